"""Scoring and statistics of the reproduction, against hand values and scipy's own tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import ndtr
from scipy.stats import binomtest
from scipy.stats import t as student_t

from terratrac.estimation import EstimateTable
from terratrac.models.brixius import paper_peak_friction
from terratrac.reproduce.results import CoverageCounts, MethodError, RunScore
from terratrac.reproduce.scoring import (
    brier_score,
    clopper_pearson,
    corrected_shares,
    coverage_rows,
    expected_brier,
    interval_coverage,
    mape_pct,
    mean_ci95,
    pooled_ci95,
    reliability_bins,
    score_run,
    seeds_for_bound,
    settling_time,
    table2_rows,
    terrain_change_time,
    tracking_lag_s,
    upper_bound,
)
from terratrac.simulation import load_scenario, simulate


def _table(**cols: np.ndarray) -> EstimateTable:
    return EstimateTable(columns=dict(cols))


# -- statistics ----------------------------------------------------------------------
def test_mean_ci95_student_t() -> None:
    mean, half, n = mean_ci95([1.0, 2.0, 3.0, math.nan])
    assert n == 3
    assert mean == pytest.approx(2.0)
    # t_{0.975, 2} = 4.302653 (printed tables), s = 1, sqrt(3)
    assert half == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)
    assert math.isnan(mean_ci95([5.0])[1])
    assert math.isnan(mean_ci95([])[0])


def test_mean_ci95_matches_scipy_interval() -> None:
    x = np.random.default_rng(3).normal(10.0, 2.0, 17)
    mean, half, _ = mean_ci95(x.tolist())
    lo, hi = student_t.interval(0.95, x.size - 1, loc=x.mean(), scale=x.std(ddof=1) / 17**0.5)
    assert (mean - half, mean + half) == pytest.approx((lo, hi), rel=1e-12)


@pytest.mark.parametrize(("k", "n"), [(0, 10), (10, 10), (3, 10), (57, 60), (190, 200), (1, 1)])
def test_clopper_pearson_matches_scipy_binomtest(k: int, n: int) -> None:
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    assert clopper_pearson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_clopper_pearson_closed_forms_and_no_trials() -> None:
    # k = 0: hi = 1 - (alpha/2)^(1/n); k = n: lo = (alpha/2)^(1/n)
    assert clopper_pearson(0, 10) == pytest.approx((0.0, 1 - 0.025 ** (1 / 10)))
    assert clopper_pearson(10, 10) == pytest.approx((0.025 ** (1 / 10), 1.0))
    assert all(math.isnan(x) for x in clopper_pearson(0, 0))


def test_pooled_ci95_by_hand() -> None:
    # p = 27/30 = 0.9; residuals c - p n = (-1, 0, 1); se = sqrt(3/2 * 2) / 30 = sqrt(3) / 30
    lo, hi = pooled_ci95(np.array([8.0, 9.0, 10.0]), np.array([10.0, 10.0, 10.0]))
    assert lo == pytest.approx(0.9 - 1.959963984540054 * math.sqrt(3) / 30, rel=1e-12)
    assert hi == 1.0  # 1.013 clipped
    assert all(math.isnan(x) for x in pooled_ci95(np.array([1.0]), np.array([2.0])))


# -- one run -------------------------------------------------------------------------
def test_mape_by_hand() -> None:
    # NaN estimate and zero truth are left out: mean of 10 % and 10 %
    estimate = np.array([1.1, 0.9, np.nan, 2.0])
    truth = np.array([1.0, 1.0, 1.0, 0.0])
    assert mape_pct(estimate, truth) == pytest.approx(10.0)
    assert math.isnan(mape_pct(np.array([np.nan]), np.array([1.0])))


def test_score_run_mape_after_first_second_valid_only() -> None:
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    log = {"time_s": t, "true_mu_peak": np.full(5, 0.5), "true_slip_peak": np.full(5, 0.4)}
    table = _table(
        time_s=t,
        mu_peak=np.array([9.0, 9.0, 0.55, 0.45, 9.0]),  # 10 % off where scored
        slip_peak=np.array([9.0, 9.0, 0.4, 0.44, 9.0]),  # 0 and 10 %
        mobility_number=np.full(5, 30.0),
        valid=np.array([True, True, True, True, False]),
        used=np.array([True, True, True, False, False]),
    )
    s = score_run(log, table)
    assert s.exact.mu_peak_error_pct == pytest.approx(10.0)
    assert s.exact.slip_peak_error_pct == pytest.approx(5.0)
    assert s.valid_fraction == pytest.approx(2 / 3)
    assert s.used_fraction == pytest.approx(1 / 3)
    assert s.samples == 2
    # eq. 6 at Bn 30 by hand: 0.932 * 30 / (9.557 + 30)
    eq6 = 0.932 * 30 / (9.557 + 30)
    assert float(paper_peak_friction(30.0)) == pytest.approx(eq6, rel=1e-12)
    assert s.paper_regression.mu_peak_error_pct == pytest.approx(100 * abs(eq6 - 0.5) / 0.5)
    assert s.coverage is None


def test_settling_time() -> None:
    t = np.arange(10) * 0.1
    truth = np.full(10, 1.0)
    est = np.array([2.0, 2.0, 2.0, 1.2, 1.01, 0.9, 1.02, 1.0, 1.0, 1.0])
    assert settling_time(t, est, truth, 0.2) == pytest.approx(0.4)  # inside from t = 0.6
    assert settling_time(t, truth, truth, 0.2) == 0.0
    est[-1] = math.nan
    assert math.isnan(settling_time(t, est, truth, 0.2))
    assert math.isnan(settling_time(t, truth, truth, math.nan))


def test_terrain_change_time_of_transition_preset() -> None:
    result = simulate(load_scenario("transition", duration_s=8.0))
    change = terrain_change_time(result.time_s, result.true_rci_kpa)
    assert 4.5 < change < 6.0  # the preset's comment: about 5.1 s
    assert math.isnan(terrain_change_time(result.time_s[:10], result.true_rci_kpa[:10]))


def test_coverage_counts_one_run() -> None:
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    log = {"time_s": t, "true_mu_peak": np.full(6, 0.5)}
    table = _table(
        mu_peak=np.array([0.5, 0.5, 0.5, 0.6, 0.5, 0.52]),
        mu_peak_lo=np.array([0.4, 0.4, 0.45, 0.55, np.nan, 0.51]),
        mu_peak_hi=np.array([0.6, 0.6, 0.55, 0.65, 0.55, 0.54]),
        valid=np.ones(6, dtype=bool),
    )
    c = interval_coverage(log, table)
    # scored: t >= 1 (4 samples); covered: t = 1.0 only (0.55 misses, NaN bound misses, 0.51 > 0.5)
    assert (c.scored, c.covered) == (4, 1)
    assert (c.final_scored, c.final_covered) == (True, False)
    assert c.final_abs_error_pct == pytest.approx(4.0)
    assert c.final_half_width_pct == pytest.approx(3.0)
    table.columns["valid"] = np.array([True, True, True, True, True, False])
    c = interval_coverage(log, table)
    assert not c.final_scored
    assert math.isnan(c.final_abs_error_pct)


# -- over seeds ----------------------------------------------------------------------
def _score(mu_error: float, slip_error: float) -> RunScore:
    return RunScore(
        valid_fraction=0.5,
        used_fraction=0.25,
        samples=10,
        exact=MethodError(mu_error, slip_error),
        paper_regression=MethodError(10 * mu_error, 10 * slip_error),
    )


def test_table2_rows_mean_and_interval_over_seeds() -> None:
    # errors 1 and 3 over two seeds: mean 2, s = sqrt(2), half-width t_{0.975,1} s / sqrt(2)
    rows = table2_rows({"firm": [_score(1.0, 0.1), _score(3.0, 0.3)]})
    exact, paper = rows
    assert (exact.terrain, exact.method, paper.method) == ("firm", "exact", "paper-regression")
    assert exact.mu_peak_error_pct == pytest.approx(2.0)
    assert exact.mu_peak_ci95_pct == pytest.approx(12.706204736174707, rel=1e-9)
    assert paper.mu_peak_error_pct == pytest.approx(20.0)
    assert exact.slip_peak_error_pct == pytest.approx(0.2)
    assert (exact.valid_fraction, exact.used_fraction, exact.seeds) == (0.5, 0.25, 2)
    assert (exact.paper_mu_peak_error_pct, exact.paper_slip_peak_error_pct) == (3.51, 1.96)


def test_coverage_rows_of_a_calibrated_interval() -> None:
    # synthetic runs whose final estimate is truth + N(0, s) with the interval +-1.96 s:
    # the final-sample coverage is Binomial(n, 0.95) / n, sd sqrt(0.95 * 0.05 / n) = 0.011
    # for n = 400; 4 sd (0.044) is a tolerance that a correct count misses with p < 1e-4
    rng = np.random.default_rng(7)
    n = 400
    runs = []
    for _ in range(n):
        e = rng.standard_normal(50)
        inside = np.abs(e) <= 1.959963984540054
        runs.append(
            CoverageCounts(
                scored=50,
                covered=int(np.count_nonzero(inside)),
                final_scored=True,
                final_covered=bool(inside[-1]),
                final_abs_error_pct=abs(float(e[-1])),
                final_half_width_pct=1.96,
            )
        )
    (row,) = coverage_rows({"synthetic": runs})
    assert row.runs == n
    assert row.final_sample_runs == n
    assert abs(row.final_sample_coverage - 0.95) < 4 * math.sqrt(0.95 * 0.05 / n)
    # pooled over 20000 independent samples here: sd 0.0015
    assert abs(row.pooled_coverage - 0.95) < 4 * math.sqrt(0.95 * 0.05 / (50 * n))
    assert row.pooled_ci95_lo < row.pooled_coverage < row.pooled_ci95_hi
    assert row.final_sample_ci95_lo < row.final_sample_coverage < row.final_sample_ci95_hi
    k = sum(r.final_covered for r in runs)
    assert row.final_sample_coverage == k / n
    assert row.scored_samples == 50 * n


def test_tracking_lag_recovers_the_delay_of_a_shifted_ramp():
    # A round trip: an estimate that is the truth delayed by 1.5 s (a ramp with a
    # plateau, so the shift is defined) gives back 1.5 s to the grid step (0.05 s).
    t = np.arange(0.0, 30.0, 0.01)
    truth = 200.0 * np.exp(0.4 * np.clip(t - 5.0, 0.0, 15.0) / 15.0)
    delayed = np.interp(t - 1.5, t, truth)
    assert tracking_lag_s(t, delayed, truth) == pytest.approx(1.5, abs=0.05)


def test_tracking_lag_of_an_estimate_on_time_is_zero():
    t = np.arange(0.0, 10.0, 0.01)
    truth = 300.0 + 10.0 * t
    assert tracking_lag_s(t, truth, truth) == 0.0


def test_the_zero_failure_bound_is_the_closed_form_and_the_seed_count_inverts_it():
    for n in (1, 8, 29, 30, 990):
        assert upper_bound(0, n) == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-9)
    assert seeds_for_bound(0.10) == 29  # ln 0.05 / ln 0.9 = 28.4
    for bound in (0.5, 0.1, 0.0951, 0.01):
        n = seeds_for_bound(bound)
        assert upper_bound(0, n) <= bound < upper_bound(0, n - 1)
    assert math.isnan(upper_bound(0, 0))


@pytest.mark.parametrize(("k", "n"), [(1, 30), (3, 8), (8, 8)])
def test_the_bound_is_the_one_sided_exact_binomial_bound(k, n):
    ci = binomtest(k, n, alternative="less").proportion_ci(confidence_level=0.95, method="exact")
    assert upper_bound(k, n) == pytest.approx(ci.high, rel=1e-9)


def test_brier_score_is_the_mean_squared_miss_of_the_forecast() -> None:
    # (0.9 - 1)^2 = 0.01, (0.3 - 0)^2 = 0.09, (0.6 - 0)^2 = 0.36, (1 - 1)^2 = 0: mean 0.115
    assert brier_score([0.9, 0.3, 0.6, 1.0], [True, False, False, True]) == pytest.approx(0.115)


def test_brier_score_of_certain_right_forecasts_is_zero_and_of_no_cell_nan() -> None:
    assert brier_score([1.0, 0.0], [True, False]) == 0.0
    assert math.isnan(brier_score([], []))


def test_reliability_bins_hold_the_mean_forecast_and_the_share_of_go() -> None:
    p = [0.05, 0.25, 0.35, 0.30, 0.95, 1.0]
    go = [False, True, False, False, True, True]
    mean, share, count = reliability_bins(p, go, bins=4)  # [0, .25) [.25, .5) [.5, .75) [.75, 1]
    assert count.tolist() == [1, 3, 0, 2]
    assert mean[[0, 1, 3]] == pytest.approx([0.05, 0.30, 0.975])
    assert share[[0, 1, 3]] == pytest.approx([0.0, 1.0 / 3.0, 1.0])
    assert math.isnan(mean[2])
    assert math.isnan(share[2])


def test_corrected_shares_count_wrong_to_right_and_right_to_wrong() -> None:
    truth = [True, True, False, False, True]
    before = [False, True, True, False, True]  # cells 0 and 2 wrong
    after = [True, True, True, True, True]  # cell 0 corrected, 2 still wrong, 3 made wrong
    assert corrected_shares(before, after, truth) == (pytest.approx(0.2), pytest.approx(0.2))


def test_corrected_shares_without_a_cell_are_nan() -> None:
    assert all(math.isnan(v) for v in corrected_shares([], [], []))


# -- the Brier score a calibrated map expects ------------------------------------------
PRIOR_LN_SD = 0.5


def test_expected_brier_of_the_prior_itself_is_its_own_p_one_minus_p() -> None:
    p0 = np.array([0.05, 0.3, 0.5, 0.9])
    expected = expected_brier(p0, np.full(4, PRIOR_LN_SD), PRIOR_LN_SD)
    np.testing.assert_allclose(expected, p0 * (1.0 - p0), rtol=1e-12)


def test_expected_brier_of_a_certain_map_or_cell_is_zero() -> None:
    assert np.all(expected_brier([0.2, 0.7], [0.0, 0.0], PRIOR_LN_SD) == 0.0)
    assert np.all(expected_brier([0.0, 1.0], [0.3, 0.3], PRIOR_LN_SD) == 0.0)


@pytest.mark.parametrize(("p0", "sigma"), [(0.2, 0.1), (0.5, 0.3), (0.85, 0.45)])
def test_expected_brier_is_p0_less_the_bivariate_normal_cdf(p0: float, sigma: float) -> None:
    from scipy.stats import multivariate_normal, norm

    a = norm.ppf(p0)
    rho = 1.0 - sigma**2 / PRIOR_LN_SD**2
    cov = [[1.0, rho], [rho, 1.0]]
    both = multivariate_normal.cdf([a, a], mean=[0.0, 0.0], cov=cov, abseps=1e-10, releps=1e-10)
    # E[p (1 - p)] = p0 - E[p^2], E[p^2] = P(Z1 <= a, Z2 <= a) at correlation rho
    assert expected_brier([p0], [sigma], PRIOR_LN_SD)[0] == pytest.approx(p0 - both, abs=1e-8)


def test_expected_brier_is_the_mean_brier_of_calibrated_maps_over_prior_fields() -> None:
    rng = np.random.default_rng(22)
    n, mu0, sigma = 400_000, 5.3, 0.3
    critical = np.array([4.8, 5.3, 5.9])  # ln RCI* of three cells
    for c in critical:
        mean = mu0 + math.sqrt(PRIOR_LN_SD**2 - sigma**2) * rng.standard_normal(n)
        truth = mean + sigma * rng.standard_normal(n)  # calibrated: the truth about the mean
        p = 1.0 - ndtr((c - mean) / sigma)
        miss = (p - (truth >= c)) ** 2
        p0 = 1.0 - ndtr((c - mu0) / PRIOR_LN_SD)
        # five Monte Carlo standard errors of the mean
        tolerance = 5.0 * miss.std() / math.sqrt(n)
        got = expected_brier([p0], [sigma], PRIOR_LN_SD)[0]
        assert got == pytest.approx(miss.mean(), abs=tolerance)
