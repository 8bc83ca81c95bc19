"""ROS 2 bags (sqlite3 and MCAP) read as drive logs: reading, time ordering, alignment, errors,
and several wheels: ``wheels=`` from one JointState, per-wheel keys, torque."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from io_bag_helpers import (
    DRIVE_MAP,
    FOUR_JOINTS,
    USER_FOUR_WHEEL_MAP,
    USER_OFFSET_M,
    BagMessage,
    drive_messages,
    float64,
    four_wheel_messages,
    four_wheel_source,
    imu,
    joint_state,
    joint_state_efforts,
    nav_sat_fix,
    odometry,
    range_msg,
    twist_drive_messages,
    twist_stamped,
    user_drive_messages,
    write_bag,
    write_store_bag,
)
from terratrac.cli._options import add_topic_options, topic_map_from_args
from terratrac.errors import InputError
from terratrac.io import align_stream, load_topic_map, log_layout, open_log, read_log
from terratrac.io.bag import BagLogReader
from terratrac.io.bag_positions import OdomOrigin

T0 = 1_700_000_000_000_000_000
MS = 1_000_000


def _expected(n: int = 20) -> dict[str, np.ndarray]:
    i = np.arange(n)
    return {
        "time_s": i * 0.01,
        "body_speed_mps": 0.5 + 0.01 * i,
        "wheel_speed_radps": 1.5 + 0.02 * i,
        # sensor_msgs/Range carries float32
        "sinkage_m": (0.01 + 0.001 * i).astype(np.float32).astype(np.float64),
        "wheel_load_kn": 2.45 + 0.001 * i,
    }


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_bag_round_trip(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages(), storage)
    log = read_log(bag, topics=DRIVE_MAP)
    expected = _expected()
    assert list(log) == list(expected)
    for name, values in expected.items():
        np.testing.assert_allclose(log[name], values, rtol=0, atol=1e-12, err_msg=name)


@pytest.mark.parametrize(("storage", "suffix"), [("sqlite3", ".db3"), ("mcap", ".mcap")])
def test_single_storage_file_reads_like_the_directory(
    tmp_path: Path, storage: str, suffix: str
) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages(), storage)
    (storage_file,) = bag.glob(f"*{suffix}")
    from_file = read_log(storage_file, topics=DRIVE_MAP)
    from_dir = read_log(bag, topics=DRIVE_MAP)
    for name, values in from_dir.items():
        np.testing.assert_array_equal(from_file[name], values)


def test_time_origin_is_the_first_sinkage_stamp(tmp_path: Path) -> None:
    reader = open_log(write_bag(tmp_path / "bag", drive_messages()), topics=DRIVE_MAP)
    assert reader.time_origin_ns == T0  # type: ignore[attr-defined]


def test_chunks_of_a_bag_match_one_read(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages(23))
    chunks = list(open_log(bag, topics=DRIVE_MAP, chunk_rows=5))
    assert [len(c) for c in chunks] == [5, 5, 5, 5, 3]
    assert [c.first_line for c in chunks] == [1, 6, 11, 16, 21]
    whole = read_log(bag, topics=DRIVE_MAP)
    np.testing.assert_array_equal(
        np.concatenate([c.columns["sinkage_m"] for c in chunks]), whole["sinkage_m"]
    )


def test_topic_map_from_toml(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages())
    toml = tmp_path / "map.toml"
    toml.write_text("[map]\n" + "".join(f'{k} = "{v}"\n' for k, v in DRIVE_MAP.items()))
    assert load_topic_map(toml) == DRIVE_MAP
    log = read_log(bag, topics=toml)
    np.testing.assert_allclose(log["wheel_load_kn"], _expected()["wheel_load_kn"])


# -- time ordering and alignment -------------------------------------------------


def test_out_of_order_messages_are_sorted_by_header_stamp(tmp_path: Path) -> None:
    stamps = [T0 + k * 10 * MS for k in (0, 2, 1, 4, 3)]
    messages: list[BagMessage] = []
    for receive, stamp in enumerate(stamps):
        # Receive times are in write order; only the header stamps are shuffled.
        rx = T0 + receive * 10 * MS
        value = (stamp - T0) / 1e9
        messages.append(("/sinkage", "sensor_msgs/msg/Range", rx, range_msg(stamp, value)))
        messages.append(("/odom", "nav_msgs/msg/Odometry", rx, odometry(stamp, 10 * value)))
        messages.append(("/slip", "std_msgs/msg/Float64", rx, float64(0.1)))
    log = read_log(
        write_bag(tmp_path / "bag", messages),
        topics={"sinkage": "/sinkage", "slip": "/slip", "body_speed": "/odom"},
    )
    np.testing.assert_allclose(log["time_s"], [0, 0.01, 0.02, 0.03, 0.04], atol=1e-12)
    np.testing.assert_allclose(log["sinkage_m"], log["time_s"], atol=1e-12)
    np.testing.assert_allclose(log["body_speed_mps"], 10 * log["time_s"], atol=1e-12)


def test_slower_stream_is_linearly_interpolated_onto_sinkage_times(tmp_path: Path) -> None:
    messages: list[BagMessage] = []
    for k in range(11):  # sinkage at 100 Hz, t = 0 .. 0.10 s
        t = T0 + k * 10 * MS
        messages.append(("/sinkage", "sensor_msgs/msg/Range", t, range_msg(t, 0.01)))
    for k, speed in enumerate([1.0, 2.0, 4.0]):  # body speed at 20 Hz, t = 0, 0.05, 0.10 s
        t = T0 + k * 50 * MS
        messages.append(("/vel", "geometry_msgs/msg/TwistStamped", t, twist_stamped(t, speed)))
    for k, omega in enumerate([3.0, 1.0]):  # wheel speed at 10 Hz, t = 0, 0.10 s
        t = T0 + k * 100 * MS
        messages.append(("/js", "sensor_msgs/msg/JointState", t, joint_state(t, {"w": omega})))
    log = read_log(
        write_bag(tmp_path / "bag", messages),
        topics={"sinkage": "/sinkage", "body_speed": "/vel", "wheel_speed": "/js"},
    )
    # Hand-computed: v goes 1 -> 2 over 0..0.05 s and 2 -> 4 over 0.05..0.10 s.
    expected_v = [1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.4, 2.8, 3.2, 3.6, 4.0]
    # w goes 3 -> 1 over 0..0.10 s; the single joint needs no name.
    expected_w = [3.0, 2.8, 2.6, 2.4, 2.2, 2.0, 1.8, 1.6, 1.4, 1.2, 1.0]
    np.testing.assert_allclose(log["body_speed_mps"], expected_v, rtol=1e-12)
    np.testing.assert_allclose(log["wheel_speed_radps"], expected_w, rtol=1e-12)


def test_samples_outside_a_stream_or_in_a_long_gap_are_flagged(tmp_path: Path) -> None:
    messages: list[BagMessage] = []
    for k in range(0, 101, 10):  # sinkage every 0.1 s, t = 0 .. 1.0 s
        t = T0 + k * 10 * MS
        messages.append(("/sinkage", "std_msgs/msg/Float64", t, float64(0.01)))
    # slip from 0.1 to 0.8 s with a 0.4 s hole between 0.3 and 0.7 s
    for k in (10, 20, 30, 70, 80):
        t = T0 + k * 10 * MS
        messages.append(("/slip", "std_msgs/msg/Float64", t, float64(k / 100)))
    log = read_log(
        write_bag(tmp_path / "bag", messages), topics={"sinkage": "/sinkage", "slip": "/slip"}
    )
    nan = np.nan
    expected = [nan, 0.1, 0.2, 0.3, nan, nan, nan, 0.7, 0.8, nan, nan]
    np.testing.assert_allclose(log["slip"], expected, atol=1e-12)


def test_align_stream_hand_computed() -> None:
    out = align_stream(
        np.array([-1.0, 0.0, 0.5, 1.0, 1.25, 3.0, 4.5, 5.0, 6.0]),
        np.array([1.0, 0.0, 5.0, 3.0]),  # unsorted on purpose
        np.array([10.0, 0.0, 50.0, 30.0]),
        max_gap_s=1.5,
    )
    # 0..1 and 1..3 are short enough... 1..3 is 2 s > 1.5: flagged except at 1 and 3.
    expected = [np.nan, 0.0, 5.0, 10.0, np.nan, 30.0, np.nan, 50.0, np.nan]
    np.testing.assert_allclose(out, expected)


def test_align_stream_keeps_the_last_of_duplicate_stamps() -> None:
    out = align_stream(np.array([0.0, 0.5]), np.array([0.0, 0.0, 1.0]), np.array([7.0, 1.0, 2.0]))
    np.testing.assert_allclose(out, [1.0, np.nan])


def test_align_stream_propagates_faults() -> None:
    out = align_stream(
        np.array([0.05, 0.15]), np.array([0.0, 0.1, 0.2]), np.array([1.0, np.nan, 1.0])
    )
    assert np.isnan(out).all()


def test_streams_on_different_clocks_are_refused_with_a_hint(tmp_path: Path) -> None:
    messages: list[BagMessage] = []
    for k in range(5):
        rx = T0 + k * 10 * MS
        messages.append(("/sinkage", "std_msgs/msg/Float64", rx, float64(0.01)))
        # header stamps on simulation time (starting at 0) while the bag runs on wall time
        messages.append(("/odom", "nav_msgs/msg/Odometry", rx, odometry(1 + k * 10 * MS, 1.0)))
        messages.append(("/slip", "std_msgs/msg/Float64", rx, float64(0.1)))
    bag = write_bag(tmp_path / "bag", messages)
    topics = {"sinkage": "/sinkage", "slip": "/slip", "body_speed": "/odom"}
    with pytest.raises(InputError, match="different clocks"):
        open_log(bag, topics=topics)
    log = read_log(bag, topics=topics, use_receive_time=True)
    np.testing.assert_array_equal(log["body_speed_mps"], np.ones(5))


# -- errors ----------------------------------------------------------------------------


def test_missing_topic_lists_the_bag_topics(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages())
    with pytest.raises(InputError) as info:
        open_log(bag, topics={**DRIVE_MAP, "body_speed": "/gps/odom"})
    message = str(info.value)
    assert "bag" in message
    assert "'/gps/odom'" in message
    assert "/odom [nav_msgs/msg/Odometry]" in message
    assert "/sinkage [sensor_msgs/msg/Range]" in message


def test_no_topic_map_and_no_guess_lists_the_topics(tmp_path: Path) -> None:
    messages: list[BagMessage] = [("/chatter", "std_msgs/msg/Float64", T0, float64(1.0))]
    with pytest.raises(
        InputError, match=r"cannot guess the topic map.*/chatter \[std_msgs/msg/Float64\]"
    ):
        open_log(write_bag(tmp_path / "bag", messages))


# -- without a topic map ---------------------------------------------------------------


def test_open_without_a_map_uses_the_suggestion(tmp_path: Path) -> None:
    reader = open_log(write_bag(tmp_path / "bag", drive_messages()))
    assert reader.columns == [
        "time_s",
        "body_speed_mps",
        "wheel_speed_radps",
        "sinkage_m",
        "wheel_load_kn",
    ]


# -- several wheels: one JointState, per-wheel keys, torque -----------------------------
WHEELS_MAP = {"body_speed": "/odom", "wheels": "/joint_states:" + ",".join(FOUR_JOINTS)}


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_wheels_from_one_joint_state_equal_the_source(tmp_path: Path, storage: str) -> None:
    source = four_wheel_source()
    bag = write_bag(tmp_path / "bag", four_wheel_messages(source), storage)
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
    source = four_wheel_source()
    shuffled = ("J_rr", "J_fl", "J_rl", "J_fr")
    bag = write_bag(tmp_path / "bag", four_wheel_messages(source, shuffled))
    log = read_log(bag, topics=WHEELS_MAP)
    for name, values in source.items():
        np.testing.assert_array_equal(log[name], values, err_msg=name)


def test_fewer_joint_names_are_the_first_positions(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", four_wheel_messages(four_wheel_source()))
    log = read_log(bag, topics={"body_speed": "/odom", "wheels": "/joint_states:J_fl,J_fr"})
    assert {c for c in log if c.endswith(("_rl", "_rr"))} == set()
    assert "wheel_torque_nm_fr" in log


def test_named_positions_pick_any_wheels(tmp_path: Path) -> None:
    source = four_wheel_source()
    bag = write_bag(tmp_path / "bag", four_wheel_messages(source))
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
    value = "/joint_states:" + ",".join(FOUR_JOINTS)
    args = parser.parse_args(["--map", f"wheels={value}", "--map", "body_speed=/odom"])
    assert topic_map_from_args(args) == WHEELS_MAP  # the commas survive
    named = parser.parse_args(["--map", "wheels=/joint_states:fl=J_fl,rr=J_rr"])
    assert topic_map_from_args(named) == {"wheels": "/joint_states:fl=J_fl,rr=J_rr"}
    toml = tmp_path / "map.toml"
    toml.write_text(f'[map]\nbody_speed = "/odom"\nwheels = "{value}"\n')
    assert load_topic_map(toml) == WHEELS_MAP
    bag = write_bag(tmp_path / "bag", four_wheel_messages(four_wheel_source()))
    np.testing.assert_array_equal(
        read_log(bag, topics=toml)["wheel_torque_nm_rl"], four_wheel_source()["wheel_torque_nm_rl"]
    )


def test_a_joint_state_without_efforts_gives_no_torque_column(tmp_path: Path) -> None:
    source = four_wheel_source()
    messages = four_wheel_messages(source, efforts=False)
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
    source = four_wheel_source(5)
    messages: list[BagMessage] = []
    for i in range(5):  # efforts of fl and fr only, in every message
        t = T0 + i * 10 * MS
        velocity = [source[f"wheel_speed_radps_{p}"][i] for p in ("fl", "fr", "rl", "rr")]
        effort = [source[f"wheel_torque_nm_{p}"][i] for p in ("fl", "fr")]
        msg = joint_state_efforts(t, FOUR_JOINTS, velocity, effort)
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
    source = four_wheel_source(5)
    messages = four_wheel_messages(source)
    t = T0 + 20 * MS  # the third JointState carries efforts of the first two joints only
    velocity = [source[f"wheel_speed_radps_{p}"][2] for p in ("fl", "fr", "rl", "rr")]
    effort = [source[f"wheel_torque_nm_{p}"][2] for p in ("fl", "fr")]
    messages[4] = (
        "/joint_states",
        "sensor_msgs/msg/JointState",
        t,
        joint_state_efforts(t, FOUR_JOINTS, velocity, effort),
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
    source = four_wheel_source(10)
    bag = write_bag(tmp_path / "bag", four_wheel_messages(source))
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
    bag = write_bag(tmp_path / "bag", four_wheel_messages(four_wheel_source(5), efforts=False))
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
    source = four_wheel_source(10)
    messages = four_wheel_messages(source)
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
    bag = write_bag(tmp_path / "bag", four_wheel_messages(four_wheel_source(5)))
    with pytest.raises(InputError, match="the topic map has no sinkage topic"):
        open_log(bag, topics=WHEELS_MAP, sinkage_offset_m=0.3)


def test_imu_topic_gives_the_forward_specific_force_and_the_pitch_nose_up(tmp_path: Path) -> None:
    # standing nose up on an 8 deg slope, then accelerating: f_x = dV/dt + g sin(pitch)
    n = 20
    half = np.radians(-8.0) / 2  # REP-103: a negative rotation about y lifts the nose
    nose_up = (0.0, float(np.sin(half)), 0.0, float(np.cos(half)))
    force = 9.81 * np.sin(np.radians(8.0)) + 0.05 * np.arange(n)
    messages = drive_messages(n)
    for i in range(n):
        t = T0 + i * 10 * MS
        messages.append(("/imu", "sensor_msgs/msg/Imu", t, imu(t, float(force[i]), nose_up)))
    bag = write_bag(tmp_path / "bag", messages)
    log = read_log(bag, topics={**DRIVE_MAP, "imu": "/imu"})
    assert list(log)[:4] == ["time_s", "body_speed_mps", "imu_accel_x_mps2", "pitch_deg"]
    np.testing.assert_array_equal(log["imu_accel_x_mps2"], force)
    np.testing.assert_allclose(log["pitch_deg"], 8.0, rtol=0, atol=1e-9)


def test_a_sinkage_on_one_wheel_of_four_reads_as_that_wheels(tmp_path: Path) -> None:
    """``sinkage=/sinkage@fl`` beside four wheels' encoders: the columns of ``sinkage_fl``."""
    bag = write_store_bag(tmp_path / "bag", user_drive_messages("humble", seconds=2.0), "humble")
    placed = BagLogReader(bag, USER_FOUR_WHEEL_MAP, sinkage_offset_m=USER_OFFSET_M)
    suffixed = {**USER_FOUR_WHEEL_MAP, "sinkage_fl": "/sinkage"}
    del suffixed["sinkage"]
    reference = BagLogReader(bag, suffixed, sinkage_offset_m=USER_OFFSET_M)
    assert placed.columns == reference.columns
    assert "sinkage_m_fl" in placed.columns
    assert "sinkage_m" not in placed.columns
    assert placed.topic_map["sinkage_fl"] == "/sinkage"
    for a, b in zip(placed, reference, strict=True):
        for name in placed.columns:
            np.testing.assert_array_equal(a.columns[name], b.columns[name])
    layout = log_layout(placed.columns)
    assert [w.position for w in layout.per_wheel] == ["fl", "fr", "rl", "rr"]
    assert layout.per_wheel[0].column("sinkage_m") == "sinkage_m_fl"


