"""Measured single-wheel tests against the estimator's routes and the net-traction peak: mu_p, S_p.

For each published wheel test (``single_wheel_experiments.csv``, read from the shared
data folder, never copied) the wheel becomes the robot the estimator needs: a rigid
wheel (tire deflection delta = 0) of the test's radius and width under the test's
load. The tire section height h only enters through (1 - delta/h) in eq. 2 and
eq. 8-9, which is 1 for delta = 0, so it is set to the wheel radius (any positive
value gives the same numbers). The test's (slip, sinkage) points then take the
estimator's *sinkage route*:

* per point, the Willoughby inversion (eq. 9), Bn (eq. 2) and the exact peak of
  eq. 5, as ``terratrac predict`` computes them;
* the points in slip order as a drive log through
  :func:`~terratrac.estimation.sinkage.estimate_batch` (the ``OnlineEstimator``
  with its default settings, the noise as configured, and the measured slip),
  whose last valid output gives RCI, Bn, mu_p and S_p with their 95 % intervals.

The tests that also report the wheel's driving torque T (``meas_torque_nm``: four of
the five, Ding's two wheels and KLS-1's two) take a second route, the
*torque route* (:class:`~terratrac.estimation.torque.TorqueEstimator`): the points at slip <= 0.3
(:data:`TORQUE_SLIP_MAX`), in slip order as a log at the test's load, with the measured
slip and no wheel speed (a steady state: ``GT/W = T / (r W)``, eq. 16 without its
inertia term), fit the amplitude of eq. 3 and give Bn, then the peak of eq. 5 with its
interval and the route's ``model_mismatch`` flag. A rig measures the gross traction
(the torque, Brixius' ``GT = T / r``) and the net traction (the drawbar pull) of the
same wheel, so ``T / (r W) - DP/W`` is the motion resistance MR/W it saw: at the
measured peak it is set against eq. 4 at the torque route's Bn, a check of the model
itself.

A third route needs no soil model: the measured DP/W points themselves, through the
offline net-traction peak (:func:`~terratrac.estimation.net_traction.net_traction_peak`
of the points at slip <= 0.3, a prediction with its interval, and
:func:`~terratrac.estimation.net_traction.observed_peak` of all points, the observed
peak with ``peak_observed``), with a reading error of :data:`NET_READING_SD` in DP/W
(:func:`net_traction_peaks`).

The predicted mu_p and S_p of both routes are compared with the measured maximum
drawbar-pull ratio DP/W and the slip where it is reached, and the single-wheel target
(mu_p within 20 % of the measured maximum, or ``model_mismatch`` raised and the
interval covering it) is decided per wheel (:func:`meets_target`). This is a record
of how far the models carry, not a fit: every wheel here is rigid and small, several
carry grousers and all run in granular planetary simulants, while Brixius (eq. 3-5)
and Willoughby (eq. 8) were fitted on pneumatic tires in fine-grained soil. The sinkage
route's ``model_mismatch`` flag needs more points than a published test has, so its
per-sample reasons (``warming_up``, ``outlier``...) and its interval are all it says;
the torque route's flag (its innovation scale) can be raised after a few points.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from terratrac.errors import InputError
from terratrac.estimation import (
    EstimateSummary,
    EstimateTable,
    EstimatorConfig,
    TorqueSettings,
    estimate_batch,
    summarize,
)
from terratrac.estimation.net_traction import (
    NetTractionPeak,
    net_traction_peak,
    observed_peak,
)
from terratrac.estimation.torque import TorqueEstimator
from terratrac.io.single_wheel import (
    EXPERIMENTS_FILE,
    SHARED_DATA_ENV,
    WheelTest,
    read_single_wheel_tests,
    single_wheel_dir,
)
from terratrac.io.soils import load_bekker_soil
from terratrac.models.brixius import (
    gross_traction_ratio,
    motion_resistance_ratio,
    traction_peak,
)
from terratrac.models.torque import gross_traction_ratio_from_torque, slip_shape
from terratrac.results import Result
from terratrac.robot import GRAVITY_MPS2, Robot, Tire

__all__ = [
    "DIGITISED_TORQUE_REL",
    "NET_COVER_MISSES",
    "NET_ERROR_TARGET",
    "NET_READING_SD",
    "SAMPLE_PERIOD_S",
    "SIMULANTS_FILE",
    "SINGLE_WHEEL_COLUMNS",
    "SINGLE_WHEEL_FILE",
    "TARGET_RELATIVE_ERROR",
    "TORQUE_SLIP_MAX",
    "SingleWheelComparison",
    "WheelComparison",
    "compare_single_wheel_tests",
    "compare_wheel_test",
    "meets_target",
    "net_traction_peaks",
    "single_wheel_for_report",
    "torque_route_config",
    "torque_route_table",
    "wheel_robot",
]

SIMULANTS_FILE = "soil_simulants.csv"
"""The soils' table beside the experiments (used only to describe the soil)."""
RIG_SLIP_SNR = 4.0
"""The torque route's slip margin k on a rig's points (its slip is a set point)."""

