"""Tests of the scalar RLS filter: object form, procedural form, closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terratrac.estimation.rls import RecursiveLeastSquares, exponential_sum, rls_filter


def _weighted_forgotten_mean(x: np.ndarray, w: np.ndarray, lam: float) -> np.ndarray:
    """Direct evaluation of argmin sum lam^(k-i) w_i (x_i - theta)^2 at every k."""
    out = np.full(x.size, np.nan)
    for k in range(x.size):
        a = lam ** (k - np.arange(k + 1)) * w[: k + 1]
        if a.sum() > 0:
            out[k] = np.sum(a * x[: k + 1]) / a.sum()
    return out


def test_object_form_matches_direct_weighted_mean() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(3.0, 1.0, 200)
    w = rng.uniform(0.1, 2.0, 200)
    w[::7] = 0.0
    rls = RecursiveLeastSquares(0.93)
    got = np.array([rls.update(xi, wi) for xi, wi in zip(x, w, strict=True)])
    # Both are exact algebra on 200 terms; round-off ~1e-15 relative per step.
    np.testing.assert_allclose(got, _weighted_forgotten_mean(x, w, 0.93), rtol=1e-12)


def test_forgetting_one_is_the_plain_weighted_mean() -> None:
    x = np.array([1.0, 2.0, 4.0])
    w = np.array([1.0, 1.0, 2.0])
    res = rls_filter(x, w, 1.0)
    assert res.theta[-1] == pytest.approx((1 + 2 + 8) / 4, rel=1e-15)
    assert res.P[-1] == pytest.approx(1 / 4, rel=1e-15)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    lam=st.floats(0.5, 1.0),
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 300),
)
def test_object_and_procedural_forms_agree(lam: float, seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    x = rng.normal(0, 10, n)
    w = np.where(rng.random(n) < 0.2, 0.0, rng.uniform(0.01, 100, n))
    res = rls_filter(x, w, lam)
    rls = RecursiveLeastSquares(lam)
    theta, p = [], []
    for xi, wi in zip(x, w, strict=True):
        theta.append(rls.update(xi, wi))
        p.append(rls.P)
    np.testing.assert_allclose(res.theta, theta, rtol=1e-12, atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(res.P, p, rtol=1e-12, equal_nan=True)


def test_no_information_leaves_theta_nan_and_p_infinite() -> None:
    res = rls_filter([1.0, 2.0], [0.0, 0.0], 0.9)
    assert np.isnan(res.theta).all()
    assert np.isinf(res.P).all()


def test_exponential_sum_with_initial_value() -> None:
    y = exponential_sum([1.0, 0.0, 0.0], 0.5, initial=4.0)
    np.testing.assert_allclose(y, [3.0, 1.5, 0.75])


@pytest.mark.parametrize("lam", [0.0, -0.1, 1.01, float("nan")])
def test_invalid_forgetting_is_rejected(lam: float) -> None:
    with pytest.raises(ValueError, match="forgetting"):
        RecursiveLeastSquares(lam)


def test_update_moments_is_the_forgotten_ratio_of_moments() -> None:
    # theta_k = sum lam^(k-i) n_i / sum lam^(k-i) d_i, evaluated directly
    rng = np.random.default_rng(4)
    lam = 0.95
    n = rng.normal(2.0, 1.0, 150)
    d = rng.uniform(0.5, 3.0, 150)
    d[4::9] = 0.0  # samples without information (not the first: 0/0 there)
    n[4::9] = 0.0
    rls = RecursiveLeastSquares(lam)
    got = np.array([rls.update_moments(ni, di) for ni, di in zip(n, d, strict=True)])
    want = np.array(
        [
            np.sum(lam ** (k - np.arange(k + 1)) * n[: k + 1])
            / np.sum(lam ** (k - np.arange(k + 1)) * d[: k + 1])
            for k in range(150)
        ]
    )
    np.testing.assert_allclose(got, want, rtol=1e-12)
