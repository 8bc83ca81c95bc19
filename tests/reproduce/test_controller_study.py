"""The controller study: run metrics and velocity against traction control on the presets.

Runs are short presets (8-35 s of simulated time, 0.05-0.6 s of wall time each);
results are deterministic (error-controlled integrator with a fixed sample grid,
seeded sensor noise).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from terratrac.reproduce.controller_study import (
    ControllerComparison,
    compare_controllers,
    run_metrics,
    time_to_target_s,
)
from terratrac.robot import load_robot
from terratrac.simulation import load_scenario, simulate
from terratrac.simulation.climb import ClimbTest, climb
from terratrac.simulation.controllers import run


@pytest.fixture(scope="module")
def comparison() -> ControllerComparison:
    return compare_controllers(measure_climb=False)


@pytest.mark.parametrize("name", ["grass", "firm", "sandy"])
def test_no_worse_where_velocity_control_does_not_saturate(name):
    """Where the ground takes every torque asked, the limiter never binds: same run."""
    scenario = load_scenario(name)
    vc = run(scenario, "velocity")
    tc = run(scenario, "traction")
    mv = run_metrics(vc, "velocity")
    mt = run_metrics(tc, "traction")
    assert not mv.saturated
    assert mt.time_to_target_s <= mv.time_to_target_s
    assert mt.distance_m >= mv.distance_m - 1e-9
    # identical torques: the wrapped speed law is PISpeedController's, bit for bit
    np.testing.assert_array_equal(tc.trajectory.torque_nm, vc.trajectory.torque_nm)


def test_traction_beats_velocity_where_velocity_saturates(comparison):
    """Measured on the corrected simulator (physical form, drive envelope).

    With the drive's power limit (6 kW) the velocity controller can no longer
    spin its wheels without bound: past the peak it creeps with the wheels
    slipping at up to 0.87-0.99, so it reaches less far and pays in motor
    energy per metre. sandy_climb (19 deg, 92 % of the 20.7 deg limit): traction
    control climbs at 1 m/s, velocity control stalls at 0.63 m/s with the front
    axle at slip 0.87 and spends three times the energy per metre.
    """
    for name in comparison.scenarios:
        if comparison.get(name, "velocity").saturated:
            assert comparison.traction_beats_velocity(name), name
    for name in ("sandy_climb", "sandy_launch"):
        v = comparison.get(name, "velocity")
        t = comparison.get(name, "traction")
        assert t.distance_m > v.distance_m or (v.immobilised and not t.immobilised), name
        assert t.energy_per_m_j < v.energy_per_m_j, name
        assert not t.immobilised, name
    climb_v = comparison.get("sandy_climb", "velocity")
    climb_t = comparison.get("sandy_climb", "traction")
    assert climb_t.distance_m > 1.3 * climb_v.distance_m
    assert climb_t.energy_per_m_j < 0.5 * climb_v.energy_per_m_j
    assert climb_v.time_to_target_s == math.inf > climb_t.time_to_target_s
    launch_v = comparison.get("sandy_launch", "velocity")
    launch_t = comparison.get("sandy_launch", "traction")
    assert launch_t.time_to_target_s < launch_v.time_to_target_s
    assert launch_t.slip_above_0_9_s <= 0.05  # the first samples from rest only
    # energies a motor could deliver: no wheel above the drive's power limit
    robot = load_robot("default")
    for r in comparison.runs:
        assert r.max_power_w <= robot.max_wheel_power_w * (1 + 1e-9), (r.scenario, r.controller)
        assert r.max_torque_nm <= robot.max_wheel_torque_nm


def test_an_immobilised_run_is_reported_and_not_integrated_on():
    """Beyond the limit (21 deg against 20.7) velocity control digs in and stalls.

    Its trajectory ends at the stall (fewer samples than the run asks) and the
    metrics say so: immobilised, never at the target; traction control on the
    same slope holds its slip below the spin threshold (it cannot climb either).
    """
    robot = load_robot("default")
    test = ClimbTest()
    scenario = test.scenario(robot, 21.0)
    res = run(scenario, "velocity")
    m = run_metrics(res, "velocity")
    assert m.immobilised
    assert m.immobilised_s is not None
    samples = round(scenario.duration_s * scenario.sample_hz) + 1
    assert len(res.trajectory.time_s) < samples
    assert res.trajectory.time_s[-1] == pytest.approx(m.immobilised_s)
    assert m.time_to_target_s == math.inf
    assert m.distance_m < test.top_m
    t = run_metrics(run(scenario, "traction"), "traction")
    assert t.slip_above_0_9_s == 0.0
    assert not climb(robot, 21.0, "traction", test).success


def test_time_to_target_definition():
    t = np.arange(6.0)
    v = np.array([0.0, 0.9, 1.0, 0.9, 0.97, 1.01])
    assert time_to_target_s(t, v, 1.0, 0.0) == 4.0
    assert time_to_target_s(t, v, 1.0, 4.5) == 0.0
    assert time_to_target_s(t, np.array([0, 1, 1, 1, 1, 0.5]), 1.0, 0.0) == math.inf


def test_open_loop_runs_are_not_scored():
    scenario = load_scenario("sandy_launch", duration_s=1.0)
    from terratrac.simulation.control import TorqueProfile

    open_loop = replace(scenario, speed_profile=None, torque_profile=TorqueProfile((0.0,), (0.0,)))
    with pytest.raises(ValueError, match="open loop"):
        run_metrics(simulate(open_loop), "velocity")


def test_probe_cost_is_energy_and_time_past_slip_half_not_distance():
    from terratrac.reproduce.controller_study import probe_cost
    from terratrac.simulation.probe import ProbeConfig

    probe = ProbeConfig(depth=0.6)
    cost = probe_cost("sandy", probe)
    # at 5 s (2.5 s), 15 s (ended at 17 s by the speed-up) and 25 s (cut at 26 s)
    assert cost.probes == 3
    assert cost.probe_s == pytest.approx(2.5 + 2.0 + 1.0, abs=0.02)
    # above slip 0.5: the first probe's 0.5 s hold and at least the last 0.5 s of its
    # 2 s ramp to 0.6 (from a cruise slip >= 0.2); never beyond the probes themselves
    assert cost.traction_slip_above_0_5_s == 0.0
    assert 1.0 <= cost.probe_slip_above_0_5_s <= cost.probe_s
    assert cost.probe_energy_j > cost.traction_energy_j
    assert cost.energy_per_probe_j == pytest.approx(
        (cost.probe_energy_j - cost.traction_energy_j) / 3
    )
    assert cost.probe_distance_m == pytest.approx(cost.traction_distance_m, rel=1e-3)
    assert cost.probe_max_speed_error_mps < 0.05
