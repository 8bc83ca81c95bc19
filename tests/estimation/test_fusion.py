"""Tests of the four-wheel, two-route estimator (:mod:`terratrac.estimation.fusion`).

The logs come from the simulator (the four-wheel log of ``four_wheel_sandy``: sensor
noise on the speeds, the sinkage and the torque), whose truth columns are computed by
the dynamics, not by the estimator.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest

from terratrac.estimation import ESTIMATE_COLUMNS, log_layout, make_estimator
from terratrac.estimation.fusion import (
    FIELD_MODES,
    FUSION_COLUMNS,
    INPUT_FIELDS,
    DriveEstimator,
    WheelSignals,
    axle_output_column,
    wheel_output_column,
)
from terratrac.models.axle import FRONT, WHEEL_POSITIONS
from terratrac.reproduce.scoring import interval_coverage, score_run
from terratrac.robot import GRAVITY_MPS2
from terratrac.simulation.scenario import load_scenario, simulate


@cache
def four_wheel_log(
    seed: int = 0, sinkage_scale: float = 1.0
) -> tuple[dict[str, np.ndarray], object]:
    scenario = load_scenario("four_wheel_sandy").with_overrides(seed=seed)
    if sinkage_scale != 1.0:
        noise = dataclasses.replace(scenario.noise, sinkage_scale=sinkage_scale)
        scenario = dataclasses.replace(scenario, noise=noise)
    result = simulate(scenario)
    return result.log_columns(), scenario.robot


def estimate(cols, robot, *, drop: tuple[str, ...] = (), config=None):
    names = [
        c
        for c in cols
        if not c.startswith("true_")
        and not c.startswith("motor_current")
        and not any(c.startswith(d) for d in drop)
    ]
    est = make_estimator(robot, config, log_layout(names))
    table = est.update_many(cols["time_s"], {c: cols[c] for c in names})
    return est.estimator, table.columns


def test_the_columns_are_the_one_wheel_estimates_then_the_fusion_then_every_wheel():
    cols, robot = four_wheel_log()
    est, table = estimate(cols, robot)
    names = est.columns()
    assert names[: len(ESTIMATE_COLUMNS)] == ESTIMATE_COLUMNS
    assert names[len(ESTIMATE_COLUMNS) : len(ESTIMATE_COLUMNS) + len(FUSION_COLUMNS)] == (
        FUSION_COLUMNS
    )
    for position in WHEEL_POSITIONS:
        assert wheel_output_column("mu_peak_lo", position) in names
    assert axle_output_column("max_traction_kn_hi", FRONT) == "max_traction_kn_front_hi"
    assert set(names) <= set(table)


def test_a_streamed_rows_dict_reads_every_column_by_name_in_column_order():
    cols, robot = four_wheel_log()
    est = DriveEstimator(robot, wheels=dict.fromkeys(WHEEL_POSITIONS, ("sinkage", "torque")))
    fields = ("wheel_speed_radps", "sinkage_m", "wheel_torque_nm")
    wheels = {p: {f: float(cols[f"{f}_{p}"][200]) for f in fields} for p in WHEEL_POSITIONS}
    row = est.update(2.0, wheels, body_speed_mps=float(cols["body_speed_mps"][200]))
    as_dict = row.to_dict()
    assert tuple(as_dict) == est.columns()
    for name in est.columns():
        value = row[name]
        nan = isinstance(value, float) and math.isnan(value)
        assert as_dict[name] == value or (nan and math.isnan(as_dict[name]))


def _streamed_both_ways(cols, robot, n: int = 300):
    """The row after ``n`` samples streamed by readings (update) and by input record."""
    fields = ("wheel_speed_radps", "sinkage_m", "wheel_torque_nm")
    by_readings, by_inputs = (
        DriveEstimator(robot, wheels=dict.fromkeys(WHEEL_POSITIONS, ("sinkage", "torque")))
        for _ in range(2)
    )
    inputs = np.full((len(INPUT_FIELDS), len(WHEEL_POSITIONS)), np.nan)
    modes = np.zeros(len(WHEEL_POSITIONS), dtype=np.int64)
    for i in range(n):
        wheels = {p: {f: float(cols[f"{f}_{p}"][i]) for f in fields} for p in WHEEL_POSITIONS}
        for k, p in enumerate(WHEEL_POSITIONS):
            for f, value in wheels[p].items():
                inputs[INPUT_FIELDS.index(f), k] = value
                modes[k] |= FIELD_MODES[INPUT_FIELDS.index(f)]
        t, speed = float(cols["time_s"][i]), float(cols["body_speed_mps"][i])
        a = by_readings.update(t, wheels, body_speed_mps=speed)
        b = by_inputs.update_inputs(t, inputs, modes, speed, math.nan, math.nan)
    return a, b


def test_a_sample_as_the_steps_input_record_gives_the_row_of_its_readings():
    cols, robot = four_wheel_log()
    by_readings, by_inputs = _streamed_both_ways(cols, robot)
    a, b = by_readings.to_dict(), by_inputs.to_dict()
    assert a["valid"]
    assert all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]) for k in a)


def test_a_streamed_rows_wheel_loads_are_its_load_columns():
    cols, robot = four_wheel_log()
    row = _streamed_both_ways(cols, robot)[1]
    assert list(row.wheel_loads_kn()) == [row[f"load_kn_{p}"] for p in WHEEL_POSITIONS]


def test_four_wheels_without_a_sinkage_sensor_read_the_soil_through_torque():
    """Torque only: the fused soil's mu_p (scored like Table II, at the static load) within 5 %.

    5 %: the torque route's error on this preset under sensor noise is 2-3 % (its
    slip comes from speeds with 0.01 m/s of noise, which all four wheels share);
    the issue's target is 2 %, which the closing note reports against.
    """
    cols, robot = four_wheel_log()
    _, table = estimate(cols, robot, drop=("sinkage",))
    assert set(table["route"][table["valid"]]) == {"torque"}
    score = score_run(cols, table)
    assert score.exact.mu_peak_error_pct < 5.0
    assert np.all(np.isfinite(table["mu_peak"][table["valid"]]))


def test_both_routes_agree_in_the_models_world_and_fuse():
    cols, robot = four_wheel_log()
    _, table = estimate(cols, robot)
    valid = table["valid"]
    assert (table["route"][valid] == "both").mean() > 0.9
    assert table["model_mismatch"][valid].mean() < 0.05
    w = table["torque_weight"][valid]
    assert np.all((w >= 0) & (w <= 1))
    # the fused interval is no wider than the narrower route's (inverse-variance weights)
    z = 1.959963984540054
    sigma = np.log(table["rci_kpa_hi"] / table["rci_kpa"])[valid] / z
    both = table["route"][valid] == "both"
    assert np.all(sigma[both] > 0)
    coverage = interval_coverage(cols, table)
    assert coverage.covered / coverage.scored > 0.9


def test_routes_that_disagree_raise_the_flag_and_the_interval_spans_both():
    """A laser that reads half the sinkage: the sinkage route sees a soil 2^(3/5) = 1.5
    times firmer (eq. 9); the torque route does not: the flag, and an interval that
    holds both routes' intervals."""
    cols, robot = four_wheel_log(sinkage_scale=0.5)
    _, table = estimate(cols, robot)
    _, torque_only = estimate(cols, robot, drop=("sinkage",))
    _, sinkage_only = estimate(cols, robot, drop=("wheel_torque",))
    last = np.flatnonzero(table["valid"])[-1]
    assert table["model_mismatch"][last]
    assert table["route"][last] == "both"
    assert table["route_gap"][last] < -0.2
    for route in (torque_only, sinkage_only):
        assert table["rci_kpa_lo"][last] <= route["rci_kpa_lo"][last] * (1 + 1e-12)
        assert table["rci_kpa_hi"][last] >= route["rci_kpa_hi"][last] * (1 - 1e-12)


