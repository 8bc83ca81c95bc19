"""Layer 4: the reproduction job (the paper's Table II and Fig. 3, 4, 9-13) and simulation output.

:func:`reproduce` simulates the ``sandy``, ``firm`` and ``grass`` scenario presets
for a number of noise seeds, runs the estimator on each log with its default
settings, scores it against the simulator's ground truth and writes the paper's
Table II, its figures, two studies the paper does not have (a noise sweep and a
terrain transition) and a Markdown report that embeds all of them. Every number
in the report is computed in the run that writes it.

Scoring (the paper's Table II, "estimation error of terrain parameters"): for
each run, the mean absolute percentage error of mu_p and of S_p over the samples
after the run's first second at which the estimator's ``valid`` flag is set,
against the exact peak of eq. 5 at the true mobility number of the measured
wheel (``true_mu_peak``, ``true_slip_peak``). Two methods are scored on the same
samples: ``exact`` (the estimator's own ``mu_peak``, ``slip_peak``) and
``paper-regression`` (the paper's eq. 6-7 applied to the estimator's
``mobility_number``). A table row is the mean over seeds with the half-width of
a 95 % Student t confidence interval over seeds.

:func:`write_simulation` writes a simulated run as a drive log (and optionally
a plot of it) for ``terratrac simulate``.
"""

from __future__ import annotations

import importlib
import math
import os
import sys
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from terratrac.errors import InputError
from terratrac.estimation.estimator import EstimateTable, EstimatorConfig, estimate_batch
from terratrac.figures import atomic_path, new_figure, plot_friction_curves, save_figure
from terratrac.io import open_writer
from terratrac.models._array import FloatArray, as_float
from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import (
    PAPER_MU_A,
    PAPER_MU_B,
    PAPER_SLIP_A,
    PAPER_SLIP_B,
    fit_peak_models,
    mobility_number,
    paper_peak_friction,
    paper_peak_slip,
    saturating_model,
    traction_peak,
)
from terratrac.models.envelope import best_load, max_traction_vs_load, traction_envelope
from terratrac.robot import Robot, load_robot
from terratrac.simulation import Scenario, SimulationResult, load_scenario, simulate
from terratrac.simulation.comparison import (
    CONTROLLERS,
    PRESETS,
    SPIN_SLIP,
    VALIDATION_TEST,
    ClimbLimits,
    ClimbTest,
    ControllerComparison,
    ControllerKind,
    RunMetrics,
    TraversabilityValidation,
    run,
    run_metrics,
    steepest_slope_deg,
    validate_traversability,
)
from terratrac.traversability import traverse

TERRAINS: tuple[str, ...] = ("sandy", "firm", "grass")
"""Scenario presets of Table II, in the paper's column order."""

METHODS: tuple[str, ...] = ("exact", "paper-regression")
"""Scored methods: the exact peak of eq. 5 (terratrac) and the paper's eq. 6-7."""

PAPER_TABLE2: Mapping[str, tuple[float, float]] = {
    "sandy": (11.43, 8.92),
    "firm": (3.51, 1.96),
    "grass": (2.45, 3.96),
}
"""The paper's Table II: estimation error [%] of (mu_p, S_p) per terrain."""

TABLE2_COLUMNS: tuple[str, ...] = (
    "terrain",
    "method",
    "mu_peak_error_pct",
    "mu_peak_ci95_pct",
    "slip_peak_error_pct",
    "slip_peak_ci95_pct",
    "paper_mu_peak_error_pct",
    "paper_slip_peak_error_pct",
)
"""Columns of ``table2.csv``, in order."""

SCORE_START_S = 1.0
"""Samples before this time [s] are not scored (the filters' warm-up)."""

DEFAULT_SEEDS = 20
"""Noise seeds per terrain for Table II."""

NOISE_FACTORS: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0)
"""Slip-noise levels of the noise sweep, as multiples of the scenario's ``slip_sigma``."""

NOISE_SWEEP_SEEDS = 5
"""Seeds per terrain and noise level in the noise sweep (at most the Table II seeds)."""

SETTLE_TOLERANCE = 0.05
"""Relative band around the true mu_p the transition estimate must stay in."""

COVERAGE_RUNS = 200
"""Simulated runs per terrain of the interval-coverage measurement (seeds 0 .. N-1)."""

COVERAGE_TARGET: tuple[float, float] = (0.93, 0.97)
"""Range the coverage of the estimator's nominal 95 % interval of mu_p should fall in."""

COVERAGE_COLUMNS: tuple[str, ...] = (
    "terrain",
    "runs",
    "pooled_coverage",
    "final_sample_coverage",
    "final_sample_ci95_lo",
    "final_sample_ci95_hi",
)
"""Columns of ``coverage.csv``, in order."""

MANEUVER_PRESETS: tuple[str, ...] = PRESETS
"""Scenario presets of the maneuverability section (velocity against traction control)."""

CLIMB_TOL_DEG = 0.05
"""Bisection tolerance [deg] of the steepest sandy slope climbed (the report's default)."""

CLIMB_TEST = ClimbTest()
"""Climb of the steepest-slope bisection: sand (RCI 200 kPa), 1 m/s, 20 m of slope."""

VALIDATION_CASES = 60
"""Random cases of the traversability validation in the report."""

VALIDATION_CONTROLLER: ControllerKind = "traction"
"""Controller of the simulated climbs of the traversability validation in the report."""

VALIDATION_SEED = 20240605
"""Seed of the validation's case draw (that of ``bench/control_bench.py``)."""

GO_NO_GO_RCI_KPA: tuple[float, float] = (150.0, 2500.0)
"""RCI range [kPa] of the go/no-go chart (that of the validation's case draw)."""

CONTROLLER_COLUMNS: tuple[str, ...] = (
    "scenario",
    "controller",
    "time_to_target_s",
    "distance_m",
    "energy_per_m_j",
    "slip_above_0_9_s",
    "time_past_peak_s",
    "max_torque_nm",
    "max_overshoot_mps",
    "steepest_sandy_slope_deg",
    "physical_limit_deg",
)
"""Columns of ``controllers.csv``, in order (the slopes repeat on every row of a controller)."""

MANEUVER_FIGURE_NAMES: tuple[str, ...] = (
    *(f"maneuver_{p}.png" for p in MANEUVER_PRESETS),
    "go_no_go.png",
)
"""Figure files of the maneuverability section."""

FIGURE_NAMES: tuple[str, ...] = (
    "fig03_friction_slip.png",
    "fig04_peak_models.png",
    "fig09_grass.png",
    "fig10_firm.png",
    "fig11_sandy.png",
    "fig12_envelope.png",
    "fig13_traction_vs_weight.png",
    "noise_sweep.png",
    "transition.png",
    *MANEUVER_FIGURE_NAMES,
)
"""Figure files :func:`reproduce` writes."""

_PAPER_FIGURE = {"grass": ("fig09_grass.png", 9), "firm": ("fig10_firm.png", 10)}
_PAPER_FIGURE["sandy"] = ("fig11_sandy.png", 11)
_TERRAIN_LABEL = {"sandy": "sandy soil", "firm": "firm soil", "grass": "grass-covered soil"}
_FIG13_RCI_KPA = 200.0


# ---------------------------------------------------------------- results


@dataclass(frozen=True, slots=True)
class Table2Row:
    """One row of the reproduced Table II.

    Attributes
    ----------
    terrain
        Scenario preset (``sandy``, ``firm``, ``grass``).
    method
        ``exact`` or ``paper-regression``.
    mu_peak_error_pct, slip_peak_error_pct
        Mean over seeds of the per-run mean absolute percentage error of mu_p
        and of S_p [%].
    mu_peak_ci95_pct, slip_peak_ci95_pct
        Half-width of the 95 % Student t confidence interval of those means
        over seeds [%] (NaN with a single seed).
    paper_mu_peak_error_pct, paper_slip_peak_error_pct
        The paper's Table II for that terrain [%].
    valid_fraction
        Mean over seeds of the fraction of samples after the first second that
        the estimator flagged valid (the scored samples) [-].
    used_fraction
        Mean over seeds of the fraction of samples after the first second that
        updated the estimator's filters (reason ``ok``) [-].
    seeds
        Number of seeds with at least one scored sample.
    """

    terrain: str
    method: str
    mu_peak_error_pct: float
    mu_peak_ci95_pct: float
    slip_peak_error_pct: float
    slip_peak_ci95_pct: float
    paper_mu_peak_error_pct: float
    paper_slip_peak_error_pct: float
    valid_fraction: float
    used_fraction: float
    seeds: int

    def to_dict(self) -> dict[str, Any]:
        """Return all fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True, slots=True)
class NoiseSweepRow:
    """Table II error of mu_p at one slip-noise level (the noise sweep).

    Attributes
    ----------
    terrain
        Scenario preset.
    method
        ``exact`` or ``paper-regression``.
    noise_factor
        Slip-noise standard deviation as a multiple of the scenario's [-].
    slip_sigma
        The slip-noise standard deviation [-].
    mu_peak_error_pct, mu_peak_ci95_pct
        Mean over seeds of the MAPE of mu_p and its 95 % half-width [%].
    seeds
        Seeds run.
    """

    terrain: str
    method: str
    noise_factor: float
    slip_sigma: float
    mu_peak_error_pct: float
    mu_peak_ci95_pct: float
    seeds: int


@dataclass(frozen=True, slots=True)
class CoverageRow:
    """Coverage of the estimator's 95 % interval of mu_p on one terrain.

    Attributes
    ----------
    terrain
        Scenario preset.
    runs
        Simulated runs (noise seeds 0 .. runs-1).
    pooled_coverage
        Covered samples over scored samples, pooled over the runs [-]: a sample
        is scored when it lies after the first second and is flagged valid, and
        covered when ``mu_peak_lo <= true_mu_peak <= mu_peak_hi``.
    final_sample_coverage
        Fraction of the runs whose final sample is covered [-] (one Bernoulli
        trial per run, over the runs whose final sample is scored).
    final_sample_ci95_lo, final_sample_ci95_hi
        Clopper-Pearson (exact binomial) 95 % interval of that fraction [-].
    pooled_ci95_lo, pooled_ci95_hi
        Normal 95 % interval of the pooled coverage with the run as the unit
        (cluster-robust standard error of a ratio estimate: the samples of one
        run are correlated, the runs are independent) [-].
    final_sample_runs
        Runs whose final sample is scored (the Bernoulli trials).
    scored_samples
        Scored samples, all runs.
    run_coverage_min
        Smallest per-run coverage [-].
    final_abs_error_median_pct
        Median over runs of ``|mu_peak - true_mu_peak| / true_mu_peak`` at the
        final sample [%].
    final_half_width_median_pct
        Median over runs of the interval's half-width relative to the truth at
        the final sample [%].
    """

    terrain: str
    runs: int
    pooled_coverage: float
    final_sample_coverage: float
    final_sample_ci95_lo: float
    final_sample_ci95_hi: float
    pooled_ci95_lo: float
    pooled_ci95_hi: float
    final_sample_runs: int
    scored_samples: int
    run_coverage_min: float
    final_abs_error_median_pct: float
    final_half_width_median_pct: float

    def to_dict(self) -> dict[str, Any]:
        """Return all fields as a plain dict."""
        return asdict(self)


@dataclass(frozen=True, slots=True)
class ReproductionResult:
    """Everything :func:`reproduce` measured.

    Attributes
    ----------
    table2
        The Table II rows, terrain by terrain, ``exact`` then ``paper-regression``.
    noise_sweep
        The noise-sweep rows.
    transition_time_s
        Seed 0 of the ``transition`` preset: time from the measured wheel's
        terrain change until the estimated mu_p stays within 5 % of the true one
        [s] (NaN if it never settles).
    transition_time_mean_s, transition_time_ci95_s
        The same over all seeds: mean and 95 % Student t half-width [s].
    transition_change_s
        Time of the terrain change under the measured wheel (seed 0) [s].
    seeds
        Seeds per terrain.
    runtime_s
        Wall time of the job up to the report [s].
    out_dir
        Output directory.
    files
        Files written, in order.
    coverage
        Interval coverage of mu_p per terrain (:func:`coverage_rows`).
    controllers
        Velocity against traction control on :data:`MANEUVER_PRESETS`, with the
        steepest sandy slope of each next to the physical limit.
    validation
        Go/no-go of :func:`~terratrac.traversability.traverse` against simulated
        climbs (:func:`~terratrac.simulation.comparison.validate_traversability`).
    """

    table2: tuple[Table2Row, ...]
    noise_sweep: tuple[NoiseSweepRow, ...]
    transition_time_s: float
    transition_time_mean_s: float
    transition_time_ci95_s: float
    transition_change_s: float
    seeds: int
    runtime_s: float
    out_dir: Path
    files: tuple[Path, ...]
    coverage: tuple[CoverageRow, ...] = ()
    controllers: ControllerComparison | None = None
    validation: TraversabilityValidation | None = None

    def to_pandas(self) -> Any:
        """Return Table II (all :class:`Table2Row` fields) as a :class:`pandas.DataFrame`."""
        pd = importlib.import_module("pandas")
        return pd.DataFrame([row.to_dict() for row in self.table2])

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready summary (paths as strings)."""
        return {
            "out_dir": str(self.out_dir),
            "seeds": self.seeds,
            "runtime_s": self.runtime_s,
            "transition_time_s": self.transition_time_s,
            "transition_time_mean_s": self.transition_time_mean_s,
            "transition_time_ci95_s": self.transition_time_ci95_s,
            "transition_change_s": self.transition_change_s,
            "table2": [row.to_dict() for row in self.table2],
            "noise_sweep": [asdict(row) for row in self.noise_sweep],
            "coverage": [row.to_dict() for row in self.coverage],
            "controllers": _controllers_dict(self.controllers),
            "validation": _validation_dict(self.validation),
            "files": [str(p) for p in self.files],
        }