SAMPLE_PERIOD_S = 0.1
"""Time between the points fed to the estimator [s]: below its ``gap_reset_s`` (0.5 s)."""
_WHEELS = 4
"""Wheels of the stand-in robot (only ``load_kn`` matters: it is set explicitly)."""
TORQUE_SLIP_MAX = 0.3
"""The torque route takes the points at slip <= this [-]: the rising
part of the traction-slip curve, from which the peak is a prediction, not a reading
(the offline net-traction peak's prediction takes the same points)."""
NET_READING_SD = 0.01
"""DP/W reading error of the digitised figures [-] (about 0.6-0.8 N on 59-80 N loads):
the offline net-traction peak's point error."""
NET_COVER_MISSES = 1
"""Target: the net-traction interval covers the measured maximum on all tests but this many."""
NET_ERROR_TARGET = 0.25
"""Target: the net-traction point error on every test, at most this [-]."""
TARGET_RELATIVE_ERROR = 0.20
"""The single-wheel target: the predicted maximum DP/W within this relative error of the
measured one [-] (or the mismatch flag raised and the interval covering it)."""
DIGITISED_TORQUE_REL = 0.02
"""Standard deviation of a digitised torque, relative to the test's largest torque [-]:
the points are read off published curves, to about 2 % of the axis (the torque
route's ``torque_noise_nm`` is this times the largest torque; the default, 2 N m, is a
full-size robot's and would swamp torques of 1 to 7 N m)."""


