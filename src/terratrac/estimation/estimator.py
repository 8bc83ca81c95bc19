"""The online traction estimator: slip and sinkage in, traction peak out.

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
  than ``outlier_sigma`` times the running innovation scale, in standard
  deviations of both, is rejected (a spike). ``change_samples`` rejections in a
  row mean the terrain itself has changed: both filters restart from the
  current sample;
* ``C`` (``slow_forgetting``) gives the output (``A`` when ``slow_forgetting``
  is None, the paper's single filter).

Braking samples are kept out: a slip below ``-gate_sigma`` standard deviations,
and, where the body speed is given, a body decelerating faster than
``braking_decel_mps2`` (gentle braking slips the wheels backwards by less than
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
``min_snr``: while cruising on firm ground the data say little, and the
estimate from the last excitation stands.

The whole recursion, every gate included, is one compiled function over one
flat state record, :func:`terratrac.estimation._step.step`:
:meth:`OnlineEstimator.update` calls it once per sample and
:meth:`OnlineEstimator.update_many` (and :func:`estimate_batch`) call a compiled
loop over its recursion half and then compute its output half (RCI, eq. 2,
eq. 5, eq. 17) over whole arrays with the models' vectorised faces. The
streaming object and the batch path therefore take the same steps by
construction, and their outputs agree to the last few ulps of ``exp``/``expm1``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from functools import partial
from statistics import NormalDist
from typing import TYPE_CHECKING, Annotated, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.config import Interval, NonNegative, Positive, Unit, validate
from terratrac.errors import ConfigError
from terratrac.estimation import _step
from terratrac.estimation._step import REASONS
from terratrac.estimation.rls import PAPER_FORGETTING
from terratrac.models._array import FloatArray, as_float
from terratrac.models.brixius import TractionForm, mobility_number_coefficient
from terratrac.models.protocols import (
    BrixiusTraction,
    WilloughbyInversion,
)
from terratrac.models.slip import STANDSTILL_MPS
from terratrac.results import Result, import_pandas
from terratrac.robot import Robot

if TYPE_CHECKING:  # pragma: no cover - typing only
    from pandas import DataFrame  # type: ignore[import-untyped,unused-ignore]


FORGETTING_RANGE = Interval(0, 1, closed="right")
"""A forgetting factor lambda is in (0, 1] (1: no forgetting)."""
AT_LEAST_ONE = Interval(1, None)
"""A count of samples that must be at least one."""


@dataclass(frozen=True, slots=True)
class EstimatorConfig:
    """Settings of the online estimator.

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
    braking_decel_mps2
        A body decelerating faster than this [m/s^2] (over the last
        ``decel_window_samples`` samples of the body speed, when it is given)
        is braking: its wheels slip backwards, by less than the slip noise when
        it brakes gently, and such samples are not used. The default is three
        standard deviations of a 0.1 s difference of a 0.01 m/s speed sensor,
        so noise alone flags almost no sample.
    decel_window_samples
        Samples over which the deceleration is measured (>= 1).
    change_samples
        This many consecutive rejected samples mean the terrain has changed:
        the filters restart from the current sample.
    min_snr
        The output estimate is updated only while theta / sigma_theta (theta =
        RCI^5) is at least this; otherwise the last such estimate is held.
    confidence
        Level of the reported intervals.
    standstill_mps
        Speed below which eq. 1 is undefined [m/s].
    traction_form
        Form of the braking end of the output (``mu_peak_braking``,
        ``slip_peak_braking``, ``min_traction_kn``), see
        :data:`~terratrac.models.brixius.TractionForm`: ``"physical"`` (the
        locked wheel, where motion resistance adds to the braking force) or
        ``"paper"`` (the mirror of the driving peak, eq. 5 and 17 as printed).
        The driving peak is the same in both.
    passes
        Passes N of eq. 8 under the logged wheel: 1 for a front wheel on fresh
        soil, 2 for a rear wheel running in the front wheel's rut.
    rear_passes
        Passes N of eq. 8 under the rear wheels of a multi-wheel log
        (:class:`~terratrac.estimation.drive.DriveEstimator`): 1 (the paper's
        world) for a laser that reads the sinkage of a fresh pass, 2 where the
        rear wheels run in the front wheels' ruts and their laser reads from the
        undisturbed surface.
    learn_noise
        Learn the sinkage and slip (or speed) noise from the differences of
        consecutive readings (the configured noise levels are then the prior,
        worth ``noise_prior_samples`` samples); False uses them as given.
    noise_forgetting
        Forgetting factor of the learned noise.
    noise_prior_samples
        Pseudo-samples of the configured noise the learned noise starts from.
    model_discrepancy
        Standard deviation of ln RCI added to every interval [-]: what neither
        the data nor the model can tell (a tire width or load the robot is
        wrongly told, the scatter of the empirical models). It does not shrink
        with the number of samples. Calibrated on the mismatch suite
        (``terratrac.reproduce.mismatch``) as the smallest value whose intervals
        cover a tire width 10 % wrong (README, "When the soil and the sensors
        are not the model"; a wrong wheel load cancels in Bn).
    mismatch_widening
        kappa: the gap between the low-slip and the high-slip estimate beyond
        twice its standard deviation, times this, is added to the interval's
        sigma of ln RCI (calibrated on the mismatch suite).
    mismatch_sigma
        A gap beyond this many standard deviations (and beyond
        ``mismatch_min``) sets ``model_mismatch``.
    mismatch_min
        The smallest gap of ln RCI that counts as a mismatch [-].
    band_smoothing
        Smoothing factor of the slip that assigns a sample to the low- or the
        high-slip band.
    band_min_samples
        Samples each band needs before the gap is tested.
    band_forgetting
        Forgetting factor of the two slip-band filters: their memory must span
        a stretch of low slip and one of high slip.
    learn_zero_slip_sinkage
        Learn the sinkage at zero slip (static sinkage plus laser offset) where
        the slip is zero by definition, at rest: both speeds below
        ``standstill_mps`` (or, with a measured slip, the body speed below it and
        the slip within ``gate_sigma`` of its noise of zero). Those samples are
        ``standstill``. When a rest ends, entered and left as a robot can (see
        ``rest_max_accel_mps2``), the mean of its readings becomes the zero-slip
        sinkage: it is subtracted from every reading after it (the last such
        rest wins). ``zero_slip_sinkage_sd_m`` still widens the interval: a
        wheel's sinkage at rest need not be its sinkage rolling at zero slip.
    rest_max_accel_mps2
        A speed that changes faster than this into or out of a rest (plus three
        standard deviations of its noise) is a sensor fault, not a stop: that
        rest's readings are discarded (a speed that drops out while the robot
        drives reads zero over a moving wheel's sinkage).
    torque_noise_nm
        Standard deviation of a wheel-torque reading [N m] (the torque route's
        prior when ``learn_noise``; a torque from a motor current carries the
        current's noise times the torque constant).
    torque_walk_per_sqrt_s
        How fast the torque route lets the gross-traction amplitude A change: a
        random walk of ``walk A`` per square root of a second [1/sqrt(s)] (a
        Kalman filter of A; its forgetting is what the data do not replace, so a
        cruise that says little keeps what an acceleration said).
    torque_slip_snr
        The torque route uses a block where the slip noise in the slip shape
        g(S) of eq. 3 is at most 1/k of g (k this; g as the torque predicts it):
        where the slip is within its noise (a cruise on firm soil) the
        errors-in-variables correction depends on a noise level known only
        roughly, and a 50 % error in it biases A by about ``(1/k)^2 / 2`` (1.4 %
        at k = 6). Chosen on the route suite (``terratrac.reproduce.routes``, 10
        seeds): k = 4, 6, 8 gave mu_p errors of 3.97, 1.76, 1.65 % on firm soil
        and 2.35, 2.28, 2.26 % on sand with the torque route alone.
    torque_steady_slip
        The torque route leaves out a block whose mean slip moved from the last
        block's by more than this fraction (and by more than four standard
        deviations of its noise): while the slip changes, the contact force lags
        the speeds by the tire's relaxation length over the speed, and the
        points would fall off the curve of eq. 3. 0: no such test (points that
        are steady runs each, as on a single-wheel rig).
    torque_min_speed_mps
        The torque route leaves out samples slower than this [m/s] when the slip
        comes from the speeds: the contact's slip lags the speeds' by the
        relaxation length over the speed (0.1 s at 0.5 m/s for 5 cm), and the
        speeds' noise in eq. 1 grows as one over the speed.
    torque_amplitude_discrepancy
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
    torque_max_mobility_number
        The torque route's Bn cap [-]: where the gross traction has saturated
        (``A = C1 (1 - e^{-C2 Bn})`` within ``C1 e^{-20}`` of C1 with the bias-ply
        set), the amplitude says only "firmer than this".
    torque_mismatch_scale
        The torque route raises ``model_mismatch`` when its innovation scale (the
        mean normalised squared residual, 1 when the points scatter as their noise
        says) exceeds this: the points do not lie on the gross-traction curve of
        eq. 3.
    route_mismatch_sigma
        Two routes (sinkage and torque) whose ln RCI differ by more than this
        many standard deviations of their difference (and by more than
        ``mismatch_min``) disagree: ``model_mismatch`` is raised and the fused
        interval spans both routes' intervals.
    zero_slip_sinkage_sd_m
        Standard deviation of a sinkage at zero slip that the data may hold and
        eq. 8 does not (a laser offset, a static sinkage) [m]. It widens the
        interval of ln RCI by ``3/5 sigma / z`` at the sinkage level z (eq. 9):
        little on soft soil, much where the sinkage is a millimetre. Set it to
        the laser's calibration uncertainty; 0 trusts the zero of the reading.
    """

    forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = PAPER_FORGETTING
    slow_forgetting: Annotated[float | None, FORGETTING_RANGE, Unit("-")] = 0.99
    slip_noise: Annotated[float, Positive, Unit("-")] = 0.005
    body_speed_noise_mps: Annotated[float, NonNegative, Unit("m/s")] = 0.01
    wheel_speed_noise_radps: Annotated[float, NonNegative, Unit("rad/s")] = 0.01
    sinkage_noise_rel: Annotated[float, NonNegative, Unit("-")] = 0.05
    sinkage_noise_m: Annotated[float, NonNegative, Unit("m")] = 0.0
    gate_sigma: Annotated[float, Positive, Unit("-")] = 3.0
    outlier_sigma: Annotated[float, Positive, Unit("-")] = 5.0
    scale_forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = 0.99
    gap_reset_s: Annotated[float, Positive, Unit("s")] = 0.5
    stuck_samples: Annotated[int, NonNegative, Unit("-")] = 10
    warmup_samples: Annotated[int, AT_LEAST_ONE, Unit("-")] = 3
    min_snr: Annotated[float, Positive, Unit("-")] = 3.0
    change_samples: Annotated[int, AT_LEAST_ONE, Unit("-")] = 8
    braking_decel_mps2: Annotated[float, Positive, Unit("m/s^2")] = 0.4
    decel_window_samples: Annotated[int, AT_LEAST_ONE, Unit("-")] = 10
    confidence: Annotated[float, Interval(0, 1, closed="neither"), Unit("-")] = 0.95
    standstill_mps: Annotated[float, NonNegative, Unit("m/s")] = STANDSTILL_MPS
    traction_form: TractionForm = "physical"
    passes: Annotated[float, Interval(1, None), Unit("-")] = 1.0
    rear_passes: Annotated[float, Interval(1, None), Unit("-")] = 1.0
    learn_noise: bool = True
    noise_forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = 0.99
    noise_prior_samples: Annotated[float, NonNegative, Unit("-")] = 20.0
    model_discrepancy: Annotated[float, NonNegative, Unit("-")] = 0.05
    mismatch_widening: Annotated[float, NonNegative, Unit("-")] = 3.0
    mismatch_sigma: Annotated[float, Positive, Unit("-")] = 4.0
    mismatch_min: Annotated[float, NonNegative, Unit("-")] = 0.01
    band_smoothing: Annotated[float, Interval(0, 1, closed="right"), Unit("-")] = 0.1
    band_min_samples: Annotated[float, NonNegative, Unit("-")] = 20.0
    zero_slip_sinkage_sd_m: Annotated[float, NonNegative, Unit("m")] = 0.0005
    band_forgetting: Annotated[float, FORGETTING_RANGE, Unit("-")] = 0.995
    learn_zero_slip_sinkage: bool = True
    rest_max_accel_mps2: Annotated[float, Positive, Unit("m/s^2")] = 5.0
    torque_noise_nm: Annotated[float, Positive, Unit("N m")] = 2.0
    torque_walk_per_sqrt_s: Annotated[float, Positive, Unit("1/sqrt(s)")] = 0.02
    torque_slip_snr: Annotated[float, Positive, Unit("-")] = 6.0
    torque_block_s: Annotated[float, NonNegative, Unit("s")] = 0.1
    torque_steady_slip: Annotated[float, NonNegative, Unit("-")] = 0.1
    torque_min_speed_mps: Annotated[float, NonNegative, Unit("m/s")] = 0.5
    torque_amplitude_discrepancy: Annotated[float, NonNegative, Unit("-")] = 0.01
    torque_max_mobility_number: Annotated[float, Positive, Unit("-")] = 200.0
    torque_mismatch_scale: Annotated[float, Positive, Unit("-")] = 4.0
    route_mismatch_sigma: Annotated[float, Positive, Unit("-")] = 4.0

    @classmethod
    def paper_mode(cls) -> EstimatorConfig:
        """Return the settings of the estimator's own world (the paper's best case).

        The slow filter of the reproduction's Table II (0.995), the noise as
        configured (not learned), the zero-slip sinkage neither learned at rest
        nor unknown, no model discrepancy and no widening by the slip bands: the
        intervals of a log made by exactly the
        models the estimator inverts, with the noise it assumes. Table II and the
        coverage study of the reproduction use it; the mismatch suite uses the
        defaults.
        """
        return cls(
            slow_forgetting=0.995,
            learn_noise=False,
            learn_zero_slip_sinkage=False,
            model_discrepancy=0.0,
            mismatch_widening=0.0,
            zero_slip_sinkage_sd_m=0.0,
        )

    def __post_init__(self) -> None:
        validate(self)  # the ranges declared on the fields (terratrac.config)
        if self.body_speed_noise_mps == 0 and self.wheel_speed_noise_radps == 0:
            msg = "body_speed_noise_mps and wheel_speed_noise_radps cannot both be 0"
            raise ConfigError(msg, key="body_speed_noise_mps")


class Estimate(NamedTuple):
    """One estimate, the output of :meth:`OnlineEstimator.update` (units in the names).

    ``*_lo`` / ``*_hi`` bound the ``confidence`` interval. Fields are NaN while
    ``valid`` is False and no estimate exists yet.
    """

    time_s: float
    slip: float
    slip_band_gap: float
    rci_raw_kpa: float
    rci_kpa: float
    rci_kpa_lo: float
    rci_kpa_hi: float
    mobility_number: float
    mobility_number_lo: float
    mobility_number_hi: float
    mu_peak: float
    mu_peak_lo: float
    mu_peak_hi: float
    slip_peak: float
    slip_peak_lo: float
    slip_peak_hi: float
    mu_peak_braking: float
    slip_peak_braking: float
    max_traction_kn: float
    max_traction_kn_lo: float
    max_traction_kn_hi: float
    min_traction_kn: float
    valid: bool
    used: bool
    model_mismatch: bool
    reason: str


ESTIMATE_COLUMNS: tuple[str, ...] = Estimate._fields
"""Column names of an estimate table, in order."""

_FLOAT_COLUMNS = ESTIMATE_COLUMNS[: _step.N_OUTPUTS]
"""The float columns, in the order of the step's output record."""