def _controllers_dict(cmp: ControllerComparison | None) -> dict[str, Any] | None:
    if cmp is None:
        return None
    runs = [r.to_dict() for r in cmp.runs]
    climb = None if cmp.climb is None else asdict(cmp.climb)
    return {"runs": runs, "climb": climb}


def _validation_dict(v: TraversabilityValidation | None) -> dict[str, Any] | None:
    if v is None:
        return None
    return {
        "controller": v.controller,
        "seed": v.seed,
        "cases": len(v.cases),
        "agreement": v.agreement,
        "max_disagreement_deg": v.max_disagreement_deg,
        "blown_up": sum(c.blown_up for c in v.cases),
        "disagreements": [asdict(c) for c in v.disagreements],
    }


# ---------------------------------------------------------------- scoring


def mean_ci95(values: Iterable[float]) -> tuple[float, float, int]:
    """Mean and 95 % Student t confidence half-width of the finite values.

    Parameters
    ----------
    values
        Per-seed numbers (NaN ones are left out).

    Returns
    -------
    tuple of (float, float, int)
        Mean, half-width ``t_{0.975, n-1} s / sqrt(n)`` (NaN for n < 2) and n;
        mean NaN for n = 0.
    """
    from scipy.stats import t as student_t

    x = np.asarray([v for v in values if math.isfinite(v)], dtype=np.float64)
    n = int(x.size)
    if n == 0:
        return math.nan, math.nan, 0
    mean = float(np.mean(x))
    if n < 2:
        return mean, math.nan, n
    half = float(student_t.ppf(0.975, n - 1) * np.std(x, ddof=1) / math.sqrt(n))
    return mean, half, n


def _mape_pct(estimate: FloatArray, truth: FloatArray) -> float:
    ok = np.isfinite(estimate) & np.isfinite(truth) & (truth != 0)
    if not ok.any():
        return math.nan
    return float(100.0 * np.mean(np.abs(estimate[ok] - truth[ok]) / np.abs(truth[ok])))


def _estimate(scenario: Scenario, cols: Mapping[str, FloatArray], config: EstimatorConfig) -> Any:
    """Run the estimator on a simulated log, as ``terratrac estimate`` would."""
    use_slip = "slip" in cols
    return estimate_batch(
        scenario.robot,
        cols["time_s"],
        cols["sinkage_m"],
        slip=cols["slip"] if use_slip else None,
        body_speed_mps=cols["body_speed_mps"],
        wheel_speed_radps=None if use_slip else cols["wheel_speed_radps"],
        wheel_load_kn=cols["wheel_load_kn"],
        config=config,
    )


def score_run(
    log: Mapping[str, FloatArray], table: EstimateTable, *, start_s: float = SCORE_START_S
) -> dict[str, float]:
    """Score one estimated run the way Table II is scored.

    Parameters
    ----------
    log
        Simulated log columns (:meth:`SimulationResult.log_columns`), with the
        truth columns ``true_mu_peak`` and ``true_slip_peak``.
    table
        The estimator's output for that log.
    start_s
        Samples before this time [s] are not scored.

    Returns
    -------
    dict of str to float
        ``valid_fraction`` (valid samples over samples after ``start_s``),
        ``used_fraction`` (samples that updated the filters, same base),
        ``samples`` (scored samples) and, per method ``m`` in :data:`METHODS`,
        ``m/mu`` and ``m/slip``: mean absolute percentage errors [%] (NaN
        without a scored sample).
    """
    time_s = as_float(log["time_s"])
    after = time_s >= start_s
    valid = np.asarray(table["valid"], dtype=bool)
    m = after & valid
    true_mu = as_float(log["true_mu_peak"])[m]
    true_sp = as_float(log["true_slip_peak"])[m]
    bn = as_float(table["mobility_number"])[m]
    used = np.asarray(table["used"], dtype=bool)
    n_after = max(int(np.count_nonzero(after)), 1)
    return {
        "valid_fraction": float(np.count_nonzero(m) / n_after),
        "used_fraction": float(np.count_nonzero(after & used) / n_after),
        "samples": float(np.count_nonzero(m)),
        "exact/mu": _mape_pct(as_float(table["mu_peak"])[m], true_mu),
        "exact/slip": _mape_pct(as_float(table["slip_peak"])[m], true_sp),
        "paper-regression/mu": _mape_pct(as_float(paper_peak_friction(bn)), true_mu),
        "paper-regression/slip": _mape_pct(as_float(paper_peak_slip(bn)), true_sp),
    }


def terrain_change_time(time_s: FloatArray, rci_kpa: FloatArray) -> float:
    """First sample time at which the RCI under the measured wheel differs from its first value.

    Parameters
    ----------
    time_s
        Sample times [s].
    rci_kpa
        True RCI under the wheel [kPa].

    Returns
    -------
    float
        The time [s], NaN if the terrain never changes.
    """
    changed = np.flatnonzero(rci_kpa != rci_kpa[0])
    return float(time_s[changed[0]]) if changed.size else math.nan


def settling_time(
    time_s: FloatArray,
    estimate: FloatArray,
    truth: FloatArray,
    start_s: float,
    tolerance: float = SETTLE_TOLERANCE,
) -> float:
    """Time from ``start_s`` until ``estimate`` stays within ``tolerance`` of ``truth`` to the end.

    A sample is inside the band when ``|estimate - truth| <= tolerance |truth|``;
    a NaN estimate (no valid output) is outside.

    Parameters
    ----------
    time_s
        Sample times [s].
    estimate, truth
        Estimated and true values per sample.
    start_s
        Time of the change [s].
    tolerance
        Relative band [-].

    Returns
    -------
    float
        Settling time [s] (0 if the estimate is inside from ``start_s`` on); NaN
        if it is outside at the last sample or ``start_s`` is NaN.
    """
    if not math.isfinite(start_s):
        return math.nan
    after = time_s >= start_s
    with np.errstate(invalid="ignore"):
        inside = np.abs(estimate - truth) <= tolerance * np.abs(truth)
    outside = np.flatnonzero(after & ~inside)
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last + 1 >= time_s.size:
        return math.nan
    return float(time_s[last + 1] - start_s)


# ---------------------------------------------------------------- coverage


def interval_coverage(
    log: Mapping[str, FloatArray],
    table: EstimateTable,
    *,
    start_s: float = SCORE_START_S,
    name: str = "mu_peak",
) -> dict[str, float]:
    """Count how often the estimator's interval of one quantity covers the truth in one run.

    A sample is *scored* when it lies at or after ``start_s`` and the estimator
    flags it valid (the samples of Table II), and *covered* when
    ``{name}_lo <= true_{name} <= {name}_hi`` (a NaN bound is a miss).

    Parameters
    ----------
    log
        Simulated log columns with the truth column ``true_{name}``.
    table
        The estimator's output on that log (columns ``{name}``, ``{name}_lo``,
        ``{name}_hi``, ``valid``).
    start_s
        Samples before this time [s] are not scored.
    name
        Estimated quantity (``mu_peak`` or ``slip_peak``).

    Returns
    -------
    dict of str to float
        ``scored`` and ``covered`` sample counts; ``final_scored`` and
        ``final_covered`` (1.0 or 0.0) for the run's final sample;
        ``final_abs_error_pct`` and ``final_half_width_pct``, the absolute error
        and the interval's half-width at the final sample relative to the truth
        [%] (NaN when the final sample is not scored).
    """
    time_s = as_float(log["time_s"])
    truth = as_float(log[f"true_{name}"])
    est = as_float(table[name])
    lo = as_float(table[f"{name}_lo"])
    hi = as_float(table[f"{name}_hi"])
    scored = (time_s >= start_s) & np.asarray(table["valid"], dtype=bool) & np.isfinite(truth)
    with np.errstate(invalid="ignore"):
        inside = (lo <= truth) & (truth <= hi)
    last = time_s.size - 1
    final = bool(last >= 0 and scored[last])
    out = {
        "scored": float(np.count_nonzero(scored)),
        "covered": float(np.count_nonzero(scored & inside)),
        "final_scored": 1.0 if final else 0.0,
        "final_covered": 1.0 if final and bool(inside[last]) else 0.0,
        "final_abs_error_pct": math.nan,
        "final_half_width_pct": math.nan,
    }
    if final:
        ref = abs(float(truth[last]))
        out["final_abs_error_pct"] = 100.0 * abs(float(est[last] - truth[last])) / ref
        out["final_half_width_pct"] = 100.0 * 0.5 * float(hi[last] - lo[last]) / ref
    return out


