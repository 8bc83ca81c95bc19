"""Tests of traversability: go/no-go, limits with load transfer, P(go), validation."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from terratrac.errors import InputError
from terratrac.models.brixius import mobility_number, traction_peak_scalar
from terratrac.models.coefficients import BIAS_PLY
from terratrac.models.envelope import best_mobility_number
from terratrac.robot import GRAVITY_MPS2, load_robot
from terratrac.simulation.comparison import validate_traversability
from terratrac.traversability import critical_rci_kpa, probability_go, traverse

ROBOT = load_robot("default")
G = GRAVITY_MPS2


def _bn(rci, load_kn):
    t = ROBOT.tire
    return mobility_number(
        rci, t.width_m, t.diameter_m, load_kn, t.section_height_m, t.deflection_m
    )


def _hand_loads_kn(slope_deg, mass_kg):
    """Eq. 12-13 by hand for the default geometry at a steady climb, F_x = m g sin(beta).

    L_f = L_r = 0.6 m, L_h = 0.4 m, two wheels per axle: W = (0.6 cos -+ 0.4 sin) m g / 2.4.
    """
    b = math.radians(slope_deg)
    mg = mass_kg * G
    return (
        (0.6 * math.cos(b) - 0.4 * math.sin(b)) * mg / 2.4 / 1000,
        (0.6 * math.cos(b) + 0.4 * math.sin(b)) * mg / 2.4 / 1000,
    )


def _no_transfer_limit_deg(rci, mass_kg):
    """tan(beta) = mu_p(Bn(m g cos(beta) / 4)): every wheel at the same load."""

    def f(b):
        w = mass_kg * G * math.cos(b) / 4 / 1000
        return traction_peak_scalar(_bn(rci, w))[0] - math.tan(b)

    return math.degrees(brentq(f, 0.0, 1.5))


def test_flat_firm_ground_is_go():
    r = traverse(ROBOT, "firm", 0.0)
    assert r.go
    assert r.margin == math.inf  # nothing required at rest on the flat
    r = traverse(ROBOT, 600.0, 0.0, speed_mps=1.0)
    assert r.go
    assert r.margin > 100  # only the drag (0.55 N) is required
    assert r.summary().keys() == {
        "go",
        "margin",
        "max_slope_deg",
        "max_accel_mps2",
        "max_decel_mps2",
        "best_payload_kg",
    }
    full = traverse(ROBOT, 600.0, 0.0).to_dict()
    assert full["load_kn"] == [pytest.approx(ROBOT.wheel_load_kn, rel=1e-15)] * 2  # at rest
    assert full["rci_kpa"] == 600.0


@pytest.mark.parametrize("slope_deg", [-20.0, 0.0, 12.0, 25.0])
def test_loads_and_mobility_numbers_by_hand(slope_deg):
    """Loads of eq. 12-13 and Bn of eq. 2 by hand.

    The default tire's factor is b d (1 + 5 delta/h) / (1 + 3 b/d) = 0.25 * 0.70 * 1.45 /
    (1 + 0.75/0.70) = 0.1225 m^2, so Bn = 0.1225 RCI / W[kN]. Tolerance: a few roundings.
    """
    r = traverse(ROBOT, 300.0, slope_deg, speed_mps=0.0)
    wf, wr = _hand_loads_kn(slope_deg, ROBOT.mass_kg)
    assert r.load_kn == pytest.approx((wf, wr), rel=1e-12)
    assert r.mobility_number == pytest.approx((0.1225 * 300.0 / wf, 0.1225 * 300.0 / wr), rel=1e-12)


@pytest.mark.parametrize("rci", [150.0, 200.0, 600.0, 2000.0])
@pytest.mark.parametrize("payload", [0.0, 300.0])
def test_steeper_than_atan_mu_p_is_no_go(rci, payload):
    """No wheel does better than the least-loaded (front) one, so tan(beta) <= mu_p(Bn_f)."""
    r = traverse(ROBOT, rci, 0.0, payload)
    wf, _ = _hand_loads_kn(r.max_slope_deg, ROBOT.mass_kg + payload)
    mu_front = traction_peak_scalar(_bn(rci, wf))[0]
    beyond = math.degrees(math.atan(mu_front)) + 0.5
    assert not traverse(ROBOT, rci, beyond, payload).go
    assert not traverse(ROBOT, rci, math.degrees(math.atan(BIAS_PLY.c1)) + 0.1, payload).go
    assert traverse(ROBOT, rci, r.max_slope_deg - 0.05, payload).go


@pytest.mark.parametrize("rci", [150.0, 200.0, 300.0, 600.0, 2000.0])
def test_max_slope_between_the_bounds(rci):
    """atan(mu_p(Bn_rear)) <= limit <= no-load-transfer bound (<= atan(mu_p(Bn_front))).

    Lower: every wheel has mu_p >= mu_p(Bn_rear) (the most loaded, lowest Bn),
    so the traction is >= mu_p(Bn_r) m g cos(beta). Upper: F_max(W) = mu_p(K/W) W
    is concave in W, so moving load between the axles can only lower the sum.
    """
    r = traverse(ROBOT, rci, 0.0)
    at = traverse(ROBOT, rci, r.max_slope_deg)
    wf, wr = _hand_loads_kn(r.max_slope_deg, ROBOT.mass_kg)
    lower = math.degrees(math.atan(traction_peak_scalar(_bn(rci, wr))[0]))
    upper = _no_transfer_limit_deg(rci, ROBOT.mass_kg)
    assert lower - 1e-9 <= r.max_slope_deg <= upper + 1e-9
    assert upper <= math.degrees(math.atan(traction_peak_scalar(_bn(rci, wf))[0]))
    # the limit is where available equals required (brentq, xtol 1e-9 deg)
    assert at.margin == pytest.approx(0.0, abs=1e-8)


def test_sandy_hand_check():
    """Sand, 20.68 deg: W_f = (0.6 cos - 0.4 sin) m g / 2.4, W_r likewise; sum of peaks."""
    r = traverse(ROBOT, "sandy", 0.0)
    b = math.radians(r.max_slope_deg)
    wf = (0.6 * math.cos(b) - 0.4 * math.sin(b)) * 1000 * G / 2.4 / 1000
    wr = (0.6 * math.cos(b) + 0.4 * math.sin(b)) * 1000 * G / 2.4 / 1000
    fx = 2 * (
        traction_peak_scalar(_bn(200, wf))[0] * wf + traction_peak_scalar(_bn(200, wr))[0] * wr
    )
    assert fx == pytest.approx(1000 * G * math.sin(b) / 1000, rel=1e-9)
    assert r.max_slope_deg == pytest.approx(20.68, abs=0.01)


def test_acceleration_and_braking():
    r = traverse(ROBOT, "sandy", 0.0)
    # fixed point: m a = 2 (F_f + F_r) with the loads of F_x = m a
    fx = ROBOT.mass_kg * r.max_accel_mps2
    wf = (0.6 * ROBOT.mass_kg * G - 0.4 * fx) / 2.4 / 1000
    wr = (0.6 * ROBOT.mass_kg * G + 0.4 * fx) / 2.4 / 1000
    cap = 2000 * (
        traction_peak_scalar(_bn(200, wf))[0] * wf + traction_peak_scalar(_bn(200, wr))[0] * wr
    )
    assert cap == pytest.approx(fx, rel=1e-9)
    # eq. 17 is symmetric, so braking mirrors the load transfer: same magnitude
    assert r.max_decel_mps2 == pytest.approx(r.max_accel_mps2, rel=1e-9)
    mu_static = traction_peak_scalar(10.0)[0]
    assert r.max_accel_mps2 < mu_static * G  # load transfer costs on sand
    assert math.isnan(traverse(ROBOT, 50.0, 0.0).max_decel_mps2)  # mu_p < 0: empty region
    # motor-limited: a weak motor caps the acceleration at wheels T / (r m)
    weak = ROBOT.with_overrides(max_wheel_torque_nm=100.0)
    assert traverse(weak, "grass", 0.0).max_accel_mps2 == pytest.approx(4 * 100 / 0.35 / 1000)


def test_best_payload_brings_the_wheel_load_to_the_best_bn():
    for rci in (600.0, 2000.0):
        r = traverse(ROBOT, rci, 0.0)
        w = (ROBOT.mass_kg + r.best_payload_kg) * G / 4 / 1000
        assert _bn(rci, w) == pytest.approx(best_mobility_number(), rel=1e-9)
    assert traverse(ROBOT, "sandy", 0.0).best_payload_kg == 0.0  # already too heavy


def test_payload_and_downhill():
    light = traverse(ROBOT, "firm", 25.0)
    heavy = traverse(ROBOT, "firm", 25.0, 500.0)
    assert heavy.max_slope_deg < light.max_slope_deg
    down = traverse(ROBOT, "firm", -20.0)
    assert down.go
    assert down.required_traction_n < 0
    assert not traverse(ROBOT, "sandy", -45.0).go  # cannot hold back


def test_bad_input():
    with pytest.raises(InputError, match="unknown uniform terrain"):
        traverse(ROBOT, "transition", 0.0)
    with pytest.raises(InputError, match="rci_kpa"):
        traverse(ROBOT, -5.0, 0.0)
    with pytest.raises(InputError, match="slope_deg"):
        traverse(ROBOT, "firm", 75.0)
    with pytest.raises(InputError, match="payload_kg"):
        traverse(ROBOT, "firm", 5.0, -1.0)
    with pytest.raises(InputError, match="rci_lo_kpa"):
        probability_go(ROBOT, 300.0, 200.0, 10.0)


def test_probability_go_centred_and_monotone():
    crit = critical_rci_kpa(ROBOT, 15.0)
    assert traverse(ROBOT, crit * 1.0001, 15.0).go
    assert not traverse(ROBOT, crit * 0.9999, 15.0).go
    assert probability_go(ROBOT, crit / 2, crit * 2, 15.0) == pytest.approx(0.5, abs=1e-9)
    p_slope = [probability_go(ROBOT, 150.0, 400.0, s) for s in np.linspace(5, 40, 15)]
    assert all(a >= b for a, b in itertools.pairwise(p_slope))
    assert p_slope[0] > 0.99
    assert p_slope[-1] < 0.01
    p_rci = [probability_go(ROBOT, lo, 2 * lo, 15.0) for lo in (80.0, 120.0, 160.0, 240.0)]
    assert all(a < b for a, b in itertools.pairwise(p_rci))
    r = traverse(ROBOT, "sandy", 15.0, rci_interval_kpa=(150.0, 300.0))
    assert r.summary()["probability_go"] == r.probability_go


def test_probability_go_is_the_integral_over_the_log_normal():
    """Monte Carlo over 20 000 seeded draws; 3 sigma of its binomial error is 0.011."""
    lo, hi, slope = 120.0, 320.0, 15.0
    p = probability_go(ROBOT, lo, hi, slope)
    rng = np.random.default_rng(7)
    mu = 0.5 * (math.log(lo) + math.log(hi))
    sigma = (math.log(hi) - math.log(lo)) / (2 * 1.959963984540054)
    crit = critical_rci_kpa(ROBOT, slope)
    draws = np.exp(rng.normal(mu, sigma, 20_000))
    mc = float(np.mean(draws >= crit))
    assert p == pytest.approx(mc, abs=3 * math.sqrt(p * (1 - p) / 20_000))
    # spot-check the indicator itself on a few draws
    for rci in draws[:5]:
        assert traverse(ROBOT, float(rci), slope).go == (rci >= crit)


@pytest.mark.slow
def test_small_validation_run_agrees():
    """Random cases: traverse's go/no-go against simulated climbs.

    With traction control (both axles at their own peak, which is what traverse
    assumes) every case agrees (200 of 200 in bench/control_bench.py). Velocity
    control splits the torque equally, so the axle that reaches its peak first
    spins and the robot stalls short of the limit: its misses are one-sided
    (predicted go, simulated no-go) and, over four 200-case draws, 1.5-3.5 % of
    the cases at up to 2.2 deg below the limit (soft sand with a heavy payload).
    """
    tc = validate_traversability(12, seed=11, controller="traction")
    assert tc.agreement == 1.0
    vc = validate_traversability(20, seed=11, controller="velocity")
    assert len(vc.cases) == 20
    assert len(vc.to_pandas()) == 20
    assert vc.agreement >= 0.9
    for miss in vc.disagreements:
        assert miss.predicted_go
        assert not miss.simulated_go
        assert -2.5 < miss.distance_deg < 0.0
