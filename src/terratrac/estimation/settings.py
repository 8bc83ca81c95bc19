"""The estimator's settings: what a user tunes, and the calibrations of each route in sections.

:class:`EstimatorConfig` holds at its top level the settings a user tunes for a
robot and its sensors: the sensors' noise, whether the noise and the zero-slip
sinkage are learned, the forgetting of the filters, the confidence of the
intervals, the discrepancy terms and the traction form. The calibrations below
them, which the reproduction's suites chose and which most users never change,
sit in frozen sections:

* :class:`FilterSettings` (``filter``): the gates, restarts and learned noise
  that every route's filter shares;
* :class:`SinkageSettings` (``sinkage``): the sinkage route's braking and rest
  tests and its slip-band mismatch test;
* :class:`TorqueSettings` (``torque``): the torque route's blocks, random walk
  and mismatch test;
* :class:`FusionSettings` (``fusion``): where two routes disagree;
* :class:`NetSettings` (``net``): the net-traction route's force balance and
  slip bins (:mod:`terratrac.estimation.net_route`).

A section's field is reached by its dotted key, in code (``cfg.torque.block_s``),
in a TOML table (``[torque] block_s = 0.2``, :func:`terratrac.config.parse`), in
:meth:`EstimatorConfig.with_keys` (``{"torque.block_s": 0.2}``) and on the command
line (``--torque.block-s 0.2``). How the sinkage sensors ride (the passes N of
eq. 8) is not a setting of the estimator but of the log:
:class:`~terratrac.estimation.layout.Mounting`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Annotated

from terratrac.config import Interval, NonNegative, Positive, Unit, replace_keys, validate
from terratrac.errors import ConfigError
from terratrac.estimation.rls import PAPER_FORGETTING
from terratrac.models.brixius import TractionForm
from terratrac.models.slip import STANDSTILL_MPS

__all__ = [
    "AT_LEAST_ONE",
    "FORGETTING_RANGE",
    "EstimatorConfig",
    "FilterSettings",
    "FusionSettings",
    "NetSettings",
    "SinkageSettings",
    "TorqueSettings",
]

FORGETTING_RANGE = Interval(0, 1, closed="right")
"""A forgetting factor lambda is in (0, 1] (1: no forgetting)."""
AT_LEAST_ONE = Interval(1, None)
"""A count of samples that must be at least one."""


@dataclass(frozen=True, slots=True)
class FilterSettings:
    """The gates, restarts and learned noise every route's filter shares (``cfg.filter``).

    Attributes
    ----------
    gate_sigma
        A slip below ``-gate_sigma`` standard deviations of its noise is braking
        (not used); a sinkage below ``-gate_sigma`` absolute standard deviations
        (or not positive, with relative noise only) is a fault. Readings between
        those and zero are noise around a small true value and are used.
    outlier_sigma
        Rejection threshold on the normalised innovation.
    scale_forgetting
        Forgetting factor of the running innovation scale.
    gap_reset_s
        A time gap longer than this [s] resets the filters.
    stuck_samples
        A used input repeated bit for bit this many times in a row counts as a
        stuck sensor (0 disables the check).
    warmup_samples
        Accepted samples after a (re)start before the estimate is ``valid``.
    min_snr
        The output estimate is updated only while theta / sigma_theta (theta =
        RCI^5) is at least this; otherwise the last such estimate is held.
    change_samples
        This many consecutive rejected samples mean the terrain has changed:
        the filters restart from the current sample.
    standstill_mps
        Speed below which eq. 1 is undefined [m/s].
    noise_forgetting
        Forgetting factor of the learned noise.
    noise_prior_samples
        Pseudo-samples of the configured noise the learned noise starts from.
    """

    gate_sigma: Annotated[float, Positive, Unit("-")] = 3.0
    outlier_sigma: Annotated[float, Positive, Unit("-")] = 5.0
    scale_forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = 0.99
    gap_reset_s: Annotated[float, Positive, Unit("s")] = 0.5
    stuck_samples: Annotated[int, NonNegative, Unit("-")] = 10
    warmup_samples: Annotated[int, AT_LEAST_ONE, Unit("-")] = 3
    min_snr: Annotated[float, Positive, Unit("-")] = 3.0
    change_samples: Annotated[int, AT_LEAST_ONE, Unit("-")] = 8
    standstill_mps: Annotated[float, NonNegative, Unit("m/s")] = STANDSTILL_MPS
    noise_forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = 0.99
    noise_prior_samples: Annotated[float, NonNegative, Unit("-")] = 20.0

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, slots=True)
class SinkageSettings:
    """The sinkage route's braking and rest tests and its slip-band test (``cfg.sinkage``).

    Attributes
    ----------
    braking_decel_mps2
        A body decelerating faster than this [m/s^2] (over the last
        ``decel_window_samples`` samples of the body speed, when it is given)
        is braking: its wheels slip backwards, by less than the slip noise when
        it brakes gently, and such samples are not used. The default is three
        standard deviations of a 0.1 s difference of a 0.01 m/s speed sensor,
        so noise alone flags almost no sample.
    decel_window_samples
        Samples over which the deceleration is measured (>= 1); the fusion's
        backward difference of the body speed (its acceleration, eq. 10-11,
        where none is logged) spans as many.
    rest_max_accel_mps2
        A speed that changes faster than this into or out of a rest (plus three
        standard deviations of its noise) is a sensor fault, not a stop: that
        rest's readings are discarded (a speed that drops out while the robot
        drives reads zero over a moving wheel's sinkage).
    mismatch_widening
        kappa: the gap between the low-slip and the high-slip estimate beyond
        twice its standard deviation, times this, is added to the interval's
        sigma of ln RCI (calibrated on the mismatch suite).
    mismatch_sigma
        A gap beyond this many standard deviations (and beyond
        ``mismatch_min``) sets ``model_mismatch``.
    mismatch_min
        The smallest gap of ln RCI that counts as a mismatch [-], between the
        slip bands and between the routes of the fusion.
    band_smoothing
        Smoothing factor of the slip that assigns a sample to the low- or the
        high-slip band.
    band_min_samples
        Samples each band needs before the gap is tested.
    band_forgetting
        Forgetting factor of the two slip-band filters: their memory must span
        a stretch of low slip and one of high slip.
    """

    braking_decel_mps2: Annotated[float, Positive, Unit("m/s^2")] = 0.4
    decel_window_samples: Annotated[int, AT_LEAST_ONE, Unit("-")] = 10
    rest_max_accel_mps2: Annotated[float, Positive, Unit("m/s^2")] = 5.0
    mismatch_widening: Annotated[float, NonNegative, Unit("-")] = 3.0
    mismatch_sigma: Annotated[float, Positive, Unit("-")] = 4.0
    mismatch_min: Annotated[float, NonNegative, Unit("-")] = 0.01
    band_smoothing: Annotated[float, Interval(0, 1, closed="right"), Unit("-")] = 0.1
    band_min_samples: Annotated[float, NonNegative, Unit("-")] = 20.0
    band_forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = 0.995

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, slots=True)
class TorqueSettings:
    """The torque route's blocks, random walk and mismatch test (``cfg.torque``).

    Attributes
    ----------
    walk_per_sqrt_s
        How fast the torque route lets the gross-traction amplitude A change: a
        random walk of ``walk A`` per square root of a second [1/sqrt(s)] (a
        Kalman filter of A; its forgetting is what the data do not replace, so a
        cruise that says little keeps what an acceleration said).
    slip_snr
        The torque route uses a block where the slip noise in the slip shape
        g(S) of eq. 3 is at most 1/k of g (k this; g as the torque predicts it):
        where the slip is within its noise (a cruise on firm soil) the
        errors-in-variables correction depends on a noise level known only
        roughly, and a 50 % error in it biases A by about ``(1/k)^2 / 2`` (1.4 %
        at k = 6). Chosen on the route suite (``terratrac.reproduce.routes``, 10
        seeds): k = 4, 6, 8 gave mu_p errors of 3.97, 1.76, 1.65 % on firm soil
        and 2.35, 2.28, 2.26 % on sand with the torque route alone.
    block_s
        The torque route averages the samples over blocks this long [s] before
        it fits them (0: every sample is a block).
    steady_slip
        The torque route leaves out a block whose mean slip moved from the last
        block's by more than this fraction (and by more than four standard
        deviations of its noise): while the slip changes, the contact force lags
        the speeds by the tire's relaxation length over the speed, and the
        points would fall off the curve of eq. 3. 0: no such test (points that
        are steady runs each, as on a single-wheel rig).
    min_speed_mps
        The torque route leaves out samples slower than this [m/s] when the slip
        comes from the speeds: the contact's slip lags the speeds' by the
        relaxation length over the speed (0.1 s at 0.5 m/s for 5 cm), and the
        speeds' noise in eq. 1 grows as one over the speed.
    amplitude_discrepancy
        Relative standard deviation of the gross-traction amplitude A that the
        torque route's data cannot tell [-] (the scatter of eq. 3 about a real
        tire; it does not shrink with the samples). Mapped through the inverse
        of eq. 3, it widens ln RCI by ``d ln Bn / d ln A`` times itself (1.7 at
        Bn = 10, 6 at Bn = 30, thousands at Bn = 100, where the amplitude has
        saturated and the route knows little of the soil: the fusion then rests
        on the sinkage route). Calibrated on the route suite
        (``terratrac.reproduce.routes``, 10 seeds, torque route alone) as the
        smallest value whose intervals cover >= 90 % on sand, firm soil and
        grass: 0.005, 0.01, 0.015 gave 88.5/91.6/87.5, 94.7/96.2/90.4 and
        97.0/97.9/92.9 %.
    max_mobility_number
        The torque route's Bn cap [-]: where the gross traction has saturated
        (``A = C1 (1 - e^{-C2 Bn})`` within ``C1 e^{-20}`` of C1 with the bias-ply
        set), the amplitude says only "firmer than this".
    mismatch_scale
        The torque route raises ``model_mismatch`` when its innovation scale (the
        mean normalised squared residual, 1 when the points scatter as their noise
        says) exceeds this: the points do not lie on the gross-traction curve of
        eq. 3.
    """

    walk_per_sqrt_s: Annotated[float, Positive, Unit("1/sqrt(s)")] = 0.02
    slip_snr: Annotated[float, Positive, Unit("-")] = 6.0
    block_s: Annotated[float, NonNegative, Unit("s")] = 0.1
    steady_slip: Annotated[float, NonNegative, Unit("-")] = 0.1
    min_speed_mps: Annotated[float, NonNegative, Unit("m/s")] = 0.5
    amplitude_discrepancy: Annotated[float, NonNegative, Unit("-")] = 0.01
    max_mobility_number: Annotated[float, Positive, Unit("-")] = 200.0
    mismatch_scale: Annotated[float, Positive, Unit("-")] = 4.0

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, slots=True)
class FusionSettings:
    """Where the routes of a drive estimate disagree (``cfg.fusion``).

    Attributes
    ----------
    mismatch_sigma
        Two routes (sinkage and torque) whose ln RCI differ by more than this
        many standard deviations of their difference (and by more than
        ``sinkage.mismatch_min``) disagree: ``model_mismatch`` is raised and the
        fused interval spans both routes' intervals.
    """

    mismatch_sigma: Annotated[float, Positive, Unit("-")] = 4.0

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, slots=True)
class NetSettings:
    """The net-traction route: the body's force balance and the slip bins (``cfg.net``).

    The route (:mod:`terratrac.estimation.net_route`) runs on a drive log with
    the forward accelerometer (``imu_accel_x_mps2``) and every logged wheel's
    torque (or motor current).

    Attributes
    ----------
    enabled
        Run the route where the log allows it (False: never; the estimate is
        then that of the sinkage and torque routes alone).
    block_s
        The samples are averaged over blocks this long [s] before the force
        balance and the slip bins take them.
    memory_s
        Memory of the balance's regression and of the slip bins [s]: both
        forget with ``exp(-block_s / memory_s)`` per block.
    min_speed_mps
        Blocks slower than this [m/s] are left out (eq. 1 and the motion
        resistance are ill-defined near rest).
    slip_bin
        Width of a slip bin of the DP/W points [-].
    steady_slip
        A wheel's block whose mean slip moved from its last block's by more than
        this [-] is left out of the bins (it still enters the balance, which holds
        at every instant): while the slip ramps, the contact's slip lags the
        speeds' by the tire's relaxation length, and the point would fall below
        the steady curve.
    load_band
        A wheel's block whose load is further than this fraction from the static
        wheel load is left out of the bins (it still enters the balance): DP/W
        at another load is another curve (its mobility number, eq. 2, goes as
        one over the load: a climb's front wheels run on a firmer-looking soil),
        and the route's peak is that of the static load [-].
    turnover_window
        Slip range below the largest bin whose slope, with every bin past it,
        tells whether the curve still rises at its maximum [-]
        (:func:`~terratrac.estimation.net_route.turned_over`).
    refit_s
        The peak (:func:`~terratrac.estimation.net_traction.net_traction_peak`)
        is recomputed from the bins at most this often [s] of log time; the
        route's columns hold it in between.
    refit_growth
        ... and only once a bin has filled or the bins have taken this fraction
        of their weight in new blocks since the last time [-] (a long steady
        drive adds little the last fit did not see; a refit's compiled curve
        fits, :mod:`~terratrac.estimation.net_fit`, cost about 1 ms).
    min_blocks
        Blocks the balance needs before the route's estimate is valid.
    torque_scale_sd
        Prior standard deviation of the torque scale (true over logged torque,
        prior 1) [-]: learned from the balance.
    resistance_prior
        Prior motion resistance ratio MR/W at zero slip [-].
    resistance_sd
        Its prior standard deviation [-].
    resistance_slope_prior
        Prior slope d(MR/W)/dS [-].
    resistance_slope_sd
        Its prior standard deviation [-].
    force_noise_n
        Prior standard deviation of a block's force-balance residual [N] (then learned).
    accel_bias_sd_mps2
        Standard deviation of an accelerometer offset [m/s^2] (a calibration
        residual, a mounting tilt delta reads ``g sin(delta)``). On level ground
        it cannot be told from the motion resistance at zero slip: it widens
        the route's interval by ``accel_bias_sd_mps2 / g`` in DP/W.
    point_sd
        Smallest standard deviation of one block's DP/W [-] (a bin of one or
        two blocks cannot estimate its own scatter).
    """

    enabled: bool = True
    block_s: Annotated[float, Positive, Unit("s")] = 0.1
    memory_s: Annotated[float, Positive, Unit("s")] = 120.0
    min_speed_mps: Annotated[float, NonNegative, Unit("m/s")] = 0.3
    slip_bin: Annotated[float, Interval(0, 1, closed="right"), Unit("-")] = 0.025
    steady_slip: Annotated[float, Positive, Unit("-")] = 0.03
    load_band: Annotated[float, Positive, Unit("-")] = 0.08
    turnover_window: Annotated[float, Positive, Unit("-")] = 0.05
    refit_s: Annotated[float, NonNegative, Unit("s")] = 1.0
    refit_growth: Annotated[float, NonNegative, Unit("-")] = 0.1
    min_blocks: Annotated[int, AT_LEAST_ONE, Unit("-")] = 30
    torque_scale_sd: Annotated[float, Positive, Unit("-")] = 0.1
    resistance_prior: Annotated[float, NonNegative, Unit("-")] = 0.1
    resistance_sd: Annotated[float, Positive, Unit("-")] = 0.1
    resistance_slope_prior: Annotated[float, NonNegative, Unit("-")] = 0.15
    resistance_slope_sd: Annotated[float, Positive, Unit("-")] = 0.2
    force_noise_n: Annotated[float, Positive, Unit("N")] = 100.0
    accel_bias_sd_mps2: Annotated[float, NonNegative, Unit("m/s^2")] = 0.05
    point_sd: Annotated[float, Positive, Unit("-")] = 0.01

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """Settings of the online estimator: what a user tunes, then the routes' calibrations.

    Attributes
    ----------
    forgetting
        Forgetting factor of the fast filters (paper: 0.93).
    slow_forgetting
        Forgetting factor of the slow filter that gives the estimate; ``None``
        gives the paper's single filter. 0.99 (a memory of 100 samples, 1 s at
        100 Hz, longer where the held output waits for enough signal) follows
        the mismatch suite's drift (RCI up 50 % over 30 m) with a lag of about
        3 s (2 s on sand to 4 s on grass, ``bench/tracking_bench.py``); 0.995
        (paper mode) lags it by 4.5 s, which is 5 % of mu_p on sand, for
        1/sqrt(2) of the noise.
    slip_noise
        Standard deviation of a measured slip [-] (used with a ``slip`` input).
    body_speed_noise_mps, wheel_speed_noise_radps
        Standard deviations of the speed sensors [m/s], [rad/s] (used when the
        slip is computed from the speeds).
    sinkage_noise_rel, sinkage_noise_m
        Relative [-] and absolute [m] standard deviation of the sinkage sensor,
        combined as ``sqrt(abs^2 + (rel z)^2)``.
    torque_noise_nm
        Standard deviation of a wheel-torque reading [N m] (the torque route's
        prior when ``learn_noise``; a torque from a motor current carries the
        current's noise times the torque constant).
    learn_noise
        Learn the sinkage and slip (or speed) noise from the differences of
        consecutive readings (the configured noise levels are then the prior,
        worth ``filter.noise_prior_samples`` samples); False uses them as given.
    learn_zero_slip_sinkage
        Learn the sinkage at zero slip (static sinkage plus laser offset) where
        the slip is zero by definition, at rest: both speeds below
        ``filter.standstill_mps`` (or, with a measured slip, the body speed below
        it and the slip within ``filter.gate_sigma`` of its noise of zero). Those
        samples are ``standstill``. When a rest ends, entered and left as a robot
        can (see ``sinkage.rest_max_accel_mps2``), the mean of its readings
        becomes the zero-slip sinkage: it is subtracted from every reading after
        it (the last such rest wins). ``zero_slip_sinkage_sd_m`` still widens the
        interval: a wheel's sinkage at rest need not be its sinkage rolling at
        zero slip.
    zero_slip_sinkage_sd_m
        Standard deviation of a sinkage at zero slip that the data may hold and
        eq. 8 does not (a laser offset, a static sinkage) [m]. It widens the
        interval of ln RCI by ``3/5 sigma / z`` at the sinkage level z (eq. 9):
        little on soft soil, much where the sinkage is a millimetre. Set it to
        the laser's calibration uncertainty; 0 trusts the zero of the reading.
    model_discrepancy
        Standard deviation of ln RCI added to every interval [-]: what neither
        the data nor the model can tell (a tire width or load the robot is
        wrongly told, the scatter of the empirical models). It does not shrink
        with the number of samples. Calibrated on the mismatch suite
        (``terratrac.reproduce.mismatch``) as the smallest value whose intervals
        cover a tire width 10 % wrong (README, "When the soil and the sensors
        are not the model"; a wrong wheel load cancels in Bn).
    confidence
        Level of the reported intervals.
    traction_form
        Form of the braking end of the output (``mu_peak_braking``,
        ``slip_peak_braking``, ``min_traction_kn``), see
        :data:`~terratrac.models.brixius.TractionForm`: ``"physical"`` (the
        locked wheel, where motion resistance adds to the braking force) or
        ``"paper"`` (the mirror of the driving peak, eq. 5 and 17 as printed).
        The driving peak is the same in both.
    filter, sinkage, torque, fusion, net
        The calibrations: :class:`FilterSettings`, :class:`SinkageSettings`,
        :class:`TorqueSettings`, :class:`FusionSettings`, :class:`NetSettings`.
    """

    forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = PAPER_FORGETTING
    slow_forgetting: Annotated[float | None, FORGETTING_RANGE, Unit("-")] = 0.99
    slip_noise: Annotated[float, Positive, Unit("-")] = 0.005
    body_speed_noise_mps: Annotated[float, NonNegative, Unit("m/s")] = 0.01
    wheel_speed_noise_radps: Annotated[float, NonNegative, Unit("rad/s")] = 0.01
    sinkage_noise_rel: Annotated[float, NonNegative, Unit("-")] = 0.05
    sinkage_noise_m: Annotated[float, NonNegative, Unit("m")] = 0.0
    torque_noise_nm: Annotated[float, Positive, Unit("N m")] = 2.0
    learn_noise: bool = True
    learn_zero_slip_sinkage: bool = True
    zero_slip_sinkage_sd_m: Annotated[float, NonNegative, Unit("m")] = 0.0005
    model_discrepancy: Annotated[float, NonNegative, Unit("-")] = 0.05
    confidence: Annotated[float, Interval(0, 1, closed="neither"), Unit("-")] = 0.95
    traction_form: TractionForm = "physical"
    filter: FilterSettings = field(default_factory=FilterSettings)
    sinkage: SinkageSettings = field(default_factory=SinkageSettings)
    torque: TorqueSettings = field(default_factory=TorqueSettings)
    fusion: FusionSettings = field(default_factory=FusionSettings)
    net: NetSettings = field(default_factory=NetSettings)

    @classmethod
    def paper_mode(cls) -> EstimatorConfig:
        """Return the settings of the estimator's own world (the paper's best case).

        The slow filter of the reproduction's Table II (0.995), the noise as
        configured (not learned), the zero-slip sinkage neither learned at rest
        nor unknown, no model discrepancy and no widening by the slip bands: the
        intervals of a log made by exactly the
        models the estimator inverts, with the noise it assumes. Table II and the
        coverage study of the reproduction use it; the mismatch suite uses the
        defaults. The paper's estimator has no net-traction route: it is off.
        """
        return cls(
            slow_forgetting=0.995,
            learn_noise=False,
            learn_zero_slip_sinkage=False,
            model_discrepancy=0.0,
            zero_slip_sinkage_sd_m=0.0,
            sinkage=SinkageSettings(mismatch_widening=0.0),
            net=NetSettings(enabled=False),
        )

    def with_keys(self, changes: Mapping[str, object]) -> EstimatorConfig:
        """Return a copy with values replaced by key path (``{"torque.block_s": 0.2}``).

        Parameters
        ----------
        changes
            Dotted key paths (a top-level name, or ``section.name``) and their values.

        Returns
        -------
        EstimatorConfig
            The new, validated settings.

        Raises
        ------
        ConfigError
            On an unknown key (with a did-you-mean) or an invalid value, naming the key path.

        Examples
        --------
        >>> EstimatorConfig().with_keys({"torque.block_s": 0.2, "confidence": 0.9}).torque.block_s
        0.2
        """
        return replace_keys(self, changes)

    def __post_init__(self) -> None:
        validate(self)  # the ranges declared on the fields (terratrac.config)
        if self.body_speed_noise_mps == 0 and self.wheel_speed_noise_radps == 0:
            msg = "body_speed_noise_mps and wheel_speed_noise_radps cannot both be 0"
            raise ConfigError(msg, key="body_speed_noise_mps")