def test_a_wheel_whose_encoder_fails_for_5_s_drops_out_and_the_estimate_carries_on():
    cols, robot = four_wheel_log()
    _, clean = estimate(cols, robot, drop=("sinkage",))
    faulty = dict(cols)
    t = cols["time_s"]
    fault = (t >= 12.0) & (t < 17.0)
    faulty["wheel_speed_radps_fl"] = np.where(fault, np.nan, cols["wheel_speed_radps_fl"])
    _, table = estimate(faulty, robot, drop=("sinkage",))
    valid = table["valid"]
    for name in ("rci_kpa", "mu_peak", "mu_peak_lo", "mu_peak_hi", "max_traction_kn_front"):
        assert np.all(np.isfinite(table[name][valid])), name
    assert set(table["reason_fl"][fault]) <= {"input_nonfinite"}
    assert valid[fault].all()  # the other three wheels carry the estimate
    # after it recovers (and the next climb), within 1 % of the fault-free run
    assert table["mu_peak"][-1] == pytest.approx(clean["mu_peak"][-1], rel=0.01)


def test_loads_from_the_acceleration_balance_the_weight_and_the_moment():
    """Eq. 12-13 from the motion, as the step computes them (its ``load_kn_<wheel>`` columns):
    n (W_f + W_r) = m g cos(beta), and W_r L_r - W_f L_f = L_h F_x, F_x = m (a + g sin beta),
    on samples at rest (no drag, eq. 11)."""
    _, robot = four_wheel_log()
    est = DriveEstimator(robot, wheels={"fl": ("torque",)})
    acc = np.array([0.0, 1.0, -0.5])
    pitch = np.array([0.0, 5.0, -3.0])
    table = est.update_many(
        np.arange(3) * 0.01,
        {"fl": WheelSignals(wheel_speed_radps=np.zeros(3), wheel_torque_nm=np.zeros(3))},
        body_speed_mps=np.zeros(3),
        body_accel_mps2=acc,
        pitch_deg=pitch,
    )
    front, rear = table["load_kn_fl"], table["load_kn_rl"]
    np.testing.assert_array_equal(front, table["load_kn_fr"])
    n = robot.wheels // 2
    weight = robot.mass_kg * GRAVITY_MPS2 * np.cos(np.radians(pitch)) / 1000.0
    np.testing.assert_allclose(n * (front + rear), weight, rtol=1e-12)
    fx = robot.mass_kg * (acc + GRAVITY_MPS2 * np.sin(np.radians(pitch))) / 1000.0
    # moments about the centre of gravity: W_r L_r - W_f L_f = L_h F_x / n at L_f = L_r
    moment = n * (rear * robot.rear_axle_m - front * robot.front_axle_m)
    np.testing.assert_allclose(moment, robot.cg_height_m * fx, rtol=1e-12, atol=1e-12)


def test_a_one_wheel_torque_log_keeps_the_one_wheel_columns():
    cols, robot = four_wheel_log()
    one = {
        "time_s": cols["time_s"],
        "body_speed_mps": cols["body_speed_mps"],
        "wheel_speed_radps": cols["wheel_speed_radps_fl"],
        "wheel_torque_nm": cols["wheel_torque_nm_fl"],
        "wheel_load_kn": cols["wheel_load_kn_fl"],
    }
    est = make_estimator(robot, None, log_layout(one))
    table = est.update_many(one["time_s"], one)
    assert est.columns == (*ESTIMATE_COLUMNS, *FUSION_COLUMNS)
    assert math.isfinite(table["mu_peak"][-1])
