"""Scenarios from TOML, the simulated sensor log and its ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from terratrac.errors import ConfigError, InputError
from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import traction_peak
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.simulation import (
    NoiseModel,
    load_scenario,
    scenario_names,
    scenario_to_toml,
    simulate,
)
from terratrac.simulation.scenario import SCENARIO_OVERRIDES

PAPER_COLUMNS = [
    "time_s",
    "body_speed_mps",
    "wheel_speed_radps",
    "slip",
    "sinkage_m",
    "wheel_load_kn",
    "true_rci_kpa",
    "true_mobility_number",
    "true_mu_peak",
    "true_slip_peak",
    "true_slip",
    "true_body_speed_mps",
]


@pytest.fixture(scope="module")
def sandy():
    return simulate(load_scenario("sandy"))


def test_presets_include_the_four_terrains_and_the_controller_presets():
    assert scenario_names() == [
        "firm",
        "four_wheel_sandy",
        "grass",
        "grass_to_sand",
        "sandy",
        "sandy_climb",
        "sandy_launch",
        "transition",
    ]


@pytest.mark.parametrize("name", ["sandy", "firm", "grass", "transition"])
def test_preset_runs_from_rest_without_nan_and_excites_slip(name):
    # Informative for the estimator: a good share of samples with slip well above
    # the paper-mode slip noise (0.005), and slips still physically plausible.
    result = simulate(load_scenario(name))
    cols = result.log_columns()
    for key, values in cols.items():
        assert np.all(np.isfinite(values)), key
    s = result.true_slip
    assert 0.03 < s.max() < 0.3
    assert np.mean(s > 3 * 0.005) > 0.2
    assert np.all(s < result.true_slip_peak)
    assert 20.0 <= result.scenario.duration_s <= 30.0 or name == "transition"


def test_log_columns_order_in_paper_mode(sandy):
    assert list(sandy.log_columns()) == PAPER_COLUMNS
    frame = sandy.to_pandas()
    assert list(frame.columns) == PAPER_COLUMNS
    assert len(frame) == round(sandy.scenario.duration_s * 100) + 1


def test_sensor_mode_has_no_slip_column():
    result = simulate(load_scenario("firm", duration_s=3.0, noise_mode="sensor"))
    assert list(result.log_columns()) == [c for c in PAPER_COLUMNS if c != "slip"]
    assert result.slip is None


def test_truth_is_the_front_left_wheel_through_the_models(sandy):
    traj = sandy.trajectory
    tire = sandy.scenario.robot.tire
    np.testing.assert_array_equal(sandy.true_rci_kpa, traj.rci_kpa[:, FRONT])
    np.testing.assert_array_equal(sandy.wheel_load_kn, traj.load_kn[:, FRONT])
    np.testing.assert_array_equal(sandy.true_slip, traj.slip[:, FRONT])
    peak = traction_peak(sandy.true_mobility_number)
    np.testing.assert_array_equal(sandy.true_mu_peak, peak.mu_peak)
    z = willoughby_sinkage(
        sandy.true_rci_kpa,
        np.abs(sandy.true_slip),
        sandy.wheel_load_kn,
        tire.width_m,
        tire.diameter_m,
        tire.section_height_m,
        tire.deflection_m,
    )
    np.testing.assert_allclose(sandy.true_sinkage_m, z, rtol=1e-15)


def test_paper_mode_noise_has_the_documented_levels(sandy):
    # Sample std of N ~ 2600 draws is within 3 * sigma / sqrt(2 N) ~ 4 % of sigma.
    moving = sandy.true_sinkage_m > 1e-4
    slip_err = sandy.slip - sandy.true_slip
    rel_z = sandy.sinkage_m[moving] / sandy.true_sinkage_m[moving] - 1.0
    assert np.std(slip_err) == pytest.approx(0.005, rel=0.05)
    assert np.std(rel_z) == pytest.approx(0.05, rel=0.05)
    np.testing.assert_array_equal(sandy.body_speed_mps, sandy.true_body_speed_mps)
    np.testing.assert_array_equal(
        sandy.wheel_speed_radps, sandy.trajectory.wheel_speed_radps[:, FRONT]
    )


def test_sensor_mode_noise_has_the_documented_levels():
    result = simulate(load_scenario("grass", noise_mode="sensor"))
    traj = result.trajectory
    assert np.std(result.body_speed_mps - traj.body_speed_mps) == pytest.approx(0.01, rel=0.05)
    dw = result.wheel_speed_radps - traj.wheel_speed_radps[:, FRONT]
    assert np.std(dw) == pytest.approx(0.01, rel=0.05)
    assert np.std(result.sinkage_m - result.true_sinkage_m) == pytest.approx(0.0005, rel=0.05)


def test_same_seed_gives_identical_logs():
    a = simulate(load_scenario("firm", duration_s=4.0, seed=7)).log_columns()
    b = simulate(load_scenario("firm", duration_s=4.0, seed=7)).log_columns()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_different_seeds_give_different_noise_but_the_same_truth():
    a = simulate(load_scenario("firm", duration_s=4.0, seed=1))
    b = simulate(load_scenario("firm", duration_s=4.0, seed=2))
    assert not np.allclose(a.slip, b.slip)
    assert not np.allclose(a.sinkage_m, b.sinkage_m)
    np.testing.assert_array_equal(a.true_slip, b.true_slip)


def test_transition_front_axle_reaches_sand_first():
    result = simulate(load_scenario("transition"))
    traj = result.trajectory
    front_on_sand = traj.time_s[np.argmax(traj.rci_kpa[:, FRONT] < 1000)]
    rear_on_sand = traj.time_s[np.argmax(traj.rci_kpa[:, REAR] < 1000)]
    assert 3.0 < front_on_sand < rear_on_sand < 8.0
    # front axle position x + L_f reaches the boundary at 6 m
    i = np.argmax(traj.rci_kpa[:, FRONT] < 1000)
    assert traj.position_m[i] + 0.6 >= 6.0 > traj.position_m[i - 1] + 0.6


@pytest.mark.parametrize("name", ["sandy", "firm", "grass", "transition"])
def test_toml_round_trip_of_presets(tmp_path, name):
    scenario = load_scenario(name)
    path = tmp_path / f"{name}.toml"
    path.write_text(scenario_to_toml(scenario), encoding="utf-8")
    assert load_scenario(path) == scenario


def test_toml_round_trip_with_custom_robot_and_noise(tmp_path):
    scenario = load_scenario("sandy")
    robot = scenario.robot.with_overrides(mass_kg=800.0, width_m=0.3, name="light")
    from dataclasses import replace

    custom = replace(
        scenario, robot=robot, noise=NoiseModel(mode="sensor", sinkage_noise_m=0.001), seed=9
    )
    path = tmp_path / "custom.toml"
    path.write_text(scenario_to_toml(custom), encoding="utf-8")
    assert load_scenario(path) == custom


def test_overrides_replace_duration_seed_and_noise_mode():
    s = load_scenario("grass", duration_s=5.0, seed=11, noise_mode="sensor")
    assert (s.duration_s, s.seed, s.noise.mode) == (5.0, 11, "sensor")
    assert s.noise.slip_noise == load_scenario("grass").noise.slip_noise


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ({"duration_s": 0.0}, "duration_s"),
        ({"seed": -1}, "seed"),
        ({"noise_mode": "x"}, "noise.mode"),
    ],
)
def test_override_errors_name_the_key_path(overrides, key):
    with pytest.raises(ConfigError) as info:
        load_scenario("grass").with_overrides(**overrides)
    assert info.value.key == key
    assert SCENARIO_OVERRIDES[next(iter(overrides))] == key


def _write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD = load_scenario("sandy")


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (lambda t: t.replace("duration_s = 26.0", 'duration_s = "long"'), "duration_s"),
        (lambda t: t.replace("duration_s = 26.0", "duration_s = -1.0"), "duration_s"),
        (lambda t: t.replace("duration_s = 26.0\n", ""), "duration_s"),
        (lambda t: t.replace('mode = "paper"', 'mode = "loud"'), "noise.mode"),
        (lambda t: t.replace("slip_noise = 0.005", "slip_noise = -0.1"), "noise.slip_noise"),
        (lambda t: t.replace("rci_kpa = 200.0", "rci_kpa = 0.0", 1), "terrain.segments[0].rci_kpa"),
        (lambda t: t.replace("seed = 1", "seed = 1.5"), "seed"),
        (lambda t: t.replace('robot = "default"', 'robot = "tank"'), "robot"),
        (lambda t: "colour = 3\n" + t, "colour"),
        (lambda t: t.replace("speed_mps = [", "speed_mps = [9.0, "), "speed_profile"),
        (lambda t: t.replace("kp_n_per_mps = 4000.0", "kp_n_per_mps = true"), "controller.kp"),
    ],
)
def test_bad_scenario_error_names_file_and_key(tmp_path, edit, key):
    path = _write(tmp_path, edit(scenario_to_toml(GOOD)))
    with pytest.raises(InputError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "bad.toml" in message
    assert key in message


def test_unreadable_scenarios_raise_input_error(tmp_path):
    with pytest.raises(InputError, match="not valid TOML"):
        load_scenario(_write(tmp_path, "name = \n"))
    with pytest.raises(InputError, match="not found"):
        load_scenario(tmp_path / "missing.toml")
    with pytest.raises(InputError, match="unknown scenario"):
        load_scenario("swamp")


def test_open_loop_scenario_round_trips_through_toml(tmp_path):
    from terratrac.simulation.checks import HARD_CASES

    sc = HARD_CASES["coast_down"]
    path = _write(tmp_path, scenario_to_toml(sc))
    again = load_scenario(path)
    assert again.torque_profile == sc.torque_profile
    assert again.initial_speed_mps == 2.0
    assert again.speed_profile is None


@pytest.mark.parametrize("profiles", ["neither", "both"])
def test_a_scenario_needs_exactly_one_profile(tmp_path, profiles):
    text = scenario_to_toml(GOOD)
    if profiles == "neither":
        head, _, tail = text.partition("[speed_profile]")
        text = head + tail.split("\n\n", 1)[1]
    else:
        text += "\n[torque_profile]\ntime_s = [0.0]\ntorque_nm = [0.0]\n"
    with pytest.raises(InputError, match="speed_profile"):
        load_scenario(_write(tmp_path, text))


def test_ground_and_laser_truths_reach_the_log_and_round_trip(tmp_path):
    from dataclasses import replace

    from terratrac.simulation.ground import GroundModel

    base = load_scenario("sandy", duration_s=3.0)
    noise = replace(base.noise, sinkage_noise_rel=0.0, sinkage_offset_m=0.001, sinkage_scale=1.1)
    sc = replace(base, noise=noise, ground=GroundModel(static_sinkage_m=0.003))
    run = simulate(sc)
    clean = simulate(replace(base, noise=replace(base.noise, sinkage_noise_rel=0.0)))
    # the truth has the static part; the laser reads 1.1 z + 1 mm of it (paper mode,
    # relative noise off: exact affine)
    np.testing.assert_allclose(run.true_sinkage_m, clean.true_sinkage_m + 0.003, rtol=1e-12)
    np.testing.assert_allclose(run.sinkage_m, 1.1 * run.true_sinkage_m + 0.001, rtol=1e-12)
    again = load_scenario(_write(tmp_path, scenario_to_toml(sc)))
    assert again.ground == sc.ground
    assert again.noise == sc.noise


# -- the IMU of log_imu ----------------------------------------------------------------
QUIET_IMU = {
    "imu_accel_bias_mps2": 0.0,
    "imu_accel_noise_mps2": 0.0,
    "imu_pitch_bias_deg": 0.0,
    "imu_pitch_noise_deg": 0.0,
}


def test_logged_imu_is_the_speed_derivative_plus_g_sin_slope() -> None:
    """An independent central difference of the logged speed against f_x - g sin(beta).

    The central difference is the mean of dV/dt over two sample periods: it departs from
    the sample by at most the change of dV/dt across them (twice the larger neighbouring
    step, for curvature between samples), plus the integrator's accepted error on V (the
    local-error tolerance, a few steps per sample: 2 TOL / h at 100 Hz, 6e-3 m/s^2).
    """
    from terratrac.simulation.dynamics import TOL_RELATIVE, TOL_SPEED_MPS

    scenario = load_scenario("sandy_climb", duration_s=14.0)  # onto a 19 deg slope at 8 m
    scenario = scenario.with_overrides(log_imu=True, **QUIET_IMU)
    log = simulate(scenario).log_columns()
    t, v = log["time_s"], log["true_body_speed_mps"]
    h = float(t[1] - t[0])
    dv_dt = log["imu_accel_x_mps2"] - 9.81 * np.sin(np.radians(log["true_pitch_deg"]))
    central = (v[2:] - v[:-2]) / (2 * h)
    step = np.abs(np.diff(dv_dt))
    tol = 2 * np.maximum(step[1:], step[:-1]) + 2 * (TOL_SPEED_MPS + TOL_RELATIVE * v[1:-1]) / h
    assert np.all(np.abs(central - dv_dt[1:-1]) <= tol)
    assert log["true_pitch_deg"].max() == pytest.approx(19.0)  # the slope term was exercised


def test_imu_standing_nose_up_on_a_slope_reads_g_sin_slope() -> None:
    from terratrac.robot import GRAVITY_MPS2, load_robot
    from terratrac.simulation import scenario_from_dict

    robot = load_robot("default")
    slope = 12.0
    # the torque that holds the robot where it stands (the motion resistance fades at rest)
    hold = robot.mass_kg * GRAVITY_MPS2 * np.sin(np.radians(slope)) * robot.radius_m
    scenario = scenario_from_dict(
        {
            "duration_s": 3.0,
            "log_imu": True,
            "noise": QUIET_IMU,
            "torque_profile": {"time_s": [0.0], "torque_nm": [hold / robot.wheels]},
            "terrain": {"segments": [{"start_m": 0.0, "rci_kpa": 200.0, "slope_deg": slope}]},
        }
    )
    log = simulate(scenario).log_columns()
    settled = log["time_s"] >= 1.0
    assert np.abs(log["true_body_speed_mps"][settled]).max() < 1e-9
    expected = 9.81 * np.sin(np.radians(slope))
    np.testing.assert_allclose(log["imu_accel_x_mps2"][settled], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(log["pitch_deg"][settled], slope, rtol=0, atol=1e-12)


def test_imu_columns_leave_every_other_column_bit_identical() -> None:
    scenario = load_scenario("sandy", duration_s=3.0)
    plain = simulate(scenario).log_columns()
    with_imu = simulate(scenario.with_overrides(log_imu=True)).log_columns()
    imu = ["imu_accel_x_mps2", "pitch_deg", "true_imu_accel_x_mps2", "true_pitch_deg"]
    assert [c for c in with_imu if c not in imu] == list(plain)
    assert list(with_imu).index("pitch_deg") == list(with_imu).index("imu_accel_x_mps2") + 1
    assert list(with_imu)[-2:] == imu[2:]
    for name, values in plain.items():
        np.testing.assert_array_equal(with_imu[name], values, err_msg=name)


def test_imu_bias_reaches_the_log_of_four_wheels() -> None:
    scenario = load_scenario("sandy", duration_s=2.0).with_overrides(
        log_imu=True, log_wheels="all", **{**QUIET_IMU, "imu_accel_bias_mps2": 0.2}
    )
    scenario = scenario.with_overrides(imu_pitch_bias_deg=-1.5)
    log = simulate(scenario).log_columns()
    assert list(log)[:5] == [
        "time_s",
        "body_speed_mps",
        "body_accel_mps2",
        "pitch_deg",
        "imu_accel_x_mps2",
    ]
    np.testing.assert_allclose(log["imu_accel_x_mps2"] - log["true_imu_accel_x_mps2"], 0.2)
    np.testing.assert_allclose(log["pitch_deg"] - log["true_pitch_deg"], -1.5)
    np.testing.assert_allclose(log["true_imu_accel_x_mps2"], log["body_accel_mps2"], atol=1e-12)


# -- a Bekker-Wong ground ------------------------------------------------------------------


@pytest.fixture(scope="module")
def bekker_four_wheel():
    from dataclasses import replace

    from terratrac.models.bekker import BekkerSoil
    from terratrac.simulation.ground import BekkerGround, GroundModel

    soil = BekkerSoil(1.10, 15.6, 2407.4, 0.25, 31.9, 0.011, name="Ding")
    ground = GroundModel(traction=BekkerGround(soil, 0.15735, 0.165, 0.080))
    base = load_scenario("four_wheel_sandy", duration_s=4.0)
    return simulate(replace(base, ground=ground))


def test_a_bekker_ground_logs_the_tables_peak_at_the_static_load(bekker_four_wheel):
    run = bekker_four_wheel
    table = run.scenario.ground.table_for(run.scenario.robot)
    cols = run.log_columns()
    mu, slip = table.peak(1000.0 * run.scenario.robot.wheel_load_kn)
    np.testing.assert_array_equal(cols["true_mu_peak"], np.full(len(run.time_s), mu))
    np.testing.assert_array_equal(cols["true_slip_peak"], np.full(len(run.time_s), slip))
    rear_mu, _ = table.peak(1000.0 * run.trajectory.load_kn[:, REAR])
    np.testing.assert_array_equal(cols["true_mu_peak_rl"], rear_mu)


def test_a_bekker_ground_sinks_each_wheel_by_its_table(bekker_four_wheel):
    run = bekker_four_wheel
    table = run.scenario.ground.table_for(run.scenario.robot)
    traj = run.trajectory
    expect = table.sinkage_at(traj.slip[:, FRONT], 1000.0 * traj.load_kn[:, FRONT])
    np.testing.assert_array_equal(run.true_sinkage_m, expect)


def test_a_bekker_ground_round_trips_through_toml(tmp_path, bekker_four_wheel):
    sc = bekker_four_wheel.scenario
    again = load_scenario(_write(tmp_path, scenario_to_toml(sc)))
    assert again.ground == sc.ground