@dataclass(frozen=True, slots=True)
class WheelComparison(Result):
    """One wheel test: measured DP/W peak against the sinkage and the torque route.

    Attributes
    ----------
    case, source
        Case group and source key of the test.
    radius_m, width_m, load_kn
        Wheel radius, width [m] and vertical load W [kN].
    grouser_height_m, grouser_count
        Grousers (0 for a smooth wheel).
    soil_simulant
        The soil.
    points
        Operating points of the test (all fed to the estimator).
    measured_dp_ratio_max
        Largest measured drawbar-pull ratio DP/W [-].
    measured_slip_at_max
        Slip where it is reached [-] (the first such point).
    point_mu_peak_min, point_mu_peak_median, point_mu_peak_max
        mu_p of eq. 5 from each point's own eq. 9 inversion (``terratrac predict``),
        over the points with slip > 0.
    point_ratio
        ``point_mu_peak_median / measured_dp_ratio_max``.
    valid
        Whether the estimator gave a valid estimate (its last valid sample is used).
    rci_kpa, rci_kpa_lo, rci_kpa_hi
        The estimator's RCI [kPa] and 95 % interval.
    mobility_number
        Its Bn (eq. 2) [-].
    mu_peak, mu_peak_lo, mu_peak_hi
        Its mu_p (eq. 5) [-] and interval.
    slip_peak, slip_peak_lo, slip_peak_hi
        Its S_p [-] and interval.
    ratio
        ``mu_peak / measured_dp_ratio_max`` (NaN without a valid estimate).
    relative_error
        ``ratio - 1`` [-].
    covers_mu
        Whether the mu_p interval contains the measured DP/W maximum.
    covers_slip
        Whether the S_p interval contains the measured slip at the maximum.
    model_mismatch
        Whether the estimator flags any valid point ``model_mismatch`` (its
        slip-band test needs ``band_min_samples`` points in each band: a test of a
        handful of points (5 or 6 here) can never raise it).
    reasons
        The estimator's per-sample reasons with their counts (``ok:4 warming_up:2``).
    target_met
        The single-wheel target (:func:`meets_target`) applied to this (sinkage) route.
    has_torque
        Whether the test reports a torque at some point with 0 < S <= 0.3.
    torque_points
        Points fed to the torque route (slip <= :data:`TORQUE_SLIP_MAX`, torque given).
    torque_noise_nm
        The torque noise the route is told [N m] (:func:`torque_route_config`).
    torque_points_above_eq3
        Of the fed points with S > 0, those whose measured GT/W = T / (r W) exceeds the
        largest gross traction eq. 3 allows at their slip, ``C1 g(S) + C4`` (Bn -> inf):
        no soil of the model gives them.
    torque_valid
        Whether the torque route gave a valid estimate (its last valid sample is used).
    torque_rci_kpa, torque_rci_kpa_lo, torque_rci_kpa_hi
        The torque route's RCI [kPa] and 95 % interval.
    torque_mobility_number
        Its Bn [-] (from the amplitude of eq. 3).
    torque_mu_peak, torque_mu_peak_lo, torque_mu_peak_hi
        Its mu_p (eq. 5) [-] and interval.
    torque_slip_peak, torque_slip_peak_lo, torque_slip_peak_hi
        Its S_p [-] and interval.
    torque_ratio, torque_relative_error
        ``torque_mu_peak / measured_dp_ratio_max`` and that minus 1 [-].
    torque_covers_mu, torque_covers_slip
        Whether its intervals contain the measured DP/W maximum and its slip.
    torque_model_mismatch
        The ``model_mismatch`` flag of its last valid output.
    torque_reasons
        Its per-sample reasons with their counts.
    measured_gt_ratio_at_max, predicted_gt_ratio_at_max
        Gross traction at the measured maximum: the rig's ``T/(r W)`` and eq. 3's at
        that slip and the torque route's Bn [-]. With the two MR/W below they split
        the route's error in DP/W at that slip into traction and resistance:
        ``(GT_pred - GT_meas) - (MR_pred - MR_meas)``.
    measured_mr_ratio_at_max
        Motion resistance the rig saw at the measured maximum, ``T/(r W) - DP/W`` [-]
        (NaN without a torque there).
    predicted_mr_ratio_at_max
        Eq. 4's MR/W at that slip and the torque route's Bn [-].
    torque_target_met
        The single-wheel target (:func:`meets_target`) for the torque route; False without
        a torque.
    net_points
        Points the net-traction prediction sees (slip <= :data:`TORQUE_SLIP_MAX`).
    net_mu_peak, net_mu_peak_lo, net_mu_peak_hi
        The offline net-traction peak predicted from those points (the measured DP/W,
        no soil model) [-] and its interval.
    net_slip_peak
        Its S_p [-].
    net_family
        The curve family that gave it (``observed`` when those points turn over).
    net_relative_error
        ``net_mu_peak / measured_dp_ratio_max - 1`` [-].
    net_covers_mu
        Whether its interval contains the measured DP/W maximum.
    net_observed_mu_peak, net_observed_slip_peak
        The model-free peak of all points [-] and its S_p [-].
    net_peak_observed
        Whether all points show the curve turning over or levelling off past it.
    outside_domain
        Why the test lies outside the domain of eq. 3-5 and eq. 8 (``;``-separated).
    """

    case: str
    source: str
    radius_m: float
    width_m: float
    load_kn: float
    grouser_height_m: float
    grouser_count: int
    soil_simulant: str
    points: int
    measured_dp_ratio_max: float
    measured_slip_at_max: float
    point_mu_peak_min: float
    point_mu_peak_median: float
    point_mu_peak_max: float
    point_ratio: float
    valid: bool
    rci_kpa: float
    rci_kpa_lo: float
    rci_kpa_hi: float
    mobility_number: float
    mu_peak: float
    mu_peak_lo: float
    mu_peak_hi: float
    slip_peak: float
    slip_peak_lo: float
    slip_peak_hi: float
    ratio: float
    relative_error: float
    covers_mu: bool
    covers_slip: bool
    model_mismatch: bool
    reasons: str
    target_met: bool
    has_torque: bool
    torque_points: int
    torque_noise_nm: float
    torque_points_above_eq3: int
    torque_valid: bool
    torque_rci_kpa: float
    torque_rci_kpa_lo: float
    torque_rci_kpa_hi: float
    torque_mobility_number: float
    torque_mu_peak: float
    torque_mu_peak_lo: float
    torque_mu_peak_hi: float
    torque_slip_peak: float
    torque_slip_peak_lo: float
    torque_slip_peak_hi: float
    torque_ratio: float
    torque_relative_error: float
    torque_covers_mu: bool
    torque_covers_slip: bool
    torque_model_mismatch: bool
    torque_reasons: str
    measured_gt_ratio_at_max: float
    predicted_gt_ratio_at_max: float
    measured_mr_ratio_at_max: float
    predicted_mr_ratio_at_max: float
    torque_target_met: bool
    net_points: int
    net_mu_peak: float
    net_mu_peak_lo: float
    net_mu_peak_hi: float
    net_slip_peak: float
    net_family: str
    net_relative_error: float
    net_covers_mu: bool
    net_observed_mu_peak: float
    net_observed_slip_peak: float
    net_peak_observed: bool
    outside_domain: str


