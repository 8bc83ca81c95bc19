"""Tests of the drive's torque-speed envelope and torque constant (models/motor.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from terratrac.models.motor import (
    FADE_FRACTION,
    limited_torque_nm,
    limited_torque_scalar,
    motor_current_a,
    torque_limit_nm,
    wheel_torque_from_current_nm,
)

PEAK, POWER, TOP = 900.0, 6000.0, 30.0
speeds = st.floats(-1.2 * TOP, 1.2 * TOP, allow_nan=False)
commands = st.floats(-2000.0, 2000.0, allow_nan=False)


def test_peak_torque_below_the_base_speed() -> None:
    base = POWER / PEAK
    assert torque_limit_nm(0.5 * base, PEAK, POWER, TOP) == PEAK


def test_constant_power_above_the_base_speed() -> None:
    w = np.linspace(POWER / PEAK, (1.0 - FADE_FRACTION) * TOP, 50)
    np.testing.assert_allclose(torque_limit_nm(w, PEAK, POWER, TOP) * w, POWER, rtol=1e-12)


@given(speeds, commands)
def test_delivered_power_never_exceeds_the_limit(w: float, t: float) -> None:
    delivered, _ = limited_torque_scalar(t, w, PEAK, POWER, TOP)
    assert abs(delivered * w) <= POWER * (1 + 1e-12)
    assert abs(delivered) <= PEAK


def test_no_motoring_torque_at_or_above_top_speed() -> None:
    assert limited_torque_scalar(500.0, TOP, PEAK, POWER, TOP)[0] == 0.0
    assert limited_torque_scalar(-500.0, -1.1 * TOP, PEAK, POWER, TOP)[0] == 0.0


def test_braking_torque_is_not_faded_at_top_speed() -> None:
    t, _ = limited_torque_scalar(-500.0, 1.1 * TOP, PEAK, POWER, TOP)
    assert t == pytest.approx(-POWER / (1.1 * TOP), rel=1e-12)


@given(speeds, commands)
def test_scalar_and_vectorized_agree(w: float, t: float) -> None:
    scalar, _ = limited_torque_scalar(t, w, PEAK, POWER, TOP)
    assert scalar == pytest.approx(float(limited_torque_nm(t, w, PEAK, POWER, TOP)), abs=1e-9)


@given(st.floats(0.1, 1.15 * TOP), st.sampled_from([2000.0, -2000.0]))
def test_slope_matches_a_central_difference(w: float, t: float) -> None:
    # Away from the kinks (base speed, fade start, top speed) the envelope is smooth:
    # a central difference with step h has error ~ h^2 |T'''| / 6 < 1e-6 N m s/rad.
    h = 1e-5
    kinks = (POWER / PEAK, (1 - FADE_FRACTION) * TOP, TOP)
    if any(abs(w - k) < 10 * h for k in kinks):
        return
    _, slope = limited_torque_scalar(t, w, PEAK, POWER, TOP)
    hi, _ = limited_torque_scalar(t, w + h, PEAK, POWER, TOP)
    lo, _ = limited_torque_scalar(t, w - h, PEAK, POWER, TOP)
    assert slope == pytest.approx((hi - lo) / (2 * h), abs=1e-4)


def test_nan_speed_gives_nan() -> None:
    assert math.isnan(float(torque_limit_nm(math.nan, PEAK, POWER, TOP)))


# ------------------------------------------------------------- torque constant

KT, GEAR = 0.5, 12.0  # the default robot's motor: 6 N m/A at the wheel


def test_default_motor_gives_the_peak_torque_at_150_a() -> None:
    # 900 N m / (0.5 N m/A * 12) = 150 A, by hand
    assert motor_current_a(900.0, KT, GEAR) == pytest.approx(150.0, rel=1e-15)
    assert wheel_torque_from_current_nm(150.0, KT, GEAR) == pytest.approx(900.0, rel=1e-15)


@given(st.floats(-5000.0, 5000.0, allow_nan=False), st.floats(0.01, 5.0), st.floats(1.0, 100.0))
def test_current_and_torque_round_trip(torque: float, kt: float, gear: float) -> None:
    # the same k_t G both ways, then two roundings (the quotient, the product) of at
    # most 2^-53 relative each: 2.2e-16 < 1e-15; where the quotient falls below the
    # normal range (|T| / (k_t G) < 2.2e-308) it is subnormal and keeps fewer digits
    back = wheel_torque_from_current_nm(motor_current_a(torque, kt, gear), kt, gear)
    assert back == pytest.approx(torque, rel=1e-15, abs=1e-290)


def test_torque_scales_with_the_gear_ratio() -> None:
    # a gearbox of G multiplies the motor's torque k_t I by G at the wheel
    currents = np.array([-20.0, 0.0, 7.5, 150.0])
    np.testing.assert_allclose(
        wheel_torque_from_current_nm(currents, KT, GEAR),
        GEAR * wheel_torque_from_current_nm(currents, KT, 1.0),
        rtol=1e-15,
    )


def test_nan_is_kept_and_a_bad_constant_gives_nan() -> None:
    out = motor_current_a(np.array([np.nan, 60.0]), KT, GEAR)
    assert np.isnan(out[0])
    assert out[1] == pytest.approx(10.0)
    assert math.isnan(wheel_torque_from_current_nm(1.0, 0.0, GEAR))
    assert math.isnan(motor_current_a(1.0, KT, -1.0))