def clopper_pearson(successes: int, trials: int, level: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) binomial confidence interval of a proportion.

    Parameters
    ----------
    successes
        Successes k.
    trials
        Trials n (>= 0).
    level
        Confidence level.

    Returns
    -------
    tuple of (float, float)
        ``(lo, hi)``: the ``(1 - level) / 2`` quantile of Beta(k, n - k + 1)
        (0 for k = 0) and the ``(1 + level) / 2`` quantile of Beta(k + 1, n - k)
        (1 for k = n); (NaN, NaN) without trials.
    """
    from scipy.stats import beta

    if trials <= 0:
        return math.nan, math.nan
    alpha = 1.0 - level
    k, n = successes, trials
    lo = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
    return lo, hi


def _pooled_ci95(covered: FloatArray, scored: FloatArray) -> tuple[float, float]:
    """95 % interval of sum(covered) / sum(scored) with the run as the unit (ratio estimate)."""
    keep = scored > 0
    c, n = covered[keep], scored[keep]
    k = int(c.size)
    if k < 2:
        return math.nan, math.nan
    p = float(c.sum() / n.sum())
    se = math.sqrt(k / (k - 1) * float(np.sum((c - p * n) ** 2))) / float(n.sum())
    z = 1.959963984540054
    return max(0.0, p - z * se), min(1.0, p + z * se)


def coverage_rows(runs: Mapping[str, Sequence[Mapping[str, float]]]) -> tuple[CoverageRow, ...]:
    """Aggregate per-run :func:`interval_coverage` counts into one :class:`CoverageRow` per terrain.

    Parameters
    ----------
    runs
        Terrain -> the per-run counts, in seed order.

    Returns
    -------
    tuple of CoverageRow
        One row per terrain, in the mapping's order.
    """
    rows = []
    for terrain, per_run in runs.items():
        covered = np.asarray([r["covered"] for r in per_run], dtype=np.float64)
        scored = np.asarray([r["scored"] for r in per_run], dtype=np.float64)
        final_n = sum(int(r["final_scored"]) for r in per_run)
        final_k = sum(int(r["final_covered"]) for r in per_run)
        ci_lo, ci_hi = clopper_pearson(final_k, final_n)
        p_lo, p_hi = _pooled_ci95(covered, scored)
        total = float(scored.sum())
        with np.errstate(invalid="ignore", divide="ignore"):
            per = covered[scored > 0] / scored[scored > 0]
        err = [r["final_abs_error_pct"] for r in per_run if r["final_scored"]]
        half = [r["final_half_width_pct"] for r in per_run if r["final_scored"]]
        rows.append(
            CoverageRow(
                terrain=terrain,
                runs=len(per_run),
                pooled_coverage=float(covered.sum()) / total if total > 0 else math.nan,
                final_sample_coverage=final_k / final_n if final_n else math.nan,
                final_sample_ci95_lo=ci_lo,
                final_sample_ci95_hi=ci_hi,
                pooled_ci95_lo=p_lo,
                pooled_ci95_hi=p_hi,
                final_sample_runs=final_n,
                scored_samples=int(total),
                run_coverage_min=float(per.min()) if per.size else math.nan,
                final_abs_error_median_pct=float(np.median(err)) if err else math.nan,
                final_half_width_median_pct=float(np.median(half)) if half else math.nan,
            )
        )
    return tuple(rows)


def measure_coverage(
    runs: int = COVERAGE_RUNS,
    *,
    terrains: Sequence[str] = TERRAINS,
    duration_s: float | None = None,
    workers: int = 2,
    progress: bool = False,
) -> tuple[CoverageRow, ...]:
    """Measure the coverage of the estimator's 95 % interval of mu_p over simulated runs.

    Each terrain preset is simulated ``runs`` times in the ``paper`` noise mode
    (noise seeds 0 .. runs-1), the estimator runs with its default settings, and
    :func:`interval_coverage` counts the covered samples (:func:`coverage_rows`).
    :func:`reproduce` does the same on the runs it shares with Table II.

    Parameters
    ----------
    runs
        Runs per terrain, >= 1.
    terrains
        Scenario presets.
    duration_s
        Override the presets' run length [s].
    workers
        Processes (1: in this process). Results do not depend on it.
    progress
        Show a progress bar on stderr.

    Returns
    -------
    tuple of CoverageRow
        One row per terrain.

    Raises
    ------
    InputError
        Bad ``runs`` or ``workers``.
    """
    _check_count("runs", runs)
    _check_count("workers", workers)
    tasks = [_Task(t, seed, 1.0, duration_s) for t in terrains for seed in range(runs)]
    results = _run_all(tasks, workers, progress)
    by_terrain: dict[str, list[dict[str, float]]] = {t: [] for t in terrains}
    for task, res in zip(tasks, results, strict=True):
        by_terrain[task.scenario].append(res)
    return coverage_rows(by_terrain)


def _check_count(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"{name} must be an integer >= 1, got {value!r}")


# ---------------------------------------------------------------- runs


@dataclass(frozen=True, slots=True)
class _Task:
    """One simulation-and-estimation run (picklable, for the process pool)."""

    scenario: str
    seed: int
    noise_factor: float = 1.0
    duration_s: float | None = None


def _scenario(task: _Task) -> tuple[Scenario, EstimatorConfig]:
    scenario = load_scenario(task.scenario, duration_s=task.duration_s, seed=task.seed)
    config = EstimatorConfig()
    if task.noise_factor != 1.0:
        sigma = scenario.noise.slip_sigma * task.noise_factor
        scenario = replace(scenario, noise=replace(scenario.noise, slip_sigma=sigma))
        # the estimator is told the sensor's noise level, as a user would configure it
        config = replace(config, slip_noise=sigma)
    return scenario, config


def _run_task(task: _Task) -> dict[str, float]:
    """Simulate, estimate and score one run (top level: runs in worker processes)."""
    scenario, config = _scenario(task)
    cols = simulate(scenario).log_columns()
    table = _estimate(scenario, cols, config)
    if task.scenario == "transition":
        t = cols["time_s"]
        change = terrain_change_time(t, cols["true_rci_kpa"])
        settle = settling_time(t, as_float(table["mu_peak"]), cols["true_mu_peak"], change)
        return {"change_s": change, "settle_s": settle}
    if task.noise_factor == 1.0:
        return score_run(cols, table) | interval_coverage(cols, table)
    return score_run(cols, table)


def _run_all(tasks: Sequence[_Task], workers: int, progress: bool) -> list[dict[str, float]]:
    from tqdm import tqdm

    bar = tqdm(
        total=len(tasks), desc="reproduce", unit="run", file=sys.stderr, disable=not progress
    )
    try:
        if workers <= 1:
            out = []
            for task in tasks:
                out.append(_run_task(task))
                bar.update(1)
            return out
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = []
            for res in pool.map(_run_task, tasks, chunksize=4):
                results.append(res)
                bar.update(1)
            return results
    finally:
        bar.close()


# ---------------------------------------------------------------- figures


def _raw_series(robot: Robot, cols: Mapping[str, FloatArray], table: EstimateTable) -> Any:
    """Per-sample (unfiltered) Bn, mu_p, S_p from the raw RCI at each sample's load."""
    tire = robot.tire
    bn = as_float(
        mobility_number(
            as_float(table["rci_raw_kpa"]),
            tire.width_m,
            tire.diameter_m,
            cols["wheel_load_kn"],
            tire.section_height_m,
            tire.deflection_m,
        )
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        peak = traction_peak(np.where(bn > 0, bn, np.nan), tire.coefficients)
    return bn, as_float(peak.mu_peak), as_float(peak.slip_peak)


def _robust_limits(*series: FloatArray, pad: float = 0.1) -> tuple[float, float]:
    values = np.concatenate([s[np.isfinite(s)] for s in series])
    if values.size == 0:
        return 0.0, 1.0
    lo, hi = np.percentile(values, [1.0, 99.0])
    span = max(float(hi - lo), 1e-6)
    return float(lo - pad * span), float(hi + pad * span)


def _seed0_summary(
    robot: Robot, cols: Mapping[str, FloatArray], table: EstimateTable
) -> dict[str, float]:
    """Numbers the report quotes about one run of Fig. 9-11."""
    tire = robot.tire
    ok = (cols["time_s"] >= SCORE_START_S) & np.asarray(table["valid"], dtype=bool)
    raw_bn = _raw_series(robot, cols, table)[0]
    true_bn = cols["true_mobility_number"]
    est_bn = as_float(table["mobility_number"])
    both = ok & np.isfinite(raw_bn)

    def rms_pct(x: FloatArray, where: np.ndarray = both) -> float:
        if not where.any():
            return math.nan
        rel = (x[where] - true_bn[where]) / true_bn[where]
        return float(100.0 * np.sqrt(np.mean(rel**2)))

    static_bn = float(
        mobility_number(
            cols["true_rci_kpa"][0],
            tire.width_m,
            tire.diameter_m,
            robot.wheel_load_kn,
            tire.section_height_m,
            tire.deflection_m,
        )
    )
    return {
        "static_bn": static_bn,
        "true_mu_static": float(traction_peak(static_bn, tire.coefficients).mu_peak),
        "est_mu_median": float(np.median(as_float(table["mu_peak"])[ok])) if ok.any() else math.nan,
        "est_bn_median": float(np.median(est_bn[ok])) if ok.any() else math.nan,
        "raw_fraction": float(np.count_nonzero(both) / max(int(np.count_nonzero(ok)), 1)),
        "raw_bn_rms_pct": rms_pct(raw_bn),
        "est_bn_rms_pct": rms_pct(est_bn),
        "est_bn_rms_all_pct": rms_pct(est_bn, ok),
    }


def plot_estimation(
    robot: Robot,
    cols: Mapping[str, FloatArray],
    table: EstimateTable,
    path: str | Path,
    title: str,
) -> None:
    """Draw estimated Bn, mu_p and S_p over time, as the paper's Fig. 9-11.

    Each panel shows the raw per-sample value (from that sample's RCI alone, at
    its load), the filtered estimate with its 95 % band, and the truth.

    Parameters
    ----------
    robot
        The simulated robot.
    cols
        Simulated log columns (with truth).
    table
        The estimator's output on that log.
    path
        Output PNG.
    title
        Figure title.
    """
    t = cols["time_s"]
    raw = _raw_series(robot, cols, table)
    valid = np.asarray(table["valid"], dtype=bool)
    panels = (
        ("mobility_number", "true_mobility_number", "mobility number Bn [-]"),
        ("mu_peak", "true_mu_peak", "peak friction mu_p [-]"),
        ("slip_peak", "true_slip_peak", "optimal slip S_p [-]"),
    )
    fig, axes = new_figure(3, 1, figsize=(7.5, 8.0), sharex=True)
    for ax, raw_y, (name, truth, label) in zip(axes, raw, panels, strict=True):
        est = np.where(valid, as_float(table[name]), np.nan)
        lo = np.where(valid, as_float(table[f"{name}_lo"]), np.nan)
        hi = np.where(valid, as_float(table[f"{name}_hi"]), np.nan)
        ax.plot(t, raw_y, ".", ms=1.5, color="0.6", label="raw (one sample)")
        ax.fill_between(t, lo, hi, color="C0", alpha=0.3, lw=0, label="95 % band")
        ax.plot(t, est, color="C0", lw=1.4, label="RLS estimate")
        ax.plot(t, cols[truth], "k--", lw=1.2, label="truth")
        ax.set_ylim(*_robust_limits(raw_y, cols[truth], est))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8, ncol=4, markerscale=4)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    save_figure(fig, path)


