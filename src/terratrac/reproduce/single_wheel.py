"""Measured single-wheel tests against the estimator's route: predicted mu_p, S_p and DP/W peak.

For each published wheel test (``single_wheel_experiments.csv``, read from the shared
data folder, never copied) the wheel becomes the robot the estimator needs: a rigid
wheel (tire deflection delta = 0) of the test's radius and width under the test's
load. The tire section height h only enters through (1 - delta/h) in eq. 2 and
eq. 8-9, which is 1 for delta = 0, so it is set to the wheel radius (any positive
value gives the same numbers). The test's (slip, sinkage) points then take the
estimator's route:

* per point, the Willoughby inversion (eq. 9), Bn (eq. 2) and the exact peak of
  eq. 5, as ``terratrac predict`` computes them;
* the points in slip order as a drive log through
  :func:`~terratrac.estimation.estimator.estimate_batch` (the ``OnlineEstimator``
  with its default settings, the noise as configured, and the measured slip),
  whose last valid output gives RCI, Bn, mu_p and S_p with their 95 % intervals.

The predicted mu_p and S_p are compared with the measured maximum drawbar-pull ratio
DP/W and the slip where it is reached. This is a record of how far the models carry,
not a fit: every wheel here is rigid and small, several carry grousers and all run in
granular planetary simulants, while Brixius (eq. 3-5) and Willoughby (eq. 8) were
fitted on pneumatic tires in fine-grained soil. The estimator's ``model_mismatch``
flag needs more points than a published test has, so its per-sample reasons
(``warming_up``, ``outlier``...) and its interval are all it says.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import ClassVar

import numpy as np

from terratrac.errors import InputError
from terratrac.estimation.estimator import EstimatorConfig, estimate_batch, summarize
from terratrac.io.single_wheel import (
    EXPERIMENTS_FILE,
    SHARED_DATA_ENV,
    WheelTest,
    default_single_wheel_dir,
    read_single_wheel_tests,
)
from terratrac.io.soils import load_bekker_soil
from terratrac.models.brixius import traction_peak
from terratrac.reproduce.tables import fmt, markdown_table
from terratrac.results import Result
from terratrac.robot import GRAVITY_MPS2, Robot, Tire

__all__ = [
    "SAMPLE_PERIOD_S",
    "SIMULANTS_FILE",
    "SINGLE_WHEEL_COLUMNS",
    "SINGLE_WHEEL_FILE",
    "SingleWheelComparison",
    "WheelComparison",
    "compare_single_wheel_tests",
    "compare_wheel_test",
    "single_wheel_for_report",
    "single_wheel_markdown",
    "wheel_robot",
]

SIMULANTS_FILE = "soil_simulants.csv"
"""The soils' table beside the experiments (used only to describe the soil)."""
SAMPLE_PERIOD_S = 0.1
"""Time between the points fed to the estimator [s]: below its ``gap_reset_s`` (0.5 s)."""
_WHEELS = 4
"""Wheels of the stand-in robot (only ``load_kn`` matters: it is set explicitly)."""


