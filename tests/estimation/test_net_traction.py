"""Tests of the offline net-traction peak (estimation/net_traction.py)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from terratrac.estimation.net_traction import (
    FAMILIES,
    Z_DEFAULT,
    akaike_weights,
    bin_points,
    brixius_net_traction,
    effective_sample_size,
    fit_family,
    net_traction_peak,
    observed_peak,
    quadratic_apex,
    saturating_net_traction,
)
from terratrac.io.single_wheel import (
    EXPERIMENTS_FILE,
    SHARED_DATA_ENV,
    default_single_wheel_dir,
    read_single_wheel_tests,
)
from terratrac.models.brixius import traction_peak
from terratrac.models.coefficients import BIAS_PLY

BN, C3 = 30.0, 7.5  # exact peak of eq. 5 at S_p ~ 0.56: past S = 0.3
SD = 0.01
REPLICATES = 3
SLIPS = np.round(np.arange(1, 21) * 0.05, 10)  # 0.05 .. 1.0


def _noisy(curve, slips, seed):
    rng = np.random.default_rng(seed)
    s = np.repeat(slips, REPLICATES)
    return s, curve(s) + rng.normal(0.0, SD, s.size)


def _brixius(s):
    return brixius_net_traction(s, BN, C3)


def _janosi(s):
    # Janosi-Hanamoto shear integrated over the contact (a Wong-Reece-like DP curve),
    # with shear length K / L = 0.05: still rising at full spin, max at S = 1.
    s = np.asarray(s, dtype=float)
    return 0.6 * (1.0 - 0.05 / s * -np.expm1(-s / 0.05)) - 0.08


TRUE_MU = float(traction_peak(BN, BIAS_PLY).mu_peak)
TRUE_SLIP = float(traction_peak(BN, BIAS_PLY).slip_peak)
SEEDS = range(10)


# -- the model-free peak ----------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS)
def test_past_the_peak_the_peak_is_observed(seed):
    s, y = _noisy(_brixius, SLIPS, seed)
    assert observed_peak(s, y, SD).peak_observed


@pytest.mark.parametrize("seed", SEEDS)
def test_past_the_peak_mu_is_within_the_noise_of_a_bin(seed):
    # The largest of ~10 bins near the flat top exceeds the truth by at most a few
    # bin standard errors (sd / sqrt(replicates)).
    s, y = _noisy(_brixius, SLIPS, seed)
    peak = observed_peak(s, y, SD)
    assert abs(peak.mu_peak - TRUE_MU) <= 3.0 * SD / math.sqrt(REPLICATES)
    assert peak.covers(TRUE_MU)
    assert peak.slip_peak_lo <= TRUE_SLIP <= peak.slip_peak_hi


def test_past_the_peak_the_net_traction_peak_is_the_observed_one():
    s, y = _noisy(_brixius, SLIPS, 0)
    assert net_traction_peak(s, y, SD) == observed_peak(s, y, SD)


def test_a_maximum_at_the_last_slip_is_not_observed():
    s = np.array([0.1, 0.2, 0.3])
    assert not observed_peak(s, np.array([0.1, 0.2, 0.3]), SD).peak_observed


def test_a_single_lower_point_past_the_maximum_must_be_significantly_lower():
    s = np.array([0.1, 0.2, 0.3])
    assert observed_peak(s, np.array([0.1, 0.2, 0.1]), SD).peak_observed
    assert not observed_peak(s, np.array([0.1, 0.2, 0.19]), SD).peak_observed


def test_a_plateau_past_the_maximum_is_observed():
    s = np.array([0.1, 0.2, 0.3, 0.4, 0.6])
    assert observed_peak(s, np.array([0.1, 0.2, 0.25, 0.25, 0.25]), SD).peak_observed


def test_a_significant_rise_after_a_dip_is_not_observed():
    s = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    assert not observed_peak(s, np.array([0.1, 0.3, 0.1, 0.2, 0.29]), SD).peak_observed


def test_bins_pool_equal_slips_by_inverse_variance():
    bins = bin_points([0.1, 0.1, 0.2], [1.0, 2.0, 3.0], [1.0, 2.0, 1.0])
    np.testing.assert_allclose(bins.slip, [0.1, 0.2])
    np.testing.assert_allclose(bins.mean, [(1.0 + 2.0 / 4) / 1.25, 3.0])
    np.testing.assert_allclose(bins.se, [1 / math.sqrt(1.25), 1.0])
    assert bins.count.tolist() == [2, 1]


@pytest.mark.parametrize(
    ("slip", "ratio", "sd", "match"),
    [
        ([0.1], [0.1, 0.2], SD, "same non-zero length"),
        ([1.2], [0.1], SD, "slip must lie"),
        ([0.1], [math.nan], SD, "finite"),
        ([0.1], [0.1], 0.0, "sd must be"),
    ],
    ids=["lengths", "slip", "nan", "sd"],
)
def test_bad_points_are_refused(slip, ratio, sd, match):
    with pytest.raises(ValueError, match=match):
        bin_points(slip, ratio, sd)


# -- the extrapolated peak --------------------------------------------------------------
@pytest.mark.parametrize("seed", SEEDS)
def test_before_the_peak_it_is_not_observed_and_the_interval_covers(seed):
    s, y = _noisy(_brixius, SLIPS[SLIPS <= 0.3], seed)
    peak = net_traction_peak(s, y, SD)
    assert not peak.peak_observed
    assert peak.family in FAMILIES
    assert peak.covers(TRUE_MU)
    assert peak.slip_peak_lo <= TRUE_SLIP <= peak.slip_peak_hi


@pytest.mark.parametrize("seed", SEEDS)
def test_a_curve_of_another_family_is_covered_before_its_peak(seed):
    s, y = _noisy(_janosi, SLIPS[SLIPS <= 0.3], seed)
    peak = net_traction_peak(s, y, SD)
    assert not peak.peak_observed
    assert peak.covers(float(_janosi(1.0)))


@pytest.mark.parametrize("seed", SEEDS)
def test_before_the_peak_of_eq5_the_point_is_within_a_tenth_of_it(seed):
    # The curve's own family, eq. 5, peaks at S_p ~ 0.56; the plateau families
    # still rising at full slip must not carry the point there.
    s, y = _noisy(_brixius, SLIPS[SLIPS <= 0.3], seed)
    assert net_traction_peak(s, y, SD).mu_peak == pytest.approx(TRUE_MU, rel=0.10)


def _ar1_series(rho: float, n: int, replicates: int, seed: int) -> np.ndarray:
    """``replicates`` stationary AR(1) series of unit variance, shape (replicates, n)."""
    rng = np.random.default_rng(seed)
    x = np.empty((replicates, n))
    x[:, 0] = rng.normal(size=replicates)
    shock = math.sqrt(1.0 - rho * rho)
    for k in range(1, n):
        x[:, k] = rho * x[:, k - 1] + shock * rng.normal(size=replicates)
    return x


@pytest.mark.parametrize(("rho", "n"), [(0.3, 5), (0.8, 40), (0.95, 10), (0.95, 400)])
def test_the_effective_sample_size_gives_the_simulated_variance_of_an_ar1_mean(rho, n):
    replicates = 8000
    means = _ar1_series(rho, n, replicates, seed=n).mean(axis=1)
    expected = 1.0 / float(effective_sample_size(n, rho))  # unit variance
    # the sample variance of 8000 normal means is within 4 of its relative sd sqrt(2/8000)
    assert float(np.var(means)) == pytest.approx(expected, rel=4.0 * math.sqrt(2.0 / replicates))


def test_independent_samples_have_their_count_as_effective_sample_size():
    np.testing.assert_allclose(effective_sample_size([1.0, 7.0, 300.0], 0.0), [1.0, 7.0, 300.0])


def test_identical_samples_have_an_effective_sample_size_of_one():
    assert float(effective_sample_size(50.0, 1.0)) == pytest.approx(1.0, rel=1e-4)


def test_a_long_ar1_series_has_the_textbook_effective_sample_size():
    n, rho = 1e7, 0.9
    assert float(effective_sample_size(n, rho)) == pytest.approx(n * (1 - rho) / (1 + rho))


def test_akaike_weights_are_the_normalised_relative_likelihoods():
    e1, e3 = math.exp(-1.0), math.exp(-3.0)
    total = 1.0 + e1 + e3
    np.testing.assert_allclose(
        akaike_weights([12.0, 10.0, 16.0]), [e1 / total, 1.0 / total, e3 / total], rtol=1e-14
    )


def test_a_fit_still_rising_at_full_slip_has_no_peak_in_the_domain():
    s = np.array([0.1, 0.2, 0.3])
    line = fit_family("brixius", s, np.array([0.0, 0.03, 0.06]), SD)
    assert line.slip_peak == 1.0
    assert not line.peaks_in_domain
    plateau = fit_family("saturating", SLIPS, saturating_net_traction(SLIPS, 0.4, 12.0, 0.05), SD)
    assert plateau.slip_peak == pytest.approx(math.log(20.0) / 12.0, rel=1e-6)
    assert plateau.peaks_in_domain


def _hand_average(fits):
    """The Akaike-weighted mean (mu_p, S_p) of ``fits``, weights by hand."""
    best = min(f.aic for f in fits)
    w = [math.exp(-(f.aic - best) / 2.0) for f in fits]
    mu = sum(wi * f.mu_peak for wi, f in zip(w, fits, strict=True)) / sum(w)
    slip = sum(wi * f.slip_peak for wi, f in zip(w, fits, strict=True)) / sum(w)
    return mu, slip


def test_the_point_averages_the_families_that_peak_below_full_slip():
    # Three points rising nearly linearly with a slight bend (the smooth KLS-1
    # wheel's shape): Brixius fits them best as a line still rising at S = 1.
    s = np.array([0.1, 0.2, 0.3])
    y = np.array([-0.0085, 0.017, 0.034])
    fits = [fit_family(family, s, y, SD) for family in FAMILIES]
    inside = [f for f in fits if f.slip_peak < 1.0]
    assert 0 < len(inside) < len(fits)
    mu, slip = _hand_average(inside)
    peak = net_traction_peak(s, y, SD)
    assert peak.mu_peak == pytest.approx(max(mu, float(y.max())), rel=1e-9)
    assert peak.slip_peak == pytest.approx(slip, rel=1e-9)
    assert peak.family in {f.family for f in inside}
    assert peak.mu_peak_hi == pytest.approx(max(f.mu_peak + 2.0 * f.mu_peak_se for f in fits))


def test_with_no_family_peaking_below_full_slip_the_point_is_what_was_observed():
    s = np.array([0.1, 0.2, 0.3])
    y = np.array([0.0, 0.03, 0.06])  # a straight rise: every family still rising at S = 1
    fits = [fit_family(family, s, y, SD) for family in FAMILIES]
    assert not any(f.peaks_in_domain for f in fits)
    peak, seen = net_traction_peak(s, y, SD), observed_peak(s, y, SD)
    assert (peak.mu_peak, peak.slip_peak, peak.mu_peak_lo) == (0.06, 0.3, seen.mu_peak_lo)
    assert (peak.family, peak.peak_observed) == ("observed", False)
    # the upper end stays the more optimistic extrapolation's upper confidence bound
    upper = max(f.mu_peak + Z_DEFAULT * f.mu_peak_se for f in fits)
    assert peak.mu_peak_hi == pytest.approx(max(upper, seen.mu_peak_hi), rel=1e-12)
    assert peak.mu_peak_hi > 2.0 * peak.mu_peak


def test_the_brixius_fit_recovers_its_parameters_from_noiseless_points():
    s = SLIPS
    fit = fit_family("brixius", s, brixius_net_traction(s, 12.0, 9.0), SD)
    np.testing.assert_allclose(fit.params, (12.0, 9.0), rtol=1e-6)
    assert fit.chi2 < 1e-12
    peak = traction_peak(12.0, replace(BIAS_PLY, c3=9.0))
    assert fit.mu_peak == pytest.approx(float(peak.mu_peak), abs=1e-9)


def test_the_saturating_fit_recovers_its_parameters_from_noiseless_points():
    s = SLIPS
    fit = fit_family("saturating", s, saturating_net_traction(s, 0.4, 12.0, 0.05), SD)
    np.testing.assert_allclose(fit.params, (0.4, 12.0, 0.05), rtol=1e-6)
    np.testing.assert_allclose(fit.curve(s), saturating_net_traction(s, 0.4, 12.0, 0.05))


def test_the_quadratic_apex_of_an_exact_parabola_is_its_vertex():
    slip = np.array([0.2, 0.3, 0.4, 0.5, 0.6])
    ratio = 0.3 - 2.0 * (slip - 0.42) ** 2  # vertex (0.42, 0.3)
    apex = quadratic_apex(slip, ratio, np.full(slip.size, 0.01))
    assert apex is not None
    assert apex[:2] == pytest.approx((0.42, 0.3), abs=1e-12)


def test_the_quadratic_apex_of_noisy_bins_is_numpys_weighted_polyfits():
    rng = np.random.default_rng(3)
    slip = np.linspace(0.2, 0.6, 9)
    se = rng.uniform(0.003, 0.01, slip.size)
    ratio = 0.3 - 2.0 * (slip - 0.42) ** 2 + rng.normal(0.0, 1.0, slip.size) * se
    c2, c1, c0 = np.polyfit(slip, ratio, 2, w=1.0 / se)
    apex = quadratic_apex(slip, ratio, se)
    assert apex is not None
    assert apex[:2] == pytest.approx((-c1 / (2 * c2), c0 - c1**2 / (4 * c2)), rel=1e-9)


def test_the_quadratic_apexs_error_is_the_delta_method_on_polyfits_covariance():
    rng = np.random.default_rng(4)
    slip = np.linspace(0.2, 0.6, 9)
    se = np.full(slip.size, 0.005)
    ratio = 0.3 - 2.0 * (slip - 0.42) ** 2 + rng.normal(0.0, 0.005, slip.size)
    (c2, c1, _), cov = np.polyfit(slip, ratio, 2, w=1.0 / se, cov="unscaled")
    grad = np.array([c1**2 / (4 * c2**2), -c1 / (2 * c2), 1.0])  # d(apex value)/d(c2, c1, c0)
    apex = quadratic_apex(slip, ratio, se)
    assert apex is not None
    assert apex[2] == pytest.approx(math.sqrt(grad @ cov @ grad), rel=1e-6)


def test_bins_that_curve_upwards_have_no_quadratic_apex():
    slip = np.array([0.2, 0.3, 0.4, 0.5])
    assert quadratic_apex(slip, slip**2, np.full(slip.size, 0.01)) is None


def test_two_slips_have_no_quadratic_apex():
    slip = np.array([0.2, 0.2, 0.4])
    assert quadratic_apex(slip, -(slip**2), np.full(slip.size, 0.01)) is None


def test_a_family_needs_as_many_slips_as_parameters():
    with pytest.raises(ValueError, match="3 distinct slips"):
        fit_family("saturating", [0.1, 0.2], [0.1, 0.2], SD)


# -- the measured single-wheel tests ----------------------------------------------------
SHARED = default_single_wheel_dir()
needs_data = pytest.mark.skipif(
    not (SHARED / EXPERIMENTS_FILE).is_file(),
    reason=f"the measured single-wheel data are not at {SHARED} (set {SHARED_DATA_ENV})",
)
MEASURED_SD = 0.01  # DP/W reading error of the digitised figures (bench/net_traction_bench.py)
TRUNCATION = 0.3
# Measured with bench/net_traction_bench.py: per test, the S <= 0.3 prediction of the
# maximum DP/W (point errors +7.5, -7.2, +55, -21 and -14.5 %), its interval (covering
# the measured maximum on all five) and whether the model-free peak of all points is
# observed.
MEASURED = {
    "ding2011_smooth_w80": (0.2015, 0.1675, 0.2470, True),
    "ding2011_lug10_w80": (0.2841, 0.2550, 0.3733, False),
    "kls1_smooth_w59": (0.0660, 0.0140, 0.3269, False),
    "kls1_lug10_w59": (0.1699, 0.1499, 0.6669, True),
    "rashid1_fjs1_w24": (0.3662, 0.3392, 0.4712, False),
}


@needs_data
@pytest.mark.parametrize("case", sorted(MEASURED))
def test_measured_test_prediction_is_as_measured(case):
    (test,) = [t for t in read_single_wheel_tests() if t.case == case]
    ratio = test.drawbar_pull_ratio
    early = test.slip <= TRUNCATION + 1e-9
    peak = net_traction_peak(test.slip[early], ratio[early], MEASURED_SD)
    mu, lo, hi, observed = MEASURED[case]
    assert (peak.mu_peak, peak.mu_peak_lo, peak.mu_peak_hi) == pytest.approx((mu, lo, hi), abs=1e-4)
    assert peak.covers(float(ratio.max()))
    full = observed_peak(test.slip, ratio, MEASURED_SD)
    assert full.peak_observed is observed
    assert full.mu_peak == float(ratio.max())