@dataclass(frozen=True, slots=True)
class SingleWheelComparison(Result):
    """All wheel tests of the experiments file against the estimator's two routes.

    Attributes
    ----------
    source
        The experiments file read.
    wheels
        One comparison per wheel test, in the file's order.
    torque_wheels
        The wheel tests the torque route ran on (those with a torque), in order.
    target_met_wheels
        Those of them that meet the single-wheel target (``torque_target_met``).
    target_met
        Whether every torque wheel meets it (and there is at least one).
    """

    _rows_field: ClassVar[str | None] = "wheels"

    source: str
    wheels: tuple[WheelComparison, ...]
    torque_wheels: tuple[str, ...]
    target_met_wheels: tuple[str, ...]
    target_met: bool

    @classmethod
    def of(cls, source: str, wheels: Sequence[WheelComparison]) -> SingleWheelComparison:
        """Gather the wheels' comparisons and the target's verdict over them.

        Parameters
        ----------
        source
            The experiments file read.
        wheels
            One comparison per wheel test.

        Returns
        -------
        SingleWheelComparison
            The comparisons with ``torque_wheels``, ``target_met_wheels`` and
            ``target_met`` computed from them.
        """
        torque = tuple(w.case for w in wheels if w.has_torque)
        met = tuple(w.case for w in wheels if w.torque_target_met)
        return cls(
            source=source,
            wheels=tuple(wheels),
            torque_wheels=torque,
            target_met_wheels=met,
            target_met=bool(torque) and met == torque,
        )


