"""Tests of the compiled fits of the net-traction families (:mod:`terratrac.estimation.net_fit`)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq, minimize_scalar

from net_fit_helpers import (
    SCIPY_STARTS,
    assert_no_worse,
    assert_same_fit,
    fit_coordinates,
    identified,
    scipy_fit,
)
from terratrac.estimation import net_fit
from terratrac.estimation.net_traction import (
    _BRIXIUS_CONSTANTS,
    _SPECS,
    FAMILIES,
    bin_points,
    brixius_net_traction,
    fit_binned,
    hyperbolic_net_traction,
    saturating_net_traction,
)

SEEDED = settings(derandomize=True, max_examples=25, deadline=None)
CURVES = {
    "brixius": lambda s, x: brixius_net_traction(s, np.exp(x[0]), np.exp(x[1])),
    "saturating": lambda s, x: saturating_net_traction(s, x[0], np.exp(x[1]), x[2]),
    "hyperbolic": lambda s, x: hyperbolic_net_traction(s, x[0], np.exp(x[1]), x[2]),
}
POINTS = {
    "brixius": np.log([12.0, 9.0]),
    "saturating": np.array([0.45, np.log(12.0), 0.05]),
    "hyperbolic": np.array([0.6, np.log(0.08), 0.04]),
}
SLIPS = np.array([0.02, 0.05, 0.1, 0.18, 0.3, 0.45, 0.7, 1.0])


def _columns(family, x, slips=SLIPS):
    jac = np.empty((slips.size, x.size + 1))
    net_fit.model(_SPECS[family].code, x, _BRIXIUS_CONSTANTS, slips, jac)
    return jac


@pytest.mark.parametrize("family", FAMILIES)
def test_the_compiled_curve_is_the_family_curve(family):
    x = POINTS[family]
    np.testing.assert_allclose(_columns(family, x)[:, 0], CURVES[family](SLIPS, x), rtol=1e-14)


@pytest.mark.parametrize("family", FAMILIES)
def test_the_compiled_jacobian_is_the_curve_derivative(family):
    x = POINTS[family]
    jac = _columns(family, x)
    for j in range(x.size):
        h = 1e-6 * (1.0 + abs(x[j]))
        up, dn = x.copy(), x.copy()
        up[j] += h
        dn[j] -= h
        central = (CURVES[family](SLIPS, up) - CURVES[family](SLIPS, dn)) / (2.0 * h)
        np.testing.assert_allclose(jac[:, 1 + j], central, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("family", FAMILIES)
def test_the_fit_recovers_a_noiseless_curve_from_every_start(family):
    bins = bin_points(SLIPS, CURVES[family](SLIPS, POINTS[family]), 0.01)
    np.testing.assert_allclose(fit_binned(family, bins).curve(SLIPS), bins.mean, atol=1e-9)


def _random_bins(draw):
    n = draw(st.integers(3, 12))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    slips = np.sort(rng.uniform(0.0, rng.uniform(0.1, 1.0), n))
    truth = FAMILIES[draw(st.integers(0, 2))]
    if truth == "brixius":
        x = np.log([rng.uniform(3.0, 60.0), rng.uniform(2.0, 30.0)])
    elif truth == "saturating":
        x = np.array([rng.uniform(0.2, 1.0), np.log(rng.uniform(2.0, 40.0)), rng.uniform(0, 0.15)])
    else:
        x = np.array([rng.uniform(0.2, 1.0), np.log(rng.uniform(0.02, 0.5)), rng.uniform(0, 0.15)])
    se = rng.uniform(0.002, 0.03, n)
    mean = CURVES[truth](slips, x) + se * rng.standard_normal(n) * rng.uniform(0.0, 2.0)
    return bin_points(slips, mean, se)


random_bins = st.composite(_random_bins)


@SEEDED
@given(bins=random_bins(), family=st.sampled_from(FAMILIES))
def test_the_fit_is_never_a_worse_minimum_than_scipys(bins, family):
    if bins.slip.size < len(_SPECS[family].lower):
        return
    assert_no_worse(fit_binned(family, bins), scipy_fit(family, bins))


@SEEDED
@given(bins=random_bins(), family=st.sampled_from(FAMILIES))
def test_at_an_identified_minimum_the_peak_is_scipys(bins, family):
    fit = fit_binned(family, bins)
    reference = scipy_fit(family, bins) if bins.slip.size >= len(_SPECS[family].lower) else None
    if reference is None or not identified(fit, bins) or fit.chi2 < reference.chi2 * (1 - 1e-8):
        return  # not identified, or SciPy stopped in another (worse) minimum
    assert_same_fit(fit, reference)


def _best_descent(family, bins, starts):
    """The lowest chi2 of the descents from ``starts`` alone (no scan of the box)."""
    spec = _SPECS[family]
    jac = np.empty((bins.slip.size, len(spec.lower) + 1))
    box = (np.array(spec.lower), np.array(spec.upper))
    args = (_BRIXIUS_CONSTANTS, bins.slip, bins.mean, bins.se, *box, jac)
    return min(2.0 * net_fit.descend(spec.code, np.array(start), *args) for start in starts)


def test_the_profile_start_finds_the_minimum_scipys_starts_miss():
    # eight saturating bins (one draw of many) whose three starts of the SciPy fit all
    # descend into a local minimum; the global one, about 1.5 % lower, is at the rate's
    # lower bound
    rng = np.random.default_rng(2833)
    slips = np.sort(rng.uniform(0.0, 0.6, 8))
    se = np.full(8, 0.01)
    curve = saturating_net_traction(slips, 0.6, rng.uniform(5.0, 60.0), 0.05)
    bins = bin_points(slips, curve + 1.5 * se * rng.standard_normal(8), se)
    from_starts = _best_descent("saturating", bins, SCIPY_STARTS["saturating"])
    assert fit_binned("saturating", bins).chi2 < 0.99 * from_starts


def test_the_grid_start_finds_the_minimum_the_brixius_starts_miss():
    # ten bins of a hyperbolic curve (one draw of many) where every start of eq. 5's
    # fit descends into a local minimum (chi2 70); the global one (chi2 39) is at
    # Bn ~ 560, C3 ~ 0.24, far from the starts
    rng = np.random.default_rng(120)
    slips = np.sort(rng.uniform(0.0, 1.0, 10))
    se = np.full(10, 0.01)
    curve = hyperbolic_net_traction(slips, rng.uniform(0.2, 1.0), rng.uniform(0.02, 0.5), 0.05)
    bins = bin_points(slips, curve + se * rng.standard_normal(10), se)
    from_starts = _best_descent("brixius", bins, _SPECS["brixius"].starts)
    assert fit_binned("brixius", bins).chi2 < 0.9 * from_starts


@pytest.mark.parametrize("family", FAMILIES)
def test_the_compiled_fit_is_the_plain_fit(family):
    rng = np.random.default_rng(3)
    mean = CURVES[family](SLIPS, POINTS[family]) + 0.01 * rng.standard_normal(SLIPS.size)
    bins = bin_points(SLIPS, mean, 0.01)
    spec = _SPECS[family]
    outputs = []
    for fit in (net_fit.fit_bins, net_fit.fit_kernel()):
        x = np.empty(len(spec.lower))
        jac = np.empty((bins.slip.size, x.size + 1))
        peak = np.empty(4)
        starts = np.array(spec.starts, dtype=np.float64).reshape(-1, x.size)
        args = (bins.slip, bins.mean, bins.se, _BRIXIUS_CONSTANTS, starts)
        cost = fit(spec.code, *args, np.array(spec.lower), np.array(spec.upper), x, jac, peak)
        outputs.append((cost, x, jac, peak))
    (cost, x, jac, peak), (cost_c, x_c, jac_c, peak_c) = outputs
    np.testing.assert_allclose(x_c, x, rtol=1e-12)
    np.testing.assert_allclose(jac_c, jac, rtol=1e-12)
    assert cost_c == pytest.approx(cost, rel=1e-12)
    np.testing.assert_allclose(peak_c, peak, rtol=1e-9)


# eq. 5 at points whose maximum is inside (0, 1), at 1 (still rising) and near 0
BRIXIUS_POINTS = [np.log([12.0, 9.0]), np.log([3.0, 2.0]), np.log([400.0, 30.0])]


@pytest.mark.parametrize("x", BRIXIUS_POINTS)
def test_the_brixius_peak_is_the_curves_maximum_over_the_slip_domain(x):
    # Brent's bounded search to 1e-12 in slip: at a smooth maximum the curve is then
    # within |f''| 1e-24 of its top, and S_p within 1e-12 plus the search's own
    # spread (the top is flat to rounding over sqrt(eps / |f''|) ~ 1e-8 of slip)
    found = minimize_scalar(
        lambda s: -CURVES["brixius"](np.array([s]), x)[0],
        bounds=(0.0, 1.0),
        method="bounded",
        options={"xatol": 1e-12},
    )
    mu_p, s_p = net_fit.peak_of(net_fit.BRIXIUS, x, _BRIXIUS_CONSTANTS)
    assert mu_p == pytest.approx(max(-found.fun, CURVES["brixius"](np.array([1.0]), x)[0]))
    assert s_p == pytest.approx(found.x, abs=1e-6)


@pytest.mark.parametrize("family", ["saturating", "hyperbolic"])
def test_a_plateau_familys_peak_is_its_value_at_full_slip_and_its_95_percent_rise(family):
    x = POINTS[family]
    a, c = x[0], x[2]
    mu_p, s_p = net_fit.peak_of(_SPECS[family].code, x, _BRIXIUS_CONSTANTS)
    assert mu_p == pytest.approx(CURVES[family](np.array([1.0]), x)[0], rel=1e-14)
    # the rise (f + c) / a reaches 0.95 at S_p (at most 1), found by root finding on the
    # curve continued past full slip (the hyperbolic point reaches it at S = 1.52)
    rise = lambda s: (CURVES[family](np.array([s]), x)[0] + c) / a - 0.95  # noqa: E731
    assert s_p == pytest.approx(min(brentq(rise, 1e-9, 100.0, xtol=1e-14), 1.0), rel=1e-10)


@pytest.mark.parametrize("family", FAMILIES)
def test_the_peaks_standard_errors_are_the_delta_method_on_the_fits_covariance(family):
    # the covariance inverted by NumPy and the peak's gradient by a five-point stencil
    # of step 1e-4 (truncation h^4 f^(5) / 30 ~ 1e-17, rounding eps / h ~ 2e-12): the
    # kernel's central differences of step 1e-6 (error ~ 1e-10) agree to 1e-7
    rng = np.random.default_rng(11)
    mean = CURVES[family](SLIPS, POINTS[family]) + 0.01 * rng.standard_normal(SLIPS.size)
    bins = bin_points(SLIPS, mean, 0.01)
    fit = fit_binned(family, bins)
    x = fit_coordinates(fit)
    jac = np.empty((bins.slip.size, x.size + 1))
    r = np.empty(bins.slip.size)
    net_fit.residuals(_SPECS[family].code, x, _BRIXIUS_CONSTANTS, *_bins(bins), jac, r)
    cov = np.linalg.inv(jac[:, 1:].T @ jac[:, 1:])
    grad = np.empty((2, x.size))
    for j in range(x.size):
        h = 1e-4
        values = []
        for k in (-2, -1, 1, 2):
            probe = x.copy()
            probe[j] += k * h
            values.append(np.array(net_fit.peak_of(_SPECS[family].code, probe, _BRIXIUS_CONSTANTS)))
        grad[:, j] = (values[0] - 8 * values[1] + 8 * values[2] - values[3]) / (12 * h)
    se = np.sqrt(np.einsum("qi,ij,qj->q", grad, cov, grad))
    np.testing.assert_allclose([fit.mu_peak_se, fit.slip_peak_se], se, rtol=1e-7)


def _bins(bins):
    return bins.slip, bins.mean, bins.se
