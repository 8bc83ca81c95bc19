"""The fast ROS2 integrator against scipy's Radau on the same right-hand side."""

from __future__ import annotations

import numpy as np
import pytest

from terratrac.models.axle import AXLE_NAMES, AXLES, REAR
from terratrac.robot import load_robot
from terratrac.simulation.dynamics import (
    LongitudinalModel,
    PISpeedController,
    SpeedProfile,
    integrate,
)
from terratrac.terrain import TerrainProfile, TerrainSegment

pytestmark = pytest.mark.slow  # a tight-tolerance Radau run (~15 s on 2 cores)

ROBOT = load_robot("default")
# Everything that makes the problem hard, in 10 s: start from rest (stiff slip ODE),
# an RCI change under each axle in turn, a 12 deg climb (a jump in load and force), a
# speed-up and a slow-down (feedforward torque steps), and the PI loop reacting.
TERRAIN = TerrainProfile(
    (
        TerrainSegment(0.0, 600.0, 0.0),
        TerrainSegment(2.0, 200.0, 0.0),
        TerrainSegment(4.0, 200.0, 12.0),
        TerrainSegment(8.0, 200.0, 0.0),
    )
)
PROFILE = SpeedProfile((0.0, 2.0, 6.0, 7.0, 8.5, 9.5), (0.0, 1.2, 1.2, 1.8, 1.8, 1.0))
DURATION_S = 10.0
# The start from rest is a boundary layer (wheel spin-up with a time constant of
# ~J v0 / (r^2 W dmu/dS), well below 1 ms) that the fixed-step method damps (it is
# L-stable) but does not resolve in shape; it has decayed well before 0.5 s.
COMPARE_FROM_S = 0.5
# Required agreement: 0.5 % of the run's largest speed and slip.
TOLERANCE = 0.005


@pytest.fixture(scope="module")
def runs():
    model = LongitudinalModel(ROBOT, TERRAIN)
    fast = integrate(model, PISpeedController(ROBOT), PROFILE, duration_s=DURATION_S)
    ref = integrate(
        model,
        PISpeedController(ROBOT),
        PROFILE,
        duration_s=DURATION_S,
        method="radau",
        rtol=1e-9,
        atol=1e-10,
    )
    return fast, ref


def test_body_speed_agrees_with_radau_within_half_a_percent(runs):
    fast, ref = runs
    w = ref.time_s >= COMPARE_FROM_S
    err = np.max(np.abs(fast.body_speed_mps[w] - ref.body_speed_mps[w]))
    assert err <= TOLERANCE * np.max(np.abs(ref.body_speed_mps))


@pytest.mark.parametrize("axle", AXLES, ids=AXLE_NAMES)
def test_slip_agrees_with_radau_within_half_a_percent(runs, axle):
    fast, ref = runs
    w = ref.time_s >= COMPARE_FROM_S
    s_fast = fast.slip[w, axle]
    s_ref = ref.slip[w, axle]
    assert np.max(np.abs(s_ref)) > 0.1  # the run does excite slip
    assert np.max(np.abs(s_fast - s_ref)) <= TOLERANCE * np.max(np.abs(s_ref))


def test_wheel_speed_and_load_agree_with_radau(runs):
    fast, ref = runs
    w = ref.time_s >= COMPARE_FROM_S
    np.testing.assert_allclose(
        fast.wheel_speed_radps[:, REAR][w],
        ref.wheel_speed_radps[:, REAR][w],
        rtol=0,
        atol=0.005 * 6.0,
    )
    np.testing.assert_allclose(fast.load_kn[:, REAR][w], ref.load_kn[:, REAR][w], rtol=0.005)
