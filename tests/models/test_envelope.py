"""Tests of the allowable traction region (paper eq. 17) and max traction vs load (Fig. 13)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from terratrac.models.brixius import traction_peak
from terratrac.models.coefficients import BIAS_PLY, RADIAL_PLY, BrixiusCoefficients
from terratrac.models.envelope import (
    TractionEnvelope,
    best_load,
    best_mobility_number,
    max_traction_vs_load,
    traction_envelope,
)

EPS = np.finfo(float).eps
SEEDED = settings(derandomize=True, max_examples=150, deadline=None)

# Default robot tire (DESIGN.md "Default robot").
GEOM = (0.25, 0.70, 0.20, 0.018)  # b, d, h, delta [m]
CUSTOM = BrixiusCoefficients(c1=0.8, c2=0.08, c3=3.0, c4=0.05, c5=1.2, c6=0.6, name="test")


def _tuple(c):
    return (c.c1, c.c2, c.c3, c.c4, c.c5, c.c6)


def _quiet(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn(*args, **kwargs)


# ---------------------------------------------------------------------- eq. 17

mu_pos = st.floats(min_value=1e-3, max_value=1.0)
loads = st.floats(min_value=0.01, max_value=100.0)


@SEEDED
@given(mu=mu_pos, w=loads)
def test_envelope_is_symmetric_by_default(mu, w):
    # Eq. 17: -mu_p W <= F_T <= mu_p W. Same product with a flipped sign -> exact.
    env = traction_envelope(mu, w)
    assert env.max_traction_kn == mu * w
    assert env.min_traction_kn == -env.max_traction_kn


@SEEDED
@given(mu=mu_pos, w=loads)
def test_axle_is_twice_the_wheel(mu, w):
    wheel = traction_envelope(mu, w)
    axle = traction_envelope(mu, w, wheels=2)
    # x2 is exact in binary floating point.
    assert axle.max_traction_kn == 2 * wheel.max_traction_kn
    assert axle.min_traction_kn == 2 * wheel.min_traction_kn


def test_explicit_braking_peak_is_used():
    env = traction_envelope(0.5, 2.0, mu_peak_braking=-0.4)
    assert env.min_traction_kn == pytest.approx(-0.8, abs=4 * EPS)
    assert env.max_traction_kn == pytest.approx(1.0, abs=4 * EPS)


def test_envelope_from_exact_peak_at_sandy_bn():
    # Sandy soil, Bn = 10 (paper), W = 2.45 kN: mu_p = 0.366 (DESIGN.md, 3 digits), so the
    # ends are +-0.897 kN to within 0.0005 * 2.45 = 1.2e-3 kN.
    peak = traction_peak(10.0)
    env = traction_envelope(peak.mu_peak, 2.45, mu_peak_braking=peak.mu_peak_braking)
    assert env.max_traction_kn == pytest.approx(0.366 * 2.45, abs=0.5e-3 * 2.45)
    assert env.min_traction_kn == pytest.approx(-0.366 * 2.45, abs=0.5e-3 * 2.45)


def test_envelope_scalar_in_float_out_and_broadcasts():
    env = traction_envelope(0.5, 2.0)
    assert isinstance(env, TractionEnvelope)
    assert type(env.max_traction_kn) is float
    env = traction_envelope(np.array([0.2, 0.4, 0.6]), np.array([[1.0], [2.0]]))
    assert np.shape(env.max_traction_kn) == (2, 3)
    assert env.max_traction_kn[1, 2] == pytest.approx(1.2, abs=4 * EPS)


def test_envelope_propagates_nan():
    env = _quiet(traction_envelope, math.nan, 2.0)
    assert math.isnan(env.max_traction_kn)
    assert math.isnan(env.min_traction_kn)


@pytest.mark.parametrize("bn", [0.5, 2.0, 4.0])
def test_envelope_is_empty_nan_where_mu_peak_is_negative(bn):
    # Below Bn ~ 4.6 (bias-ply) mu_p < 0: no slip gives net traction, eq. 17 has no region.
    peak = traction_peak(bn)
    assert peak.mu_peak < 0
    env = traction_envelope(peak.mu_peak, 2.45, mu_peak_braking=peak.mu_peak_braking)
    assert math.isnan(env.min_traction_kn)
    assert math.isnan(env.max_traction_kn)


# ---------------------------------------------------------- Fig. 13, best load


def _ref_max_traction(rci, w, ref, c=BIAS_PLY):
    bn = ref.mobility_number(rci, GEOM[0], GEOM[1], w, GEOM[2], GEOM[3])
    return ref.numerical_peak(bn, _tuple(c))[0] * w


@pytest.mark.parametrize("w", [0.5, 2.45, 10.0, 50.0])
@pytest.mark.parametrize("rci", [200.0, 600.0, 2000.0])
def test_max_traction_vs_load_matches_independent_eq2_and_peak(rci, w, ref):
    # mu_p from the independent optimizer is exact to a few ulp (flat max); times W.
    expected = _ref_max_traction(rci, w, ref)
    got = max_traction_vs_load(rci, w, *GEOM)
    assert got == pytest.approx(expected, abs=64 * EPS * w * (1 + 1 / (0.05 * rci / w)))


@pytest.mark.parametrize("rci", [200.0, 600.0, 2000.0])
def test_max_traction_vs_load_peaks_at_best_load_dense_grid(rci):
    # Fig. 13: F_max(W) rises then falls. Dense log grid (0.2 % spacing) over 4 decades.
    w = np.logspace(-2, 3, 6001)
    f = np.asarray(max_traction_vs_load(rci, w, *GEOM))
    i = int(np.argmax(f))
    assert 0 < i < len(w) - 1  # interior maximum on the grid
    w_star = best_load(rci, *GEOM)
    # The grid maximum brackets the true one: W* lies between the neighbours of the argmax.
    assert w[i - 1] <= w_star <= w[i + 1]
    # and no grid load beats the traction at W* (up to round-off).
    assert max_traction_vs_load(rci, w_star, *GEOM) >= f.max() - 1e-12


@pytest.mark.parametrize("tire", [BIAS_PLY, RADIAL_PLY, CUSTOM], ids=lambda c: c.name)
@pytest.mark.parametrize("rci", [200.0, 1000.0])
def test_best_load_matches_independent_optimizer(rci, tire, ref):
    # Brent on log W of the independent F(W) = mu_p(Bn(W)) W; bracket from a coarse grid.
    # F is flat at its max, so W* is determined only to ~sqrt(eps) relative (~1.5e-8) and
    # to the inner/outer Brent tolerances; 1e-5 relative is a comfortable bound.
    grid = np.logspace(-2, 3, 201)
    vals = [_ref_max_traction(rci, float(w), ref, tire) for w in grid]
    i = int(np.argmax(vals))
    res = minimize_scalar(
        lambda lw: -_ref_max_traction(rci, 10.0**lw, ref, tire),
        bounds=(math.log10(grid[i - 1]), math.log10(grid[i + 1])),
        method="bounded",
        options={"xatol": 1e-12},
    )
    assert best_load(rci, *GEOM, coefficients=tire) == pytest.approx(10.0**res.x, rel=1e-5)


def test_best_load_maps_to_best_mobility_number():
    w_star = best_load(600.0, *GEOM)
    bn = 600.0 * 0.25 * 0.7 / w_star * (1 + 5 * 0.018 / 0.2) / (1 + 3 * 0.25 / 0.7)
    assert bn == pytest.approx(best_mobility_number(), rel=16 * EPS)


@pytest.mark.parametrize("tire", [BIAS_PLY, RADIAL_PLY, CUSTOM], ids=lambda c: c.name)
def test_best_mobility_number_maximises_mu_over_bn(tire, ref):
    # Independent: maximise mu_p(Bn)/Bn over 0.01 <= Bn <= 1e4 (grid, then Brent on log Bn).
    c = _tuple(tire)
    grid = np.logspace(-2, 4, 301)
    vals = [ref.numerical_peak(float(b), c)[0] / b for b in grid]
    i = int(np.argmax(vals))
    res = minimize_scalar(
        lambda lb: -ref.numerical_peak(10.0**lb, c)[0] / 10.0**lb,
        bounds=(math.log10(grid[i - 1]), math.log10(grid[i + 1])),
        method="bounded",
        options={"xatol": 1e-12},
    )
    assert best_mobility_number(tire) == pytest.approx(10.0**res.x, rel=1e-5)


def test_best_mobility_number_not_clipped_by_search_bracket(ref):
    heavy_resistance = BrixiusCoefficients(c1=0.88, c2=0.1, c3=7.5, c4=0.04, c5=100.0, c6=0.5)
    c = _tuple(heavy_resistance)
    grid = np.logspace(0, 4, 401)
    vals = [ref.numerical_peak(float(b), c)[0] / b for b in grid]
    bn_grid = grid[int(np.argmax(vals))]
    # Grid spacing is 2.3 %, so the true optimum is within 2.3 % of the grid argmax.
    assert best_mobility_number(heavy_resistance) == pytest.approx(bn_grid, rel=0.023)


@pytest.mark.parametrize("load", [0.0, -1.0, math.nan])
def test_max_traction_vs_load_nan_for_bad_load(load):
    assert math.isnan(_quiet(max_traction_vs_load, 600.0, load, *GEOM))


@pytest.mark.parametrize("rci", [0.0, -100.0, math.nan])
def test_max_traction_vs_load_nan_for_bad_rci(rci):
    assert math.isnan(_quiet(max_traction_vs_load, rci, 2.45, *GEOM))


def test_best_load_nan_for_nan_rci():
    assert math.isnan(_quiet(best_load, math.nan, *GEOM))


@pytest.mark.parametrize("rci", [0.0, -100.0])
def test_best_load_nan_for_non_positive_rci(rci):
    assert math.isnan(_quiet(best_load, rci, *GEOM))


def test_best_load_scales_linearly_with_rci():
    # Eq. 2: Bn is proportional to RCI/W, so W* is proportional to RCI.
    w = np.asarray(best_load(np.array([200.0, 600.0, 2000.0]), *GEOM))
    np.testing.assert_allclose(w / w[0], [1.0, 3.0, 10.0], rtol=8 * EPS)


def test_max_traction_scalar_in_float_out():
    assert type(max_traction_vs_load(600.0, 2.45, *GEOM)) is float
    assert type(best_load(600.0, *GEOM)) is float
