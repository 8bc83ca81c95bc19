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
RCI through eq. 2. The recursion is :mod:`terratrac.estimation._torque_step`;
its output half (RCI, Bn, the peak of eq. 5 and the envelope of eq. 17, with
their intervals) is the sinkage route's, so :class:`TorqueEstimator` returns the
same :class:`~terratrac.estimation.estimator.Estimate` and
:class:`~terratrac.estimation.estimator.EstimateTable` as
:class:`~terratrac.estimation.estimator.OnlineEstimator`.

What the torque route needs that the sinkage route does not: the wheel's inertia
J (``Robot.wheel_inertia_kgm2``) and a torque that is the wheel's (a motor
current times the torque constant and the gear ratio). What it does not need:
any sinkage. Its weak spots: firm soil, where the amplitude saturates (A within
0.5 % of C1 beyond Bn = 50 with the bias-ply set) so that its interval of Bn is
wide, while the peak of eq. 5, for the same reason, depends little on Bn; and a
slip within its noise (a cruise on firm soil), whose samples it leaves out
(``torque_slip_snr``) and holds what the last acceleration said.
"""

from __future__ import annotations

import math
from functools import partial
from statistics import NormalDist

import numpy as np
from numpy.typing import ArrayLike

from terratrac.estimation import _step
from terratrac.estimation import _torque_step as ts
from terratrac.estimation._step import REASONS
from terratrac.estimation.estimator import (
    _FLOAT_COLUMNS,
    _NOT_GIVEN,
    _REASON_OBJECTS,
    Estimate,
    EstimateTable,
    EstimatorConfig,
    _column,
    _new_estimate,
    _settings,
)
from terratrac.models._array import FloatArray
from terratrac.models.brixius import mobility_number_coefficient
from terratrac.models.protocols import BrixiusTraction, WilloughbyInversion
from terratrac.robot import Robot


class TorqueEstimator:
    """Streaming torque route of one wheel: one sample in, one :class:`Estimate` out.

    Parameters
    ----------
    robot
        The robot: tire, coefficients, rolling radius, wheel inertia, static load.
    config
        Estimator settings (the ``torque_*`` fields, the gates, the noise of the
        speeds, ``slow_forgetting`` as the filter's forgetting factor).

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
        self.robot = robot
        self.config = cfg = config or EstimatorConfig()
        tire = robot.tire
        traction = BrixiusTraction(tire.coefficients)
        sinkage = WilloughbyInversion(
            tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m
        )
        self._out_settings = _settings(robot, cfg, traction, sinkage)
        self._settings = torque_settings(robot, cfg)
        self._peak = traction.peak
        self._braking = partial(traction.braking, form="physical")
        self._state = ts.new_state()
        self._out = np.empty(_step.N_OUTPUTS)
        self._step: ts.TorqueStepFunction | None = None

    def reset(self) -> None:
        """Forget the terrain (the input history for time order is kept)."""
        ts.reset_filter(self._state)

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
        step = self._step
        if step is None:
            step = self._step = ts.step_kernel()
        mode, s, w, om = _mode(slip, wheel_load_kn, wheel_speed_radps)
        out = self._out
        code, valid, used, mismatch = step(
            float(time_s),
            float(torque_nm),
            math.nan if body_speed_mps is None else float(body_speed_mps),
            om,
            s,
            w,
            mode,
            self._state,
            self._settings,
            self._out_settings,
            out,
        )
        return _new_estimate(Estimate, (*out.tolist(), valid, used, mismatch, REASONS[code]))

    def advance_many(
        self,
        time_s: ArrayLike,
        torque_nm: ArrayLike,
        *,
        body_speed_mps: ArrayLike | None = None,
        wheel_speed_radps: ArrayLike | None = None,
        slip: ArrayLike | None = None,
        wheel_load_kn: ArrayLike | None = None,
    ) -> RouteRecursion:
        """Run the recursion over a chunk without the output stage.

        Parameters
        ----------
        time_s, torque_nm, body_speed_mps, wheel_speed_radps, slip, wheel_load_kn
            As :meth:`update_many`.

        Returns
        -------
        RouteRecursion
            The raw output record (held ln RCI and sigma in the ``rci_kpa`` and
            ``rci_kpa_lo`` rows, the load in ``mobility_number``'s) and the flags.
        """
        t = _column(time_s, None, "time_s")
        n = t.size
        torque = _column(torque_nm, n, "wheel_torque_nm")
        v = _column(body_speed_mps, n, "body_speed_mps")
        om = _column(wheel_speed_radps, n, "wheel_speed_radps")
        mode = ts.SPEED_GIVEN if wheel_speed_radps is not None else 0
        s = _NOT_GIVEN
        if slip is not None:
            s = _column(slip, n, "slip")
            mode |= _step.SLIP_GIVEN
        w = _NOT_GIVEN
        if wheel_load_kn is not None:
            w = _column(wheel_load_kn, n, "wheel_load_kn")
            mode |= _step.LOAD_GIVEN
        rec = RouteRecursion.empty(n)
        ts.run_kernel()(
            t,
            torque,
            v,
            om,
            s,
            w,
            mode,
            self._state,
            self._settings,
            rec.out,
            rec.valid,
            rec.used,
            rec.code,
            rec.mismatch,
        )
        return rec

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
        rec = self.advance_many(
            time_s,
            torque_nm,
            body_speed_mps=body_speed_mps,
            wheel_speed_radps=wheel_speed_radps,
            slip=slip,
            wheel_load_kn=wheel_load_kn,
        )
        return rec.table(self._out_settings, self._peak, self._braking)


class RouteRecursion:
    """The recursion half of a route over a chunk: the raw output record and the flags.

    Attributes
    ----------
    out
        Shape ``(22, n)``: the output record as :func:`terratrac.estimation._step.run`
        leaves it (held ln RCI in the ``rci_kpa`` row, its sigma in ``rci_kpa_lo``'s,
        the sample's load in ``mobility_number``'s).
    valid, used, mismatch
        Flags per sample.
    code
        Reason codes (int8, indices into :data:`REASONS`).
    """

    __slots__ = ("code", "mismatch", "out", "used", "valid")

    def __init__(
        self,
        out: FloatArray,
        valid: np.ndarray,
        used: np.ndarray,
        code: np.ndarray,
        mismatch: np.ndarray,
    ) -> None:
        self.out = out
        self.valid = valid
        self.used = used
        self.code = code
        self.mismatch = mismatch

    @classmethod
    def empty(cls, n: int) -> RouteRecursion:
        """Return buffers for ``n`` samples."""
        return cls(
            np.empty((_step.N_OUTPUTS, n)),
            np.empty(n, dtype=bool),
            np.empty(n, dtype=bool),
            np.empty(n, dtype=np.int8),
            np.empty(n, dtype=bool),
        )

    def table(
        self, out_settings: FloatArray, peak: _step.PeakFunction, braking: _step.PeakFunction
    ) -> EstimateTable:
        """Run the output stage over the record and return the estimate table (consumes it)."""
        _step.emit_many(out_settings, peak, braking, self.out, self.valid)
        cols: dict[str, np.ndarray] = dict(zip(_FLOAT_COLUMNS, self.out, strict=True))
        cols["valid"] = self.valid
        cols["used"] = self.used
        cols["model_mismatch"] = self.mismatch
        cols["reason"] = _REASON_OBJECTS[self.code]
        return EstimateTable(cols, reason_code=self.code)


def _mode(
    slip: float | None, load: float | None, wheel_speed: float | None
) -> tuple[int, float, float, float]:
    """Return the mode bits and the slip, load and wheel speed as floats (NaN: not given)."""
    mode = 0
    s = w = om = math.nan
    if slip is not None:
        mode |= _step.SLIP_GIVEN
        s = float(slip)
    if load is not None:
        mode |= _step.LOAD_GIVEN
        w = float(load)
    if wheel_speed is not None:
        mode |= ts.SPEED_GIVEN
        om = float(wheel_speed)
    return mode, s, w, om


def torque_settings(robot: Robot, cfg: EstimatorConfig) -> FloatArray:
    """Return the torque route's settings record (see :mod:`terratrac.estimation._torque_step`)."""
    tire = robot.tire
    c = tire.coefficients
    par = np.empty(ts.N_SETTINGS)
    par[ts.WALK] = cfg.torque_walk_per_sqrt_s
    par[ts.SCALE_FORGETTING] = cfg.scale_forgetting
    par[ts.OUTLIER2] = cfg.outlier_sigma**2
    par[ts.WARMUP] = cfg.warmup_samples
    par[ts.MIN_SNR] = cfg.min_snr
    par[ts.CHANGE_RUN] = cfg.change_samples
    par[ts.GATE_SIGMA] = cfg.gate_sigma
    par[ts.Z_CONF] = NormalDist().inv_cdf(0.5 + cfg.confidence / 2)
    par[ts.GAP_RESET_S] = cfg.gap_reset_s
    par[ts.STUCK_SAMPLES] = cfg.stuck_samples
    par[ts.SLIP_NOISE] = cfg.slip_noise
    par[ts.SPEED_NOISE] = math.hypot(
        cfg.body_speed_noise_mps, robot.radius_m * cfg.wheel_speed_noise_radps
    )
    par[ts.WHEEL_SPEED_NOISE] = cfg.wheel_speed_noise_radps
    par[ts.RADIUS] = robot.radius_m
    par[ts.STANDSTILL_SPEED] = cfg.standstill_mps
    par[ts.STATIC_LOAD] = robot.wheel_load_kn
    par[ts.INERTIA] = robot.wheel_inertia_kgm2
    par[ts.TORQUE_NOISE] = cfg.torque_noise_nm
    par[ts.LEARN_NOISE] = 1.0 if cfg.learn_noise else 0.0
    par[ts.NOISE_FORGETTING] = cfg.noise_forgetting
    par[ts.NOISE_PRIOR] = cfg.noise_prior_samples
    par[ts.C4] = c.c4
    par[ts.C1] = c.c1
    par[ts.C2] = c.c2
    par[ts.C3] = c.c3
    par[ts.BN_PER_RCI] = mobility_number_coefficient(
        tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m
    )
    par[ts.BN_MAX] = cfg.torque_max_mobility_number
    par[ts.AMP_DISCREPANCY] = cfg.torque_amplitude_discrepancy
    par[ts.MISMATCH_SCALE] = cfg.torque_mismatch_scale
    par[ts.SLIP_SNR] = cfg.torque_slip_snr
    par[ts.BLOCK_S] = cfg.torque_block_s
    par[ts.STEADY_SLIP] = cfg.torque_steady_slip
    par[ts.MIN_SPEED] = cfg.torque_min_speed_mps
    return par


__all__ = ["TorqueEstimator", "torque_settings"]
