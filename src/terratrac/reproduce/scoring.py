"""Scoring and statistics of the reproduction: Table II errors, settling, coverage, intervals.

Table II (the paper's "estimation error of terrain parameters"): for each run,
the mean absolute percentage error (:func:`mape_pct`) of mu_p and of S_p over
the samples at or after :data:`SCORE_START_S` at which the estimator's
``valid`` flag is set, against the exact peak of eq. 5 at the true mobility
number of the measured wheel (``true_mu_peak``, ``true_slip_peak``). Two
methods are scored on the same samples: ``exact`` (the estimator's own
``mu_peak``, ``slip_peak``) and ``paper-regression`` (the paper's eq. 6-7 on
the estimator's ``mobility_number``). A table row is the mean over seeds with
the half-width of a 95 % Student t confidence interval over seeds
(:func:`mean_ci95`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtri, owens_t

from terratrac.estimation import EstimateTable
from terratrac.models.arrays import FloatArray, as_float
from terratrac.models.brixius import (
    mobility_number,
    paper_peak_friction,
    paper_peak_slip,
    traction_peak,
)
from terratrac.plotting.estimation import raw_series
from terratrac.reproduce.results import (
    METHODS,
    PAPER_TABLE2,
    CoverageCounts,
    CoverageRow,
    EstimationSummary,
    MethodError,
    NoiseSweepRow,
    RunScore,
    Table2Row,
)
from terratrac.robot import Robot

SCORE_START_S = 1.0
"""Samples before this time [s] are not scored (the filters' warm-up)."""

SETTLE_TOLERANCE = 0.05
"""Relative band around the true mu_p the transition estimate must stay in [-]."""

Z_975 = 1.959963984540054
"""The 97.5 % quantile of the standard normal distribution (two-sided 95 %)."""

BOUND_LEVEL = 0.95
"""Confidence level of the one-sided upper bounds on the rate of confidently wrong runs."""


# ---------------------------------------------------------------- statistics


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


def upper_bound(failures: int, trials: int, level: float = BOUND_LEVEL) -> float:
    """One-sided exact (Clopper-Pearson) upper confidence bound of a failure rate.

    The ``level`` quantile of Beta(k + 1, n - k), i.e. the upper end of the
    two-sided interval at level ``2 level - 1``
    (:func:`clopper_pearson`); ``1 - (1 - level)^(1/n)``
    for k = 0.

    Parameters
    ----------
    failures
        Failures k.
    trials
        Trials n.
    level
        Confidence level of the bound.

    Returns
    -------
    float
        The bound [-] (NaN without trials).
    """
    return clopper_pearson(failures, trials, level=2.0 * level - 1.0)[1]


def seeds_for_bound(bound: float, level: float = BOUND_LEVEL) -> int:
    """Fewest trials whose zero failures bound the failure rate by ``bound`` (one-sided).

    Solves ``1 - (1 - level)^(1/n) <= bound`` for n:
    ``n = ceil(ln(1 - level) / ln(1 - bound))``.

    Parameters
    ----------
    bound
        Upper bound wanted, in (0, 1).
    level
        Confidence level.

    Returns
    -------
    int
        Trials n (29 for a 10 % bound at 95 %).
    """
    return math.ceil(math.log(1.0 - level) / math.log1p(-bound) - 1e-12)


def pooled_ci95(covered: FloatArray, scored: FloatArray) -> tuple[float, float]:
    """95 % interval of ``sum(covered) / sum(scored)`` with the run as the unit.

    The ratio estimator's cluster-robust standard error: with ``p`` the pooled
    ratio and k runs that have a scored sample,
    ``se = sqrt(k / (k - 1) * sum((c_i - p n_i)^2)) / sum(n_i)``; the interval
    ``p -/+ z_0.975 se`` is clipped to [0, 1].

    Parameters
    ----------
    covered, scored
        Covered and scored samples per run.

    Returns
    -------
    tuple of (float, float)
        ``(lo, hi)``; (NaN, NaN) with fewer than two runs that have a scored sample.
    """
    keep = scored > 0
    c, n = covered[keep], scored[keep]
    k = int(c.size)
    if k < 2:
        return math.nan, math.nan
    p = float(c.sum() / n.sum())
    se = math.sqrt(k / (k - 1) * float(np.sum((c - p * n) ** 2))) / float(n.sum())
    return max(0.0, p - Z_975 * se), min(1.0, p + Z_975 * se)


# ---------------------------------------------------------------- one run


def brier_score(p_go: ArrayLike, go: ArrayLike) -> float:
    """Brier score of forecasts of GO: the mean of ``(p - o)^2`` [-] (NaN without a cell).

    Parameters
    ----------
    p_go
        Forecast probabilities of GO, in [0, 1].
    go
        The outcomes: True (1) where the cell is GO.

    Returns
    -------
    float
        0 for certain, right forecasts; 0.25 for 0.5 everywhere.

    Examples
    --------
    >>> brier_score([1.0, 0.5, 0.2], [True, False, False])
    0.09666666666666668
    """
    p = np.asarray(p_go, dtype=float)
    o = np.asarray(go, dtype=float)
    return float(np.mean((p - o) ** 2)) if p.size else math.nan


def expected_brier(p_prior: ArrayLike, ln_sd: ArrayLike, prior_ln_sd: float) -> FloatArray:
    r"""Return the Brier score a calibrated map of P(go) expects on each cell [-].

    A cell is go where its ln RCI is at least a critical value ``c`` (go is monotone in
    RCI, :func:`~terratrac.mobility.probability.critical_rci_kpa`). Before any data ln
    RCI is ``N(mu_0, s_0^2)``, so the prior's P(go) is ``p_0 = Phi(a)``, ``a = (mu_0 -
    c) / s_0``. A map learned from data that is calibrated (the truth is ``N(m,
    sigma^2)`` about its mean ``m``) has, over the fields the prior allows, its mean
    ``m ~ N(mu_0, s_0^2 - sigma^2)``, and forecasts ``p = Phi((m - c) / sigma)``. Its
    expected Brier score is ``E[p (1 - p)] = p_0 - E[p^2]`` with ``E[p^2] =
    Phi_2(a, a; rho)``, ``rho = 1 - sigma^2 / s_0^2`` (the bivariate normal CDF), which
    by Owen's T function is ``Phi(a) - 2 T(a, alpha)``:

    .. math:: E[\mathrm{Brier}] = 2\, T\!\left(a, \sqrt{\frac{1 - \rho}{1 + \rho}}\right)
              = 2\, T\!\left(a, \frac{\sigma}{\sqrt{2 s_0^2 - \sigma^2}}\right)

    ``sigma = s_0`` gives the prior's own ``p_0 (1 - p_0)``, ``sigma = 0`` a perfect
    forecast, 0. It needs no critical value: ``a`` is ``Phi^-1`` of the prior's P(go).

    Parameters
    ----------
    p_prior
        The prior's P(go) per cell, in [0, 1] (0 or 1: a certain cell, expected 0).
    ln_sd
        The learned map's standard deviation of ln RCI per cell [-], clipped to
        ``[0, prior_ln_sd]``.
    prior_ln_sd
        The prior's standard deviation of ln RCI, ``s_0`` [-], > 0.

    Returns
    -------
    numpy.ndarray
        The expected Brier score per cell [-], in [0, 0.25].
    """
    a = ndtri(np.clip(as_float(p_prior), 0.0, 1.0))
    sigma = np.clip(as_float(ln_sd), 0.0, prior_ln_sd)
    alpha = sigma / np.sqrt(2.0 * prior_ln_sd**2 - sigma**2)
    return np.asarray(2.0 * owens_t(a, alpha), dtype=np.float64)


def reliability_bins(
    p_go: ArrayLike, go: ArrayLike, bins: int = 10
) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """Reliability of forecasts of GO: the mean P(go) and the share of GO in equal bins.

    Bin k holds ``k / bins <= p < (k + 1) / bins`` (the last also p = 1).

    Parameters
    ----------
    p_go
        Forecast probabilities of GO, in [0, 1].
    go
        The outcomes (True: GO).
    bins
        Number of bins, >= 1.

    Returns
    -------
    tuple of numpy.ndarray
        Per bin: the mean forecast, the share of GO (both NaN in an empty bin) and the
        count. A reliable forecast has the two equal.

    Examples
    --------
    >>> mean, share, count = reliability_bins([0.05, 0.15, 0.95, 0.9], [False, True, True, True], 2)
    >>> mean.tolist(), share.tolist(), count.tolist()
    ([0.1, 0.925], [0.5, 1.0], [2, 2])
    """
    p = np.asarray(p_go, dtype=float).ravel()
    o = np.asarray(go, dtype=float).ravel()
    k = np.minimum((p * bins).astype(np.int64), bins - 1)
    count = np.bincount(k, minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.bincount(k, weights=p, minlength=bins) / count
        share = np.bincount(k, weights=o, minlength=bins) / count
    return mean, share, count.astype(np.int64)


def corrected_shares(before: ArrayLike, after: ArrayLike, truth: ArrayLike) -> tuple[float, float]:
    """Share of cells whose GO/NO-GO a new map corrected, and the share it made wrong.

    Parameters
    ----------
    before, after
        GO (True) or NO-GO of each cell on the old map (the prior's) and the new one.
    truth
        The true GO/NO-GO of each cell.

    Returns
    -------
    tuple of float
        Of all the cells: those wrong before and right after, and those right before
        and wrong after (NaN, NaN without a cell).

    Examples
    --------
    >>> corrected_shares([1, 1, 0, 0], [0, 1, 1, 0], [0, 0, 0, 0])
    (0.25, 0.25)
    """
    b = np.asarray(before, dtype=bool)
    a = np.asarray(after, dtype=bool)
    t = np.asarray(truth, dtype=bool)
    if not t.size:
        return math.nan, math.nan
    return float(np.mean((b != t) & (a == t))), float(np.mean((b == t) & (a != t)))


def mape_pct(estimate: FloatArray, truth: FloatArray) -> float:
    """Mean absolute percentage error ``100 mean(|estimate - truth| / |truth|)`` [%].

    Samples with a non-finite value or a zero truth are left out.

    Parameters
    ----------
    estimate, truth
        Estimated and true values per sample.

    Returns
    -------
    float
        The error [%], NaN without a usable sample.
    """
    ok = np.isfinite(estimate) & np.isfinite(truth) & (truth != 0)
    if not ok.any():
        return math.nan
    return float(100.0 * np.mean(np.abs(estimate[ok] - truth[ok]) / np.abs(truth[ok])))


def score_run(
    log: Mapping[str, FloatArray],
    table: EstimateTable,
    *,
    start_s: float = SCORE_START_S,
    coverage: CoverageCounts | None = None,
) -> RunScore:
    """Score one estimated run the way Table II is scored (see the module docstring).

    Parameters
    ----------
    log
        Simulated log columns (:meth:`~terratrac.simulation.SimulationResult.log_columns`),
        with the truth columns ``true_mu_peak`` and ``true_slip_peak``.
    table
        The estimator's output for that log.
    start_s
        Samples before this time [s] are not scored.
    coverage
        The run's interval coverage, kept with the score.

    Returns
    -------
    RunScore
        Valid and used fractions, scored samples and each method's errors.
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
    return RunScore(
        valid_fraction=float(np.count_nonzero(m) / n_after),
        used_fraction=float(np.count_nonzero(after & used) / n_after),
        samples=int(np.count_nonzero(m)),
        exact=MethodError(
            mape_pct(as_float(table["mu_peak"])[m], true_mu),
            mape_pct(as_float(table["slip_peak"])[m], true_sp),
        ),
        paper_regression=MethodError(
            mape_pct(as_float(paper_peak_friction(bn)), true_mu),
            mape_pct(as_float(paper_peak_slip(bn)), true_sp),
        ),
        coverage=coverage,
    )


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


def tracking_lag_s(
    time_s: FloatArray,
    estimate: FloatArray,
    truth: FloatArray,
    *,
    max_lag_s: float = 10.0,
    step_s: float = 0.05,
) -> float:
    """Delay of an estimate behind a changing truth: the shift that best aligns them.

    The lag tau minimises the mean squared difference of ``ln estimate(t)`` and
    ``ln truth(t - tau)`` over the samples where both are finite (the truth
    interpolated linearly in time), on a grid of ``step_s`` up to ``max_lag_s``.
    For a truth that ramps at a constant rate, a filter that lags by tau is
    biased by the rate times tau; this is that tau.

    Parameters
    ----------
    time_s
        Sample times [s], increasing.
    estimate, truth
        Estimated and true values (positive, e.g. RCI [kPa]).
    max_lag_s, step_s
        Largest lag tried and the grid step [s].

    Returns
    -------
    float
        The lag [s]; NaN when fewer than two samples are finite.
    """
    t = as_float(time_s)
    with np.errstate(invalid="ignore", divide="ignore"):
        est = np.log(as_float(estimate))
        true = np.log(as_float(truth))
    ok = np.isfinite(est) & np.isfinite(true)
    if ok.sum() < 2:
        return math.nan
    lags = np.arange(0.0, max_lag_s + 0.5 * step_s, step_s)
    errors = np.empty(lags.size)
    for i, lag in enumerate(lags):
        shifted = np.interp(t[ok] - lag, t[ok], true[ok])
        inside = t[ok] - lag >= t[ok][0]
        errors[i] = np.mean((est[ok][inside] - shifted[inside]) ** 2) if inside.any() else math.inf
    return float(lags[int(np.argmin(errors))])


def interval_coverage(
    log: Mapping[str, FloatArray],
    table: EstimateTable,
    *,
    start_s: float = SCORE_START_S,
    name: str = "mu_peak",
) -> CoverageCounts:
    """Count how often the estimator's interval of one quantity covers the truth in one run.

    A sample is *scored* when it lies at or after ``start_s``, the estimator
    flags it valid (the samples of Table II) and the truth is finite, and
    *covered* when ``{name}_lo <= true_{name} <= {name}_hi`` (a NaN bound is a miss).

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
    CoverageCounts
        Scored and covered samples, and the final sample's verdict and errors.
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
    error_pct = half_width_pct = math.nan
    if final:
        ref = abs(float(truth[last]))
        error_pct = 100.0 * abs(float(est[last] - truth[last])) / ref
        half_width_pct = 100.0 * 0.5 * float(hi[last] - lo[last]) / ref
    return CoverageCounts(
        scored=int(np.count_nonzero(scored)),
        covered=int(np.count_nonzero(scored & inside)),
        final_scored=final,
        final_covered=final and bool(inside[last]),
        final_abs_error_pct=error_pct,
        final_half_width_pct=half_width_pct,
    )


def estimation_summary(
    robot: Robot, log: Mapping[str, FloatArray], table: EstimateTable
) -> EstimationSummary:
    """Summarize one run of Fig. 9-11: static Bn, medians and RMS errors of Bn.

    The raw Bn is that of the figure's grey dots
    (:func:`~terratrac.plotting.estimation.raw_series`); samples are scored as
    in Table II (after :data:`SCORE_START_S`, valid).

    Parameters
    ----------
    robot
        The simulated robot.
    log
        Simulated log columns with the truth.
    table
        The estimator's output.

    Returns
    -------
    EstimationSummary
        The numbers the report quotes.
    """
    tire = robot.tire
    ok = (log["time_s"] >= SCORE_START_S) & np.asarray(table["valid"], dtype=bool)
    raw_bn = raw_series(robot, log, table).mobility_number
    true_bn = log["true_mobility_number"]
    est_bn = as_float(table["mobility_number"])
    both = ok & np.isfinite(raw_bn)

    def rms_pct(x: FloatArray, where: NDArray[np.bool_]) -> float:
        if not where.any():
            return math.nan
        rel = (x[where] - true_bn[where]) / true_bn[where]
        return float(100.0 * np.sqrt(np.mean(rel**2)))

    static_bn = float(
        mobility_number(
            log["true_rci_kpa"][0],
            tire.width_m,
            tire.diameter_m,
            robot.wheel_load_kn,
            tire.section_height_m,
            tire.deflection_m,
        )
    )
    return EstimationSummary(
        static_bn=static_bn,
        true_mu_static=float(traction_peak(static_bn, tire.coefficients).mu_peak),
        est_mu_median=float(np.median(as_float(table["mu_peak"])[ok])) if ok.any() else math.nan,
        est_bn_median=float(np.median(est_bn[ok])) if ok.any() else math.nan,
        raw_fraction=float(np.count_nonzero(both) / max(int(np.count_nonzero(ok)), 1)),
        raw_bn_rms_pct=rms_pct(raw_bn, both),
        est_bn_rms_pct=rms_pct(est_bn, both),
        est_bn_rms_all_pct=rms_pct(est_bn, ok),
    )


# ---------------------------------------------------------------- over seeds


def table2_rows(
    scores: Mapping[str, Sequence[RunScore]], traction_form: str = "physical"
) -> tuple[Table2Row, ...]:
    """Aggregate per-seed scores into the rows of Table II.

    Parameters
    ----------
    scores
        Terrain -> its runs' scores (one per seed); the terrains are those of
        :data:`~terratrac.reproduce.results.PAPER_TABLE2`, in the mapping's order.
    traction_form
        Traction form the runs were simulated under (written on every row).

    Returns
    -------
    tuple of Table2Row
        Per terrain, one row per method of :data:`~terratrac.reproduce.results.METHODS`.
    """
    rows = []
    for terrain, runs in scores.items():
        valid, _, _ = mean_ci95(r.valid_fraction for r in runs)
        used, _, _ = mean_ci95(r.used_fraction for r in runs)
        paper_mu, paper_sp = PAPER_TABLE2[terrain]
        for method in METHODS:
            mu, mu_ci, n = mean_ci95(r.error(method).mu_peak_error_pct for r in runs)
            sp, sp_ci, _ = mean_ci95(r.error(method).slip_peak_error_pct for r in runs)
            rows.append(
                Table2Row(
                    terrain,
                    method,
                    mu,
                    mu_ci,
                    sp,
                    sp_ci,
                    paper_mu,
                    paper_sp,
                    traction_form,
                    valid,
                    used,
                    n,
                )
            )
    return tuple(rows)


def noise_sweep_rows(
    terrain: str, noise_factor: float, slip_noise: float, runs: Sequence[RunScore]
) -> tuple[NoiseSweepRow, ...]:
    """Aggregate the runs of one terrain and noise level into one row per method.

    Parameters
    ----------
    terrain
        Scenario preset.
    noise_factor
        Slip noise as a multiple of the preset's [-].
    slip_noise
        The slip-noise standard deviation [-].
    runs
        The runs' scores, one per seed.

    Returns
    -------
    tuple of NoiseSweepRow
        One row per method.
    """
    rows = []
    for method in METHODS:
        mu, ci, n = mean_ci95(r.error(method).mu_peak_error_pct for r in runs)
        rows.append(NoiseSweepRow(terrain, method, noise_factor, slip_noise, mu, ci, n))
    return tuple(rows)


def coverage_rows(runs: Mapping[str, Sequence[CoverageCounts]]) -> tuple[CoverageRow, ...]:
    """Aggregate per-run :func:`interval_coverage` counts into one row per terrain.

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
        covered = np.asarray([r.covered for r in per_run], dtype=np.float64)
        scored = np.asarray([r.scored for r in per_run], dtype=np.float64)
        final_n = sum(int(r.final_scored) for r in per_run)
        final_k = sum(int(r.final_covered) for r in per_run)
        ci_lo, ci_hi = clopper_pearson(final_k, final_n)
        p_lo, p_hi = pooled_ci95(covered, scored)
        total = float(scored.sum())
        with np.errstate(invalid="ignore", divide="ignore"):
            per = covered[scored > 0] / scored[scored > 0]
        err = [r.final_abs_error_pct for r in per_run if r.final_scored]
        half = [r.final_half_width_pct for r in per_run if r.final_scored]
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