def wheel_robot(test: WheelTest) -> Robot:
    """Build the robot the estimator needs for one rigid test wheel.

    Parameters
    ----------
    test
        The wheel test.

    Returns
    -------
    Robot
        Tire of width b, diameter 2 r, deflection 0 and section height r (it cancels
        in (1 - delta/h) of eq. 2 and 8-9 when delta = 0), rolling radius r, wheel load
        W; the default (bias-ply) Brixius coefficients, as ``terratrac predict`` uses.
    """
    tire = Tire(
        width_m=test.width_m,
        diameter_m=2.0 * test.radius_m,
        section_height_m=test.radius_m,
        deflection_m=0.0,
        rated_load_kn=max(test.load_kn, Tire().rated_load_kn),
    )
    return Robot(
        name=test.case,
        mass_kg=test.load_n * _WHEELS / GRAVITY_MPS2,
        wheels=_WHEELS,
        tire=tire,
        wheel_radius_m=test.radius_m,
        load_kn=test.load_kn,
    )


def _outside_domain(test: WheelTest, soil_note: str) -> str:
    """List the ways a test lies outside the fitted domain of Brixius and Willoughby."""
    notes = ["rigid wheel (delta = 0), not a pneumatic tire"]
    if test.has_grousers:
        notes.append(f"{test.grouser_count} grousers of {1000 * test.grouser_height_m:.0f} mm")
    notes.append(soil_note)
    return "; ".join(notes)


def _soil_note(test: WheelTest, simulants: Path | None) -> str:
    """Describe the soil from ``soil_simulants.csv`` when it is there."""
    base = f"granular simulant {test.soil_simulant}, not fine-grained soil"
    if simulants is None or not simulants.is_file():
        return base
    try:
        soil = load_bekker_soil(simulants, test.soil_simulant, shear_modulus_m=test.shear_modulus_m)
    except InputError:
        return base
    return f"{base} (c = {soil.cohesion_kpa:g} kPa, phi = {soil.friction_angle_deg:g} deg)"


def meets_target(relative_error: float, covers: bool, mismatch: bool) -> bool:
    """Decide the single-wheel target for one wheel and one route.

    "Predicted maximum drawbar-pull ratio within 20 % of the measured one, or the
    mismatch flag raised and the interval covering it."

    Parameters
    ----------
    relative_error
        ``mu_p / (DP/W)_max - 1`` [-] (NaN without an estimate).
    covers
        Whether the route's 95 % interval of mu_p contains the measured maximum.
    mismatch
        Whether the route raised ``model_mismatch``.

    Returns
    -------
    bool
        ``|relative_error| <= TARGET_RELATIVE_ERROR or (mismatch and covers)``.
    """
    return bool(abs(relative_error) <= TARGET_RELATIVE_ERROR or (mismatch and covers))


def _torque_points(test: WheelTest) -> NDArray[np.bool_]:
    """Select the points the torque route takes: slip <= TORQUE_SLIP_MAX with a torque."""
    return (test.slip <= TORQUE_SLIP_MAX) & np.isfinite(test.torque_nm)


def torque_route_config(test: WheelTest) -> EstimatorConfig:
    """Return the settings of the torque route on one wheel test.

    Parameters
    ----------
    test
        The wheel test.

    Returns
    -------
    EstimatorConfig
        The defaults, with the noise taken as configured (``learn_noise=False``: the
        points are steady runs, not a time series, so their differences say nothing
        about the noise), ``torque_noise_nm`` :data:`DIGITISED_TORQUE_REL` times the
        test's largest torque (the default where the test reports none); neither
        blocks nor the steady-slip test (``torque.block_s`` and ``torque.steady_slip``
        0: every point is a steady run at its slip, fitted alone; the jump between
        two is not a transient); and ``torque.slip_snr`` :data:`RIG_SLIP_SNR` (a rig's
        slip is a set point of its carriage, not eq. 1 of noisy speeds: a drive's
        margin of 6 would leave a soft soil's three points at S <= 0.3 too few to
        warm up).
    """
    torque = test.torque_nm[np.isfinite(test.torque_nm)]
    largest = float(np.max(np.abs(torque))) if torque.size else 0.0
    config = EstimatorConfig(
        learn_noise=False,
        torque=TorqueSettings(steady_slip=0.0, block_s=0.0, slip_snr=RIG_SLIP_SNR),
    )
    if largest > 0.0:
        config = replace(config, torque_noise_nm=DIGITISED_TORQUE_REL * largest)
    return config


