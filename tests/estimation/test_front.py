"""Tests of the front door of estimation (:func:`terratrac.estimation.make_estimator`)."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from terratrac.errors import InputError
from terratrac.estimation import ESTIMATE_COLUMNS, Mounting, log_layout, make_estimator
from terratrac.estimation.front import SampleFeeds
from terratrac.estimation.fusion import INPUT_FIELDS, DriveEstimator
from terratrac.estimation.sinkage import OnlineEstimator
from terratrac.robot import load_robot
from terratrac.simulation.scenario import load_scenario, simulate

ROBOT = load_robot("default")
N = 400


def _columns(*names: str) -> dict[str, np.ndarray]:
    t = np.arange(N) / 100.0
    values = {
        "time_s": t,
        "body_speed_mps": np.full(N, 1.5),
        "slip": 0.1 + 0.02 * np.sin(t),
        "sinkage_m": np.full(N, 0.012) * (1.0 + 0.05 * np.sin(3.0 * t)),
    }
    out = {"time_s": t}
    for name in names:
        quantity = name.rsplit("_", 1)[0] if name.endswith(("_fl", "_fr", "_rl", "_rr")) else name
        if quantity == "wheel_speed_radps":
            out[name] = 1.5 / (ROBOT.radius_m * (1.0 - values["slip"]))
        elif quantity == "wheel_torque_nm":
            out[name] = np.full(N, 400.0) + 10.0 * np.sin(t)
        elif quantity == "motor_current_a":
            out[name] = np.full(N, 400.0 / 6.0) + np.sin(t)
        else:
            out[name] = values[quantity]
    return out


def test_a_one_wheel_sinkage_log_gets_the_papers_sinkage_route():
    est = make_estimator(ROBOT, None, log_layout(["time_s", "sinkage_m", "slip"]))
    assert isinstance(est.estimator, OnlineEstimator)
    assert est.columns == ESTIMATE_COLUMNS


@pytest.mark.parametrize(
    "names",
    [
        ("body_speed_mps", "wheel_speed_radps", "wheel_torque_nm"),
        ("body_speed_mps", "wheel_speed_radps_fl", "sinkage_m_fl", "sinkage_m_rr", "slip_rr"),
    ],
    ids=["one wheel with a torque", "two wheels"],
)
def test_a_torque_or_several_wheels_get_the_fusion(names):
    est = make_estimator(ROBOT, None, log_layout(["time_s", *names]))
    assert isinstance(est.estimator, DriveEstimator)
    assert est.estimator.components == tuple(
        (w.position, r) for w in log_layout(["time_s", *names]).per_wheel for r in w.routes
    )


def test_a_motor_current_reads_as_the_torque_it_drives():
    # the same wheel logged by its torque and by the current that gives that torque
    # (k_t 0.5 N m/A times the gear ratio 12: 6 N m/A at the wheel) estimates the same
    current = _columns("body_speed_mps", "wheel_speed_radps", "motor_current_a")
    torque = dict(current)
    torque["wheel_torque_nm"] = torque.pop("motor_current_a") * 6.0
    by_current = make_estimator(ROBOT, None, log_layout(current)).update_many(
        current["time_s"], current
    )
    by_torque = make_estimator(ROBOT, None, log_layout(torque)).update_many(
        torque["time_s"], torque
    )
    for col in ("rci_kpa", "valid", "reason"):
        np.testing.assert_array_equal(by_current[col], by_torque[col], err_msg=col)


def test_a_motor_current_without_the_robots_torque_constant_is_refused():
    robot = dataclasses.replace(ROBOT, motor_torque_constant_nm_per_a=None)
    layout = log_layout(["time_s", "body_speed_mps", "wheel_speed_radps_fl", "motor_current_a_fl"])
    with pytest.raises(InputError, match="motor_torque_constant_nm_per_a") as err:
        make_estimator(robot, None, layout, source="run.csv")
    assert err.value.source == "run.csv"


def test_a_sample_gives_the_row_of_its_chunk():
    cols = _columns("body_speed_mps", "wheel_speed_radps_fl", "wheel_torque_nm_fl", "sinkage_m_fl")
    layout = log_layout(cols)
    table = make_estimator(ROBOT, None, layout).update_many(cols["time_s"], cols)
    est = make_estimator(ROBOT, None, layout)
    rows = [
        est.update(float(cols["time_s"][i]), {c: float(v[i]) for c, v in cols.items()})
        for i in range(N)
    ]
    assert [r["reason"] for r in rows] == list(table["reason"])
    np.testing.assert_allclose(
        [r["rci_kpa"] for r in rows], table["rci_kpa"], rtol=1e-12, equal_nan=True
    )


def test_the_layouts_mounting_sets_the_passes_of_the_sinkage_route():
    cols = _columns("sinkage_m", "slip")
    once = make_estimator(ROBOT, None, log_layout(cols)).update_many(cols["time_s"], cols)
    layout = log_layout(cols, mounting=Mounting(passes=2.0))
    twice = make_estimator(ROBOT, None, layout).update_many(cols["time_s"], cols)
    # eq. 9: told the sinkage is of two passes, the soil under one pass is firmer by 2^(3/10)
    ratio = twice["rci_kpa"][-1] / once["rci_kpa"][-1]
    assert ratio == pytest.approx(2**0.3, rel=1e-9)


def _same_rows(a, b) -> bool:
    """Whether two rows have the same columns and values (NaN equal to NaN)."""
    return list(a) == list(b) and all(
        a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a
    )


def test_a_sample_missing_a_column_streams_as_the_fusions_sample_without_that_reading():
    cols = _columns("body_speed_mps", "wheel_speed_radps_fl", "wheel_torque_nm_fl", "sinkage_m_fl")
    est = make_estimator(ROBOT, None, log_layout(cols))
    drive = DriveEstimator(ROBOT, wheels={"fl": ("sinkage", "torque")})
    fields = ("wheel_speed_radps", "wheel_torque_nm", "sinkage_m")
    same = []
    for i in range(N):
        sample = {c: float(v[i]) for c, v in cols.items()}
        wheel = {f: sample[f"{f}_fl"] for f in fields}
        if i % 7 == 3:  # the wheel's speed not read at this sample
            del sample["wheel_speed_radps_fl"], wheel["wheel_speed_radps"]
        row = est.update(sample["time_s"], sample)
        direct = drive.update(sample["time_s"], {"fl": wheel}, body_speed_mps=1.5)
        same.append(_same_rows(dict(row), direct.to_dict()))
    assert all(same)
    assert row["valid"]


def test_a_streamed_motor_current_reads_as_the_torque_it_drives():
    scenario = load_scenario("four_wheel_sandy").with_overrides(duration_s=8.0)
    robot = scenario.robot
    torque = {
        k: v
        for k, v in simulate(scenario).log_columns().items()
        if not k.startswith(("true_", "motor_current_a"))
    }
    # the current that drives the logged torque (k_t times the gear ratio per ampere)
    current = {
        k.replace("wheel_torque_nm", "motor_current_a"): (
            v / robot.wheel_torque_nm(1.0) if k.startswith("wheel_torque_nm") else v
        )
        for k, v in torque.items()
    }
    streams = []
    for log in (torque, current):
        est = make_estimator(robot, None, log_layout(log))
        streams.append(
            [
                est.update(float(log["time_s"][i]), {c: float(v[i]) for c, v in log.items()})
                for i in range(log["time_s"].size)
            ]
        )
    by_torque, by_current = streams
    assert any(row["valid"] for row in by_current)
    assert [r["reason"] for r in by_current] == [r["reason"] for r in by_torque]
    np.testing.assert_allclose(  # the torque through the current, to a few ulps
        [r["rci_kpa"] for r in by_current],
        [r["rci_kpa"] for r in by_torque],
        rtol=1e-9,
        equal_nan=True,
    )


def _feeds(robot, *names: str) -> tuple[SampleFeeds, np.ndarray, np.ndarray]:
    inputs = np.empty((5, 4))
    modes = np.zeros(4, dtype=np.int64)
    return (
        SampleFeeds(
            log_layout(["time_s", "body_speed_mps", *names]).per_wheel, robot, inputs, modes
        ),
        inputs,
        modes,
    )


def test_a_sample_after_one_missing_a_column_gets_every_cell_and_bit_back():
    feeds, inputs, modes = _feeds(ROBOT, "wheel_speed_radps_fl", "sinkage_m_fl", "wheel_load_kn_fl")
    sample = {"wheel_speed_radps_fl": 3.0, "sinkage_m_fl": 0.01, "wheel_load_kn_fl": 2.0}
    feeds.fill(sample)
    full = (inputs.copy(), modes.copy())
    feeds.fill({k: v for k, v in sample.items() if k != "wheel_load_kn_fl"})  # no load
    assert math.isnan(inputs[INPUT_FIELDS.index("wheel_load_kn"), 0])
    feeds.fill(sample)
    np.testing.assert_array_equal(inputs, full[0])
    np.testing.assert_array_equal(modes, full[1])


def test_a_sample_missing_a_motor_current_has_no_torque_at_its_wheel():
    robot = dataclasses.replace(ROBOT, motor_torque_constant_nm_per_a=0.1)
    feeds, inputs, _ = _feeds(robot, "wheel_speed_radps_fl", "motor_current_a_fl")
    torque = INPUT_FIELDS.index("wheel_torque_nm")
    feeds.fill({"wheel_speed_radps_fl": 3.0, "motor_current_a_fl": 50.0})
    assert inputs[torque, 0] == robot.wheel_torque_nm(50.0)
    feeds.fill({"wheel_speed_radps_fl": 3.0})
    assert math.isnan(inputs[torque, 0])


def test_a_copy_of_a_streaming_estimator_streams_as_the_original():
    scenario = load_scenario("four_wheel_sandy").with_overrides(log_imu=True, duration_s=12.0)
    cols = {k: v for k, v in simulate(scenario).log_columns().items() if not k.startswith("true_")}
    est = make_estimator(scenario.robot, None, log_layout(list(cols)))
    assert est.net is not None
    samples = [{k: float(v[i]) for k, v in cols.items()} for i in range(cols["time_s"].size)]
    half = len(samples) // 2
    for sample in samples[:half]:
        est.update(sample["time_s"], sample)
    twin = copy.deepcopy(est)
    same = [
        _same_rows(est.update(s["time_s"], s).to_dict(), twin.update(s["time_s"], s).to_dict())
        for s in samples[half:]
    ]
    assert all(same)
