"""What a ROS 2 bag holds and the topic map it suggests (``terratrac inspect``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from io_bag_helpers import (
    FOUR_JOINTS,
    BagMessage,
    drive_messages,
    float64,
    four_wheel_messages,
    four_wheel_source,
    joint_state,
    joint_state_efforts,
    odometry,
    range_msg,
    twist_drive_messages,
    twist_stamped,
    write_bag,
    write_positions_bag,
)
from terratrac.cli import main
from terratrac.io import inspect_bag, read_log

T0 = 1_700_000_000_000_000_000
RANGE_TYPE = "sensor_msgs/msg/Range"
MS = 1_000_000


def test_inspect_bag_counts_rates_and_suggests_a_mapping(tmp_path: Path) -> None:
    summary = inspect_bag(write_bag(tmp_path / "bag", drive_messages(), "mcap"))
    by_name = {t.name: t for t in summary.topics}
    assert set(by_name) == {"/odom", "/joint_states", "/sinkage", "/wheel_load"}
    assert by_name["/odom"].msgtype == "nav_msgs/msg/Odometry"
    assert by_name["/sinkage"].count == 20
    assert by_name["/sinkage"].rate_hz == pytest.approx(100.0)
    assert by_name["/joint_states"].joints == ["front_wheel", "rear_left_wheel"]
    assert summary.duration_s == pytest.approx(0.19)
    assert summary.suggested_mapping == {
        "sinkage": "/sinkage",
        "load": "/wheel_load",
        "body_speed": "/odom",
        "wheel_speed": "/joint_states:front_wheel",
    }
    data = json.loads(json.dumps(summary.to_dict()))
    sinkage = next(t for t in data["topics"] if t["name"] == "/sinkage")
    assert sinkage["type"] == "sensor_msgs/msg/Range"
    assert sinkage["count"] == 20


def test_wheel_odometry_is_not_suggested_as_body_speed(tmp_path: Path) -> None:
    messages = drive_messages(3)
    messages += [("/wheel/odom", "nav_msgs/msg/Odometry", T0, odometry(T0, 1.0))]
    messages += [("/gps/odom", "nav_msgs/msg/Odometry", T0, odometry(T0, 1.0))]
    summary = inspect_bag(write_bag(tmp_path / "bag", messages))
    assert summary.suggested_mapping["body_speed"] == "/gps/odom"


NAMINGS = [
    ("front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel"),
    ("wheel_fl_joint", "wheel_fr_joint", "wheel_rl_joint", "wheel_rr_joint"),
    ("FrontLeftWheel", "FrontRightWheel", "BackLeftWheel", "BackRightWheel"),
    (
        "left_front_wheel_joint",
        "right_front_wheel_joint",
        "left_rear_wheel_joint",
        "right_rear_wheel_joint",
    ),
    ("lf_wheel", "rf_wheel", "lb_wheel", "rb_wheel"),
]


@pytest.mark.parametrize("names", NAMINGS, ids=lambda n: n[0])
def test_inspect_suggests_wheels_in_fl_fr_rl_rr_order(
    tmp_path: Path, names: tuple[str, ...]
) -> None:
    source = four_wheel_source(5)
    messages = []
    order = [3, 0, 2, 1]
    for topic, msgtype, t, msg in four_wheel_messages(source):
        # rename, shuffle and add an arm joint
        renamed = (
            joint_state_efforts(
                t,
                [names[i] for i in order] + ["arm_joint"],
                [*msg.velocity[order], 0.0],
                [*msg.effort[order], 0.0],
            )
            if topic == "/joint_states"
            else msg
        )
        messages.append((topic, msgtype, t, renamed))
    bag = write_bag(tmp_path / "bag", messages)
    summary = inspect_bag(bag)
    value = "/joint_states:" + ",".join(names)
    assert summary.suggested_mapping == {"wheels": value, "body_speed": "/odom"}
    (states,) = [t for t in summary.topics if t.name == "/joint_states"]
    assert states.efforts is True
    assert states.wheels == value
    # the suggestion reads: no map given
    log = read_log(bag)
    np.testing.assert_array_equal(log["wheel_torque_nm_rl"], source["wheel_torque_nm_rl"])


def test_inspect_without_efforts_keeps_the_one_wheel_map_and_says_so(
    tmp_path: Path, capsys
) -> None:
    source = four_wheel_source(5)
    messages = four_wheel_messages(source, names=FOUR_JOINTS, efforts=False)
    for topic, _, t, _ in list(messages):
        if topic == "/odom":
            messages.append(("/sinkage", "std_msgs/msg/Float64", t, float64(0.01)))
    bag = write_bag(tmp_path / "bag", messages)
    summary = inspect_bag(bag)
    assert "wheels" not in summary.suggested_mapping
    assert summary.suggested_mapping["wheel_speed"] == "/joint_states:J_fl"
    assert main(["inspect", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "wheels: /joint_states carries 4 wheels (no efforts" in out
    assert "--map wheels=/joint_states:J_fl,J_fr,J_rl,J_rr" in out


def test_inspect_cli_prints_the_wheels_flag(tmp_path: Path, capsys) -> None:
    bag = write_bag(tmp_path / "bag", four_wheel_messages(four_wheel_source(5)))
    assert main(["inspect", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "wheels: /joint_states carries 4 wheels (with efforts" in out
    assert "--map wheels=/joint_states:J_fl,J_fr,J_rl,J_rr --map body_speed=/odom" in out
    assert main(["inspect", str(bag), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    (states,) = [t for t in data["topics"] if t["name"] == "/joint_states"]
    assert states["efforts"] is True
    assert states["wheels"] == "/joint_states:J_fl,J_fr,J_rl,J_rr"


def test_two_left_and_right_wheels_are_the_front_axle(tmp_path: Path) -> None:
    messages: list[BagMessage] = []
    for k in range(3):
        t = T0 + k * 10 * MS
        msg = joint_state_efforts(
            t, ["right_wheel_joint", "left_wheel_joint"], [1.0, 2.0], [5.0, 6.0]
        )
        messages.append(("/joint_states", "sensor_msgs/msg/JointState", t, msg))
        messages.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, 1.0)))
    summary = inspect_bag(write_bag(tmp_path / "bag", messages))
    assert summary.suggested_mapping["wheels"] == "/joint_states:left_wheel_joint,right_wheel_joint"


def test_rear_wheels_are_suggested_by_position(tmp_path: Path) -> None:
    messages: list[BagMessage] = []
    for k in range(3):
        t = T0 + k * 10 * MS
        msg = joint_state_efforts(
            t, ["rear_left_wheel", "rear_right_wheel"], [1.0, 2.0], [5.0, 6.0]
        )
        messages.append(("/joint_states", "sensor_msgs/msg/JointState", t, msg))
        messages.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, 1.0)))
        messages.append(("/sinkage_rr", "std_msgs/msg/Float64", t, float64(0.01)))
    summary = inspect_bag(write_bag(tmp_path / "bag", messages))
    assert summary.suggested_mapping == {
        "wheels": "/joint_states:rl=rear_left_wheel,rr=rear_right_wheel",
        "body_speed": "/odom",
        "sinkage_rr": "/sinkage_rr",
    }


# -- the offset of a Range sinkage topic ---------------------------------------------


def _sinkage_bag(
    path: Path, speeds_mps: list[float], values: list[float], msgtype: str = RANGE_TYPE
) -> Path:
    """Body speed, one wheel's speed (at no slip, r 0.35 m) and a sinkage sensor per sample."""
    messages: list[BagMessage] = []
    for k, (v, value) in enumerate(zip(speeds_mps, values, strict=True)):
        t = T0 + k * 10 * MS
        messages.append(("/twist", "geometry_msgs/msg/TwistStamped", t, twist_stamped(t, v)))
        wheel = joint_state(t, {"wheel": v / 0.35})
        messages.append(("/joint_states", "sensor_msgs/msg/JointState", t, wheel))
        sensor = range_msg(t, value) if msgtype == RANGE_TYPE else float64(value)
        messages.append(("/sinkage_laser", msgtype, t, sensor))
    return write_bag(path, messages)