def plot_peak_models(path: str | Path, bn_min: float = 10.0, bn_max: float = 100.0) -> Any:
    """Draw the paper's Fig. 4: exact mu_p and S_p against Bn, eq. 6-7 and the refit.

    Parameters
    ----------
    path
        Output PNG.
    bn_min, bn_max
        Bn range of the refit (:func:`~terratrac.models.brixius.fit_peak_models`).

    Returns
    -------
    PeakModelFit
        The refit.
    """
    fit = fit_peak_models(bn_min, bn_max)
    bn = np.linspace(5.0, 110.0, 400)
    peak = traction_peak(bn)
    fig, axes = new_figure(1, 2, figsize=(10.0, 4.2))
    curves = (
        (peak.mu_peak, (PAPER_MU_A, PAPER_MU_B), (fit.mu_a, fit.mu_b), "mu_p [-]", "6"),
        (peak.slip_peak, (PAPER_SLIP_A, PAPER_SLIP_B), (fit.slip_a, fit.slip_b), "S_p [-]", "7"),
    )
    for ax, (exact, paper, refit, label, eq) in zip(axes, curves, strict=True):
        ax.plot(bn, exact, "k", lw=2, label="exact peak of eq. 5")
        ax.plot(
            bn,
            saturating_model(bn, *paper),
            "C3--",
            label=f"paper eq. {eq}: {paper[0]:.4g} Bn/({paper[1]:.4g}+Bn)",
        )
        ax.plot(
            bn,
            saturating_model(bn, *refit),
            "C0:",
            lw=2,
            label=f"refit [{bn_min:g}, {bn_max:g}]: {refit[0]:.4g} Bn/({refit[1]:.4g}+Bn)",
        )
        ax.axvspan(bn_min, bn_max, color="0.9", zorder=0)
        ax.set_xlabel("mobility number Bn [-]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axes[0].set_title("peak friction coefficient")
    axes[1].set_title("optimal slip")
    fig.tight_layout()
    save_figure(fig, path)
    return fit


def plot_envelopes(
    robot: Robot, mu_peaks: Mapping[str, tuple[float, float]], path: str | Path
) -> dict[str, float]:
    """Draw the paper's Fig. 12: allowable traction region (eq. 17) per terrain.

    The region of a 4WD robot in the plane of front-axle force F_T1 and rear-axle
    force F_T2 is the rectangle ``|F_Ti| <= mu_p W_i`` with the static axle load
    ``W_i`` (``wheels / 2`` times the wheel load).

    Parameters
    ----------
    robot
        The robot.
    mu_peaks
        Terrain -> (estimated mu_p, true mu_p) [-].
    path
        Output PNG.

    Returns
    -------
    dict of str to float
        Terrain -> largest axle force of the estimated region [kN].
    """
    import matplotlib.patches as mpatches

    axle = robot.wheels // 2
    load = robot.wheel_load_kn
    fig, ax = new_figure(figsize=(6.0, 6.0))
    limits: dict[str, float] = {}
    for i, terrain in enumerate(TERRAINS):
        est, true = mu_peaks[terrain]
        color = f"C{i}"
        env = traction_envelope(est, load, wheels=axle)
        lo, hi = float(env.min_traction_kn), float(env.max_traction_kn)
        limits[terrain] = hi
        ax.add_patch(
            mpatches.Rectangle(
                (lo, lo),
                hi - lo,
                hi - lo,
                facecolor=color,
                alpha=0.15,
                edgecolor=color,
                lw=2,
                label=f"{_TERRAIN_LABEL[terrain]}: |F_T| <= {hi:.2f} kN (est. mu_p {est:.3f})",
            )
        )
        tenv = traction_envelope(true, load, wheels=axle)
        tlo, thi = float(tenv.min_traction_kn), float(tenv.max_traction_kn)
        ax.add_patch(
            mpatches.Rectangle(
                (tlo, tlo), thi - tlo, thi - tlo, fill=False, edgecolor=color, ls="--", lw=1
            )
        )
    span = max(limits.values()) * 1.25
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.axvline(0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("front axle traction F_T1 [kN]")
    ax.set_ylabel("rear axle traction F_T2 [kN]")
    ax.set_title("allowable traction region, eq. 17 (dashed: true mu_p)")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
    return limits


def plot_traction_vs_weight(
    robot: Robot, path: str | Path, rci_kpa: float = _FIG13_RCI_KPA
) -> tuple[float, float]:
    """Draw the paper's Fig. 13: maximum traction of the robot against its weight.

    The weight is shared equally by the wheels; the maximum traction is
    ``wheels * mu_p(Bn(RCI, W)) * W`` (:func:`~terratrac.models.envelope.max_traction_vs_load`).

    Parameters
    ----------
    robot
        The robot (tire and number of wheels).
    path
        Output PNG.
    rci_kpa
        Terrain RCI [kPa].

    Returns
    -------
    tuple of (float, float)
        Best robot weight [kN] and the maximum traction there [kN].
    """
    t = robot.tire
    n = robot.wheels
    wheel_load = np.linspace(0.05, 6.0, 600)
    traction = n * as_float(
        max_traction_vs_load(
            rci_kpa, wheel_load, t.width_m, t.diameter_m, t.section_height_m, t.deflection_m
        )
    )
    w_best = float(best_load(rci_kpa, t.width_m, t.diameter_m, t.section_height_m, t.deflection_m))
    f_best = n * float(
        max_traction_vs_load(
            rci_kpa, w_best, t.width_m, t.diameter_m, t.section_height_m, t.deflection_m
        )
    )
    w_now = robot.wheel_load_kn
    f_now = n * float(
        max_traction_vs_load(
            rci_kpa, w_now, t.width_m, t.diameter_m, t.section_height_m, t.deflection_m
        )
    )
    fig, ax = new_figure(figsize=(6.4, 4.2))
    ax.plot(n * wheel_load, traction, "k", lw=2, label=f"RCI {rci_kpa:g} kPa")
    ax.plot(n * w_best, f_best, "C3o", ms=8, label=f"best: {n * w_best:.2f} kN -> {f_best:.2f} kN")
    ax.plot(n * w_now, f_now, "C0s", ms=7, label=f"default robot: {n * w_now:.2f} kN")
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_ylim(bottom=min(0.0, float(np.nanmin(traction))) - 0.2)
    ax.set_xlabel(f"robot weight [kN] ({n} wheels, equal load)")
    ax.set_ylabel("maximum traction mu_p W [kN]")
    ax.set_title("maximum traction against weight on sandy soil (eq. 17, Fig. 13)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    return n * w_best, f_best


def plot_noise_sweep(rows: Sequence[NoiseSweepRow], path: str | Path) -> None:
    """Draw the Table II error of mu_p against the slip-noise level, per terrain and method.

    Parameters
    ----------
    rows
        Noise-sweep rows.
    path
        Output PNG.
    """
    fig, ax = new_figure(figsize=(6.4, 4.4))
    for i, terrain in enumerate(TERRAINS):
        for method, style in zip(METHODS, ("-o", "--s"), strict=True):
            sel = [r for r in rows if r.terrain == terrain and r.method == method]
            sel.sort(key=lambda r: r.slip_sigma)
            ax.errorbar(
                [r.slip_sigma for r in sel],
                [r.mu_peak_error_pct for r in sel],
                yerr=[0.0 if math.isnan(r.mu_peak_ci95_pct) else r.mu_peak_ci95_pct for r in sel],
                fmt=style,
                color=f"C{i}",
                capsize=3,
                label=f"{terrain}, {method}",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("slip noise standard deviation [-]")
    ax.set_ylabel("mu_p error (MAPE after 1 s) [%]")
    ax.set_title("Table II error of mu_p against slip noise")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)


def plot_transition(
    cols: Mapping[str, FloatArray],
    table: EstimateTable,
    change_s: float,
    settle_s: float,
    path: str | Path,
) -> None:
    """Draw true and estimated mu_p across a terrain change, with the settling time.

    Parameters
    ----------
    cols
        Simulated log columns of the ``transition`` preset.
    table
        The estimator's output.
    change_s
        Time of the terrain change under the measured wheel [s].
    settle_s
        Measured settling time [s].
    path
        Output PNG.
    """
    t = cols["time_s"]
    valid = np.asarray(table["valid"], dtype=bool)
    est = np.where(valid, as_float(table["mu_peak"]), np.nan)
    lo = np.where(valid, as_float(table["mu_peak_lo"]), np.nan)
    hi = np.where(valid, as_float(table["mu_peak_hi"]), np.nan)
    truth = cols["true_mu_peak"]
    fig, axes = new_figure(2, 1, figsize=(7.5, 6.0), sharex=False)
    for ax, window in zip(axes, (None, (change_s - 0.5, change_s + 1.5)), strict=True):
        ax.fill_between(t, lo, hi, color="C0", alpha=0.3, lw=0, label="95 % band")
        ax.plot(t, est, "C0", lw=1.4, label="estimated mu_p")
        ax.plot(t, truth, "k--", lw=1.2, label="true mu_p")
        ax.fill_between(
            t,
            truth * (1 - SETTLE_TOLERANCE),
            truth * (1 + SETTLE_TOLERANCE),
            color="0.85",
            lw=0,
            zorder=0,
            label="true +/- 5 %",
        )
        ax.axvline(change_s, color="C3", lw=1, label=f"terrain change {change_s:.2f} s")
        if math.isfinite(settle_s):
            ax.axvline(
                change_s + settle_s, color="C2", lw=1, label=f"within 5 % after {settle_s:.2f} s"
            )
        if window is not None and math.isfinite(window[0]):
            ax.set_xlim(*window)
        ax.set_ylabel("mu_p [-]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[0].set_title("grass to sand (transition preset, seed 0)")
    axes[1].set_title("zoom on the change")
    axes[1].set_xlabel("time [s]")
    fig.tight_layout()
    save_figure(fig, path)


# ---------------------------------------------------------------- maneuverability


def _steepest(args: tuple[Robot, ControllerKind, ClimbTest, float, float]) -> float:
    """Bisect one controller's steepest climb (top level: runs in worker processes)."""
    robot, kind, test, hi_deg, tol_deg = args
    return steepest_slope_deg(robot, kind, test, hi_deg=hi_deg, tol_deg=tol_deg)


def controller_comparison(
    presets: Sequence[str] = MANEUVER_PRESETS,
    *,
    climb_test: ClimbTest = CLIMB_TEST,
    tol_deg: float = CLIMB_TOL_DEG,
    workers: int = 2,
) -> tuple[ControllerComparison, dict[str, dict[str, SimulationResult]]]:
    """Run velocity and traction control on the presets and bisect the steepest sandy climb.

    The same measurement as
    :func:`~terratrac.simulation.comparison.compare_controllers` (the same
    :func:`~terratrac.simulation.comparison.run` and
    :func:`~terratrac.simulation.comparison.run_metrics` per preset and
    controller, the physical limit from
    :func:`~terratrac.traversability.traverse` and the bisection of
    :func:`~terratrac.simulation.comparison.steepest_slope_deg` with the bracket
    of :func:`~terratrac.simulation.comparison.climb_limits`), keeping the runs
    for the figures and bisecting the two controllers in parallel.

    Parameters
    ----------
    presets
        Scenario presets.
    climb_test
        Climb of the bisection.
    tol_deg
        Bisection tolerance [deg].
    workers
        Processes for the two bisections (1: in this process).

    Returns
    -------
    tuple of (ControllerComparison, dict)
        The comparison, and preset -> controller -> simulated run.
    """
    robot = load_robot("default")
    results: dict[str, dict[str, SimulationResult]] = {}
    metrics: list[RunMetrics] = []
    for name in presets:
        scenario = load_scenario(name)
        results[name] = {}
        for kind in CONTROLLERS:
            res = run(scenario, kind)
            results[name][kind] = res
            metrics.append(run_metrics(res, kind))
    limit = traverse(
        robot, climb_test.rci_kpa, 0.0, climb_test.payload_kg, speed_mps=climb_test.speed_mps
    ).max_slope_deg
    hi = min(limit + 10.0, 60.0)
    jobs = [(robot, kind, climb_test, hi, tol_deg) for kind in CONTROLLERS]
    if workers > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            slopes = list(pool.map(_steepest, jobs))
    else:
        slopes = [_steepest(j) for j in jobs]
    by_kind = dict(zip(CONTROLLERS, slopes, strict=True))
    climb = ClimbLimits(
        climb_test.rci_kpa, limit, by_kind["velocity"], by_kind["traction"], tol_deg
    )
    return ControllerComparison(tuple(metrics), climb), results


def controller_table(cmp: ControllerComparison) -> dict[str, list[Any]]:
    """Return the comparison as the columns of ``controllers.csv`` (:data:`CONTROLLER_COLUMNS`).

    Parameters
    ----------
    cmp
        The comparison (with its climb limits).

    Returns
    -------
    dict of str to list
        Column -> values, one row per preset and controller.
    """
    climb = cmp.climb
    cols: dict[str, list[Any]] = {c: [] for c in CONTROLLER_COLUMNS}
    for r in cmp.runs:
        d = r.to_dict()
        for c in CONTROLLER_COLUMNS[:-2]:
            cols[c].append(d[c])
        if climb is None:
            slope = math.nan
        else:
            slope = climb.traction_deg if r.controller == "traction" else climb.velocity_deg
        cols["steepest_sandy_slope_deg"].append(slope)
        cols["physical_limit_deg"].append(math.nan if climb is None else climb.physical_limit_deg)
    return cols


def plot_maneuver(runs: Mapping[str, SimulationResult], path: str | Path, title: str) -> None:
    """Draw body speed, slip of both axles and wheel torque over time, one line per controller.

    Parameters
    ----------
    runs
        Controller name -> simulated run of the same scenario.
    path
        Output PNG.
    title
        Figure title.
    """
    colors = {"velocity": "C3", "traction": "C0"}
    fig, axes = new_figure(3, 1, figsize=(8.0, 8.0), sharex=True)
    first = next(iter(runs.values())).trajectory
    axes[0].plot(first.time_s, first.reference_speed_mps, "k:", lw=1.2, label="reference")
    slip_top = 0.0
    for kind, res in runs.items():
        tr = res.trajectory
        c = colors.get(kind, "C2")
        axes[0].plot(tr.time_s, tr.body_speed_mps, color=c, lw=1.4, label=f"{kind} control")
        axes[1].plot(tr.time_s, tr.slip[:, FRONT], color=c, lw=1.2, label=f"{kind}: front")
        axes[1].plot(tr.time_s, tr.slip[:, REAR], color=c, lw=1.2, ls="--", label=f"{kind}: rear")
        axes[2].plot(tr.time_s, tr.torque_nm[:, FRONT], color=c, lw=1.2, label=f"{kind}: front")
        axes[2].plot(
            tr.time_s, tr.torque_nm[:, REAR], color=c, lw=1.2, ls="--", label=f"{kind}: rear"
        )
        slip_top = max(slip_top, float(np.nanmax(np.maximum(tr.slip[:, FRONT], tr.slip[:, REAR]))))
    if "traction" in runs:
        tr = runs["traction"].trajectory
        coeff = runs["traction"].scenario.robot.tire.coefficients
        sp = as_float(traction_peak(tr.mobility[:, REAR], coeff).slip_peak)
        axes[1].plot(tr.time_s, sp, color="0.5", lw=1, ls=":", label="true S_p, rear (traction)")
    axes[1].axhline(SPIN_SLIP, color="0.3", lw=0.8, ls="-.", label=f"spin: slip {SPIN_SLIP:g}")
    axes[1].set_ylim(-0.05, min(1.05, max(0.3, 1.1 * slip_top)))
    axes[0].set_ylabel("body speed [m/s]")
    axes[1].set_ylabel("slip S [-]")
    axes[2].set_ylabel("wheel torque [N m]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right", ncol=2)
    axes[0].set_title(title)
    fig.tight_layout()
    save_figure(fig, path)


def go_no_go_boundary(
    robot: Robot,
    rci_kpa: FloatArray,
    *,
    payload_kg: float = 0.0,
    speed_mps: float = VALIDATION_TEST.speed_mps,
) -> FloatArray:
    """Steepest steady climb [deg] against RCI (:func:`~terratrac.traversability.traverse`).

    Parameters
    ----------
    robot
        The robot.
    rci_kpa
        RCI grid [kPa].
    payload_kg
        Payload [kg].
    speed_mps
        Steady climbing speed [m/s] (drag of eq. 11).

    Returns
    -------
    numpy.ndarray
        ``max_slope_deg`` at each RCI [deg].
    """
    return np.asarray(
        [
            traverse(robot, float(r), 0.0, payload_kg, speed_mps=speed_mps).max_slope_deg
            for r in rci_kpa
        ],
        dtype=np.float64,
    )


def plot_go_no_go(
    robot: Robot,
    path: str | Path,
    *,
    rci_range_kpa: tuple[float, float] = GO_NO_GO_RCI_KPA,
    speed_mps: float = VALIDATION_TEST.speed_mps,
) -> dict[str, float]:
    """Draw the go/no-go chart: steepest climbable slope against RCI, go region shaded.

    Parameters
    ----------
    robot
        The robot (no payload).
    path
        Output PNG.
    rci_range_kpa
        RCI range of the log x axis [kPa].
    speed_mps
        Steady climbing speed [m/s].

    Returns
    -------
    dict of str to float
        Terrain preset (``sandy``, ``firm``, ``grass``) -> steepest slope [deg],
        plus ``rci_min_kpa`` / ``rci_max_kpa`` -> the boundary at the range ends.
    """
    from terratrac.traversability import terrain_rci_kpa

    rci = np.geomspace(rci_range_kpa[0], rci_range_kpa[1], 80)
    limit = go_no_go_boundary(robot, rci, speed_mps=speed_mps)
    fig, ax = new_figure(figsize=(7.0, 4.6))
    top = max(float(np.max(limit)) * 1.15, 5.0)
    ax.fill_between(rci, 0.0, limit, color="C2", alpha=0.25, lw=0, label="go")
    ax.fill_between(rci, limit, top, color="C3", alpha=0.12, lw=0, label="no-go")
    ax.plot(rci, limit, "k", lw=2, label="steepest steady climb (traverse)")
    out: dict[str, float] = {}
    for i, terrain in enumerate(TERRAINS):
        r = terrain_rci_kpa(terrain)
        s = float(traverse(robot, r, 0.0, speed_mps=speed_mps).max_slope_deg)
        out[terrain] = s
        ax.axvline(r, color=f"C{i}", lw=0.8, ls=":")
        ax.plot(r, s, "o", color=f"C{i}", ms=8, label=f"{terrain} (RCI {r:g} kPa): {s:.1f} deg")
    ax.set_xscale("log")
    ax.set_xlim(*rci_range_kpa)
    ax.set_ylim(0.0, top)
    ax.set_xlabel("rating cone index RCI [kPa] (log scale)")
    ax.set_ylabel("slope [deg]")
    ax.set_title(
        f"go/no-go of the default robot ({robot.mass_kg:g} kg, no payload, {speed_mps:g} m/s)"
    )
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    save_figure(fig, path)
    out["rci_min_kpa"] = float(limit[0])
    out["rci_max_kpa"] = float(limit[-1])
    return out


def simulation_figure(result: SimulationResult) -> Any:
    """Return a figure of body and wheel speed, slip and sinkage over time of a simulated run.

    Parameters
    ----------
    result
        The run.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (the caller saves and closes it).
    """
    t = result.time_s
    r = result.scenario.robot.radius_m
    fig, axes = new_figure(3, 1, figsize=(7.5, 7.0), sharex=True)
    axes[0].plot(t, result.body_speed_mps, lw=1, label="body speed v (measured)")
    axes[0].plot(t, result.wheel_speed_radps * r, lw=1, label="wheel rim speed r w (measured)")
    axes[0].plot(t, result.true_body_speed_mps, "k--", lw=1, label="true v")
    axes[0].set_ylabel("speed [m/s]")
    if result.slip is not None:
        axes[1].plot(t, result.slip, ".", ms=1.5, color="0.6", label="measured slip")
    else:
        from terratrac.models.slip import slip_ratio

        measured = slip_ratio(result.body_speed_mps, result.wheel_speed_radps, r)
        axes[1].plot(t, measured, ".", ms=1.5, color="0.6", label="eq. 1 from measured speeds")
        axes[1].set_ylim(*_robust_limits(as_float(measured), result.true_slip))
    axes[1].plot(t, result.true_slip, "k", lw=1, label="true slip")
    axes[1].set_ylabel("slip S [-]")
    axes[2].plot(t, 1000.0 * result.sinkage_m, ".", ms=1.5, color="0.6", label="measured")
    axes[2].plot(t, 1000.0 * result.true_sinkage_m, "k", lw=1, label="true (eq. 8)")
    axes[2].set_ylabel("sinkage z [mm]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right", markerscale=4)
    sc = result.scenario
    axes[0].set_title(
        f"simulated run: {sc.name}, seed {sc.seed}, {sc.noise.mode} noise (front-left wheel)"
    )
    fig.tight_layout()
    return fig


def write_simulation(
    result: SimulationResult, out: str | Path, plot: str | Path | None = None
) -> dict[str, Any]:
    """Write a simulated run as a drive log that ``terratrac estimate`` reads, and a plot.

    Both files appear together or not at all (each is written to a temporary
    file and renamed; the plot only after the log is complete).

    Parameters
    ----------
    result
        The run.
    out
        Log file (``.csv`` or ``.parquet``).
    plot
        Optional figure (``.png``, ``.svg`` or ``.pdf``) of speed, slip and sinkage.

    Returns
    -------
    dict
        Summary: scenario, seed, noise, samples, duration, means, output paths.

    Raises
    ------
    InputError
        Bad output path or suffix (nothing is written).
    """
    out = Path(out)
    if plot is not None:
        plot = Path(plot)
        if plot.suffix.lower() not in (".png", ".svg", ".pdf"):
            raise InputError("figure must be .png, .svg or .pdf", source=str(plot))
        if plot.resolve() == out.resolve():
            raise InputError("--plot and --out are the same file", source=str(plot))
    cols = result.log_columns()
    if plot is None:
        with open_writer(out, list(cols)) as writer:
            writer.write(cols)
    else:
        import matplotlib.pyplot as plt

        fig = simulation_figure(result)
        try:
            with atomic_path(plot) as tmp_plot:
                fig.savefig(tmp_plot, dpi=120, format=plot.suffix.lower().lstrip("."))
                with open_writer(out, list(cols)) as writer:
                    writer.write(cols)
        finally:
            plt.close(fig)
    sc = result.scenario
    t = result.time_s
    return {
        "scenario": sc.name,
        "seed": sc.seed,
        "noise": sc.noise.mode,
        "samples": int(t.size),
        "duration_s": float(t[-1] - t[0]) if t.size else 0.0,
        "sample_hz": sc.sample_hz,
        "distance_m": float(np.trapezoid(result.true_body_speed_mps, t)) if t.size > 1 else 0.0,
        "mean_body_speed_mps": float(np.mean(result.true_body_speed_mps)),
        "mean_true_slip": float(np.mean(result.true_slip)),
        "max_true_slip": float(np.max(result.true_slip)),
        "mean_true_sinkage_m": float(np.mean(result.true_sinkage_m)),
        "mean_true_mobility_number": float(np.mean(result.true_mobility_number)),
        "mean_true_mu_peak": float(np.mean(result.true_mu_peak)),
        "columns": list(cols),
        "output": str(out),
        "plot": None if plot is None else str(plot),
    }


# ---------------------------------------------------------------- tables


def _fmt(value: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(value) else f"{value:.{digits}f}"


def _markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def table2_markdown(rows: Sequence[Table2Row]) -> str:
    """Return Table II as a Markdown table (the content of ``table2.csv``, readable).

    Parameters
    ----------
    rows
        Table II rows.

    Returns
    -------
    str
        Markdown text.
    """
    header = (
        "terrain",
        "method",
        "mu_p error [%]",
        "mu_p 95 % CI [%]",
        "S_p error [%]",
        "S_p 95 % CI [%]",
        "paper mu_p [%]",
        "paper S_p [%]",
    )
    body = (
        (
            r.terrain,
            r.method,
            _fmt(r.mu_peak_error_pct),
            "± " + _fmt(r.mu_peak_ci95_pct),
            _fmt(r.slip_peak_error_pct),
            "± " + _fmt(r.slip_peak_ci95_pct),
            _fmt(r.paper_mu_peak_error_pct),
            _fmt(r.paper_slip_peak_error_pct),
        )
        for r in rows
    )
    return _markdown_table(header, body)


def _write_text(path: Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def _write_rows(path: Path, columns: Sequence[str], rows: Sequence[Any]) -> None:
    data = {c: [getattr(r, c) for r in rows] for c in columns}
    with open_writer(path, columns) as writer:
        writer.write(data)


# ---------------------------------------------------------------- the job


def _prepare_dir(out_dir: Path) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError("exists and is not a directory", source=str(out_dir))
    parent = out_dir.absolute().parent
    if not parent.is_dir():
        raise InputError(f"parent directory '{out_dir.parent}' does not exist", source=str(out_dir))
    try:
        out_dir.mkdir(exist_ok=True)
    except OSError as err:
        raise InputError(f"cannot create directory: {err.strerror}", source=str(out_dir)) from None
    if not os.access(out_dir, os.W_OK):
        raise InputError("directory is not writable", source=str(out_dir))


def _table2_rows(scores: Mapping[str, list[dict[str, float]]]) -> tuple[Table2Row, ...]:
    rows = []
    for terrain in TERRAINS:
        runs = scores[terrain]
        valid, _, _ = mean_ci95(r["valid_fraction"] for r in runs)
        used, _, _ = mean_ci95(r["used_fraction"] for r in runs)
        for method in METHODS:
            mu, mu_ci, n = mean_ci95(r[f"{method}/mu"] for r in runs)
            sp, sp_ci, _ = mean_ci95(r[f"{method}/slip"] for r in runs)
            paper_mu, paper_sp = PAPER_TABLE2[terrain]
            rows.append(
                Table2Row(terrain, method, mu, mu_ci, sp, sp_ci, paper_mu, paper_sp, valid, used, n)
            )
    return tuple(rows)


def reproduce(
    out_dir: str | Path,
    seeds: int = DEFAULT_SEEDS,
    *,
    duration_s: float | None = None,
    noise_seeds: int = NOISE_SWEEP_SEEDS,
    workers: int = 2,
    progress: bool = True,
    coverage_runs: int = COVERAGE_RUNS,
    validation_cases: int = VALIDATION_CASES,
    climb_tol_deg: float = CLIMB_TOL_DEG,
) -> ReproductionResult:
    """Reproduce the paper's Table II and figures, plus a noise sweep and a transition study.

    Writes into ``out_dir``: ``table2.csv``, ``table2.md``, ``noise_sweep.csv``,
    ``coverage.csv``, ``controllers.csv``, ``validation.csv``, the figures of
    :data:`FIGURE_NAMES` and ``report.md`` (each file atomically).

    Besides the paper's results the report has the coverage of the estimator's
    95 % interval of mu_p (:func:`coverage_rows`, on ``coverage_runs`` runs per
    terrain, the first ``seeds`` of them shared with Table II) and a
    maneuverability section: velocity against traction control on
    :data:`MANEUVER_PRESETS` (:func:`controller_comparison`), the go/no-go chart
    (:func:`plot_go_no_go`) and the traversability validation
    (:func:`~terratrac.simulation.comparison.validate_traversability`, with
    :data:`VALIDATION_CONTROLLER`).

    Parameters
    ----------
    out_dir
        Output directory; created if missing (its parent must exist).
    seeds
        Noise seeds per terrain (0 .. seeds-1), >= 1.
    duration_s
        Override the run length of the terrain scenarios [s] (default: the
        presets' 26 s). The transition run keeps its own length.
    noise_seeds
        Seeds per terrain and noise level in the noise sweep (at most ``seeds``).
    workers
        Processes for the runs, the two bisections and the validation (1: in
        this process). Results do not depend on it.
    progress
        Show a progress bar over the runs on stderr.
    coverage_runs
        Runs per terrain of the coverage measurement (seeds 0 .. N-1), >= 1.
    validation_cases
        Random cases of the traversability validation, >= 1.
    climb_tol_deg
        Bisection tolerance of the steepest sandy slope [deg], > 0.

    Returns
    -------
    ReproductionResult
        Table II, noise sweep, transition time, coverage, controller comparison,
        validation, runtime and the files written.

    Raises
    ------
    InputError
        Bad ``seeds``, ``duration_s``, ``workers``, ``coverage_runs``,
        ``validation_cases`` or ``climb_tol_deg``; ``out_dir`` not creatable.
    """
    start = time.perf_counter()
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise InputError(f"seeds must be an integer >= 1, got {seeds!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be an integer >= 1, got {workers!r}")
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > SCORE_START_S):
        raise InputError(f"duration_s must be above {SCORE_START_S} s, got {duration_s}")
    _check_count("coverage_runs", coverage_runs)
    _check_count("validation_cases", validation_cases)
    if not (isinstance(climb_tol_deg, int | float) and 0 < climb_tol_deg < 10):
        raise InputError(f"climb_tol_deg must be in (0, 10) deg, got {climb_tol_deg!r}")
    out_dir = Path(out_dir)
    _prepare_dir(out_dir)
    n_noise = max(1, min(noise_seeds, seeds))

    # every run, each once: Table II (factor 1), the sweep (factor 1 shared), the transition
    keys: dict[_Task, None] = {}
    for terrain in TERRAINS:
        for seed in range(max(seeds, coverage_runs)):
            keys[_Task(terrain, seed, 1.0, duration_s)] = None
        for factor in NOISE_FACTORS:
            for seed in range(n_noise):
                keys[_Task(terrain, seed, factor, duration_s)] = None
    for seed in range(seeds):
        keys[_Task("transition", seed)] = None
    tasks = list(keys)
    results = dict(zip(tasks, _run_all(tasks, workers, progress), strict=True))

    scores = {t: [results[_Task(t, s, 1.0, duration_s)] for s in range(seeds)] for t in TERRAINS}
    table2 = _table2_rows(scores)
    sweep = []
    for terrain in TERRAINS:
        base = load_scenario(terrain).noise.slip_sigma
        for factor in NOISE_FACTORS:
            runs = [results[_Task(terrain, s, factor, duration_s)] for s in range(n_noise)]
            for method in METHODS:
                mu, ci, n = mean_ci95(r[f"{method}/mu"] for r in runs)
                sweep.append(NoiseSweepRow(terrain, method, factor, base * factor, mu, ci, n))
    trans = [results[_Task("transition", s)] for s in range(seeds)]
    settle_mean, settle_ci, _ = mean_ci95(r["settle_s"] for r in trans)
    coverage = coverage_rows(
        {t: [results[_Task(t, s, 1.0, duration_s)] for s in range(coverage_runs)] for t in TERRAINS}
    )
    t_runs = time.perf_counter() - start

    # maneuverability: controllers on the presets, steepest climb, validation of traverse
    t0 = time.perf_counter()
    comparison, maneuvers = controller_comparison(tol_deg=climb_tol_deg, workers=workers)
    t_cmp = time.perf_counter() - t0
    t0 = time.perf_counter()
    validation = validate_traversability(
        validation_cases,
        seed=VALIDATION_SEED,
        controller=VALIDATION_CONTROLLER,
        processes=workers,
    )
    t_val = time.perf_counter() - t0

    files: list[Path] = []

    def path(name: str) -> Path:
        p = out_dir / name
        files.append(p)
        return p

    _write_rows(path("table2.csv"), TABLE2_COLUMNS, table2)
    _write_text(path("table2.md"), table2_markdown(table2))
    _write_rows(path("noise_sweep.csv"), [f.name for f in fields(NoiseSweepRow)], sweep)
    _write_rows(path("coverage.csv"), COVERAGE_COLUMNS, coverage)
    with open_writer(path("controllers.csv"), CONTROLLER_COLUMNS) as writer:
        writer.write(controller_table(comparison))
    vcols = validation.columns()
    with open_writer(path("validation.csv"), list(vcols)) as writer:
        writer.write(vcols)

    # figures
    plot_friction_curves([10.0, 15.0, 30.0, 50.0, 100.0], path("fig03_friction_slip.png"))
    fit = plot_peak_models(path("fig04_peak_models.png"))
    seed0: dict[str, dict[str, float]] = {}
    mu_for_envelope: dict[str, tuple[float, float]] = {}
    robot: Robot | None = None
    for terrain in ("grass", "firm", "sandy"):
        scenario, config = _scenario(_Task(terrain, 0, 1.0, duration_s))
        robot = scenario.robot
        cols = simulate(scenario).log_columns()
        table = _estimate(scenario, cols, config)
        name, number = _PAPER_FIGURE[terrain]
        plot_estimation(
            robot,
            cols,
            table,
            path(name),
            f"Fig. {number}: {_TERRAIN_LABEL[terrain]} "
            f"(RCI {cols['true_rci_kpa'][0]:g} kPa), seed 0",
        )
        seed0[terrain] = _seed0_summary(robot, cols, table)
        mu_for_envelope[terrain] = (
            seed0[terrain]["est_mu_median"],
            seed0[terrain]["true_mu_static"],
        )
    assert robot is not None
    limits = plot_envelopes(robot, mu_for_envelope, path("fig12_envelope.png"))
    best_w, best_f = plot_traction_vs_weight(robot, path("fig13_traction_vs_weight.png"))
    plot_noise_sweep(sweep, path("noise_sweep.png"))
    scenario, config = _scenario(_Task("transition", 0))
    tcols = simulate(scenario).log_columns()
    ttable = _estimate(scenario, tcols, config)
    change = terrain_change_time(tcols["time_s"], tcols["true_rci_kpa"])
    settle0 = settling_time(
        tcols["time_s"], as_float(ttable["mu_peak"]), tcols["true_mu_peak"], change
    )
    plot_transition(tcols, ttable, change, settle0, path("transition.png"))
    for name in MANEUVER_PRESETS:
        plot_maneuver(
            maneuvers[name],
            path(f"maneuver_{name}.png"),
            f"{name}: velocity (PI) control against traction control",
        )
    go_limits = plot_go_no_go(robot, path("go_no_go.png"))

    runtime = time.perf_counter() - start
    report = _report_markdown(
        table2=table2,
        sweep=sweep,
        seeds=seeds,
        n_noise=n_noise,
        duration_s=duration_s,
        fit=fit,
        seed0=seed0,
        limits=limits,
        best=(best_w, best_f, robot),
        transition=(change, settle0, settle_mean, settle_ci, trans),
        runtime_s=runtime,
        workers=workers,
    )
    report += _extra_markdown(
        coverage=coverage,
        comparison=comparison,
        maneuvers=maneuvers,
        go_limits=go_limits,
        validation=validation,
        timings={"runs": t_runs, "comparison": t_cmp, "validation": t_val},
        duration_s=duration_s,
    )
    _write_text(path("report.md"), report)
    return ReproductionResult(
        table2=table2,
        noise_sweep=tuple(sweep),
        transition_time_s=settle0,
        transition_time_mean_s=settle_mean,
        transition_time_ci95_s=settle_ci,
        transition_change_s=change,
        seeds=seeds,
        runtime_s=runtime,
        out_dir=out_dir,
        files=tuple(files),
        coverage=coverage,
        controllers=comparison,
        validation=validation,
    )


# ---------------------------------------------------------------- report text


def _eq6_error_pct(bn: float) -> float:
    """Relative error of the paper's eq. 6 against the exact mu_p at ``bn`` [%]."""
    return 100.0 * (float(paper_peak_friction(bn)) / float(traction_peak(bn).mu_peak) - 1.0)


def _zero_traction_bn() -> float:
    """Mobility number below which the exact mu_p of eq. 5 is negative (bias-ply)."""
    from scipy.optimize import brentq

    return float(brentq(lambda b: float(traction_peak(b).mu_peak), 0.5, 50.0, xtol=1e-10))


def _row(rows: Sequence[Table2Row], terrain: str, method: str) -> Table2Row:
    return next(r for r in rows if r.terrain == terrain and r.method == method)


def _paragraphs(*parts: str) -> Iterator[str]:
    for p in parts:
        yield p.strip() + "\n"


def _report_markdown(
    *,
    table2: Sequence[Table2Row],
    sweep: Sequence[NoiseSweepRow],
    seeds: int,
    n_noise: int,
    duration_s: float | None,
    fit: Any,
    seed0: Mapping[str, Mapping[str, float]],
    limits: Mapping[str, float],
    best: tuple[float, float, Robot],
    transition: tuple[float, float, float, float, Sequence[Mapping[str, float]]],
    runtime_s: float,
    workers: int,
) -> str:
    best_w, best_f, robot = best
    zero_bn = _zero_traction_bn()
    slopes = ", ".join(
        f"{t}: {max(seg.slope_deg for seg in load_scenario(t).terrain.segments):g} deg"
        for t in TERRAINS
    )
    t_ = robot.tire
    zero_w = (
        robot.wheels
        * float(
            mobility_number(
                _FIG13_RCI_KPA, t_.width_m, t_.diameter_m, 1.0, t_.section_height_m, t_.deflection_m
            )
        )
        / zero_bn
    )
    change, settle0, settle_mean, settle_ci, trans = transition
    sandy = load_scenario("sandy")
    noise = sandy.noise
    length = f"{duration_s:g} s" if duration_s is not None else f"{sandy.duration_s:g} s"
    ex = {t: _row(table2, t, "exact") for t in TERRAINS}
    pr = {t: _row(table2, t, "paper-regression") for t in TERRAINS}
    exact_bn10 = float(traction_peak(10.0).mu_peak)
    paper_bn10 = float(paper_peak_friction(10.0))
    settled = sum(1 for r in trans if math.isfinite(r["settle_s"]))
    worst_ex = max(TERRAINS, key=lambda t: ex[t].mu_peak_error_pct)
    worst_pr = max(TERRAINS, key=lambda t: pr[t].mu_peak_error_pct)

    def pct(r: Table2Row, which: str) -> str:
        mean = getattr(r, f"{which}_error_pct")
        ci = getattr(r, f"{which}_ci95_pct")
        return f"{_fmt(mean)} % (± {_fmt(ci)})"

    sweep_header = (
        "terrain",
        "method",
        *[f"{f:g}x ({f * noise.slip_sigma:g})" for f in NOISE_FACTORS],
    )
    sweep_rows = []
    for terrain in TERRAINS:
        for method in METHODS:
            cells = []
            for factor in NOISE_FACTORS:
                r = next(
                    x
                    for x in sweep
                    if x.terrain == terrain and x.method == method and x.noise_factor == factor
                )
                cells.append(f"{_fmt(r.mu_peak_error_pct)} ± {_fmt(r.mu_peak_ci95_pct)}")
            sweep_rows.append((terrain, method, *cells))
    low = {t: next(x for x in sweep if x.terrain == t and x.method == "exact") for t in TERRAINS}
    high = {t: [x for x in sweep if x.terrain == t and x.method == "exact"][-1] for t in TERRAINS}
    low_pr = {
        t: next(x for x in sweep if x.terrain == t and x.method == "paper-regression")
        for t in TERRAINS
    }
    high_pr = {
        t: [x for x in sweep if x.terrain == t and x.method == "paper-regression"][-1]
        for t in TERRAINS
    }
    valid_rows = [
        (
            t,
            _fmt(100.0 * ex[t].valid_fraction, 1) + " %",
            _fmt(100.0 * ex[t].used_fraction, 1) + " %",
            str(ex[t].seeds),
        )
        for t in TERRAINS
    ]
    est_rows = [
        (
            t,
            _fmt(seed0[t]["static_bn"], 1),
            _fmt(seed0[t]["est_bn_median"], 1),
            _fmt(seed0[t]["raw_bn_rms_pct"], 1) + " %",
            _fmt(seed0[t]["est_bn_rms_pct"], 2) + " %",
            _fmt(seed0[t]["est_bn_rms_all_pct"], 2) + " %",
            _fmt(seed0[t]["true_mu_static"], 3),
            _fmt(seed0[t]["est_mu_median"], 3),
        )
        for t in TERRAINS
    ]
    trans_line = (
        f"{_fmt(settle_mean, 3)} s ± {_fmt(settle_ci, 3)} s (mean and 95 % CI over "
        f"{settled} of {seeds} seeds that settled)"
    )
    n = robot.wheels
    parts = [
        "# terratrac: reproduction of the paper's Table II and Fig. 3, 4, 9-13",
        f"Generated by `terratrac reproduce` ({seeds} seeds per terrain, run length {length}, "
        f"{workers} worker process{'es' if workers > 1 else ''}). Every number below was "
        f"computed in this run. **Runtime: {runtime_s:.1f} s** (wall time of the runs, "
        "tables and figures).",
        "## Table II: estimation error of the terrain parameters",
        "Mean absolute percentage error (MAPE) of mu_p and S_p over each run after its first "
        f"second, valid samples only, averaged over {seeds} seeds; ± is the half-width of the "
        "95 % Student t confidence interval over seeds. `exact` is terratrac's estimator (exact "
        "peak of eq. 5 at the filtered Bn); `paper-regression` applies the paper's eq. 6-7 to "
        "the same filtered Bn. Both are scored against the exact peak of eq. 5 at the true Bn "
        "of the measured wheel, at its dynamic load. The last two columns are the paper's "
        "printed Table II.",
        table2_markdown(table2),
        "Fraction of samples after the first second that the estimator flagged valid "
        "(these are the scored samples) and that updated its filters (the others hold the "
        "last estimate: slip or sinkage below the noise floor, braking, outliers); mean over "
        "seeds:",
        _markdown_table(
            ("terrain", "valid (scored) samples", "samples used by the filter", "seeds scored"),
            valid_rows,
        ),
        f"The exact estimator's mu_p error is {pct(ex['sandy'], 'mu_peak')} on sand, "
        f"{pct(ex['firm'], 'mu_peak')} on firm soil and {pct(ex['grass'], 'mu_peak')} on grass "
        f"(largest on {worst_ex}). With the paper's regressions the mu_p error is "
        f"{pct(pr['sandy'], 'mu_peak')}, {pct(pr['firm'], 'mu_peak')} and "
        f"{pct(pr['grass'], 'mu_peak')} (largest on {worst_pr}). The paper reports "
        + ", ".join(f"{PAPER_TABLE2[t][0]:g}" for t in TERRAINS)
        + " % and attributes the sandy-soil error to the modelling error of its regressions. "
        f"At Bn = 10 eq. 6 gives mu_p = {paper_bn10:.3f} against the exact peak "
        f"{exact_bn10:.3f}, a model error of {_eq6_error_pct(10.0):+.1f} % that "
        "no filter can remove; on sand the paper-regression error here is "
        f"{pr['sandy'].mu_peak_error_pct / max(ex['sandy'].mu_peak_error_pct, 1e-12):.1f} times "
        "the exact estimator's. The S_p errors are "
        f"{pct(ex['sandy'], 'slip_peak')}, {pct(ex['firm'], 'slip_peak')}, "
        f"{pct(ex['grass'], 'slip_peak')} (exact) and {pct(pr['sandy'], 'slip_peak')}, "
        f"{pct(pr['firm'], 'slip_peak')}, {pct(pr['grass'], 'slip_peak')} (paper regression), "
        "against the paper's 8.92, 1.96 and 3.96 %.",
        "## Fig. 3: friction-slip curves",
        "![Fig. 3](fig03_friction_slip.png)",
        "The friction coefficient of eq. 5 against slip for Bn = 10, 15, 30, 50 and 100 "
        "(the paper draws 15 and 50), with the exact peak of each curve marked. Softer ground "
        "(lower Bn) gives a lower and later peak: "
        + ", ".join(
            f"Bn {b:g}: mu_p {float(traction_peak(b).mu_peak):.3f} at S_p "
            f"{float(traction_peak(b).slip_peak):.3f}"
            for b in (10.0, 15.0, 30.0, 50.0, 100.0)
        )
        + ".",
        "## Fig. 4: prediction models of the terrain parameters",
        "![Fig. 4](fig04_peak_models.png)",
        "The exact peak mu_p and S_p of eq. 5 against Bn (black), the paper's regressions "
        "eq. 6-7 (red, dashed) and our refit of the same form a Bn / (b + Bn) to the exact peaks "
        f"over Bn in [{fit.bn_min:g}, {fit.bn_max:g}] (blue, dotted; shaded range). The refit "
        f"gives mu_p = {fit.mu_a:.4f} Bn / ({fit.mu_b:.4f} + Bn) (paper: 0.932, 9.557) and "
        f"S_p = {fit.slip_a:.4f} Bn / ({fit.slip_b:.4f} + Bn) (paper: 0.6943, 6.0487), with "
        f"largest relative errors of {100 * fit.max_rel_error_mu:.1f} % and "
        f"{100 * fit.max_rel_error_slip:.1f} % on the grid. Eq. 6 departs most from the exact "
        "peak at low Bn: "
        + ", ".join(f"{_eq6_error_pct(b):+.1f} % at Bn = {b:g}" for b in (10.0, 30.0, 100.0))
        + ".",
    ]
    for terrain in ("grass", "firm", "sandy"):
        name, number = _PAPER_FIGURE[terrain]
        s = seed0[terrain]
        parts += [
            f"## Fig. {number}: estimation on {_TERRAIN_LABEL[terrain]}",
            f"![Fig. {number}]({name})",
            f"Seed 0 of the `{terrain}` preset: mobility number, peak friction and optimal slip "
            "over time. Grey dots are the raw value of each sample (the RCI of that sample "
            "alone, eq. 9, turned into Bn at the sample's wheel load, then into the exact peak); "
            "the blue line is the filtered estimate with its 95 % band (drawn where the "
            "estimate is valid); the dashed line is the truth, which moves with the load "
            f"transfer on the slope and under acceleration. The static Bn is {s['static_bn']:.1f}; "
            f"the median estimate after 1 s is {s['est_bn_median']:.1f}. Over the "
            f"{100 * s['raw_fraction']:.0f} % of the valid samples that have a raw value "
            f"(the others were gated: slip or sinkage below the noise floor, or braking; the "
            f"estimate is held there), the RMS error of Bn against the truth is "
            f"{s['raw_bn_rms_pct']:.1f} % for the raw values and {s['est_bn_rms_pct']:.2f} % for "
            f"the filtered estimate; over all valid samples, held ones included, the filtered "
            f"estimate's RMS error is {s['est_bn_rms_all_pct']:.2f} %. "
            f"Median estimated mu_p {s['est_mu_median']:.3f} "
            f"(true at the static load {s['true_mu_static']:.3f}).",
        ]
    parts += [
        "Summary of the seed-0 runs:",
        _markdown_table(
            (
                "terrain",
                "static Bn",
                "median est. Bn",
                "raw Bn RMS error",
                "filtered Bn RMS error (same samples)",
                "filtered Bn RMS error (all valid)",
                "true mu_p (static)",
                "median est. mu_p",
            ),
            est_rows,
        ),
        "## Fig. 12: allowable traction region",
        "![Fig. 12](fig12_envelope.png)",
        "Eq. 17 for a four-wheel-drive robot in the plane of the front-axle force F_T1 and "
        "the rear-axle force F_T2: each terrain allows the square |F_T1|, |F_T2| <= mu_p W_axle, "
        f"with the static axle load W_axle = {n // 2} x {robot.wheel_load_kn:.3f} kN and mu_p the "
        "median estimate of the seed-0 run (solid; dashed: the true mu_p at the static load). "
        "The largest axle force is "
        + ", ".join(f"{limits[t]:.2f} kN on {t}" for t in TERRAINS)
        + ". Under acceleration or on a slope the rear axle carries more load, so in motion the "
        "square becomes a rectangle; the figure shows the static case as the paper does.",
        "## Fig. 13: maximum traction against robot weight",
        "![Fig. 13](fig13_traction_vs_weight.png)",
        f"Maximum traction {n} mu_p(Bn) W of the robot on sandy soil (RCI {_FIG13_RCI_KPA:g} kPa) "
        f"as its weight, shared equally by the {n} wheels, varies. A heavier robot presses "
        "harder but sinks in (lower Bn, lower mu_p), so the traction has a maximum: "
        f"{best_f:.2f} kN at a weight of {best_w:.2f} kN ({1000 * best_w / 9.80665:.0f} kg), "
        f"against the default robot's {n * robot.wheel_load_kn:.2f} kN. Above "
        f"{_fmt(zero_w)} kN, where mu_p reaches zero (Bn = {_fmt(zero_bn)}), the robot "
        "cannot produce net traction at all.",
        "## Noise sweep (not in the paper)",
        "![noise sweep](noise_sweep.png)",
        "The Table II error of mu_p against the standard deviation of the slip noise, "
        f"{', '.join(f'{f:g}' for f in NOISE_FACTORS)} times the presets' {noise.slip_sigma:g}, "
        f"{n_noise} seeds per point (error bars: 95 % CI over seeds), for the exact estimator "
        "(solid) and the paper's regression (dashed). The estimator is configured with the "
        "true slip-noise level at each point (`slip_noise`). From the lowest to the highest "
        "noise the exact error goes "
        + ", ".join(
            f"from {_fmt(low[t].mu_peak_error_pct)} to {_fmt(high[t].mu_peak_error_pct)} % on {t}"
            for t in TERRAINS
        )
        + "; the paper-regression error "
        + ", ".join(
            f"from {_fmt(low_pr[t].mu_peak_error_pct)} to {_fmt(high_pr[t].mu_peak_error_pct)} % "
            f"on {t}"
            for t in TERRAINS
        )
        + ". Where the paper-regression error stays high at the lowest noise, the regression's "
        "model error, not the noise, dominates.",
        _markdown_table(sweep_header, sweep_rows),
        "## Terrain transition (not in the paper)",
        "![transition](transition.png)",
        "The `transition` preset drives from grass (RCI 2000 kPa) onto sand (RCI 200 kPa) at "
        f"1.5 m/s. The terrain under the measured (front) wheel changes at {change:.2f} s. "
        "The measured time from the change until the estimated mu_p stays within 5 % of the "
        f"true mu_p to the end of the run is **{_fmt(settle0, 3)} s** for seed 0; over all seeds "
        f"it is {trans_line}. The lower panel zooms on the change.",
        "## Ambiguities of the paper and the choices made",
        '- **Table II\'s "accuracy".** The paper says accuracy rates come from comparing '
        "estimated and actual values but gives no formula, time window or aggregation. We use "
        f"the mean absolute percentage error over each run after its first {SCORE_START_S:g} s "
        "(the filters' warm-up), over the samples the estimator flags valid, averaged over "
        'noise seeds. The paper\'s overall "94 %" (mu_p) and "95 %" (S_p) accuracy match 100 % '
        "minus the mean of its three Table II errors ("
        f"{100 - sum(v[0] for v in PAPER_TABLE2.values()) / 3:.1f} % and "
        f"{100 - sum(v[1] for v in PAPER_TABLE2.values()) / 3:.1f} %).",
        '- **The truth.** "Actual values on each terrain model" is taken as the exact peak '
        "of eq. 5 at the true Bn of the measured wheel at its dynamic load (eq. 12-13), for "
        "both methods. Scoring the paper-regression method against eq. 6-7 at the true Bn "
        "instead would remove the regression's model error and measure only the noise.",
        "- **Which estimate.** The paper's pipeline is eq. 9 -> Bn -> eq. 6-7 with one RLS "
        "filter (forgetting 0.93). terratrac's default estimator filters ln RCI with a fast "
        "(0.93) and a slow (0.99) filter, weighs samples by their information and gates "
        "uninformative ones (slip or sinkage below the noise floor, braking); the "
        "`paper-regression` row uses the same filtered Bn, so the two rows differ only by the "
        "peak model.",
        "- **The scenarios.** The paper gives terrain ranges (Table I) and Bn 10 / 30 / 100 "
        "but no speed profile. The presets drive the default 1-ton robot (Bn = 0.05 RCI at the "
        "static load) from rest, cruise, climb an 8 m slope "
        f"({slopes}), "
        "speed up and slow down, at RCI 200, 600 and 2000 kPa. Cruising on flat ground gives "
        "too little slip to estimate from, so the slope and speed changes are what make the "
        "runs informative; the valid fraction above shows how much is usable.",
        f"- **The noise model.** The paper puts Gaussian noise on slip and sinkage without "
        f"levels. We use the `paper` noise mode: additive slip noise of standard deviation "
        f"{noise.slip_sigma:g} and multiplicative sinkage noise of "
        f"{100 * noise.sinkage_rel_sigma:g} % "
        "on the front-left wheel, 100 Hz, body and wheel speeds clean; the estimator uses the "
        "noisy slip column directly.",
        "- **Eq. 9** is garbled in the text; it is derived from eq. 8 with N = 1 "
        "(RCI = 5^(3/5) W (1 - delta/h)^(3/2) S^(1/5) / (b d^(2/5) z^(3/5))).",
        '- **Fig. 12** shows the static axle loads; **Fig. 13** takes "weight" as the total '
        f"weight of the {n}-wheel robot on sandy soil at RCI {_FIG13_RCI_KPA:g} kPa, shared "
        "equally by the wheels.",
        "- **Transition time.** Measured from the first sample at which the RCI under the "
        "measured wheel changes until the last sample outside the 5 % band of the "
        "(load-dependent) true mu_p; samples without a valid estimate count as outside.",
    ]
    return "\n".join(_paragraphs(*parts))


def _fmt_time(value: float) -> str:
    return "never (inf)" if value == math.inf else _fmt(value)


def _pct(x: float, digits: int = 1) -> str:
    return _fmt(100.0 * x, digits) + " %"


def _target_verdict(x: float) -> str:
    lo, hi = COVERAGE_TARGET
    if not math.isfinite(x):
        return "n/a"
    if x < lo:
        return "below"
    if x > hi:
        return "above"
    return "yes"


def _coverage_markdown(rows: Sequence[CoverageRow], duration_s: float | None) -> list[str]:
    lo_t, hi_t = COVERAGE_TARGET
    length = f"{duration_s:g} s" if duration_s is not None else "the presets' length"
    runs = sorted({r.runs for r in rows})
    runs_text = " / ".join(str(n) for n in runs)
    header = (
        "terrain",
        "runs",
        "scored samples",
        "pooled coverage",
        "pooled 95 % CI (run as unit)",
        "lowest run",
        "final-sample coverage",
        "final-sample 95 % CI",
        "runs scored at the end",
        "in 93-97 % (pooled / final)",
    )
    body = [
        (
            r.terrain,
            str(r.runs),
            str(r.scored_samples),
            _pct(r.pooled_coverage, 2),
            f"{_pct(r.pooled_ci95_lo, 2)} - {_pct(r.pooled_ci95_hi, 2)}",
            _pct(r.run_coverage_min, 1),
            _pct(r.final_sample_coverage, 1),
            f"{_pct(r.final_sample_ci95_lo, 1)} - {_pct(r.final_sample_ci95_hi, 1)}",
            str(r.final_sample_runs),
            f"{_target_verdict(r.pooled_coverage)} / {_target_verdict(r.final_sample_coverage)}",
        )
        for r in rows
    ]
    verdicts = []
    for r in rows:
        pooled = _target_verdict(r.pooled_coverage)
        final = _target_verdict(r.final_sample_coverage)
        text = (
            f"On **{r.terrain}** the interval covers the true mu_p in "
            f"{_pct(r.pooled_coverage, 2)} of the scored samples "
            + ("(inside the target)" if pooled == "yes" else f"(**{pooled} the target**)")
            + f" and at the final sample of {_pct(r.final_sample_coverage, 1)} of the runs "
            f"(95 % CI {_pct(r.final_sample_ci95_lo, 1)} - {_pct(r.final_sample_ci95_hi, 1)}, "
            + ("inside the target" if final == "yes" else f"**{final} the target**")
            + "). At the final sample the median absolute error of mu_p is "
            f"{_fmt(r.final_abs_error_median_pct, 3)} % of the truth and the median half-width "
            f"of the interval {_fmt(r.final_half_width_median_pct, 3)} %"
        )
        ratio = r.final_abs_error_median_pct / max(r.final_half_width_median_pct, 1e-300)
        if final == "below" and math.isfinite(ratio):
            text += (
                f": the typical error there is {ratio:.1f} times the half-width, so the "
                "interval is too narrow for the error left at that instant (the estimate "
                "carries a bias that its interval does not account for)."
            )
        elif final == "above" and math.isfinite(ratio):
            text += f": the typical error is {ratio:.2f} times the half-width (a wide interval)."
        else:
            text += "."
        verdicts.append(text)
    return [
        "## Coverage of the 95 % interval of mu_p (not in the paper)",
        f"Each terrain preset was simulated {runs_text} times (noise seeds from 0, `paper` "
        f"noise mode, run length {length}; the first runs are those of Table II) and the "
        "estimator run with its default settings. A sample is scored when it lies after the "
        "first second and the estimator flags it valid (the samples of Table II); it is "
        "covered when `mu_peak_lo <= true_mu_peak <= mu_peak_hi`. The **pooled coverage** is "
        "covered over scored samples, all runs together; its interval treats the run as the "
        "unit (the samples of one run are strongly correlated, so a binomial interval over "
        "samples would be far too narrow). The **final-sample coverage** looks at one fixed "
        "instant, the last sample of each run: one independent Bernoulli trial per run, with "
        "its exact (Clopper-Pearson) binomial 95 % interval. The nominal level is 95 %; the "
        f"target is {100 * lo_t:g}-{100 * hi_t:g} %. The estimator was not tuned for this "
        "measurement; the numbers are what it gives.",
        _markdown_table(header, body),
        *verdicts,
    ]


def _maneuver_paragraph(name: str, runs: Mapping[str, SimulationResult], cmp: Any) -> str:
    parts = []
    for kind in CONTROLLERS:
        tr = runs[kind].trajectory
        m = cmp.get(name, kind)
        peak = float(np.nanmax(np.maximum(tr.slip[:, FRONT], tr.slip[:, REAR])))
        parts.append(
            f"With {kind} control the largest slip of either axle is {peak:.3f}, the slip "
            f"exceeds {SPIN_SLIP:g} for {m.slip_above_0_9_s:.2f} s and an axle runs past its "
            f"true S_p for {m.time_past_peak_s:.2f} s, the largest wheel torque is "
            f"{m.max_torque_nm:.0f} N m, "
            + (
                "the speed never settles within 5 % of the final reference"
                if m.time_to_target_s == math.inf
                else f"the speed settles to the final reference {_fmt(m.time_to_target_s)} s "
                "after its last change"
            )
            + f" and the run costs {_fmt(m.energy_per_m_j, 1)} J/m over {m.distance_m:.2f} m."
        )
    sc = runs["velocity"].scenario
    desc = sc.description if getattr(sc, "description", "") else sc.name
    return (
        f"`{name}` ({desc.rstrip('.')}): body speed against the reference (top), slip of the "
        "front (solid) and rear (dashed) axle with the rear axle's true S_p and the spin "
        "threshold (middle) and the wheel torques (bottom), velocity control in red, "
        "traction control in blue. "
        + " ".join(parts)
        + " Traction control is "
        + ("" if cmp.traction_beats_velocity(name) else "**not** ")
        + "better on this preset by the comparison's test (no slower to the target, less "
        "energy per metre, no more spin time)."
    )


def _extra_markdown(
    *,
    coverage: Sequence[CoverageRow],
    comparison: ControllerComparison,
    maneuvers: Mapping[str, Mapping[str, SimulationResult]],
    go_limits: Mapping[str, float],
    validation: TraversabilityValidation,
    timings: Mapping[str, float],
    duration_s: float | None,
) -> str:
    parts = _coverage_markdown(coverage, duration_s)
    climb = comparison.climb
    assert climb is not None
    header = (
        "preset",
        "controller",
        "time to target [s]",
        "distance [m]",
        "energy per metre [J/m]",
        "slip > 0.9 [s]",
        "past true S_p [s]",
        "max torque [N m]",
        "traction better?",
    )
    body = [
        (
            r.scenario,
            r.controller,
            _fmt_time(r.time_to_target_s),
            _fmt(r.distance_m),
            _fmt(r.energy_per_m_j, 1),
            _fmt(r.slip_above_0_9_s),
            _fmt(r.time_past_peak_s),
            _fmt(r.max_torque_nm, 0),
            ("yes" if comparison.traction_beats_velocity(r.scenario) else "no")
            if r.controller == "traction"
            else "",
        )
        for r in comparison.runs
    ]
    better = [n for n in comparison.scenarios if comparison.traction_beats_velocity(n)]
    ratios = {
        n: comparison.get(n, "traction").energy_per_m_j
        / comparison.get(n, "velocity").energy_per_m_j
        for n in comparison.scenarios
    }
    energy_ratio = ", ".join(f"{n}: {r:.3g}" for n, r in ratios.items())
    climb_rows = [
        ("physical limit (traverse)", _fmt(climb.physical_limit_deg, 3), ""),
        (
            "velocity control",
            _fmt(climb.velocity_deg, 3),
            f"{100 * climb.relative_error('velocity'):+.2f} %",
        ),
        (
            "traction control",
            _fmt(climb.traction_deg, 3),
            f"{100 * climb.relative_error('traction'):+.2f} %",
        ),
    ]
    parts += [
        "## Maneuverability: velocity control against traction control (not in the paper)",
        "The velocity controller is the presets' PI speed loop on the total traction force; "
        "the traction controller wraps the same loop and caps each axle's torque so that its "
        "slip stays just below the S_p estimated live by one estimator per axle "
        "(`terratrac.simulation.traction_control`). Both drive the same simulated robot with "
        "the same sensor noise. Metrics (`terratrac.simulation.comparison.run_metrics`): "
        "time from the last reference change until the speed stays within ±5 % of the final "
        "reference (`inf`: never), distance made good, drive energy (sum of |T w|) per metre, "
        f"time with the slip of any axle above {SPIN_SLIP:g} (spinning) and above the axle's "
        "true S_p (past the peak). The table is `controllers.csv`.",
        _markdown_table(header, body),
        f"Traction control is better (no slower, less energy per metre, no more spinning) on "
        f"{len(better)} of {len(comparison.scenarios)} presets"
        + (f" ({', '.join(better)})" if better else "")
        + f". Its energy per metre relative to velocity control is {energy_ratio}. Over a "
        "fixed run time a velocity controller that overshoots travels further, so the "
        "distance is reported but not part of the test.",
    ]
    for name in comparison.scenarios:
        parts += [
            f"### {name}",
            f"![maneuver {name}](maneuver_{name}.png)",
            _maneuver_paragraph(name, maneuvers[name], comparison),
        ]
    test = CLIMB_TEST
    parts += [
        "### Steepest sandy slope",
        f"The steepest slope each controller climbs on sand (RCI {climb.rci_kpa:g} kPa): the "
        f"robot starts at rest, ramps to {test.speed_mps:g} m/s, meets a "
        f"{test.slope_length_m:g} m slope after {test.approach_m:g} m and must reach its top at "
        f"{test.threshold_mps:g} m/s or faster; bisection in the simulator to "
        f"{climb.tol_deg:g} deg. The physical limit is the steepest steady climb of "
        "`traverse` (both axles at their own peak traction at their transferred loads, "
        "eq. 5, 12-13).",
        _markdown_table(("", "steepest slope [deg]", "against the limit"), climb_rows),
        f"Traction control climbs {_fmt(climb.traction_deg, 2)} deg, "
        f"{100 * climb.relative_error('traction'):+.2f} % of the physical limit of "
        f"{_fmt(climb.physical_limit_deg, 2)} deg; velocity control "
        f"{_fmt(climb.velocity_deg, 2)} deg ({100 * climb.relative_error('velocity'):+.2f} %): "
        "past the peak of eq. 5 its wheels spin up and it stalls on slopes the ground "
        "could carry. The bisection's tolerance and the success definition's own slack "
        "(see `terratrac.simulation.comparison`) bound how far above the limit a result can "
        "lie.",
        "### Go/no-go chart",
        "![go/no-go](go_no_go.png)",
        "The steepest slope the default robot (no payload) can climb at a steady "
        f"{VALIDATION_TEST.speed_mps:g} m/s against the soil's RCI, from "
        "`terratrac.traversability.traverse` (peak traction of each axle at its transferred "
        "load, motor limit included): below the line is go, above it no-go. It rises from "
        f"{go_limits['rci_min_kpa']:.1f} deg at {GO_NO_GO_RCI_KPA[0]:g} kPa to "
        f"{go_limits['rci_max_kpa']:.1f} deg at {GO_NO_GO_RCI_KPA[1]:g} kPa and flattens on "
        "firm ground, where mu_p saturates. The three terrains: "
        + ", ".join(f"{t} {go_limits[t]:.1f} deg" for t in TERRAINS)
        + ".",
        *_validation_markdown(validation),
        "### Time spent",
        f"Simulation and estimation runs (Table II, noise sweep, transition, coverage): "
        f"{timings['runs']:.1f} s; controller comparison and the two bisections: "
        f"{timings['comparison']:.1f} s; validation: {timings['validation']:.1f} s.",
        "## Files",
        "`table2.csv`, `table2.md`, `noise_sweep.csv`, `coverage.csv`, `controllers.csv`, "
        "`validation.csv`, " + ", ".join(f"`{f}`" for f in FIGURE_NAMES) + ", `report.md`.",
    ]
    return "\n" + "\n".join(_paragraphs(*parts))


def _validation_markdown(v: TraversabilityValidation) -> list[str]:
    n = len(v.cases)
    agree = sum(c.agrees for c in v.cases)
    lo, hi = clopper_pearson(agree, n)
    dis = v.disagreements
    blown = sum(c.blown_up for c in v.cases)
    pred_go = sum(c.predicted_go for c in v.cases)
    text = (
        f"`validate_traversability` drew {n} random cases (seed {v.seed}: RCI log-uniform in "
        "150-2500 kPa, slope 0-35 deg, payload 0-500 kg), predicted go/no-go with "
        f"`traverse` ({pred_go} go, {n - pred_go} no-go) and simulated each climb "
        f"({VALIDATION_TEST.slope_length_m:g} m of slope at {VALIDATION_TEST.speed_mps:g} m/s, "
        f"success at {VALIDATION_TEST.threshold_mps:g} m/s or faster at the top) with "
        f"**{v.controller} control**, the motor limit lifted in both so that only traction "
        f"decides. Agreement: **{agree} of {n} ({_pct(v.agreement, 1)}; exact 95 % CI "
        f"{_pct(lo, 1)} - {_pct(hi, 1)})**; {blown} simulated runs were flagged as "
        "integrator blow-ups (counted as failed climbs). "
    )
    if not dis:
        text += "There are no disagreements. The full case list is `validation.csv`."
        return ["### Traversability validation", text]
    text += (
        f"{len(dis)} disagreement{'s' if len(dis) > 1 else ''}, the farthest "
        f"{v.max_disagreement_deg:.2f} deg from the predicted limit (all cases: "
        "`validation.csv`):"
    )
    rows = [
        (
            _fmt(c.rci_kpa, 1),
            _fmt(c.slope_deg),
            _fmt(c.payload_kg, 1),
            "go" if c.predicted_go else "no-go",
            "go" if c.simulated_go else "no-go",
            _fmt(c.predicted_limit_deg),
            f"{c.distance_deg:+.2f}",
            "yes" if c.blown_up else "",
        )
        for c in dis
    ]
    header = (
        "RCI [kPa]",
        "slope [deg]",
        "payload [kg]",
        "predicted",
        "simulated",
        "predicted limit [deg]",
        "slope - limit [deg]",
        "blow-up",
    )
    return ["### Traversability validation", text, _markdown_table(header, rows)]