def torque_route_table(test: WheelTest) -> EstimateTable:
    """Run the torque route on a wheel test's points at slip <= :data:`TORQUE_SLIP_MAX`.

    The points, in slip order, are a log sampled every :data:`SAMPLE_PERIOD_S`, with the
    measured slip, the test's vertical load as the wheel load and no wheel speed: each
    is a steady run, so ``GT/W = T / (r W)`` (eq. 16 without its inertia term) is fitted
    to ``A g(S) + C4`` (eq. 3) by :class:`~terratrac.estimation.torque.TorqueEstimator`.

    Parameters
    ----------
    test
        The wheel test (points without a torque are left out).

    Returns
    -------
    EstimateTable
        One row per point fed (no row when none has a torque).
    """
    chosen = _torque_points(test)
    n = int(chosen.sum())
    estimator = TorqueEstimator(wheel_robot(test), torque_route_config(test))
    return estimator.update_many(
        SAMPLE_PERIOD_S * np.arange(n, dtype=np.float64),
        test.torque_nm[chosen],
        slip=test.slip[chosen],
        wheel_load_kn=np.full(n, test.load_kn),
    )


def _final(summary: EstimateSummary) -> dict[str, float]:
    """Return the last valid estimate by column name (empty without one)."""
    return dict(summary.final) if summary.final is not None else {}


def _value(final: dict[str, float], name: str) -> float:
    return float(final.get(name, math.nan))


def _route_fields(
    summary: EstimateSummary, mismatch: bool, measured: float, measured_slip: float
) -> dict[str, Any]:
    """One route's fields of :class:`WheelComparison`, by the sinkage route's names.

    Parameters
    ----------
    summary
        The route's estimate summary (its last valid estimate is compared).
    mismatch
        Whether the route raised ``model_mismatch``.
    measured, measured_slip
        The test's maximum DP/W [-] and its slip [-].

    Returns
    -------
    dict
        ``valid`` to ``target_met`` (the torque route's fields are these with
        ``torque_`` before the name).
    """
    final = _final(summary)
    mu, mu_lo, mu_hi = (_value(final, c) for c in ("mu_peak", "mu_peak_lo", "mu_peak_hi"))
    sp_lo, sp_hi = _value(final, "slip_peak_lo"), _value(final, "slip_peak_hi")
    covers_mu = bool(mu_lo <= measured <= mu_hi)
    return {
        "valid": summary.final is not None,
        "rci_kpa": _value(final, "rci_kpa"),
        "rci_kpa_lo": _value(final, "rci_kpa_lo"),
        "rci_kpa_hi": _value(final, "rci_kpa_hi"),
        "mobility_number": _value(final, "mobility_number"),
        "mu_peak": mu,
        "mu_peak_lo": mu_lo,
        "mu_peak_hi": mu_hi,
        "slip_peak": _value(final, "slip_peak"),
        "slip_peak_lo": sp_lo,
        "slip_peak_hi": sp_hi,
        "ratio": mu / measured,
        "relative_error": mu / measured - 1.0,
        "covers_mu": covers_mu,
        "covers_slip": bool(sp_lo <= measured_slip <= sp_hi),
        "model_mismatch": mismatch,
        "reasons": _reasons(summary),
        "target_met": meets_target(mu / measured - 1.0, covers_mu, mismatch),
    }


def net_traction_peaks(test: WheelTest) -> tuple[NetTractionPeak, NetTractionPeak]:
    """Return the offline net-traction peaks of a wheel test's measured DP/W points.

    Parameters
    ----------
    test
        The wheel test.

    Returns
    -------
    tuple of NetTractionPeak
        The peak predicted from the points at slip <= :data:`TORQUE_SLIP_MAX`
        (:func:`~terratrac.estimation.net_traction.net_traction_peak`), and the
        model-free peak of all points
        (:func:`~terratrac.estimation.net_traction.observed_peak`), each with a
        reading error of :data:`NET_READING_SD`.
    """
    ratio = test.drawbar_pull_ratio
    early = test.slip <= TORQUE_SLIP_MAX + 1e-9
    return (
        net_traction_peak(test.slip[early], ratio[early], NET_READING_SD),
        observed_peak(test.slip, ratio, NET_READING_SD),
    )


