"""Tests of the load transfer of paper eq. 12-13 (both faces, both clamps).

The default geometry (L_f = L_r = 0.6 m, L_h = 0.4 m, two wheels per axle,
1000 kg) gives hand-computable loads; the balance checks use the force and
moment equilibrium of the rigid body, not the formulas under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terratrac.models.axle import FRONT, REAR
from terratrac.models.load_transfer import (
    load_transfer_rate,
    static_wheel_loads,
    transferred_wheel_loads_scalar,
    wheel_loads,
    wheel_loads_scalar,
)

SEEDED = settings(derandomize=True, max_examples=200, deadline=None)
LF, LR, LH, N = 0.6, 0.6, 0.4, 2
WEIGHT_N = 1000.0 * 9.81


def test_hand_computed_loads():
    """9810 N on the flat, 1200 N of traction: 0.4 * 1200 / 2.4 = 200 N per wheel move back."""
    assert wheel_loads_scalar(WEIGHT_N, 0.0, LF, LR, LH, N) == pytest.approx((2452.5, 2452.5))
    assert wheel_loads_scalar(WEIGHT_N, 1200.0, LF, LR, LH, N) == pytest.approx((2252.5, 2652.5))
    # braking (F_x < 0) loads the front axle; an off-centre CG splits the static load
    assert wheel_loads_scalar(WEIGHT_N, -1200.0, LF, LR, LH, N) == pytest.approx((2652.5, 2252.5))
    assert wheel_loads_scalar(1000.0, 0.0, 0.25, 0.75, LH, 1) == pytest.approx((750.0, 250.0))
    # 20 deg uphill at a steady climb: F_x = m g sin(beta)
    b = math.radians(20.0)
    wf, wr = wheel_loads_scalar(WEIGHT_N * math.cos(b), WEIGHT_N * math.sin(b), LF, LR, LH, N)
    assert wf == pytest.approx((0.6 * math.cos(b) - 0.4 * math.sin(b)) * WEIGHT_N / 2.4)
    assert wr == pytest.approx((0.6 * math.cos(b) + 0.4 * math.sin(b)) * WEIGHT_N / 2.4)


@SEEDED
@given(
    weight=st.floats(100.0, 1e5),
    fx_frac=st.floats(-0.8, 0.8),
    lf=st.floats(0.2, 2.0),
    lr=st.floats(0.2, 2.0),
    lh=st.floats(0.0, 1.0),
    n=st.integers(1, 4),
)
def test_force_and_moment_balance(weight, fx_frac, lf, lr, lh, n):
    """Where no clamp acts: n (W_f + W_r) = m g cos(beta), and the moments about each contact.

    About the front contact the rear wheels' reaction n W_r L balances the weight at
    L_f and the resultant -F_x of gravity, drag and inertia acting at the CG height
    (n W_r L = W L_f + F_x L_h); about the rear contact likewise. Tolerance: a few
    roundings of quantities of size W L.
    """
    fx = fx_frac * weight * min(lf, lr) / max(lh, 1e-9)
    fx = max(min(fx, 0.99 * weight * lr / max(lh, 1e-9)), -0.99 * weight * lf / max(lh, 1e-9))
    wf, wr = wheel_loads_scalar(weight, fx, lf, lr, lh, n)
    tol = 1e-12 * (weight + abs(fx)) * (lf + lr + lh)
    assert n * (wf + wr) == pytest.approx(weight, abs=tol)
    assert n * wr * (lf + lr) == pytest.approx(weight * lf + fx * lh, abs=tol)
    assert n * wf * (lf + lr) == pytest.approx(weight * lr - fx * lh, abs=tol)
    # the simulator's affine form is the same equations to round-off
    w0f, w0r = static_wheel_loads(weight, lf, lr, n)
    a = load_transfer_rate(lf, lr, lh, n)
    af, ar = transferred_wheel_loads_scalar(w0f, w0r, a, fx, -math.inf)
    assert af == pytest.approx(wf, abs=tol)
    assert ar == pytest.approx(wr, abs=tol)


def test_clamps_are_explicit():
    """A lifted front axle: 0 N by default, the given minimum where one is asked for."""
    lift = 2.0 * WEIGHT_N * LR / LH  # twice the force that unloads the front axle
    wf, wr = wheel_loads_scalar(WEIGHT_N, lift, LF, LR, LH, N)
    assert wf == 0.0
    assert wr > WEIGHT_N / N  # unclamped: more than the whole weight, the moment still balances
    assert wheel_loads_scalar(WEIGHT_N, lift, LF, LR, LH, N, min_load_n=2.5)[FRONT] == 2.5
    w0 = static_wheel_loads(WEIGHT_N, LF, LR, N)
    a = load_transfer_rate(LF, LR, LH, N)
    assert transferred_wheel_loads_scalar(*w0, a, lift, 2.5)[FRONT] == 2.5
    assert transferred_wheel_loads_scalar(*w0, a, -lift, 2.5)[REAR] == 2.5


def test_vectorized_face_equals_the_scalar_face():
    """Same operations in the same order: equal to the last bit, shape (..., 2)."""
    rng = np.random.default_rng(3)
    weight = rng.uniform(1e3, 2e4, 50)
    fx = rng.uniform(-2e4, 2e4, 50)
    loads = wheel_loads(weight, fx, LF, LR, LH, N, min_load_n=1.0)
    assert loads.shape == (50, 2)
    for i in range(50):
        expect = wheel_loads_scalar(float(weight[i]), float(fx[i]), LF, LR, LH, N, 1.0)
        assert tuple(loads[i].tolist()) == expect
    assert wheel_loads(WEIGHT_N, fx, LF, LR, LH, N).shape == (50, 2)  # broadcast
    assert wheel_loads(WEIGHT_N, 0.0, LF, LR, LH, N).shape == (2,)
    assert np.isnan(wheel_loads(np.nan, 0.0, LF, LR, LH, N)).all()
