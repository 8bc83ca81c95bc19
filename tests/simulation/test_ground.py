"""Truths beyond the estimator's model: the ground's sinkage law (simulation/ground.py)."""

from __future__ import annotations

import numpy as np
import pytest

from terratrac.errors import ConfigError
from terratrac.models.bekker import BekkerSoil, wheel_forces
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.robot import load_robot
from terratrac.simulation.ground import REFERENCE_SLIP, BekkerGround, GroundModel

TIRE = load_robot("default").tire
GEOMETRY = (TIRE.width_m, TIRE.diameter_m, TIRE.section_height_m, TIRE.deflection_m)
SLIP = np.array([0.0, 0.01, 0.05, 0.1, 0.3, -0.2])


def test_default_ground_is_eq8_bit_for_bit():
    z = GroundModel().sinkage_m(200.0, SLIP, 2.45, TIRE)
    np.testing.assert_array_equal(z, willoughby_sinkage(200.0, np.abs(SLIP), 2.45, *GEOMETRY))
    assert GroundModel().is_willoughby


def test_static_sinkage_is_there_at_zero_slip_and_adds_everywhere():
    ground = GroundModel(static_sinkage_m=0.004)
    z = ground.sinkage_m(200.0, SLIP, 2.45, TIRE)
    assert z[0] == 0.004
    np.testing.assert_allclose(z - 0.004, GroundModel().sinkage_m(200.0, SLIP, 2.45, TIRE))
    assert not ground.is_willoughby


@pytest.mark.parametrize("exponent", [0.2, 0.5, 1.0])
def test_other_slip_exponents_scale_as_a_power_and_meet_eq8_at_the_reference_slip(exponent):
    ground = GroundModel(sinkage_exponent=exponent)
    z = ground.sinkage_m(200.0, np.array([REFERENCE_SLIP, 0.4]), 2.45, TIRE)
    assert z[0] == pytest.approx(float(willoughby_sinkage(200.0, REFERENCE_SLIP, 2.45, *GEOMETRY)))
    assert z[1] / z[0] == pytest.approx((0.4 / REFERENCE_SLIP) ** exponent, rel=1e-12)


def test_ground_parameters_are_checked():
    from terratrac.errors import ConfigError

    with pytest.raises(ConfigError, match="sinkage_exponent"):
        GroundModel(sinkage_exponent=0.0)
    with pytest.raises(ConfigError, match="static_sinkage_m"):
        GroundModel(static_sinkage_m=-0.001)


def test_rear_wheel_in_the_ruts_sinks_sqrt_n_deeper():
    # eq. 8: z grows with sqrt(N); the front wheels always meet fresh soil
    ground = GroundModel(rear_passes=2.0)
    front = ground.sinkage_m(200.0, SLIP, 2.45, TIRE)
    rear = ground.sinkage_m(200.0, SLIP, 2.45, TIRE, rear=True)
    np.testing.assert_array_equal(front, GroundModel().sinkage_m(200.0, SLIP, 2.45, TIRE))
    np.testing.assert_allclose(rear[1:], np.sqrt(2.0) * front[1:], rtol=1e-12)


def test_a_scenario_can_log_the_rear_wheel():
    from dataclasses import replace

    from terratrac.models.axle import REAR
    from terratrac.simulation.scenario import load_scenario, simulate

    sc = replace(
        load_scenario("sandy", duration_s=3.0),
        measured_axle="rear",
        ground=GroundModel(rear_passes=2.0),
    )
    run = simulate(sc)
    np.testing.assert_array_equal(run.wheel_load_kn, run.trajectory.load_kn[:, REAR])
    expect = GroundModel(rear_passes=2.0).sinkage_m(
        run.true_rci_kpa, run.true_slip, run.wheel_load_kn, TIRE, rear=True
    )
    np.testing.assert_array_equal(run.true_sinkage_m, expect)


# -- the Bekker-Wong traction law of [ground.traction] ------------------------------------

ROBOT = load_robot("default")
DING = BekkerSoil(1.10, 15.6, 2407.4, 0.25, 31.9, 0.011, name="Ding")
DING_WHEEL = BekkerGround(DING, 0.15735, 0.165, 0.080)


def test_the_default_ground_has_no_traction_table():
    assert GroundModel().table_for(ROBOT) is None


def test_a_traction_law_is_not_eq8():
    assert not GroundModel(traction=DING_WHEEL).is_willoughby


def test_the_traction_table_is_built_once_per_law_and_robot():
    ground = GroundModel(traction=DING_WHEEL)
    assert ground.table_for(ROBOT) is GroundModel(traction=DING_WHEEL).table_for(ROBOT)


def test_the_table_maps_the_robots_static_load_onto_the_wheels_load():
    table = DING_WHEEL.table(ROBOT)
    exact = wheel_forces(0.2, DING_WHEEL.load_kn, DING_WHEEL.radius_m, DING_WHEEL.width_m, DING)
    assert table.sinkage_of(0.2, 1000.0 * ROBOT.wheel_load_kn) == pytest.approx(
        exact.sinkage_m * ROBOT.radius_m / DING_WHEEL.radius_m, rel=1e-3
    )


def test_the_robots_own_wheel_is_its_tire_as_a_rigid_wheel_at_its_static_load():
    law = BekkerGround.robot_wheel(DING, ROBOT)
    assert (law.radius_m, law.width_m) == (0.5 * TIRE.diameter_m, TIRE.width_m)
    assert law.load_kn == ROBOT.wheel_load_kn


def test_a_traction_law_with_its_own_sinkage_keys_is_a_config_error():
    with pytest.raises(ConfigError, match="traction"):
        GroundModel(static_sinkage_m=0.01, traction=DING_WHEEL)


def test_a_bekker_wheel_needs_a_positive_load():
    with pytest.raises(ConfigError, match="load_kn"):
        BekkerGround(DING, 0.15, 0.16, 0.0)
