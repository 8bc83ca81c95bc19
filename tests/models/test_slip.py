"""Tests of the slip ratio, paper eq. 1: S = (r w - v) / max(v, r w)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terratrac.models.slip import (
    STANDSTILL_MPS,
    regularized_slip,
    regularized_slip_scalar,
    slip_ratio,
)

# Eq. 1 is one subtraction and one division: the result is exact to ~2 ulp of S,
# so 4 machine epsilons absolute is a safe bound for |S| <= 1.
EPS4 = 4 * np.finfo(float).eps

SEEDED = settings(derandomize=True, max_examples=200, deadline=None)


def _no_warnings(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn(*args, **kwargs)


def test_driving_matches_eq1_by_hand():
    # v = 1.0 m/s, r w = 0.35 m * 4 rad/s = 1.4 m/s -> S = 0.4 / 1.4
    assert slip_ratio(1.0, 4.0, 0.35) == pytest.approx(0.4 / 1.4, abs=EPS4)


def test_braking_matches_eq1_by_hand():
    # v = 2 m/s, r w = 0.5 * 2 = 1 m/s -> S = (1 - 2) / 2 = -0.5
    assert slip_ratio(2.0, 2.0, 0.5) == pytest.approx(-0.5, abs=EPS4)


def test_pure_spin_is_one():
    assert slip_ratio(0.0, 10.0, 0.35) == 1.0


def test_locked_wheel_is_minus_one():
    assert slip_ratio(3.0, 0.0, 0.35) == -1.0


def test_free_rolling_is_zero():
    assert slip_ratio(1.4, 4.0, 0.35) == pytest.approx(0.0, abs=EPS4)


def test_standstill_is_nan_without_warnings():
    s = _no_warnings(slip_ratio, 0.0, 0.0, 0.35)
    assert math.isnan(s)


def test_below_standstill_threshold_is_nan():
    tiny = 0.5 * STANDSTILL_MPS
    assert math.isnan(_no_warnings(slip_ratio, tiny, tiny / 0.35 * 1.5, 0.35))


def test_just_above_standstill_threshold_is_defined():
    v = 2.0 * STANDSTILL_MPS
    assert slip_ratio(v, 0.0, 0.35) == -1.0


def test_reversing_keeps_the_sign_meaning_driving():
    # Backwards at 1 m/s with the rim turning backwards at 1.4 m/s: driving, S = 0.4/1.4.
    assert slip_ratio(-1.0, -4.0, 0.35) == pytest.approx(0.4 / 1.4, abs=EPS4)


def test_reversing_braking_is_negative():
    assert slip_ratio(-2.0, -2.0, 0.5) == pytest.approx(-0.5, abs=EPS4)


def test_wheel_turning_against_travel_is_nan():
    assert math.isnan(_no_warnings(slip_ratio, 1.0, -2.0, 0.35))


@pytest.mark.parametrize("radius", [0.0, -0.35])
def test_non_positive_radius_is_nan(radius):
    assert math.isnan(_no_warnings(slip_ratio, 1.0, 4.0, radius))


@pytest.mark.parametrize(
    ("v", "w", "r"),
    [(np.nan, 4.0, 0.35), (1.0, np.nan, 0.35), (1.0, 4.0, np.nan), (np.nan, np.nan, np.nan)],
)
def test_nan_input_propagates(v, w, r):
    assert math.isnan(_no_warnings(slip_ratio, v, w, r))


def test_scalar_in_float_out():
    out = slip_ratio(1.0, 4.0, 0.35)
    assert type(out) is float


def test_broadcasting_and_values_match_elementwise():
    v = np.array([[0.5], [1.0], [2.0]])
    w = np.array([0.0, 2.0, 4.0, 8.0])
    out = _no_warnings(slip_ratio, v, w, 0.35)
    assert out.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            assert out[i, j] == slip_ratio(float(v[i, 0]), float(w[j]), 0.35)


def test_array_with_standstill_entry_has_nan_only_there():
    out = _no_warnings(slip_ratio, np.array([0.0, 1.0]), np.array([0.0, 4.0]), 0.35)
    assert math.isnan(out[0])
    assert out[1] == pytest.approx(0.4 / 1.4, abs=EPS4)


speed = st.floats(min_value=0.01, max_value=50.0)


@SEEDED
@given(v=speed, rim=speed)
def test_driving_in_zero_one_braking_in_minus_one_zero(v, rim):
    s = slip_ratio(v, rim / 0.35, 0.35)
    # rim/0.35*0.35 can differ from rim by an ulp, so compare with the recomputed rim.
    rim_eff = rim / 0.35 * 0.35
    if rim_eff > v:
        assert 0.0 < s <= 1.0
    elif rim_eff < v:
        assert -1.0 <= s < 0.0
    else:
        assert s == 0.0


@SEEDED
@given(v=speed, rim=speed)
def test_reversing_is_mirror_of_forward(v, rim):
    assert slip_ratio(-v, -rim / 0.35, 0.35) == slip_ratio(v, rim / 0.35, 0.35)


@SEEDED
@given(v=speed, rim=speed)
def test_matches_eq1_formula(v, rim):
    expected = (rim - v) / max(v, rim)
    assert slip_ratio(v, rim, 1.0) == pytest.approx(expected, abs=EPS4)


# -- the simulator's regularized slip -------------------------------------------------

R_M, V0 = 0.35, 0.05


@SEEDED
@given(v=st.floats(0.05, 20.0), omega=st.floats(0.15, 60.0))
def test_regularized_slip_is_eq1_away_from_rest(v, omega):
    """For u = max(V, r omega) >= v0 and forward motion the regularization is eq. 1."""
    s, _, _, phi = regularized_slip_scalar(v, omega, R_M, V0)
    if max(v, R_M * omega) >= V0:
        assert s == pytest.approx(slip_ratio(v, omega, R_M), abs=EPS4)
        assert phi == 1.0


def test_regularized_slip_through_standstill():
    """At rest S = 0 and phi = 0; S and phi are continuous at u = v0; |S| <= 1."""
    assert regularized_slip_scalar(0.0, 0.0, R_M, V0) == (
        0.0,
        R_M / (0.5 * V0),
        -1.0 / (0.5 * V0),
        0.0,
    )
    below = regularized_slip_scalar(0.0, (V0 - 1e-12) / R_M, R_M, V0)
    above = regularized_slip_scalar(0.0, (V0 + 1e-12) / R_M, R_M, V0)
    assert below[0] == pytest.approx(above[0], abs=1e-9)
    assert below[3] == pytest.approx(above[3], abs=1e-9)
    # a wheel spinning backwards under a forward body is clipped at -1, partials 0
    assert regularized_slip_scalar(1.0, -10.0, R_M, V0) == (-1.0, 0.0, 0.0, 1.0)
    # the fade is u/v0 (2 - u/v0) below v0
    assert regularized_slip_scalar(0.02, 0.0, R_M, V0)[3] == pytest.approx(0.4 * 1.6)


def test_regularized_slip_partials_and_vectorized_face():
    """Partials against central differences (step 1e-7, error ~ 1e-14 S''' / 6, so 1e-6
    relative); the vectorized face against the scalar one (same operations: exact)."""
    h = 1e-7
    pts = [(1.0, 3.0), (0.5, 1.0), (0.02, 0.1), (0.01, 0.0), (-0.5, -1.0), (0.03, 0.12), (1.0, 2.0)]
    for v, w in pts:
        s, ds_dw, ds_dv, phi = regularized_slip_scalar(v, w, R_M, V0)
        fd_w = (
            regularized_slip_scalar(v, w + h, R_M, V0)[0]
            - regularized_slip_scalar(v, w - h, R_M, V0)[0]
        ) / (2 * h)
        fd_v = (
            regularized_slip_scalar(v + h, w, R_M, V0)[0]
            - regularized_slip_scalar(v - h, w, R_M, V0)[0]
        ) / (2 * h)
        assert ds_dw == pytest.approx(fd_w, rel=1e-6, abs=1e-6)
        assert ds_dv == pytest.approx(fd_v, rel=1e-6, abs=1e-6)
        vs, vphi = regularized_slip(v, w, R_M, V0)
        assert (vs, vphi) == (s, phi)
    v = np.array([p[0] for p in pts])
    w = np.array([p[1] for p in pts])
    vs, vphi = regularized_slip(v, w, R_M, V0)
    assert vs.tolist() == [regularized_slip_scalar(a, b, R_M, V0)[0] for a, b in pts]
    assert vphi.tolist() == [regularized_slip_scalar(a, b, R_M, V0)[3] for a, b in pts]