def test_a_range_sinkage_at_rest_suggests_its_first_range_as_the_offset(tmp_path: Path) -> None:
    bag = _sinkage_bag(tmp_path / "bag", [0.0, 0.0, 0.5, 1.0], [0.2876, 0.2874, 0.27, 0.26])
    summary = inspect_bag(bag)
    assert summary.range_sinkage_topics == ("/sinkage_laser",)
    assert summary.suggested_sinkage_offset_m == 0.288  # the first range, to the millimetre
    assert json.loads(json.dumps(summary.to_dict()))["suggested_sinkage_offset_m"] == 0.288


def test_a_bag_that_starts_moving_suggests_no_offset(tmp_path: Path, capsys) -> None:
    bag = _sinkage_bag(tmp_path / "bag", [1.0, 1.0, 1.0], [0.27, 0.26, 0.26])
    assert inspect_bag(bag).suggested_sinkage_offset_m is None
    assert main(["inspect", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "--sinkage-offset-m M --out est.csv" in out
    assert "note: /sinkage_laser is a sensor_msgs/Range, a distance to the ground: replace M" in out


def test_a_float64_sinkage_needs_no_offset(tmp_path: Path) -> None:
    bag = _sinkage_bag(tmp_path / "bag", [0.0, 0.0], [0.01, 0.01], "std_msgs/msg/Float64")
    summary = inspect_bag(bag)
    assert summary.suggested_mapping["sinkage"] == "/sinkage_laser"
    assert summary.range_sinkage_topics == ()
    assert summary.suggested_sinkage_offset_m is None


def test_a_navsatfix_topic_is_suggested_as_the_gps_position(tmp_path: Path) -> None:
    summary = inspect_bag(write_positions_bag(tmp_path / "bag"))
    assert summary.suggested_positions["gps"] == "/fix"


def test_an_odometry_topic_is_suggested_as_the_position(tmp_path: Path) -> None:
    summary = inspect_bag(write_bag(tmp_path / "bag", drive_messages()))
    assert summary.suggested_positions == {"position": "/odom"}


def test_a_bag_without_a_fix_or_an_odometry_suggests_no_position(tmp_path: Path) -> None:
    summary = inspect_bag(write_bag(tmp_path / "bag", twist_drive_messages()))
    assert summary.suggested_positions == {}


def test_the_position_keys_stay_out_of_the_suggested_map(tmp_path: Path) -> None:
    # a bag read without a map uses the suggested map: it has no position columns
    summary = inspect_bag(write_positions_bag(tmp_path / "bag"))
    assert not {"gps", "position"} & set(summary.suggested_mapping)


def test_the_json_summary_has_the_suggested_positions(tmp_path: Path) -> None:
    data = json.loads(json.dumps(inspect_bag(write_positions_bag(tmp_path / "bag")).to_dict()))
    assert data["suggested_positions"] == {"gps": "/fix", "position": "/odom"}