@dataclass(frozen=True, slots=True)
class WheelComparison(Result):
    """One wheel test: measured DP/W peak against the estimator's route.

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
    covers_mu: bool
    covers_slip: bool
    model_mismatch: bool
    reasons: str
    outside_domain: str


@dataclass(frozen=True, slots=True)
class SingleWheelComparison(Result):
    """All wheel tests of the experiments file against the estimator's route.

    Attributes
    ----------
    source
        The experiments file read.
    wheels
        One comparison per wheel test, in the file's order.
    """

    _rows_field: ClassVar[str | None] = "wheels"

    source: str
    wheels: tuple[WheelComparison, ...]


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


def compare_wheel_test(test: WheelTest, *, simulants: Path | None = None) -> WheelComparison:
    """Run the estimator's route on one wheel test's points and compare with its DP/W peak.

    Parameters
    ----------
    test
        The wheel test.
    simulants
        ``soil_simulants.csv`` to describe the soil (optional).

    Returns
    -------
    WheelComparison
        The comparison; NaN where the estimator gave no valid estimate.
    """
    robot = wheel_robot(test)
    tire = robot.tire
    load_kn = robot.wheel_load_kn
    bn = tire.soil_from_sinkage(test.slip, test.sinkage_m, load_kn).mobility_number
    point_mu = np.asarray(traction_peak(bn, tire.coefficients).mu_peak, dtype=np.float64)
    point_mu = point_mu[np.isfinite(point_mu)]

    time_s = SAMPLE_PERIOD_S * np.arange(test.slip.size, dtype=np.float64)
    # The points of a test are not a time series (each is a steady run at its own
    # slip), so their differences say nothing about the sensor noise: the noise is
    # taken as configured; the discrepancy and the slip-band test stay on.
    table = estimate_batch(
        robot, time_s, test.sinkage_m, slip=test.slip, config=EstimatorConfig(learn_noise=False)
    )
    summary = summarize(table)
    final = summary.final or {}

    def out(name: str) -> float:
        return float(final.get(name, math.nan))

    ratio = test.drawbar_pull_ratio
    best = int(np.argmax(ratio))
    measured, measured_slip = float(ratio[best]), float(test.slip[best])
    mu, mu_lo, mu_hi = out("mu_peak"), out("mu_peak_lo"), out("mu_peak_hi")
    sp_lo, sp_hi = out("slip_peak_lo"), out("slip_peak_hi")
    nan_stat = point_mu.size == 0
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
        valid=summary.final is not None,
        rci_kpa=out("rci_kpa"),
        rci_kpa_lo=out("rci_kpa_lo"),
        rci_kpa_hi=out("rci_kpa_hi"),
        mobility_number=out("mobility_number"),
        mu_peak=mu,
        mu_peak_lo=mu_lo,
        mu_peak_hi=mu_hi,
        slip_peak=out("slip_peak"),
        slip_peak_lo=sp_lo,
        slip_peak_hi=sp_hi,
        ratio=mu / measured,
        covers_mu=bool(mu_lo <= measured <= mu_hi),
        covers_slip=bool(sp_lo <= measured_slip <= sp_hi),
        model_mismatch=bool(np.any(table["model_mismatch"] & table["valid"])),
        reasons=" ".join(f"{name}:{count}" for name, count in summary.reasons.items()),
        outside_domain=_outside_domain(test, _soil_note(test, simulants)),
    )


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
    root = Path(folder) if folder is not None else default_single_wheel_dir()
    path = root / EXPERIMENTS_FILE
    chosen = list(tests) if tests is not None else read_single_wheel_tests(path)
    simulants = root / SIMULANTS_FILE
    return SingleWheelComparison(
        source=str(path),
        wheels=tuple(compare_wheel_test(t, simulants=simulants) for t in chosen),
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
    root = Path(folder) if folder is not None else default_single_wheel_dir()
    if not (root / EXPERIMENTS_FILE).is_file():
        return None, (
            f"the measured single-wheel data are not at {root} "
            f"(set {SHARED_DATA_ENV} to the folder holding {EXPERIMENTS_FILE})"
        )
    try:
        return compare_single_wheel_tests(root), ""
    except InputError as error:
        return None, f"the measured single-wheel data cannot be used: {error}"


def _interval(mid: float, lo: float, hi: float, digits: int) -> str:
    if not math.isfinite(mid):
        return "none"
    return f"{fmt(mid, digits)} [{fmt(lo, digits)}, {fmt(hi, digits)}]"


def single_wheel_markdown(comparison: SingleWheelComparison | None, skipped: str) -> str:
    """Return the variable part of the report's section on the measured single-wheel tests.

    Parameters
    ----------
    comparison
        The comparison, or None when it was skipped.
    skipped
        Why it was skipped.

    Returns
    -------
    str
        Markdown: the table (wheel, measured DP/W maximum and its slip, predicted mu_p
        with its 95 % interval, S_p, ratio, the estimator's reasons) and what it says,
        or one sentence saying that the section was skipped and why.
    """
    if comparison is None:
        return f"Skipped: {skipped}. `{SINGLE_WHEEL_FILE}` holds its header only."
    rows = [
        (
            w.case,
            f"{w.measured_dp_ratio_max:.3f} at S {w.measured_slip_at_max:g}",
            _interval(w.mu_peak, w.mu_peak_lo, w.mu_peak_hi, 3),
            _interval(w.slip_peak, w.slip_peak_lo, w.slip_peak_hi, 3),
            f"{fmt(w.point_mu_peak_median, 3)} ({fmt(w.point_mu_peak_min, 3)} .. "
            f"{fmt(w.point_mu_peak_max, 3)})",
            fmt(w.ratio, 2),
            fmt(w.point_ratio, 2),
            "yes" if w.covers_mu else "no",
            "yes" if w.model_mismatch else "no",
            w.reasons,
        )
        for w in comparison.wheels
    ]
    header = (
        "wheel test",
        "measured DP/W max",
        "estimator mu_p [95 %]",
        "estimator S_p [95 %]",
        "mu_p per point: median (range)",
        "estimator mu_p / DP/W max",
        "median per point / DP/W max",
        "interval covers",
        "model_mismatch",
        "estimator's reasons",
    )
    valid = [w for w in comparison.wheels if w.valid]
    none = [w.case for w in comparison.wheels if not w.valid]
    covered = [w.case for w in comparison.wheels if w.covers_mu]
    ratios = [w.ratio for w in valid]
    parts = [markdown_table(header, rows)]
    if ratios:
        parts.append(
            f"Where the estimator gives an estimate ({len(valid)} of {len(comparison.wheels)} "
            f"wheels) its mu_p is {min(ratios):.2f} to {max(ratios):.2f} times the measured "
            "maximum drawbar-pull ratio."
        )
    point = [w.point_ratio for w in comparison.wheels if math.isfinite(w.point_ratio)]
    if point:
        parts.append(
            "Point by point (`terratrac predict`), the median mu_p is "
            f"{min(point):.2f} to {max(point):.2f} times it."
        )
    if none:
        parts.append(
            f"On {', '.join(none)} it gives none: after the warm-up it rejects every point "
            "as an outlier, too few in a row to restart."
        )
    flagged = [w.case for w in comparison.wheels if w.model_mismatch]
    parts.append(
        f"The 95 % interval (with the model discrepancy) covers the measured maximum on "
        f"{len(covered)} of {len(comparison.wheels)} wheels, and `model_mismatch` is raised "
        f"on {len(flagged)}: a test of 5 or 6 points is far too short for the slip-band test "
        "(it needs 20 points in each band), so nothing in the output says that the "
        "wheels are outside the models' domain. "
        f"Domain per wheel, and every number: `{SINGLE_WHEEL_FILE}`."
    )
    return "\n\n".join(parts)
