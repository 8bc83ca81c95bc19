"""The sinkage route, the paper's online estimator: slip and sinkage in, traction peak out.

Pipeline per sample (paper Fig. 1, section III): slip S (eq. 1, or measured) and
sinkage z give the soil's rating cone index RCI through the Willoughby model
(eq. 8); a recursive least squares filter with forgetting smooths it; the RCI
and the wheel load W give the mobility number Bn (eq. 2), the exact traction
peak mu_p, S_p of eq. 5 and the traction envelope of eq. 17, whose braking end
is the braking limit of the configured traction form (``traction_form``: the
locked wheel by default, or the paper's mirror of the driving peak).

terratrac estimates the soil (RCI) rather than Bn: RCI is the property of the
soil, while Bn also moves with the wheel load (load transfer, eq. 12-13).
Raised to the third power, eq. 8 is a regression that is linear in a soil
parameter,

    S = theta * phi(z, W),   theta = RCI^5,   phi = G z^3 / W^5,

so the filter is a *bias-compensated* RLS (Sakai and Arase; Zheng): slip noise
is additive in S (the regression's output), and the sinkage noise in the
regressor phi is removed from the filter's moments by the Hermite identities of
:meth:`~terratrac.models.protocols.WilloughbyInversion.regressor`. Samples are
weighted by the inverse slip-noise variance. Unlike averaging the per-sample
inversion of eq. 9 (ln RCI from ln S and ln z), this is unbiased when the slip
is close to its noise floor: a slip reading of 0.002 +/- 0.005 at cruise, or a
slightly negative one, enters as it is, carrying its (small) information;
dropping or log-transforming such readings biases RCI upward by 10-20 % on firm
soil and grass. Two filters run side by side (scalar RLS,
:func:`terratrac.estimation.rls.rls_step`), both fed the accepted samples:

* ``A`` (forgetting ``forgetting``, 0.93 as in the paper) is the reference of
  the outlier test: a sample whose own ln RCI (eq. 9) lies further from A's
  than ``filter.outlier_sigma`` times the running innovation scale, in standard
  deviations of both, is rejected (a spike). ``filter.change_samples`` rejections in a
  row mean the terrain itself has changed: both filters restart from the
  current sample;
* ``C`` (``slow_forgetting``) gives the output (``A`` when ``slow_forgetting``
  is None, the paper's single filter).

Braking samples are kept out: a slip below ``-filter.gate_sigma`` standard deviations,
and, where the body speed is given, a body decelerating faster than
``sinkage.braking_decel_mps2`` (gentle braking slips the wheels backwards by less than
the slip noise, and the regression, which assumes driving, would take them with
the wrong sign). The outlier test is made only where the slip that A predicts
from the sinkage is clear of the slip noise, so which samples are tested does
not depend on the slip noise itself.

The variance of the output is the sandwich form of the weighted least squares
estimate, scaled by the running innovation scale (so a wrong noise setting
widens the interval rather than making it over-confident); the interval of
ln RCI is ``ln(theta)/5 +/- z sigma_theta / (5 theta)`` and maps through the
monotone chain RCI -> Bn -> mu_p, S_p to the other intervals. The output holds
the last estimate whose signal-to-noise ratio theta / sigma_theta is at least
``filter.min_snr``: while cruising on firm ground the data say little, and the
estimate from the last excitation stands.

The whole recursion, every gate included, is one compiled function over one
flat state record, :func:`terratrac.estimation.sinkage_step.advance`, which the
kernels every route shares call (:mod:`terratrac.estimation.route_step`):
:meth:`OnlineEstimator.update` calls it once per sample and
:meth:`OnlineEstimator.update_many` (and :func:`estimate_batch`) call a compiled
loop over its recursion half and then compute its output half (RCI, eq. 2,
eq. 5, eq. 17, :mod:`terratrac.estimation.output_stage`) over whole arrays with
the models' vectorised faces (:class:`~terratrac.estimation.route.RouteEstimator`,
the face both routes share). The streaming object and the batch path therefore
take the same steps by construction, and their outputs agree to the last few
ulps of ``exp``/``expm1``. The settings named here are those of
:class:`~terratrac.estimation.settings.EstimatorConfig` (``forgetting``) and of
its sections (``filter.outlier_sigma``, ``sinkage.braking_decel_mps2``).
"""

from __future__ import annotations

import math

from numpy.typing import ArrayLike

from terratrac.estimation import sinkage_step as ss
from terratrac.estimation.records import pack, shared_settings
from terratrac.estimation.results import Estimate, EstimateTable
from terratrac.estimation.route import RouteEstimator, RouteKind
from terratrac.estimation.route_step import SINKAGE
from terratrac.estimation.settings import EstimatorConfig
from terratrac.models.arrays import FloatArray
from terratrac.models.protocols import BrixiusTraction, WilloughbyInversion
from terratrac.robot import Robot