def _net_fields(test: WheelTest, measured: float) -> dict[str, Any]:
    """Return the net-traction fields of :class:`WheelComparison` (``net_points`` onwards)."""
    pred, full = net_traction_peaks(test)
    return {
        "net_points": pred.n_points,
        "net_mu_peak": pred.mu_peak,
        "net_mu_peak_lo": pred.mu_peak_lo,
        "net_mu_peak_hi": pred.mu_peak_hi,
        "net_slip_peak": pred.slip_peak,
        "net_family": pred.family,
        "net_relative_error": pred.mu_peak / measured - 1.0,
        "net_covers_mu": bool(pred.covers(measured)),
        "net_observed_mu_peak": full.mu_peak,
        "net_observed_slip_peak": full.slip_peak,
        "net_peak_observed": full.peak_observed,
    }


def compare_wheel_test(test: WheelTest, *, simulants: Path | None = None) -> WheelComparison:
    """Run both routes on one wheel test's points and compare with its DP/W peak.

    Parameters
    ----------
    test
        The wheel test.
    simulants
        ``soil_simulants.csv`` to describe the soil (optional).

    Returns
    -------
    WheelComparison
        The comparison; NaN where a route gave no valid estimate (the torque route's
        fields are NaN, its flags False, when the test reports no torque).
    """
    robot = wheel_robot(test)
    tire = robot.tire
    coefficients = tire.coefficients
    load_kn = robot.wheel_load_kn
    bn = tire.soil_from_sinkage(test.slip, test.sinkage_m, load_kn).mobility_number
    point_mu = np.asarray(traction_peak(bn, coefficients).mu_peak, dtype=np.float64)
    point_mu = point_mu[np.isfinite(point_mu)]

    time_s = SAMPLE_PERIOD_S * np.arange(test.slip.size, dtype=np.float64)
    # The points of a test are not a time series (each is a steady run at its own
    # slip), so their differences say nothing about the sensor noise: the noise is
    # taken as configured; the discrepancy and the slip-band test stay on.
    table = estimate_batch(
        robot, time_s, test.sinkage_m, slip=test.slip, config=EstimatorConfig(learn_noise=False)
    )
    summary = summarize(table)

    ratio = test.drawbar_pull_ratio
    best = int(np.argmax(ratio))
    measured, measured_slip = float(ratio[best]), float(test.slip[best])
    mismatch = bool(np.any(table["model_mismatch"] & table["valid"]))
    nan_stat = point_mu.size == 0

    # the torque route
    chosen = _torque_points(test)
    torque_summary = summarize(torque_route_table(test))
    radius_m = robot.radius_m
    inertia = robot.wheel_inertia_kgm2
    gt_ratio = np.asarray(
        gross_traction_ratio_from_torque(test.torque_nm, 0.0, load_kn, radius_m, inertia),
        dtype=np.float64,
    )
    # eq. 3 at Bn -> inf: A = C1, the largest gross traction the model allows at S
    gt_limit = coefficients.c1 * np.asarray(slip_shape(test.slip, coefficients)) + coefficients.c4
    driving = chosen & (test.slip > 0.0)
    above = int(np.count_nonzero(gt_ratio[driving] > gt_limit[driving]))
    has_torque = bool(np.any(driving))
    torque = _route_fields(torque_summary, torque_summary.model_mismatch, measured, measured_slip)
    torque["target_met"] = has_torque and torque["target_met"]
    t_bn = torque["mobility_number"]
    measured_mr = float(gt_ratio[best] - measured)
    predicted_mr = float(motion_resistance_ratio(measured_slip, t_bn, coefficients))
    return WheelComparison(
        case=test.case,
        source=test.source,
        radius_m=test.radius_m,
        width_m=test.width_m,
        load_kn=load_kn,
        grouser_height_m=test.grouser_height_m,
        grouser_count=test.grouser_count,
        soil_simulant=test.soil_simulant,
        points=int(test.slip.size),
        measured_dp_ratio_max=measured,
        measured_slip_at_max=measured_slip,
        point_mu_peak_min=math.nan if nan_stat else float(point_mu.min()),
        point_mu_peak_median=math.nan if nan_stat else float(np.median(point_mu)),
        point_mu_peak_max=math.nan if nan_stat else float(point_mu.max()),
        point_ratio=(math.nan if nan_stat else float(np.median(point_mu))) / measured,
        **_route_fields(summary, mismatch, measured, measured_slip),
        has_torque=has_torque,
        torque_points=int(chosen.sum()),
        torque_noise_nm=torque_route_config(test).torque_noise_nm if has_torque else math.nan,
        torque_points_above_eq3=above,
        **{f"torque_{name}": value for name, value in torque.items()},
        measured_gt_ratio_at_max=float(gt_ratio[best]),
        predicted_gt_ratio_at_max=float(gross_traction_ratio(measured_slip, t_bn, coefficients)),
        measured_mr_ratio_at_max=measured_mr,
        predicted_mr_ratio_at_max=predicted_mr,
        **_net_fields(test, measured),
        outside_domain=_outside_domain(test, _soil_note(test, simulants)),
    )


