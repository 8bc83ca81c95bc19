"""Tests of the traction controller (slip limiter at the estimated S_p) and the comparison.

Runs are short presets (8-35 s of simulated time, 0.1-0.6 s of wall time each);
results are deterministic (fixed-step integrator, seeded sensor noise).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import (
    traction_peak,
    traction_peak_scalar,
)
from terratrac.robot import load_robot
from terratrac.simulation import PISpeedController, load_scenario, simulate
from terratrac.simulation.comparison import (
    ClimbTest,
    ControllerComparison,
    climb,
    compare_controllers,
    run,
    run_metrics,
    time_to_target_s,
)
from terratrac.simulation.traction_control import (
    TractionControlConfig,
    TractionController,
    fallback_slip_peak,
)
from terratrac.traversability import traverse


@pytest.fixture(scope="module")
def comparison() -> ControllerComparison:
    return compare_controllers(measure_climb=False)


def test_fallback_slip_is_below_every_mobile_peak():
    s0 = fallback_slip_peak()
    # mu_p = 0 at the Bn whose S_p is the fallback; S_p grows with Bn above it
    bn = np.geomspace(1.0, 1e4, 2001)
    mu, sp = zip(*(traction_peak_scalar(float(b)) for b in bn), strict=True)
    mobile = np.asarray(mu) > 0
    assert np.all(np.asarray(sp)[mobile] >= s0 - 1e-9)
    assert 0.3 < s0 < 0.35


def test_front_sensors_reproduce_the_simulated_log():
    """The controller measures what simulate() logs for the front-left wheel."""
    scenario = load_scenario("sandy_launch", duration_s=3.0)
    ctl = TractionController.for_scenario(scenario)
    seen = []

    class Spy:
        def reset(self):
            ctl_sensors.reset()

        def read(self, state):
            m = ctl_sensors.read(state)
            seen.append((m.slip[FRONT], m.sinkage_m[FRONT]))
            return m

    ctl_sensors = ctl.sensors
    ctl.sensors = Spy()
    result = simulate(scenario, controller=ctl)
    slip, z = np.array(seen).T
    np.testing.assert_allclose(slip, result.slip, rtol=0, atol=1e-12)
    np.testing.assert_allclose(z, result.sinkage_m, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("limit_nm", [900.0, 250.0])
def test_never_exceeds_the_motor_limit(limit_nm):
    robot = load_robot("default").with_overrides(max_wheel_torque_nm=limit_nm)
    for name in ("sandy_launch", "grass_to_sand"):
        scenario = replace(load_scenario(name), robot=robot)
        tr = run(scenario, "traction").trajectory
        assert np.all(np.isfinite(tr.torque_nm[:, FRONT]))
        assert np.max(np.abs(tr.torque_nm[:, FRONT])) <= limit_nm
        assert np.max(np.abs(tr.torque_nm[:, REAR])) <= limit_nm


@pytest.mark.parametrize("name", ["grass", "firm"])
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
    np.testing.assert_array_equal(
        tc.trajectory.torque_nm[:, FRONT], vc.trajectory.torque_nm[:, FRONT]
    )


def test_wraps_the_speed_law_of_the_pi_controller():
    robot = load_robot("default")
    pi = PISpeedController(robot, kp_n_per_mps=3000.0, ki_n_per_m=1500.0)
    tc = TractionController(pi)
    scenario = load_scenario("grass", duration_s=6.0)
    a = simulate(scenario, controller=pi).trajectory
    b = simulate(scenario, controller=tc).trajectory
    np.testing.assert_array_equal(a.torque_nm[:, FRONT], b.torque_nm[:, FRONT])


def test_holds_slip_near_the_peak_on_sand_where_velocity_control_spins(comparison):
    """sandy_launch: while the ground limits the robot the axles sit just below S_p.

    The reference is 0.95 S_p_est and the estimate of S_p is within a few per cent
    of the truth, so while the limiter binds (after the first 0.2 s from rest,
    where slip is undefined and the first sample spins the wheels) the median
    slip of each axle lies in [0.80, 1.02] S_p and the force is within 5 % of
    the peak mu_p W (the friction-slip curve is flat near its peak). Velocity
    control spins both axles (slip > 0.9) for more than a second.
    """
    scenario = load_scenario("sandy_launch")
    ctl = TractionController.for_scenario(scenario, record=True)
    tr = simulate(scenario, controller=ctl).trajectory
    demand = np.array([h.demand_nm for h in ctl.history])
    limited = (
        (demand > tr.torque_nm[:, FRONT] + 1.0)
        & (demand > tr.torque_nm[:, REAR] + 1.0)
        & (tr.time_s > 1.2)
    )
    assert np.count_nonzero(limited) > 30
    coeff = scenario.robot.tire.coefficients
    axles = (
        (
            tr.slip[:, FRONT],
            tr.mobility_number[:, FRONT],
            tr.force_n[:, FRONT],
            tr.load_kn[:, FRONT],
        ),
        (tr.slip[:, REAR], tr.mobility_number[:, REAR], tr.force_n[:, REAR], tr.load_kn[:, REAR]),
    )
    for slip, bn, force, load in axles:
        peak = traction_peak(bn[limited], coeff)
        ratio = slip[limited] / np.asarray(peak.slip_peak)
        assert 0.80 < np.median(ratio) < 1.02
        assert np.percentile(ratio, 95) < 1.05
        efficiency = force[limited] / (np.asarray(peak.mu_peak) * load[limited] * 1000.0)
        assert np.median(efficiency) > 0.95
    v = comparison.get("sandy_launch", "velocity")
    assert v.slip_above_0_9_s > 1.0
    climb_v = comparison.get("sandy_climb", "velocity")
    climb_t = comparison.get("sandy_climb", "traction")
    assert climb_v.slip_above_0_9_s > 10.0
    assert climb_t.slip_above_0_9_s == 0.0
    assert climb_t.distance_m > 25.0 > climb_v.distance_m


def test_traction_beats_velocity_where_velocity_saturates(comparison):
    for name in comparison.scenarios:
        if comparison.get(name, "velocity").saturated:
            assert comparison.traction_beats_velocity(name), name
    launch_v = comparison.get("sandy_launch", "velocity")
    launch_t = comparison.get("sandy_launch", "traction")
    # 3 m/s at the 3.44 m/s^2 the sand allows takes 0.87 s; with the 5 % band, less
    limit = traverse(load_robot("default"), "sandy", 0.0).max_accel_mps2
    assert launch_t.time_to_target_s < 1.25 * 2.85 / limit
    assert launch_t.slip_above_0_9_s <= 0.05  # the first samples from rest only
    assert launch_v.max_overshoot_mps > 1.0 > launch_t.max_overshoot_mps


def test_climbs_close_to_the_physical_limit():
    """At 98 % of the limit from mu_p and load transfer traction control still climbs."""
    robot = load_robot("default")
    test = ClimbTest()
    limit = traverse(robot, test.rci_kpa, 0.0, speed_mps=test.speed_mps).max_slope_deg
    assert climb(robot, 0.98 * limit, "traction", test).success
    assert not climb(robot, 0.98 * limit, "velocity", test).success
    beyond = climb(robot, limit + 0.5, "traction", test)
    assert not beyond.success


def test_sensor_noise_mode_and_config():
    scenario = load_scenario("sandy_launch", duration_s=4.0, noise_mode="sensor")
    ctl = TractionController.for_scenario(scenario, TractionControlConfig(margin=0.1), record=True)
    tr = simulate(scenario, controller=ctl).trajectory
    assert np.all(np.isfinite(tr.body_speed_mps))
    assert abs(tr.body_speed_mps[-1] - 3.0) < 0.15
    assert len(ctl.history) == len(tr.time_s)
    late = [h for h in ctl.history if h.time_s > 2.0]
    assert all(math.isfinite(h.slip_peak[FRONT]) for h in late)
    with pytest.raises(ValueError, match="margin"):
        TractionControlConfig(margin=0.7)


def test_time_to_target_definition():
    t = np.arange(6.0)
    v = np.array([0.0, 0.9, 1.0, 0.9, 0.97, 1.01])
    assert time_to_target_s(t, v, 1.0, 0.0) == 4.0
    assert time_to_target_s(t, v, 1.0, 4.5) == 0.0
    assert time_to_target_s(t, np.array([0, 1, 1, 1, 1, 0.5]), 1.0, 0.0) == math.inf