__all__ = ["OnlineEstimator", "estimate_batch", "sinkage_settings"]


class OnlineEstimator(RouteEstimator):
    """The sinkage route of one wheel: one sample in, one :class:`Estimate` out.

    Every sample, informative or not, advances the filters by one step of
    forgetting; a sample that carries no information (or is rejected) only
    forgets, which leaves the estimate where it was.

    Parameters
    ----------
    robot
        The robot: tire geometry, coefficients, rolling radius, static load.
    config
        Estimator settings.
    passes
        Passes N of eq. 8 under the wheel
        (:attr:`~terratrac.estimation.layout.Mounting.passes`).
    traction_model
        Bn -> traction peak (default: exact peak of the robot's Brixius set).
    sinkage_model
        Sinkage inversion (default: Willoughby, ``passes`` passes).

    Raises
    ------
    TypeError
        If a model is not one the compiled step implements
        (:class:`~terratrac.models.protocols.BrixiusTraction`,
        :class:`~terratrac.models.protocols.WilloughbyInversion`): another
        model plugs in by adding its scalar face to :mod:`terratrac.models.scalar`.

    Examples
    --------
    Noise-free sinkage of the default robot's tire at RCI 200 kPa and 10 % slip
    (the sinkage that eq. 8 gives), three samples to warm up:

    >>> from terratrac.models.willoughby import willoughby_sinkage
    >>> from terratrac.robot import load_robot
    >>> robot = load_robot("default")
    >>> tire = robot.tire
    >>> z = willoughby_sinkage(200.0, 0.1, robot.wheel_load_kn, tire.width_m,
    ...                        tire.diameter_m, tire.section_height_m, tire.deflection_m)
    >>> est = OnlineEstimator(robot, EstimatorConfig(sinkage_noise_rel=0.0))
    >>> for k in range(3):
    ...     e = est.update(0.01 * k, sinkage_m=z, slip=0.1 + 0.001 * k)
    >>> e.valid, e.reason, round(e.rci_kpa)
    (True, 'ok', 200)
    """

    def __init__(
        self,
        robot: Robot,
        config: EstimatorConfig | None = None,
        *,
        passes: float = 1.0,
        traction_model: BrixiusTraction | None = None,
        sinkage_model: WilloughbyInversion | None = None,
    ) -> None:
        cfg = config or EstimatorConfig()
        tire = robot.tire
        self.traction_model = traction_model or BrixiusTraction(tire.coefficients)
        self.sinkage_model = sinkage_model or WilloughbyInversion(
            tire.width_m,
            tire.diameter_m,
            tire.section_height_m,
            tire.deflection_m,
            passes=passes,
        )
        traction, sinkage = self.traction_model, self.sinkage_model
        # exactly these classes: a subclass could override what the step compiles in
        if type(traction) is not BrixiusTraction or type(sinkage) is not WilloughbyInversion:
            msg = (
                "the estimator's compiled step implements BrixiusTraction and "
                f"WilloughbyInversion, got {type(traction).__name__} and "
                f"{type(sinkage).__name__}"
            )
            raise TypeError(msg)
        super().__init__(
            robot,
            cfg,
            sinkage_settings(robot, cfg, traction, sinkage),
            ss.new_state(cfg.sinkage.decel_window_samples),
            traction,
            ROUTE,
        )

    def update(
        self,
        time_s: float,
        sinkage_m: float,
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
        sinkage_m
            Measured sinkage z [m].
        body_speed_mps, wheel_speed_radps
            Body speed [m/s] and wheel angular speed [rad/s]; used for the slip
            (eq. 1) when ``slip`` is None.
        slip
            Measured slip ratio [-]; takes precedence over the speeds.
        wheel_load_kn
            Wheel load [kN]; None uses the robot's static load.

        Returns
        -------
        Estimate
            The estimate, its interval, validity and the reason code.
        """
        return self._update(
            time_s, sinkage_m, body_speed_mps, wheel_speed_radps, slip, wheel_load_kn
        )

    def update_many(
        self,
        time_s: ArrayLike,
        sinkage_m: ArrayLike,
        *,
        body_speed_mps: ArrayLike | None = None,
        wheel_speed_radps: ArrayLike | None = None,
        slip: ArrayLike | None = None,
        wheel_load_kn: ArrayLike | None = None,
    ) -> EstimateTable:
        """Fold in a whole chunk of samples at once, continuing the current state.

        Runs the recursion of :meth:`update` over every sample in turn, in one
        compiled loop, then the output stage over the whole chunk with the
        models' vectorised faces (:class:`~terratrac.estimation.route.RouteEstimator`):
        the same steps as :meth:`update` (flags, reasons and slip bit for bit),
        the same estimates to a few ulps. Chunks of one log may be passed one
        after another (the estimates are then those of one call, bit for bit),
        and mixed with :meth:`update`.

        Parameters
        ----------
        time_s, sinkage_m
            Sample times [s] and sinkages [m], equal length.
        body_speed_mps, wheel_speed_radps
            Speeds [m/s], [rad/s] for eq. 1, used when ``slip`` is None.
        slip
            Measured slip [-].
        wheel_load_kn
            Wheel load [kN]; None uses the robot's static load.

        Returns
        -------
        EstimateTable
            One row per sample.
        """
        return self._update_many(
            time_s, sinkage_m, body_speed_mps, wheel_speed_radps, slip, wheel_load_kn
        )


ROUTE = RouteKind(SINKAGE, ss.reset_filters, "sinkage_m")
"""The sinkage route (:mod:`terratrac.estimation.sinkage_step`)."""


def sinkage_settings(
    robot: Robot,
    cfg: EstimatorConfig,
    traction: BrixiusTraction,
    sinkage: WilloughbyInversion,
) -> FloatArray:
    """Return the sinkage route's settings record (:mod:`terratrac.estimation.sinkage_step`)."""
    c = traction.coefficients
    ds, dz = sinkage.sensitivities()
    gates, route = cfg.filter, cfg.sinkage
    rel2 = cfg.sinkage_noise_rel * cfg.sinkage_noise_rel
    return pack(
        ss.N_SETTINGS,
        {
            **shared_settings(robot, cfg, c),
            ss.FORGETTING: cfg.forgetting,
            ss.SLOW_FORGETTING: math.nan if cfg.slow_forgetting is None else cfg.slow_forgetting,
            ss.POWER: float(sinkage.exponent),
            ss.DS2: ds * ds,
            ss.DZ2: dz * dz,
            ss.GATE2: gates.gate_sigma**2,
            ss.BRAKING_DECEL: route.braking_decel_mps2,
            ss.DECEL_WINDOW: route.decel_window_samples,
            # a sinkage at or below this reading is a fault: -gate sigma with absolute
            # noise, 0 with relative noise only
            ss.Z_FLOOR: -gates.gate_sigma * cfg.sinkage_noise_m,
            ss.VAR_REL: rel2 / (1.0 + rel2),
            ss.VAR_ABS: cfg.sinkage_noise_m * cfg.sinkage_noise_m,
            ss.LOG_C: sinkage._log_c,  # the model's constants, as bound by its __post_init__
            ss.G: sinkage._g,
            ss.DISCREPANCY2: cfg.model_discrepancy**2,
            ss.WIDEN: route.mismatch_widening,
            ss.MISMATCH_T: route.mismatch_sigma,
            ss.MISMATCH_MIN: route.mismatch_min,
            ss.BAND_SMOOTH: route.band_smoothing,
            ss.BAND_MIN: route.band_min_samples,
            ss.OFFSET_SD: cfg.zero_slip_sinkage_sd_m,
            ss.BAND_FORGETTING: route.band_forgetting,
            ss.LEARN_REST: 1.0 if cfg.learn_zero_slip_sinkage else 0.0,
            ss.REST_ACCEL: route.rest_max_accel_mps2,
        },
    )


def estimate_batch(
    robot: Robot,
    time_s: ArrayLike,
    sinkage_m: ArrayLike,
    *,
    body_speed_mps: ArrayLike | None = None,
    wheel_speed_radps: ArrayLike | None = None,
    slip: ArrayLike | None = None,
    wheel_load_kn: ArrayLike | None = None,
    config: EstimatorConfig | None = None,
) -> EstimateTable:
    """Estimate the traction peak at every sample of a whole log (procedural form).

    Feeds every sample to a fresh :class:`OnlineEstimator` (:meth:`OnlineEstimator.update_many`).

    Parameters
    ----------
    robot
        The robot.
    time_s, sinkage_m
        Sample times [s] and sinkages [m].
    body_speed_mps, wheel_speed_radps
        Speeds for eq. 1 (when ``slip`` is None).
    slip
        Measured slip [-].
    wheel_load_kn
        Wheel load [kN] (default: the static load).
    config
        Estimator settings.

    Returns
    -------
    EstimateTable
        One row per sample.
    """
    return OnlineEstimator(robot, config).update_many(
        time_s,
        sinkage_m,
        body_speed_mps=body_speed_mps,
        wheel_speed_radps=wheel_speed_radps,
        slip=slip,
        wheel_load_kn=wheel_load_kn,
    )
