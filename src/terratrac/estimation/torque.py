"""The torque route: the soil from wheel torque and slip, without a sinkage sensor.

Every field robot knows its wheel speeds and its motor torques (or currents).
The wheel's torque balance (eq. 16, physical form), ``J domega/dt = T - r GT W``,
turns each sample into a measured gross traction ratio
``GT/W = (T - J domega/dt) / (r W)``
(:func:`~terratrac.models.torque.gross_traction_ratio_from_torque`), a point on
the curve of eq. 3, ``GT/W = A g(S) + C4``. A scalar Kalman filter of the
amplitude A (at the robot's static load; a sample at another load is scaled by
eq. 2 and 3) gives Bn through
:func:`~terratrac.models.torque.mobility_number_of_amplitude`, and the soil's
RCI through eq. 2. The recursion is :mod:`terratrac.estimation.torque_step`;
its output half (RCI, Bn, the peak of eq. 5 and the envelope of eq. 17, with
their intervals) is the sinkage route's, so :class:`TorqueEstimator` returns the
same :class:`~terratrac.estimation.results.Estimate` and
:class:`~terratrac.estimation.results.EstimateTable` as
:class:`~terratrac.estimation.sinkage.OnlineEstimator`, through the face both
routes share (:class:`~terratrac.estimation.route.RouteEstimator`).

What the torque route needs that the sinkage route does not: the wheel's inertia
J (``Robot.wheel_inertia_kgm2``) and a torque that is the wheel's (a motor
current times the torque constant and the gear ratio). What it does not need:
any sinkage. Its weak spots: firm soil, where the amplitude saturates (A within
0.5 % of C1 beyond Bn = 50 with the bias-ply set) so that its interval of Bn is
wide, while the peak of eq. 5, for the same reason, depends little on Bn; and a
slip within its noise (a cruise on firm soil), whose samples it leaves out
(``torque.slip_snr``) and holds what the last acceleration said.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from terratrac.estimation import torque_step as ts
from terratrac.estimation.records import pack, shared_settings
from terratrac.estimation.results import Estimate, EstimateTable
from terratrac.estimation.route import RouteEstimator, RouteKind
from terratrac.estimation.route_step import TORQUE
from terratrac.estimation.settings import EstimatorConfig
from terratrac.models.arrays import FloatArray
from terratrac.models.protocols import BrixiusTraction
from terratrac.robot import Robot


class TorqueEstimator(RouteEstimator):
    """Streaming torque route of one wheel: one sample in, one :class:`Estimate` out.

    Parameters
    ----------
    robot
        The robot: tire, coefficients, rolling radius, wheel inertia, static load.
    config
        Estimator settings (the ``torque`` section, the gates, the noise of the
        speeds and of the torque).

    Examples
    --------
    Noise-free torque of the default robot's wheel on a soil of Bn = 10 at its
    static load (RCI 200.204 kPa, eq. 2) at slips rising from 0.05 to 0.2 over
    5 s, each in a steady state (``GT/W = A g(S) + C4``), with the noise of a
    clean log:

    >>> import numpy as np
    >>> from terratrac.models.brixius import gross_traction_ratio
    >>> from terratrac.robot import load_robot
    >>> robot = load_robot("default")
    >>> slip = np.linspace(0.05, 0.2, 500)
    >>> torque = gross_traction_ratio(slip, 10.0) * robot.radius_m * robot.wheel_load_kn * 1e3
    >>> est = TorqueEstimator(robot, EstimatorConfig(learn_noise=False, slip_noise=1e-6))
    >>> table = est.update_many(np.arange(500) * 0.01, torque, slip=slip)
    >>> round(float(table["rci_kpa"][-1]), 3)
    200.204
    """

    def __init__(self, robot: Robot, config: EstimatorConfig | None = None) -> None:
        cfg = config or EstimatorConfig()
        traction = BrixiusTraction(robot.tire.coefficients)
        super().__init__(robot, cfg, torque_settings(robot, cfg), ts.new_state(), traction, ROUTE)

    def update(
        self,
        time_s: float,
        torque_nm: float,
        *,
        body_speed_mps: float | None = None,
        wheel_speed_radps: float | None = None,
        slip: float | None = None,
        wheel_load_kn: float | None = None,
    ) -> Estimate:
        """Fold in one sample and return the estimate after it.

        Parameters
        ----------
        time_s
            Sample time [s], strictly increasing.
        torque_nm
            Drive torque at the wheel [N m].
        body_speed_mps, wheel_speed_radps
            Body speed [m/s] and wheel speed [rad/s]: the slip (eq. 1) when
            ``slip`` is None, and the wheel speed's derivative the inertia term.
        slip
            Measured slip [-]; takes precedence over the speeds for the slip.
        wheel_load_kn
            Wheel load [kN]; None uses the robot's static load.

        Returns
        -------
        Estimate
            The estimate (``slip_band_gap`` is NaN: the torque route has no bands).
        """
        return self._update(
            time_s, torque_nm, body_speed_mps, wheel_speed_radps, slip, wheel_load_kn
        )

    def update_many(
        self,
        time_s: ArrayLike,
        torque_nm: ArrayLike,
        *,
        body_speed_mps: ArrayLike | None = None,
        wheel_speed_radps: ArrayLike | None = None,
        slip: ArrayLike | None = None,
        wheel_load_kn: ArrayLike | None = None,
    ) -> EstimateTable:
        """Fold in a whole chunk at once, continuing the current state.

        The same steps as :meth:`update` (flags, reasons and slip bit for bit;
        the estimates to a few ulps, the output stage running vectorised).

        Parameters
        ----------
        time_s, torque_nm
            Sample times [s] and wheel torques [N m], equal length.
        body_speed_mps, wheel_speed_radps
            Speeds [m/s], [rad/s].
        slip
            Measured slip [-].
        wheel_load_kn
            Wheel load [kN].

        Returns
        -------
        EstimateTable
            One row per sample, the columns of the sinkage route.
        """
        return self._update_many(
            time_s, torque_nm, body_speed_mps, wheel_speed_radps, slip, wheel_load_kn
        )


ROUTE = RouteKind(TORQUE, ts.reset_filter, "wheel_torque_nm")
"""The torque route (:mod:`terratrac.estimation.torque_step`)."""


def torque_settings(robot: Robot, cfg: EstimatorConfig) -> FloatArray:
    """Return the torque route's settings record (:mod:`terratrac.estimation.torque_step`)."""
    c = robot.tire.coefficients
    route = cfg.torque
    return pack(
        ts.N_SETTINGS,
        {
            **shared_settings(robot, cfg, c),
            ts.WALK: route.walk_per_sqrt_s,
            ts.WHEEL_SPEED_NOISE: cfg.wheel_speed_noise_radps,
            ts.INERTIA: robot.wheel_inertia_kgm2,
            ts.TORQUE_NOISE: cfg.torque_noise_nm,
            ts.C4: c.c4,
            ts.BN_MAX: route.max_mobility_number,
            ts.MISMATCH_SCALE: route.mismatch_scale,
            ts.SLIP_SNR: route.slip_snr,
            ts.BLOCK_S: route.block_s,
            ts.AMP_DISCREPANCY: route.amplitude_discrepancy,
            ts.STEADY_SLIP: route.steady_slip,
            ts.MIN_SPEED: route.min_speed_mps,
        },
    )


__all__ = ["TorqueEstimator", "torque_settings"]