# -- positions: an odometry's pose on the map, a NavSatFix ----------------------------------------
def _positions_messages(n: int = 20, no_fix: int = 10) -> list[BagMessage]:
    """``drive_messages`` with a moving pose (x = 0.1 i, y = 0.05 i) and a fix every 5th stamp."""
    out: list[BagMessage] = []
    for topic, msgtype, t, sent in drive_messages(n):
        i = (t - T0) // (10 * MS)
        msg = sent
        if topic == "/odom":
            msg = odometry(t, float(sent.twist.twist.linear.x), x=0.1 * i, y=0.05 * i)
            if i % 5 == 0:
                fix = nav_sat_fix(t, 36.0 + 1e-5 * i, -97.0 - 2e-5 * i, -1 if i == no_fix else 0)
                out.append(("/fix", "sensor_msgs/msg/NavSatFix", t, fix))
        out.append((topic, msgtype, t, msg))
    return out


def test_a_position_topic_gives_its_pose_placed_by_the_origin(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _positions_messages())
    origin = OdomOrigin(500_000.0, 4_100_000.0, 90.0)  # the x axis north, y west
    log = read_log(bag, topics={**DRIVE_MAP, "position": "/odom"}, odom_origin=origin)
    assert list(log)[:4] == ["time_s", "body_speed_mps", "x_m", "y_m"]
    i = np.arange(20)
    np.testing.assert_allclose(log["x_m"], 500_000.0 - 0.05 * i, rtol=0, atol=1e-9)
    np.testing.assert_allclose(log["y_m"], 4_100_000.0 + 0.1 * i, rtol=0, atol=1e-9)


