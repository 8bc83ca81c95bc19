"""ROS 2 bags with several wheels: ``wheels=`` from one JointState, per-wheel keys, torque."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest
from io_bag_helpers import (
    BagMessage,
    float64,
    joint_state,
    joint_state_efforts,
    odometry,
    range_msg,
    write_bag,
)

from terratrac.cli import main
from terratrac.cli._options import add_topic_options, topic_map_from_args
from terratrac.errors import ConfigError, InputError
from terratrac.io import inspect_bag, load_topic_map, log_layout, open_log, read_log
from terratrac.io.bag import parse_topic_map, wheel_joints

T0 = 1_700_000_000_000_000_000
MS = 1_000_000
JOINTS = ("J_fl", "J_fr", "J_rl", "J_rr")
WHEELS_MAP = {"body_speed": "/odom", "wheels": "/joint_states:" + ",".join(JOINTS)}


def _source(n: int = 40) -> dict[str, np.ndarray]:
    """The signals the bag carries, per wheel position (independent of the reader)."""
    rng = np.random.default_rng(11)
    # time as the reader computes it from integer ns stamps: exact
    out = {"time_s": np.arange(n) * 10 * MS / 1e9, "body_speed_mps": rng.uniform(0.5, 1.5, n)}
    for position in ("fl", "fr", "rl", "rr"):
        out[f"wheel_speed_radps_{position}"] = rng.uniform(1.0, 5.0, n)
        out[f"wheel_torque_nm_{position}"] = rng.normal(100.0, 20.0, n)
    return out


def _four_wheel_messages(
    source: dict[str, np.ndarray], names: tuple[str, ...] = JOINTS, *, efforts: bool = True
) -> list[BagMessage]:
    """JointState (four joints, velocity and effort) and Odometry at one rate, same stamps."""
    by_joint = dict(zip(JOINTS, ("fl", "fr", "rl", "rr"), strict=True))
    out: list[BagMessage] = []
    for i in range(source["time_s"].size):
        t = T0 + i * 10 * MS
        velocity = [source[f"wheel_speed_radps_{by_joint[j]}"][i] for j in names]
        effort = [source[f"wheel_torque_nm_{by_joint[j]}"][i] for j in names] if efforts else []
        msg = joint_state_efforts(t, names, velocity, effort)
        out.append(("/joint_states", "sensor_msgs/msg/JointState", t, msg))
        out.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, source["body_speed_mps"][i])))
    return out


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_wheels_from_one_joint_state_equal_the_source(tmp_path: Path, storage: str) -> None:
    source = _source()
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(source), storage)
    log = read_log(bag, topics=WHEELS_MAP)
    assert list(log) == [
        "time_s",
        "body_speed_mps",
        *(
            f"{q}_{p}"
            for p in ("fl", "fr", "rl", "rr")
            for q in ("wheel_speed_radps", "wheel_torque_nm")
        ),
    ]
    for name, values in source.items():
        np.testing.assert_array_equal(log[name], values, err_msg=name)
    layout = log_layout(log)
    assert layout.wheels == ("fl", "fr", "rl", "rr")
    assert all(w.routes == ("torque",) for w in layout.per_wheel)


def test_joints_are_found_by_name_in_any_order(tmp_path: Path) -> None:
    source = _source()
    shuffled = ("J_rr", "J_fl", "J_rl", "J_fr")
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(source, shuffled))
    log = read_log(bag, topics=WHEELS_MAP)
    for name, values in source.items():
        np.testing.assert_array_equal(log[name], values, err_msg=name)


def test_fewer_joint_names_are_the_first_positions(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(_source()))
    log = read_log(bag, topics={"body_speed": "/odom", "wheels": "/joint_states:J_fl,J_fr"})
    assert {c for c in log if c.endswith(("_rl", "_rr"))} == set()
    assert "wheel_torque_nm_fr" in log


def test_named_positions_pick_any_wheels(tmp_path: Path) -> None:
    source = _source()
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(source))
    log = read_log(bag, topics={"body_speed": "/odom", "wheels": "/joint_states:rr=J_rr, fl=J_fl"})
    assert [c for c in log if c.startswith("wheel_")] == [
        "wheel_speed_radps_fl",
        "wheel_torque_nm_fl",
        "wheel_speed_radps_rr",
        "wheel_torque_nm_rr",
    ]
    np.testing.assert_array_equal(log["wheel_torque_nm_rr"], source["wheel_torque_nm_rr"])


def test_wheels_from_the_cli_map_flag_and_from_toml(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    add_topic_options(parser)
    value = "/joint_states:" + ",".join(JOINTS)
    args = parser.parse_args(["--map", f"wheels={value}", "--map", "body_speed=/odom"])
    assert topic_map_from_args(args) == WHEELS_MAP  # the commas survive
    named = parser.parse_args(["--map", "wheels=/joint_states:fl=J_fl,rr=J_rr"])
    assert topic_map_from_args(named) == {"wheels": "/joint_states:fl=J_fl,rr=J_rr"}
    toml = tmp_path / "map.toml"
    toml.write_text(f'[map]\nbody_speed = "/odom"\nwheels = "{value}"\n')
    assert load_topic_map(toml) == WHEELS_MAP
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(_source()))
    np.testing.assert_array_equal(
        read_log(bag, topics=toml)["wheel_torque_nm_rl"], _source()["wheel_torque_nm_rl"]
    )


def test_a_joint_state_without_efforts_gives_no_torque_column(tmp_path: Path) -> None:
    source = _source()
    messages = _four_wheel_messages(source, efforts=False)
    for i, t_s in enumerate(source["time_s"]):  # a sinkage on the front-left wheel
        t = T0 + round(t_s * 1e9)
        messages.append(("/sinkage", "std_msgs/msg/Float64", t, float64(0.01 + 0.001 * i)))
    bag = write_bag(tmp_path / "bag", messages)
    reader = open_log(
        bag,
        topics={"body_speed": "/odom", "wheels": "/joint_states:J_fl", "sinkage_fl": "/sinkage"},
    )
    assert reader.columns == ["time_s", "body_speed_mps", "wheel_speed_radps_fl", "sinkage_m_fl"]
    assert reader.warnings == (
        f"{bag}: JointState topic '/joint_states' carries no efforts for joints J_fl "
        "(map.wheels): no wheel_torque_nm_fl",
    )
    # four wheels and no other route: refused in one line that says why
    with pytest.raises(InputError) as info:
        open_log(bag, topics=WHEELS_MAP)
    message = str(info.value)
    assert "wheel fl: missing column 'sinkage_m_fl'" in message
    assert "JointState topic '/joint_states' carries no efforts for joints J_fl, J_fr" in message
    assert "\n" not in message


def test_efforts_of_some_joints_only_drop_the_other_torques(tmp_path: Path) -> None:
    source = _source(5)
    messages: list[BagMessage] = []
    for i in range(5):  # efforts of fl and fr only, in every message
        t = T0 + i * 10 * MS
        velocity = [source[f"wheel_speed_radps_{p}"][i] for p in ("fl", "fr", "rl", "rr")]
        effort = [source[f"wheel_torque_nm_{p}"][i] for p in ("fl", "fr")]
        msg = joint_state_efforts(t, JOINTS, velocity, effort)
        messages.append(("/joint_states", "sensor_msgs/msg/JointState", t, msg))
        messages.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, 1.0)))
        messages.append(("/z_rl", "std_msgs/msg/Float64", t, float64(0.01)))
        messages.append(("/z_rr", "std_msgs/msg/Float64", t, float64(0.02)))
    topics = {**WHEELS_MAP, "sinkage_rl": "/z_rl", "sinkage_rr": "/z_rr"}
    reader = open_log(write_bag(tmp_path / "bag", messages), topics=topics)
    assert "wheel_torque_nm_fr" in reader.columns
    assert "wheel_torque_nm_rl" not in reader.columns
    (warning,) = reader.warnings
    assert "carries no efforts for joints J_rl, J_rr (map.wheels)" in warning
    assert warning.endswith("no wheel_torque_nm_rl, wheel_torque_nm_rr")


def test_a_message_with_a_shorter_effort_gives_nan(tmp_path: Path) -> None:
    source = _source(5)
    messages = _four_wheel_messages(source)
    t = T0 + 20 * MS  # the third JointState carries efforts of the first two joints only
    velocity = [source[f"wheel_speed_radps_{p}"][2] for p in ("fl", "fr", "rl", "rr")]
    effort = [source[f"wheel_torque_nm_{p}"][2] for p in ("fl", "fr")]
    messages[4] = (
        "/joint_states",
        "sensor_msgs/msg/JointState",
        t,
        joint_state_efforts(t, JOINTS, velocity, effort),
    )
    log = read_log(write_bag(tmp_path / "bag", messages), topics=WHEELS_MAP)
    assert np.isnan(log["wheel_torque_nm_rl"][2])
    assert np.isnan(log["wheel_torque_nm_rr"][2])
    assert log["wheel_torque_nm_fr"][2] == source["wheel_torque_nm_fr"][2]
    assert np.isfinite(np.delete(log["wheel_torque_nm_rr"], 2)).all()


def test_torque_and_current_from_float64_topics_per_wheel(tmp_path: Path) -> None:
    messages: list[BagMessage] = []
    for k in range(11):  # torque of fl at 100 Hz: the timeline (no sinkage)
        t = T0 + k * 10 * MS
        messages.append(("/torque_fl", "std_msgs/msg/Float64", t, float64(50.0 + k)))
        messages.append(("/js", "sensor_msgs/msg/JointState", t, joint_state(t, {"w_fl": 3.0})))
        messages.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, 1.0)))
    for k, amps in enumerate([10.0, 20.0, 40.0]):  # current of rr at 20 Hz
        t = T0 + k * 50 * MS
        messages.append(("/current_rr", "std_msgs/msg/Float64", t, float64(amps)))
        messages.append(("/slip_rr", "std_msgs/msg/Float64", t, float64(0.1)))
    topics = {
        "body_speed": "/odom",
        "wheel_speed_fl": "/js",
        "torque_fl": "/torque_fl",
        "current_rr": "/current_rr",
        "slip_rr": "/slip_rr",
    }
    log = read_log(write_bag(tmp_path / "bag", messages), topics=topics)
    np.testing.assert_allclose(log["time_s"], np.arange(11) * 0.01, atol=1e-12)
    np.testing.assert_array_equal(log["wheel_torque_nm_fl"], 50.0 + np.arange(11))
    # hand-computed: 10 -> 20 A over 0..0.05 s, 20 -> 40 A over 0.05..0.10 s
    expected = [10, 12, 14, 16, 18, 20, 24, 28, 32, 36, 40]
    np.testing.assert_allclose(log["motor_current_a_rr"], expected, rtol=1e-12)
    layout = log_layout(log)
    assert layout.wheels == ("fl", "rr")
    assert layout.wheel("rr").routes == ("torque",)
    assert not layout.wheel("rr").slip_from_speeds


def test_torque_from_a_joint_state_effort_and_one_wheel_torque(tmp_path: Path) -> None:
    source = _source(10)
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(source))
    log = read_log(
        bag,
        topics={
            "body_speed": "/odom",
            "wheel_speed": "/joint_states:J_fr",
            "torque": "/joint_states:J_fr",
        },
    )
    assert list(log) == ["time_s", "body_speed_mps", "wheel_speed_radps", "wheel_torque_nm"]
    np.testing.assert_array_equal(log["wheel_torque_nm"], source["wheel_torque_nm_fr"])


def test_a_torque_key_on_a_joint_state_without_efforts_is_refused(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(_source(5), efforts=False))
    with pytest.raises(
        InputError, match=r"carries no effort for joint 'J_rl' \(mapped to torque_rl\)"
    ):
        open_log(
            bag,
            topics={
                "body_speed": "/odom",
                "wheel_speed_rl": "/joint_states:J_rl",
                "torque_rl": "/joint_states:J_rl",
            },
        )


def test_a_per_wheel_key_replaces_what_wheels_gives(tmp_path: Path) -> None:
    source = _source(10)
    messages = _four_wheel_messages(source)
    for i, t_s in enumerate(source["time_s"]):
        t = T0 + round(t_s * 1e9)
        messages.append(("/torque_fl", "std_msgs/msg/Float64", t, float64(-float(i))))
    log = read_log(
        write_bag(tmp_path / "bag", messages), topics={**WHEELS_MAP, "torque_fl": "/torque_fl"}
    )
    np.testing.assert_array_equal(log["wheel_torque_nm_fl"], -np.arange(10.0))
    np.testing.assert_array_equal(log["wheel_torque_nm_fr"], source["wheel_torque_nm_fr"])


def test_range_sinkage_offsets_are_learned_per_wheel(tmp_path: Path) -> None:
    # fl's laser hangs 0.30 m, rr's 0.40 m above undisturbed ground; 50 samples standing
    # (all speeds 0), then 50 rolling with 10 mm (fl) and 20 mm (rr) of sinkage
    messages: list[BagMessage] = []
    for k in range(100):
        t = T0 + k * 10 * MS
        moving = k >= 50
        z_fl, z_rr = (0.010, 0.020) if moving else (0.0, 0.0)
        omega = 3.0 if moving else 0.0
        messages.append(("/laser_fl", "sensor_msgs/msg/Range", t, range_msg(t, 0.30 - z_fl)))
        messages.append(("/laser_rr", "sensor_msgs/msg/Range", t, range_msg(t, 0.40 - z_rr)))
        messages.append(
            (
                "/joint_states",
                "sensor_msgs/msg/JointState",
                t,
                joint_state(t, {"a": omega, "d": omega}),
            )
        )
        messages.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, 1.0 if moving else 0.0)))
    topics = {
        "body_speed": "/odom",
        "wheels": "/joint_states:fl=a,rr=d",
        "sinkage_fl": "/laser_fl",
        "sinkage_rr": "/laser_rr",
    }
    reader = open_log(
        write_bag(tmp_path / "bag", messages), topics=topics, sinkage_offset_m="learn"
    )
    f32 = lambda x: float(np.float32(x))  # noqa: E731 - Range carries float32
    assert reader.sinkage_offsets_m == {"sinkage_m_fl": f32(0.30), "sinkage_m_rr": f32(0.40)}  # type: ignore[attr-defined]
    assert reader.sinkage_offsets_samples == {"sinkage_m_fl": 50, "sinkage_m_rr": 50}  # type: ignore[attr-defined]
    assert reader.sinkage_offset_m == f32(0.30)  # type: ignore[attr-defined]
    log = read_log(write_bag(tmp_path / "bag2", messages), topics=topics, sinkage_offset_m="learn")
    # float32 ranges: 0.3 and 0.01 each within 2^-24 relative, so 1e-7 m
    np.testing.assert_allclose(log["sinkage_m_fl"][50:], 0.010, atol=1e-7)
    np.testing.assert_allclose(log["sinkage_m_rr"][50:], 0.020, atol=1e-7)
    np.testing.assert_allclose(log["sinkage_m_rr"][:50], 0.0, atol=1e-7)


def test_an_offset_without_a_range_sinkage_is_refused(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(_source(5)))
    with pytest.raises(InputError, match="the topic map has no sinkage topic"):
        open_log(bag, topics=WHEELS_MAP, sinkage_offset_m=0.3)


# -- the topic map's checks -------------------------------------------------------


@pytest.mark.parametrize(
    ("mapping", "key", "words"),
    [
        ({"body_speed": "/o", "wheels": "/js"}, "map.wheels", "needs the wheels' joint names"),
        ({"body_speed": "/o", "wheels": "/js:a,b,c,d,e"}, "map.wheels", "has 5 joints"),
        ({"body_speed": "/o", "wheels": "/js:fll=a"}, "map.wheels", "did you mean 'fl'"),
        (
            {"body_speed": "/o", "wheels": "/js:fl=a,b"},
            "map.wheels",
            "every joint as position=joint",
        ),
        ({"body_speed": "/o", "wheels": "/js:a,a"}, "map.wheels", "names joint 'a' for two wheels"),
        ({"body_speed": "/o", "wheels": "/js:fl=a,fl=b"}, "map.wheels", "gives wheel fl twice"),
        ({"body_speed": "/o", "wheels": "/js:a,,c"}, "map.wheels", "empty joint name"),
        ({"wheels": "/js:a,b"}, "map.wheels", "wheel fl lacks body_speed (each wheel needs"),
        (
            {"sinkage": "/s", "slip": "/p", "wheels": "/js:a"},
            "map",
            "mixes one-wheel keys (sinkage)",
        ),
        ({"sinkage": "/s", "slip": "/p", "torque_rr": "/t"}, "map", "mixes one-wheel keys"),
        ({"sinkage_fr": "/s"}, "map", "wheel fr lacks body_speed, wheel_speed_fr"),
        (
            {"slip_rl": "/s", "load_rl": "/l"},
            "map",
            "wheel rl lacks sinkage_rl, torque_rl or current_rl",
        ),
        (
            {"wheels": "/js:a", "slip_fr": "/s", "body_speed": "/o"},
            "map",
            "wheel fr lacks sinkage_fr",
        ),
        ({"torque_fl": "odom", "slip_fl": "/s"}, "map.torque_fl", "a topic name starting with '/'"),
    ],
)
def test_bad_wheel_maps_name_the_key(mapping: dict[str, str], key: str, words: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_topic_map(mapping, "map.toml")
    assert info.value.key == key
    assert str(info.value).startswith(f"map.toml: {key}: ")
    assert words in str(info.value)


@pytest.mark.parametrize(
    "mapping",
    [
        {"body_speed": "/o", "wheels": "/js:a,b,c,d"},
        {"current_fl": "/c", "slip_fl": "/s"},
        {"torque": "/js:w", "slip": "/s"},  # a one-wheel map with the torque route
        {"body_speed": "/o", "wheels": "/js:a", "slip_rr": "/s", "sinkage_rr": "/z"},
    ],
)
def test_good_wheel_maps_parse(mapping: dict[str, str]) -> None:
    assert set(parse_topic_map(mapping)) == set(mapping)


def test_wheel_joints_parses_both_forms() -> None:
    assert wheel_joints("a, b") == {"fl": "a", "fr": "b"}
    assert wheel_joints("rl=c,fr=b") == {"fr": "b", "rl": "c"}  # WHEEL_POSITIONS order


# -- inspection ------------------------------------------------------------------------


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
    source = _source(5)
    messages = []
    order = [3, 0, 2, 1]
    for topic, msgtype, t, msg in _four_wheel_messages(source):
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
    source = _source(5)
    messages = _four_wheel_messages(source, names=JOINTS, efforts=False)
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
    bag = write_bag(tmp_path / "bag", _four_wheel_messages(_source(5)))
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
