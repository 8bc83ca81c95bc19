"""The live node's statuses (terratrac.ros.node) against the estimator's rows read key by key.

:meth:`~terratrac.ros.node.LiveEstimator.statuses` reads a row once
(:func:`~terratrac.ros.node.plain_row`) and formats its values together
(:func:`~terratrac.ros.node.format_values`). The reference here is the
straightforward way: an estimator of its own fed the same samples, whose row
is read key by key (a drive's lazily, through its readers), each value written
with :func:`~terratrac.ros.node.format_value`, the level from the row's flags.
No graph: the samples go straight into the node's work.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest

from terratrac.estimation import EstimatorConfig, make_estimator
from terratrac.estimation.front import LayeredRow
from terratrac.estimation.fusion import DriveEstimate
from terratrac.robot import load_robot
from terratrac.ros.align import AlignedSample
from terratrac.ros.node import (
    LEVEL_ERROR,
    LEVEL_OK,
    LEVEL_WARN,
    LiveEstimator,
    NodeSettings,
    WheelStatus,
    format_value,
    plain_row,
)
from terratrac.simulation import load_scenario
from terratrac.simulation.scenario import simulate

TYPES = {
    "/odom": "nav_msgs/msg/Odometry",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/sinkage_fl": "sensor_msgs/msg/Range",
    "/sinkage": "sensor_msgs/msg/Range",
    "/imu": "sensor_msgs/msg/Imu",
    "/fix": "sensor_msgs/msg/NavSatFix",
}
FOUR_MAP = {
    "body_speed": "/odom",
    "wheels": "/joint_states:J_fl,J_fr,J_rl,J_rr",
    "sinkage_fl": "/sinkage_fl",
}
ONE_WHEEL_MAP = {"sinkage": "/sinkage", "body_speed": "/odom", "wheel_speed": "/joint_states:J"}
NET_MAP = {
    "body_speed": "/odom",
    "wheels": "/joint_states:fl,fr,rl,rr",
    "imu": "/imu",
    "gps": "/fix",
}
SAMPLES = 900


def _level(valid: bool, mismatch: bool, reason: str, estimate: float) -> int:
    if valid and not mismatch:
        return LEVEL_OK
    return LEVEL_WARN if reason == "warming_up" or not math.isnan(estimate) else LEVEL_ERROR


def _reference(
    live: LiveEstimator, row: Mapping[str, Any], sample: AlignedSample, distance: float
) -> list[WheelStatus]:
    """The statuses the old way: each key's value read from the row, then ``format_value``."""
    probe_after = live.settings.probe_after_m
    mismatch = bool(row["model_mismatch"])
    out = []
    for skeleton, position in zip(
        live.warm_statuses, [None, *(w.position for w in live.layout.per_wheel)], strict=True
    ):
        values = []
        for key, _ in skeleton.values:
            if key in live.columns:
                value = row[key]
            elif key == "distance_since_peak_m":
                value = distance
            elif key == "probe_due":
                value = distance >= probe_after
            else:  # the sample's positions
                value = sample.values[key]
            values.append((key, format_value(value)))
        if skeleton is live.warm_statuses[0]:
            flags = ("valid", "reason", "rci_kpa")
        elif position is None:
            flags = ("valid", "reason", "mu_peak")
        else:
            flags = (f"valid_{position}", f"reason_{position}", f"mu_peak_{position}")
        valid, reason, estimate = (row[f] for f in flags)
        level = _level(bool(valid), mismatch, str(reason), float(estimate))
        out.append(WheelStatus(skeleton.name, level, str(reason), tuple(values)))
    return out


def _drive(mapping: dict[str, str], log: Mapping[str, np.ndarray]) -> set[int]:
    """Run a drive through the node and a reference estimator; assert every row's statuses.

    Returns the levels seen.
    """
    robot = load_robot("default")
    settings = NodeSettings(robot, EstimatorConfig(), mapping, probe_after_m=0.5)
    live = LiveEstimator(settings, TYPES)
    live.warm_up()
    reference = make_estimator(robot, EstimatorConfig(), live.layout, source="topic map")
    names = live.aligner.columns[1:]
    levels = set()
    for i in range(SAMPLES):
        sample = AlignedSample(i, float(log["time_s"][i]), {c: float(log[c][i]) for c in names})
        got = live.statuses(live.step(sample), sample)
        row = reference.update(sample.time_s, sample.values)
        # the distance driven is the node's own (its tests: test_node.py)
        assert got == _reference(live, row, sample, live.distance_since_peak_m), i
        levels.update(s.level for s in got)
    return levels


@pytest.fixture(scope="module")
def faulty_log() -> dict[str, np.ndarray]:
    """A four-wheel drive with faults: NaN sinkage, NaN torques on a wheel, an odometry dropout."""
    log = dict(simulate(load_scenario("four_wheel_sandy")).log_columns())
    log = {k: np.array(v, dtype=float) for k, v in log.items()}
    log["sinkage_m_fl"][250:262] = math.nan
    log["wheel_torque_nm_rl"][300:306] = math.nan
    log["body_speed_mps"][400:480] = math.nan
    # the one-wheel map's columns: the front-left wheel's
    for column in ("wheel_speed_radps", "sinkage_m"):
        log[column] = log[f"{column}_fl"]
    return log


def test_four_wheel_statuses_equal_each_value_formatted_in_turn(
    faulty_log: dict[str, np.ndarray],
) -> None:
    assert _drive(FOUR_MAP, faulty_log) == {LEVEL_OK, LEVEL_WARN, LEVEL_ERROR}


def test_one_wheel_statuses_equal_each_value_formatted_in_turn(
    faulty_log: dict[str, np.ndarray],
) -> None:
    assert LEVEL_OK in _drive(ONE_WHEEL_MAP, faulty_log)


def test_net_route_statuses_with_positions_equal_each_value_formatted_in_turn() -> None:
    scenario = load_scenario("four_wheel_sandy").with_overrides(seed=1, log_imu=True)
    log = {k: np.asarray(v, dtype=float) for k, v in simulate(scenario).log_columns().items()}
    n = log["time_s"].size
    log["lat_deg"] = 52.0 + 1e-6 * np.arange(n)
    log["lon_deg"] = 13.0 - 1e-6 * np.arange(n)
    log["lat_deg"][100:120] = math.nan
    assert LEVEL_OK in _drive(NET_MAP, log)


@pytest.mark.parametrize(
    ("mapping", "lazy_type"),
    [(FOUR_MAP, DriveEstimate), (NET_MAP, LayeredRow)],
    ids=["drive_estimate", "net_route_layered_row"],
)
def test_a_plain_row_has_the_lazy_rows_every_column_in_order(
    mapping: dict[str, str], lazy_type: type
) -> None:
    robot = load_robot("default")
    live = LiveEstimator(NodeSettings(robot, EstimatorConfig(), mapping), TYPES)
    reference = make_estimator(robot, EstimatorConfig(), live.layout, source="topic map")
    sample = AlignedSample(0, 0.0, dict.fromkeys(live.aligner.columns[1:], 0.5))
    lazy = reference.update(sample.time_s, sample.values)
    row = plain_row(lazy)
    assert isinstance(lazy, lazy_type)
    assert type(row) is dict
    assert list(row) == list(live.columns)
    assert all(format_value(row[k]) == format_value(lazy[k]) for k in live.columns)