def test_a_position_topic_without_an_origin_gives_the_frames_coordinates(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _positions_messages())
    log = read_log(bag, topics={**DRIVE_MAP, "position": "/odom"})
    np.testing.assert_array_equal(log["x_m"], 0.1 * np.arange(20))
    np.testing.assert_array_equal(log["y_m"], 0.05 * np.arange(20))


def test_an_origin_places_the_body_speed_odometry_without_a_position_key(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _positions_messages())
    origin = OdomOrigin(10.0, 20.0, 0.0)
    reader = BagLogReader(bag, DRIVE_MAP, odom_origin=origin)
    explicit = read_log(bag, topics={**DRIVE_MAP, "position": "/odom"}, odom_origin=origin)
    assert reader.topic_map["position"] == "/odom"
    (chunk,) = reader
    for name in ("x_m", "y_m"):
        np.testing.assert_array_equal(chunk.columns[name], explicit[name])


def test_without_an_origin_the_body_speed_odometry_gives_no_position(tmp_path: Path) -> None:
    log = read_log(write_bag(tmp_path / "bag", _positions_messages()), topics=DRIVE_MAP)
    assert not {"x_m", "y_m"} & set(log)


def test_a_gps_topic_gives_latitude_and_longitude_nan_without_a_fix(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _positions_messages())
    reader = BagLogReader(bag, {**DRIVE_MAP, "gps": "/fix"})
    (chunk,) = reader
    lat, lon = chunk.columns["lat_deg"], chunk.columns["lon_deg"]
    i = np.arange(20)
    # fixes at 0, 5, 15 (10 has none): interpolated up to 5, NaN where 10 brackets, past 15
    fixed = i <= 5
    np.testing.assert_allclose(lat[fixed], 36.0 + 1e-5 * i[fixed], rtol=0, atol=1e-12)
    np.testing.assert_allclose(lon[fixed], -97.0 - 2e-5 * i[fixed], rtol=0, atol=1e-12)
    assert lat[15] == 36.0 + 1e-5 * 15
    assert np.isnan(lat[6:15]).all()
    assert np.isnan(lon[6:15]).all()
    assert np.isnan(lat[16:]).all()
    assert reader.no_fix_messages == {"/fix": 1}
    assert any("'/fix' has 1 of 4 messages without a fix" in w for w in reader.warnings)


def test_every_message_with_a_fix_gives_no_warning(tmp_path: Path) -> None:
    reader = BagLogReader(
        write_bag(tmp_path / "bag", _positions_messages(no_fix=-1)), {**DRIVE_MAP, "gps": "/fix"}
    )
    assert reader.no_fix_messages == {"/fix": 0}
    assert not any("without a fix" in w for w in reader.warnings)


def test_a_gps_key_on_an_odometry_topic_is_refused(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", _positions_messages())
    with pytest.raises(InputError, match="type nav_msgs/msg/Odometry, not supported for gps"):
        open_log(bag, topics={**DRIVE_MAP, "gps": "/odom"})


def test_an_origin_with_a_twist_body_speed_is_refused(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", twist_drive_messages())
    with pytest.raises(InputError, match=r"an odometry origin .* body_speed '/odom' is geometry"):
        open_log(bag, topics=DRIVE_MAP, odom_origin=OdomOrigin())