def _reasons(summary: EstimateSummary) -> str:
    """Return a summary's per-sample reasons with their counts (``ok:4 warming_up:2``)."""
    return " ".join(f"{name}:{count}" for name, count in summary.reasons.items())


def compare_single_wheel_tests(
    folder: str | Path | None = None, *, tests: Sequence[WheelTest] | None = None
) -> SingleWheelComparison:
    """Compare every wheel test of the shared experiments file with the estimator's route.

    Parameters
    ----------
    folder
        The data folder (default :func:`~terratrac.io.single_wheel.default_single_wheel_dir`).
    tests
        Wheel tests already read (default: read ``single_wheel_experiments.csv`` there).

    Returns
    -------
    SingleWheelComparison
        One row per wheel test.

    Raises
    ------
    InputError
        The experiments file cannot be read or is malformed.
    """
    root = single_wheel_dir(folder)
    path = root / EXPERIMENTS_FILE
    chosen = list(tests) if tests is not None else read_single_wheel_tests(path)
    simulants = root / SIMULANTS_FILE
    return SingleWheelComparison.of(
        str(path), [compare_wheel_test(t, simulants=simulants) for t in chosen]
    )


SINGLE_WHEEL_FILE = "single_wheel.csv"
"""The comparison's table in the reproduction (a header only when the data are absent)."""
SINGLE_WHEEL_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(WheelComparison))
"""Its columns: every field of :class:`WheelComparison`."""


def single_wheel_for_report(
    folder: str | Path | None = None,
) -> tuple[SingleWheelComparison | None, str]:
    """Compare the wheel tests for ``terratrac reproduce``, or say why not.

    Parameters
    ----------
    folder
        The data folder (default :func:`~terratrac.io.single_wheel.default_single_wheel_dir`).

    Returns
    -------
    tuple
        The comparison (None when the experiments file is absent or unreadable) and
        the reason it was skipped ("" when it was not).
    """
    root = single_wheel_dir(folder)
    if not (root / EXPERIMENTS_FILE).is_file():
        return None, (
            f"the measured single-wheel data are not at {root} "
            f"(set {SHARED_DATA_ENV} to the folder holding {EXPERIMENTS_FILE})"
        )
    try:
        return compare_single_wheel_tests(root), ""
    except InputError as error:
        return None, f"the measured single-wheel data cannot be used: {error}"
