"""Tests of what both single-wheel routes do around their own fold (estimation/gates.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation_helpers import ROBOT
from terratrac.estimation import OnlineEstimator, gates, output_stage, sinkage_step, torque_step
from terratrac.estimation.output_stage import (
    BRAKING,
    GAP_RESET,
    INPUT_NONFINITE,
    LOAD_INVALID,
    OK,
    SINKAGE_BELOW_NOISE,
    SLIP_OUT_OF_RANGE,
    STANDSTILL,
    STUCK_SENSOR,
    TIME_INVALID,
    TIME_NOT_INCREASING,
    WARMING_UP,
)

PAR = OnlineEstimator(ROBOT)._settings
"""A settings record of the defaults: its shared slots are what every route reads here."""


def fresh_state() -> np.ndarray:
    state = np.full(gates.N_SHARED_STATE, 123.0)
    gates.start_shared(state)
    return state


def test_every_route_record_starts_with_the_shared_slots() -> None:
    assert sinkage_step.A_THETA == gates.N_SHARED_STATE
    assert torque_step.THETA == gates.N_SHARED_STATE


def test_time_in_order_is_kept_and_the_first_sample_does_not_reset() -> None:
    state = fresh_state()
    assert gates.check_time(state, PAR, 10.0) == (OK, False)
    assert state[gates.T_LAST] == 10.0


@pytest.mark.parametrize(("t", "code"), [(math.nan, TIME_INVALID), (9.0, TIME_NOT_INCREASING)])
def test_a_time_out_of_order_is_refused_and_the_last_time_kept(t: float, code: int) -> None:
    state = fresh_state()
    gates.check_time(state, PAR, 10.0)
    assert gates.check_time(state, PAR, t) == (code, False)
    assert state[gates.T_LAST] == 10.0


def test_a_gap_longer_than_gap_reset_s_resets() -> None:
    state = fresh_state()
    gates.check_time(state, PAR, 10.0)
    assert gates.check_time(state, PAR, 10.0 + 0.9 * PAR[output_stage.GAP_RESET_S]) == (OK, False)
    t = 10.0 + 0.9 * PAR[output_stage.GAP_RESET_S] + 1.1 * PAR[output_stage.GAP_RESET_S]
    assert gates.check_time(state, PAR, t) == (OK, True)


def test_slip_from_the_speeds_is_eq_1_with_the_speed_noise_over_the_larger_speed() -> None:
    r = ROBOT.radius_m
    v, om = 1.0, 1.25 / r  # the rim at 1.25 m/s: S = 1 - v / (r omega) = 0.2 (eq. 1)
    s, sig_s, denom, reading, readable = gates.slip_reading(PAR, 0, v, om, math.nan)
    assert s == pytest.approx(0.2, rel=1e-12)
    assert denom == pytest.approx(1.25, rel=1e-12)
    assert sig_s == pytest.approx(PAR[output_stage.SPEED_NOISE] / 1.25, rel=1e-12)
    assert reading == pytest.approx(0.25, rel=1e-12)  # r omega - V
    assert readable


def test_a_measured_slip_is_taken_as_it_is_with_the_configured_noise() -> None:
    s, sig_s, denom, reading, readable = gates.slip_reading(
        PAR, output_stage.SLIP_GIVEN, math.nan, math.nan, 0.3
    )
    assert (s, sig_s, reading, readable) == (0.3, PAR[output_stage.SLIP_NOISE], 0.3, True)
    assert math.isnan(denom)


def test_a_speed_that_cannot_be_read_makes_the_sample_unreadable() -> None:
    assert not gates.slip_reading(PAR, 0, math.nan, 3.0, math.nan)[4]


def test_a_measured_load_is_used_where_valid_else_the_static_load_flagged() -> None:
    given = output_stage.LOAD_GIVEN
    assert gates.wheel_load(PAR, given, 3.0) == (3.0, True)
    assert gates.wheel_load(PAR, given, -1.0) == (ROBOT.wheel_load_kn, False)
    assert gates.wheel_load(PAR, 0, 3.0) == (ROBOT.wheel_load_kn, True)


def test_a_channel_repeating_stuck_samples_times_is_stuck_and_nan_never_is() -> None:
    state = fresh_state()
    n = int(PAR[output_stage.STUCK_SAMPLES])
    flags = [gates.stuck_sensor(state, PAR, 1.0, float(k), math.nan) for k in range(n + 1)]
    assert flags == [False] * n + [True]  # the first reading starts the run
    state = fresh_state()
    assert not any(gates.stuck_sensor(state, PAR, math.nan, 1.0 * k, 2.0 * k) for k in range(3 * n))


# (finite, slip, braking, own, load_ok, stuck) each failing one gate, in the gates' order
FAILS = [
    ((False, 0.1, False, OK, True, True), INPUT_NONFINITE),
    ((True, 1.5, True, OK, True, True), SLIP_OUT_OF_RANGE),
    ((True, 0.1, True, SINKAGE_BELOW_NOISE, False, True), BRAKING),
    ((True, 0.1, False, SINKAGE_BELOW_NOISE, False, True), SINKAGE_BELOW_NOISE),
    ((True, 0.1, False, OK, False, True), LOAD_INVALID),
    ((True, 0.1, False, OK, True, True), STUCK_SENSOR),
    ((True, 0.1, False, OK, True, False), OK),
]


@pytest.mark.parametrize(("inputs", "code"), FAILS)
def test_the_first_failing_gate_names_the_sample(inputs: tuple, code: int) -> None:
    finite, s, braking, own, load_ok, stuck = inputs
    assert gates.gate(PAR, OK, finite, s, 0.01, 1.0, braking, own, load_ok, stuck) == code


def test_a_fault_found_before_the_gates_is_kept() -> None:
    assert gates.gate(PAR, TIME_INVALID, False, 9.0, 0.01, 1.0, True, OK, False, True) == (
        TIME_INVALID
    )


def test_an_undefined_slip_at_standstill_is_standstill_and_above_it_out_of_range() -> None:
    slow = 0.5 * PAR[output_stage.STANDSTILL_SPEED]
    assert gates.gate(PAR, OK, True, math.nan, 0.01, slow, False, OK, True, False) == STANDSTILL
    fast = 2.0 * PAR[output_stage.STANDSTILL_SPEED]
    assert gates.gate(PAR, OK, True, math.nan, 0.01, fast, False, OK, True, False) == (
        SLIP_OUT_OF_RANGE
    )


def test_a_slip_below_minus_gate_sigma_of_its_noise_is_braking() -> None:
    sig = 0.01
    s = -1.01 * PAR[output_stage.GATE_SIGMA] * sig
    assert gates.gate(PAR, OK, True, s, sig, 1.0, False, OK, True, False) == BRAKING
    s = -0.99 * PAR[output_stage.GATE_SIGMA] * sig
    assert gates.gate(PAR, OK, True, s, sig, 1.0, False, OK, True, False) == OK


def test_settle_reports_a_restart_then_the_warm_up() -> None:
    warm = PAR[output_stage.WARMUP]
    assert gates.settle(PAR, OK, True, warm, 5.0) == (GAP_RESET, True)
    assert gates.settle(PAR, OK, False, warm - 1.0, 5.0) == (WARMING_UP, False)
    assert gates.settle(PAR, OK, False, warm, math.nan) == (WARMING_UP, False)
    assert gates.settle(PAR, BRAKING, True, warm, 5.0) == (BRAKING, True)