_new_estimate = tuple.__new__  # Estimate from a sequence without the Python-level __new__

_REASON_OBJECTS = np.array(REASONS, dtype=object)
"""The reason strings as an object array: ``_REASON_OBJECTS[code]`` is the ``reason``
column at eight bytes a row, no string copied."""

_CODES_BY_NAME = sorted(range(len(REASONS)), key=REASONS.__getitem__)
"""Reason codes in the alphabetical order of their names (the order of the summary)."""

_NOT_GIVEN = np.full(1, math.nan)
"""A column that is not given, for the batch loop (one value for every sample)."""
_NOT_GIVEN.flags.writeable = False


@dataclass(frozen=True, slots=True)
class EstimateTable:
    """Per-sample estimates over a whole log (columns as in :class:`Estimate`).

    Attributes
    ----------
    columns
        Column name -> array (float64; ``valid``/``used`` bool; ``reason`` str).
    reason_code
        The ``reason`` column as indices into :data:`REASONS` (int8), for
        writers that store it as a categorical column.
    """

    columns: dict[str, np.ndarray]
    reason_code: NDArray[np.int8] | None = None

    def __len__(self) -> int:
        return len(self.columns["time_s"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def to_pandas(self) -> DataFrame:
        """Return the table as a :class:`pandas.DataFrame` (pandas imported lazily)."""
        return import_pandas().DataFrame(self.columns)

    def rows(self) -> Iterator[Estimate]:
        """Iterate the rows as :class:`Estimate` tuples (Python floats, bools and str)."""
        columns = [self.columns[c].tolist() for c in ESTIMATE_COLUMNS]
        for values in zip(*columns, strict=True):
            yield _new_estimate(Estimate, values)


@dataclass(frozen=True, slots=True)
class EstimateSummary(Result):
    """Counts, reasons and the last valid estimate of an estimate table (:func:`summarize`).

    Attributes
    ----------
    samples
        Rows of the table.
    valid_samples
        Rows with a valid estimate.
    used_samples
        Rows whose sample passed every gate.
    reasons
        Number of rows per reason (see :data:`REASONS`), sorted by name (in a
        merged summary, reasons that first appear in a later chunk follow).
    final
        The last valid estimate, float column name -> value; None when no row
        is valid.
    mismatch_samples
        Valid rows flagged ``model_mismatch``.
    model_mismatch
        Whether the last valid row is flagged.
    mismatch_reason
        Why, in words, when it is ("" otherwise).
    route
        The route the last valid estimate rests on (``sinkage``, ``torque``,
        ``both``; a one-wheel sinkage estimate: ``sinkage``).
    """

    samples: int
    valid_samples: int
    used_samples: int
    reasons: Mapping[str, int]
    final: Mapping[str, float] | None
    mismatch_samples: int = 0
    model_mismatch: bool = False
    mismatch_reason: str = ""
    route: str = ""

    def merged(self, later: EstimateSummary) -> EstimateSummary:
        """Return the summary of this table followed by ``later`` (chunks of one log).

        Parameters
        ----------
        later
            Summary of the rows after this one's.

        Returns
        -------
        EstimateSummary
            Counts added, reasons added (new reasons appended in order), and
            the final estimate of ``later`` where it has one.
        """
        reasons = dict(self.reasons)
        for reason, count in later.reasons.items():
            reasons[reason] = reasons.get(reason, 0) + count
        last = self if later.final is None else later
        return EstimateSummary(
            samples=self.samples + later.samples,
            valid_samples=self.valid_samples + later.valid_samples,
            used_samples=self.used_samples + later.used_samples,
            reasons=reasons,
            final=last.final,
            mismatch_samples=self.mismatch_samples + later.mismatch_samples,
            model_mismatch=last.model_mismatch,
            mismatch_reason=last.mismatch_reason,
            route=last.route,
        )


EMPTY_SUMMARY = EstimateSummary(0, 0, 0, {}, None)
"""The summary of no samples (the start of :meth:`EstimateSummary.merged` over chunks)."""


class OnlineEstimator:
    """Streaming traction estimator: one sample in, one :class:`Estimate` out.

    Every sample, informative or not, advances the filters by one step of
    forgetting; a sample that carries no information (or is rejected) only
    forgets, which leaves the estimate where it was.

    Parameters
    ----------
    robot
        The robot: tire geometry, coefficients, rolling radius, static load.
    config
        Estimator settings.
    traction_model
        Bn -> traction peak (default: exact peak of the robot's Brixius set).
    sinkage_model
        Sinkage inversion (default: Willoughby, one pass).

    Raises
    ------
    TypeError
        If a model is not one the compiled step implements
        (:class:`~terratrac.models.protocols.BrixiusTraction`,
        :class:`~terratrac.models.protocols.WilloughbyInversion`): another
        model plugs in by adding its scalar face to :mod:`terratrac.models._compiled`.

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
        traction_model: BrixiusTraction | None = None,
        sinkage_model: WilloughbyInversion | None = None,
    ) -> None:
        self.robot = robot
        self.config = cfg = config or EstimatorConfig()
        tire = robot.tire
        self.traction_model = traction_model or BrixiusTraction(tire.coefficients)
        self.sinkage_model = sinkage_model or WilloughbyInversion(
            tire.width_m,
            tire.diameter_m,
            tire.section_height_m,
            tire.deflection_m,
            passes=cfg.passes,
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
        self._settings = _settings(robot, cfg, traction, sinkage)
        self._peak = traction.peak  # the vectorised face of eq. 5, for the batch output
        # the locked wheel, read by the batch output in the physical form only
        self._braking = partial(traction.braking, form="physical")
        self._state = _step.new_state(cfg.decel_window_samples)
        self._out = np.empty(_step.N_OUTPUTS)
        self._step: _step.StepFunction | None = None  # compiled on the first update()

    def reset(self) -> None:
        """Forget the terrain (the input history for time order is kept)."""
        _step.reset_filters(self._state)

    # -- streaming -----------------------------------------------------------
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
        step = self._step
        if step is None:
            step = self._step = _step.step_kernel()
        mode = 0
        s = w = math.nan
        if slip is not None:
            mode = _step.SLIP_GIVEN
            s = float(slip)
        if wheel_load_kn is not None:
            mode |= _step.LOAD_GIVEN
            w = float(wheel_load_kn)
        out = self._out
        code, valid, used, mismatch = step(
            float(time_s),
            float(sinkage_m),
            math.nan if body_speed_mps is None else float(body_speed_mps),
            math.nan if wheel_speed_radps is None else float(wheel_speed_radps),
            s,
            w,
            mode,
            self._state,
            self._settings,
            out,
        )
        return _new_estimate(Estimate, (*out.tolist(), valid, used, mismatch, REASONS[code]))

    # -- batch ---------------------------------------------------------------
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
        models' vectorised faces (a chunk longer than :data:`PIPELINE_BLOCK`
        samples block by block, the output of one block in a second thread
        while the recursion runs on): the same steps as :meth:`update` (flags,
        reasons and slip bit for bit), the same estimates to a few ulps. Chunks
        of one log may be passed one after another (the estimates are then
        those of one call, bit for bit), and mixed with :meth:`update`.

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
        t = _column(time_s, None, "time_s")
        n = t.size
        z = _column(sinkage_m, n, "sinkage_m")
        v = _column(body_speed_mps, n, "body_speed_mps")
        mode = 0
        if slip is None:
            om = _column(wheel_speed_radps, n, "wheel_speed_radps")
            s = _NOT_GIVEN
        else:
            om = _NOT_GIVEN
            s = _column(slip, n, "slip")
            mode = _step.SLIP_GIVEN
        w = _NOT_GIVEN
        if wheel_load_kn is not None:
            w = _column(wheel_load_kn, n, "wheel_load_kn")
            mode |= _step.LOAD_GIVEN
        out = np.empty((_step.N_OUTPUTS, n))
        valid = np.empty(n, dtype=bool)
        used = np.empty(n, dtype=bool)
        code = np.empty(n, dtype=np.int8)
        mismatch = np.empty(n, dtype=bool)
        run = _step.run_kernel()
        state, par, peak, braking = self._state, self._settings, self._peak, self._braking
        pending: Future[None] | None = None
        # The recursion of block k+1 (compiled, without the GIL) runs while another
        # thread computes the output of block k (NumPy, mostly without the GIL).
        block = PIPELINE_BLOCK if n > PIPELINE_BLOCK and _cores() > 1 else max(n, 1)
        for start in range(0, n, block):
            b = slice(start, min(start + block, n))
            run(
                t[b],
                z[b],
                v[b] if v.size == n else v,
                om[b] if om.size == n else om,
                s[b] if s.size == n else s,
                w[b] if w.size == n else w,
                mode,
                state,
                par,
                out[:, b],
                valid[b],
                used[b],
                code[b],
                mismatch[b],
            )
            if block == n:
                _step.emit_many(par, peak, braking, out, valid)
                break
            if pending is not None:
                pending.result()
            pending = _output_thread().submit(
                _step.emit_many, par, peak, braking, out[:, b], valid[b]
            )
        if pending is not None:
            pending.result()
        cols: dict[str, np.ndarray] = dict(zip(_FLOAT_COLUMNS, out, strict=True))
        cols["valid"] = valid
        cols["used"] = used
        cols["model_mismatch"] = mismatch
        cols["reason"] = _REASON_OBJECTS[code]
        return EstimateTable(cols, reason_code=code)

    @property
    def output_stage(self) -> tuple[FloatArray, _step.PeakFunction, _step.PeakFunction]:
        """The settings record and the peak and braking faces :func:`_step.emit_many` takes."""
        return self._settings, self._peak, self._braking


PIPELINE_BLOCK = 65536
"""Samples per block of a chunk longer than this, whose output is computed in a
second thread while the recursion runs on (with more than one core)."""

_OUTPUT_THREAD: list[ThreadPoolExecutor] = []
# A forked child (parallel_map's workers) inherits the executor but not its thread:
# drop it there, so that the child starts its own on first use instead of waiting forever.
os.register_at_fork(after_in_child=_OUTPUT_THREAD.clear)


def _output_thread() -> ThreadPoolExecutor:
    """Return the one worker thread of the batch output stage (started on first use)."""
    if not _OUTPUT_THREAD:
        _OUTPUT_THREAD.append(ThreadPoolExecutor(1, thread_name_prefix="terratrac-output"))
    return _OUTPUT_THREAD[0]


def _cores() -> int:
    """Return the number of cores this process may run on."""
    affinity = getattr(os, "sched_getaffinity", None)
    return len(affinity(0)) if affinity is not None else os.cpu_count() or 1


def _settings(
    robot: Robot,
    cfg: EstimatorConfig,
    traction: BrixiusTraction,
    sinkage: WilloughbyInversion,
) -> FloatArray:
    """Return the step's settings record (see :mod:`terratrac.estimation._step`)."""
    tire = robot.tire
    c = traction.coefficients
    par = np.empty(_step.N_SETTINGS)
    par[_step.FORGETTING] = cfg.forgetting
    par[_step.SLOW_FORGETTING] = math.nan if cfg.slow_forgetting is None else cfg.slow_forgetting
    par[_step.SCALE_FORGETTING] = cfg.scale_forgetting
    par[_step.OUTLIER2] = cfg.outlier_sigma**2
    par[_step.WARMUP] = cfg.warmup_samples
    par[_step.MIN_SNR] = cfg.min_snr
    par[_step.CHANGE_RUN] = cfg.change_samples
    par[_step.POWER] = float(sinkage.exponent)
    ds, dz = sinkage.sensitivities()
    par[_step.DS2] = ds * ds
    par[_step.DZ2] = dz * dz
    par[_step.GATE2] = cfg.gate_sigma**2
    par[_step.GATE_SIGMA] = cfg.gate_sigma
    par[_step.Z_CONF] = NormalDist().inv_cdf(0.5 + cfg.confidence / 2)
    par[_step.GAP_RESET_S] = cfg.gap_reset_s
    par[_step.STUCK_SAMPLES] = cfg.stuck_samples
    par[_step.SLIP_NOISE] = cfg.slip_noise
    par[_step.SPEED_NOISE] = math.hypot(
        cfg.body_speed_noise_mps, robot.radius_m * cfg.wheel_speed_noise_radps
    )
    par[_step.RADIUS] = robot.radius_m
    par[_step.STANDSTILL_SPEED] = cfg.standstill_mps
    par[_step.BRAKING_DECEL] = cfg.braking_decel_mps2
    par[_step.DECEL_WINDOW] = cfg.decel_window_samples
    # a sinkage at or below this reading is a fault: -gate sigma with absolute
    # noise, 0 with relative noise only
    par[_step.Z_FLOOR] = -cfg.gate_sigma * cfg.sinkage_noise_m
    rel2 = cfg.sinkage_noise_rel * cfg.sinkage_noise_rel
    par[_step.VAR_REL] = rel2 / (1.0 + rel2)
    par[_step.VAR_ABS] = cfg.sinkage_noise_m * cfg.sinkage_noise_m
    par[_step.STATIC_LOAD] = robot.wheel_load_kn
    par[_step.LOG_C] = sinkage._log_c  # the model's constants, as bound by its __post_init__
    par[_step.G] = sinkage._g
    par[_step.BN_PER_RCI] = mobility_number_coefficient(
        tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m
    )
    par[_step.C1 : _step.C6 + 1] = (c.c1, c.c2, c.c3, c.c5, c.c6)
    par[_step.PHYSICAL_BRAKING] = 1.0 if cfg.traction_form == "physical" else 0.0
    par[_step.LEARN_NOISE] = 1.0 if cfg.learn_noise else 0.0
    par[_step.NOISE_FORGETTING] = cfg.noise_forgetting
    par[_step.NOISE_PRIOR] = cfg.noise_prior_samples
    par[_step.DISCREPANCY2] = cfg.model_discrepancy**2
    par[_step.WIDEN] = cfg.mismatch_widening
    par[_step.MISMATCH_T] = cfg.mismatch_sigma
    par[_step.MISMATCH_MIN] = cfg.mismatch_min
    par[_step.BAND_SMOOTH] = cfg.band_smoothing
    par[_step.BAND_MIN] = cfg.band_min_samples
    par[_step.OFFSET_SD] = cfg.zero_slip_sinkage_sd_m
    par[_step.BAND_FORGETTING] = cfg.band_forgetting
    par[_step.LEARN_REST] = 1.0 if cfg.learn_zero_slip_sinkage else 0.0
    par[_step.REST_ACCEL] = cfg.rest_max_accel_mps2
    return par


def _column(values: ArrayLike | None, n: int | None, name: str) -> FloatArray:
    """Return one input column as a contiguous float64 array (or the not-given marker)."""
    if values is None:
        return _NOT_GIVEN
    arr = as_float(values).ravel()
    if n is not None and arr.size != n:
        msg = f"column '{name}' has {arr.size} values, time_s has {n}"
        raise ValueError(msg)
    return arr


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


def summarize(table: EstimateTable) -> EstimateSummary:
    """Summary of an estimate table: counts, reasons and the last valid estimate.

    Parameters
    ----------
    table
        The estimates.

    Returns
    -------
    EstimateSummary
        ``samples``, ``valid_samples``, ``used_samples``, ``reasons`` (count per
        reason, sorted by name) and ``final`` (last valid estimate by column
        name, or None).
    """
    valid = np.asarray(table["valid"], dtype=bool)
    code = table.reason_code
    if code is None:  # a table built by hand: codes from the strings
        code = np.array([REASONS.index(r) for r in table["reason"]], dtype=np.int8)
    counts = np.bincount(code, minlength=len(REASONS))
    reasons = {REASONS[c]: int(counts[c]) for c in _CODES_BY_NAME if counts[c]}
    final: dict[str, float] | None = None
    flagged = np.asarray(table.columns.get("model_mismatch", np.zeros(valid.size)), dtype=bool)
    mismatch = False
    reason = ""
    route = ""
    if valid.any():
        i = int(np.flatnonzero(valid)[-1])
        final = {c: float(table[c][i]) for c in _FLOAT_COLUMNS}
        mismatch = bool(flagged[i])
        routes = table.columns.get("route")
        route = "sinkage" if routes is None else str(routes[i])
        gap = float(table.columns["route_gap"][i]) if "route_gap" in table.columns else math.nan
        if mismatch and route == "torque" and math.isfinite(gap):
            reason = route_mismatch_reason(gap)
        elif mismatch:
            reason = mismatch_reason(final["slip_band_gap"])
    return EstimateSummary(
        samples=len(table),
        valid_samples=int(valid.sum()),
        used_samples=int(np.asarray(table["used"], dtype=bool).sum()),
        reasons=reasons,
        final=final,
        mismatch_samples=int((flagged & valid).sum()),
        model_mismatch=mismatch,
        mismatch_reason=reason,
        route=route,
    )


def route_mismatch_reason(gap: float) -> str:
    """Say in words that the two routes to the soil disagree, from their gap of ln RCI.

    Parameters
    ----------
    gap
        ``route_gap``: ln RCI of the torque route minus the sinkage route's.

    Returns
    -------
    str
        One sentence.
    """
    side = "higher" if gap > 0 else "lower"
    return (
        f"the torque route gives an RCI {100 * abs(math.expm1(gap)):.0f} % {side} than the "
        "sinkage route, beyond both intervals: the wheel's traction does not follow the "
        "sinkage as eq. 8 and 3-5 say together (another sinkage law, a laser offset, a tire "
        "or soil the empirical models do not describe); the answer rests on the torque "
        "route, which measures the traction force itself"
    )


def mismatch_reason(gap: float) -> str:
    """Say in words why the data contradict the model, from the slip-band gap of ln RCI.

    Parameters
    ----------
    gap
        ``slip_band_gap``: ln RCI of the high-slip samples minus the low-slip samples'.

    Returns
    -------
    str
        One sentence.
    """
    side = "lower" if gap > 0 else "higher"
    return (
        f"the low-slip samples give an RCI {100 * abs(math.expm1(-gap)):.0f} % {side} than "
        "the high-slip samples: the sinkage does not grow with slip as eq. 8 says (a "
        "zero-slip sinkage such as a laser offset or a static sinkage, another slip "
        "exponent, or a soil that changed between them); the interval is widened by the "
        "part of the gap beyond its noise (unless mismatch_widening is 0)"
    )


__all__ = [
    "EMPTY_SUMMARY",
    "ESTIMATE_COLUMNS",
    "REASONS",
    "Estimate",
    "EstimateSummary",
    "EstimateTable",
    "EstimatorConfig",
    "OnlineEstimator",
    "estimate_batch",
    "mismatch_reason",
    "route_mismatch_reason",
    "summarize",
]
