"""The online alignment against the offline bag reader, on the same messages.

Each test writes a bag with rosbags, reads it with :class:`BagLogReader` (the
reference: the offline alignment of ``terratrac estimate``), and feeds the
same messages in their receive order to :class:`OnlineAligner`. The two do
the same floating-point steps (NumPy's ``interp`` formula, the same seconds
since the same origin), so the rows agree to round-off: 1e-12 absolute (the
values are O(1), the stamps O(10) s; a single ulp of 10 s is 2e-15).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from io_bag_helpers import (
    TYPESTORE,
    USER_FOUR_WHEEL_MAP,
    USER_OFFSET_M,
    USER_ONE_WHEEL_MAP,
    BagMessage,
    float64,
    imu,
    joint_state_efforts,
    odometry,
    range_msg,
    user_drive_messages,
    write_bag,
    write_store_bag,
)
from ros_helpers import ORDERS, USER_TYPES, interleave, replayed_messages
from terratrac.io.bag import BagLogReader
from terratrac.io.bag_topics import parse_topic_map
from terratrac.ros.align import CLOCK_JUMP_S, MAX_BUFFERED, QUIET_AFTER_S, OnlineAligner

TOL = 1e-12
START_NS = 1_700_000_000_000_000_000
MS = 1_000_000
JOINTS = ("J_fl", "J_fr", "J_rl", "J_rr")
FOUR_MAP = {
    "body_speed": "/odom",
    "wheels": "/joint_states:" + ",".join(JOINTS),
    "sinkage_fl": "/sinkage",
    "load_fl": "/load_fl",
}
TYPES = {
    "/odom": "nav_msgs/msg/Odometry",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/sinkage": "sensor_msgs/msg/Range",
    "/load_fl": "std_msgs/msg/Float64",
}


def four_wheel_messages(
    seconds: float = 3.0, start_ns: int = START_NS, seed: int = 1
) -> list[BagMessage]:
    """Four topics at different rates, phases and latencies, with every fault the reader knows.

    The timeline ``/sinkage`` (Range) at 100 Hz with stamp jitter and two
    swapped deliveries; ``/odom`` at 50 Hz, 3 ms after, with a duplicate stamp
    and a 0.5 s dropout; ``/joint_states`` at 100 Hz delivered 15 ms late
    (efforts shorter on one message: NaN); ``/load_fl`` at 20 Hz with a NaN.
    Messages are returned in receive order, the order of the bag.
    """
    rng = np.random.default_rng(seed)
    out: list[BagMessage] = []
    n = round(seconds * 100)
    for i in range(n):
        stamp = start_ns + i * 10 * MS + int(rng.integers(-500_000, 500_000))
        receive = stamp + 1 * MS + (12 * MS if i in (40, 120) else 0)  # two late: swapped
        out.append(("/sinkage", TYPES["/sinkage"], receive, range_msg(stamp, 0.3 - 0.01 * i / n)))
        js = start_ns + i * 10 * MS + 5 * MS
        speeds = [2.0 + 0.5 * math.sin(0.05 * i + k) for k in range(4)]
        torques = [150.0 + 40.0 * math.cos(0.03 * i + k) for k in range(4)]
        if i == 77:
            torques = torques[:2]
        out.append(
            (
                "/joint_states",
                TYPES["/joint_states"],
                js + 15 * MS,
                joint_state_efforts(js, JOINTS, speeds, torques),
            )
        )
        if i % 2 == 0 and not 100 <= i < 150:
            od = start_ns + i * 10 * MS + 3 * MS
            speed = 0.6 + 0.1 * math.sin(0.02 * i)
            out.append(("/odom", TYPES["/odom"], od + 2 * MS, odometry(od, speed)))
            if i == 60:
                out.append(("/odom", TYPES["/odom"], od + 3 * MS, odometry(od, speed + 0.5)))
        if i % 5 == 0:
            load = math.nan if i == 95 else 2.45 + 0.1 * math.sin(0.01 * i)
            out.append(("/load_fl", TYPES["/load_fl"], stamp + 4 * MS, float64(load)))
    return sorted(out, key=lambda m: m[2])


def offline(
    tmp_path: Path, messages: list[BagMessage], mapping: dict[str, str], **kw: Any
) -> BagLogReader:
    return BagLogReader(write_bag(tmp_path / "bag", messages), mapping, **kw)


def online(
    messages: list[BagMessage], mapping: dict[str, str], types: dict[str, str], **kw: Any
) -> tuple[OnlineAligner, list[Any]]:
    aligner = OnlineAligner(parse_topic_map(mapping), types, **kw)
    rows = []
    for topic, msgtype, receive, msg in messages:
        rows += aligner.add(topic, wire(msg, msgtype), receive)
    rows += aligner.flush()
    return aligner, rows


def wire(msg: Any, msgtype: str) -> Any:
    """The message as a subscriber gets it: through CDR (a Range's float32 range)."""
    return TYPESTORE.deserialize_cdr(TYPESTORE.serialize_cdr(msg, msgtype), msgtype)


def assert_rows_equal(reader: BagLogReader, rows: list[Any], columns: list[str]) -> None:
    table = {name: np.concatenate([c.columns[name] for c in reader]) for name in reader.columns}
    assert columns == reader.columns
    assert len(rows) == reader.n_rows
    got_t = np.array([r.time_s for r in rows])
    np.testing.assert_allclose(got_t, table["time_s"], rtol=0, atol=TOL)
    for name in reader.columns[1:]:
        got = np.array([r.values[name] for r in rows])
        np.testing.assert_allclose(got, table[name], rtol=0, atol=TOL, equal_nan=True, err_msg=name)


def test_four_wheels_equal_the_bag_reader(tmp_path: Path) -> None:
    messages = four_wheel_messages()
    reader = offline(tmp_path, messages, FOUR_MAP, sinkage_offset_m=0.35)
    aligner, rows = online(messages, FOUR_MAP, TYPES, sinkage_offset_m=0.35)
    assert_rows_equal(reader, rows, aligner.columns)
    # the faults are in the data: NaN from the dropout, the short efforts and the NaN load
    speed = np.array([r.values["body_speed_mps"] for r in rows])
    assert np.isnan(speed).sum() >= 40
    assert any(math.isnan(r.values["wheel_torque_nm_rl"]) for r in rows)
    assert any(math.isnan(r.values["wheel_load_kn_fl"]) for r in rows)
    assert aligner.late_samples == 0
    assert not any(r.restart for r in rows)


def test_samples_wait_for_one_message_of_each_stream() -> None:
    """Bounded latency: a sample leaves with the message that completes it, not later."""
    messages = four_wheel_messages(seconds=2.0)
    aligner = OnlineAligner(parse_topic_map(FOUR_MAP), TYPES)
    newest: dict[str, int] = {}
    for topic, _, receive, msg in messages:
        before = dict(newest)
        newest[topic] = max(newest.get(topic, 0), aligner.stamp_of(msg, receive))
        for row in aligner.add(topic, msg, receive):
            # something was missing before this message: the sample was not ready earlier
            missing = [t for t in TYPES if t != "/sinkage" and before.get(t, 0) < row.stamp_ns]
            assert missing or topic == "/sinkage"
        # held: the samples up to the next message of the slowest stream (the 20 Hz load:
        # 5 samples of 10 ms); while the odometry falls silent (0.5 s, shorter than
        # QUIET_AFTER_S), until it speaks again: 50 samples more
        in_dropout = 1.0 <= (receive - START_NS) / 1e9 <= 1.52
        assert aligner.held <= (56 if in_dropout else 5)


def test_timeline_carrying_several_columns(tmp_path: Path) -> None:
    """A torque timeline from one JointState: speed and effort as sent, the body interpolated."""
    mapping = {"body_speed": "/odom", "torque": "/js:J", "wheel_speed": "/js:J"}
    types = {"/odom": TYPES["/odom"], "/js": TYPES["/joint_states"]}
    messages: list[BagMessage] = []
    for i in range(300):
        t = START_NS + i * 7 * MS
        messages.append(("/js", types["/js"], t, joint_state_efforts(t, ["J"], [1.0 + i], [i])))
        if i % 3 == 1:
            messages.append(("/odom", types["/odom"], t + MS, odometry(t - 2 * MS, 0.01 * i)))
    reader = offline(tmp_path, messages, mapping)
    aligner, rows = online(messages, mapping, types)
    assert_rows_equal(reader, rows, aligner.columns)


def test_a_bag_restarting_restarts_the_alignment(tmp_path: Path) -> None:
    """Time jumping back (a replay from the start): a new origin, as a bag of the second run."""
    first = four_wheel_messages(seconds=1.0)
    second = four_wheel_messages(seconds=1.5, start_ns=START_NS - 10_000 * MS, seed=2)
    # the receive clock jumps back too (use_sim_time and a replayed /clock), so the
    # header-less load topic, stamped with its receive time, stays on the stamps' clock
    aligner, rows = online(first + second, FOUR_MAP, TYPES)
    restarts = [k for k, r in enumerate(rows) if r.restart]
    assert len(restarts) == 1
    assert aligner.restarts == 1
    # the samples after the jump are those of a bag of the second run alone
    reader = offline(tmp_path, second, FOUR_MAP)
    assert_rows_equal(reader, rows[restarts[0] :], aligner.columns)
    assert rows[restarts[0]].time_s == 0.0


def test_late_timeline_message_is_dropped_and_counted() -> None:
    """The documented difference: a sample later than an emitted one cannot be inserted."""
    mapping = {"sinkage": "/s", "slip": "/slip"}
    types = {"/s": "std_msgs/msg/Float64", "/slip": "std_msgs/msg/Float64"}
    aligner = OnlineAligner(parse_topic_map(mapping), types)
    out = aligner.add("/slip", float64(0.1), START_NS)
    out += aligner.add("/slip", float64(0.2), START_NS + 20 * MS)
    out += aligner.add("/s", float64(0.01), START_NS + 10 * MS)
    assert [r.values["slip"] for r in out] == [pytest.approx(0.15, abs=TOL)]
    assert aligner.add("/s", float64(0.02), START_NS + 5 * MS) == []
    assert aligner.late_samples == 1


def test_memory_is_bounded() -> None:
    """A topic running on while the timeline is silent keeps at most MAX_BUFFERED messages."""
    mapping = {"sinkage": "/s", "slip": "/slip"}
    types = {"/s": "std_msgs/msg/Float64", "/slip": "std_msgs/msg/Float64"}
    aligner = OnlineAligner(parse_topic_map(mapping), types)
    for i in range(3 * MAX_BUFFERED):
        aligner.add("/slip", float64(0.1), START_NS + i * MS)
        if i % 10 == 0 and i < 1000:
            aligner.add("/s", float64(0.01), START_NS + i * MS)
    buffered = aligner._core._buffers["/slip"].stamps
    assert len(buffered) <= MAX_BUFFERED
    assert CLOCK_JUMP_S > 0.2  # a jump is longer than any gap that is interpolated


def test_imu_columns_equal_the_bag_reader(tmp_path: Path) -> None:
    """The node's ``imu=`` map: an Imu at 200 Hz, 4 ms late, interpolated as offline."""
    mapping = {**FOUR_MAP, "imu": "/imu"}
    types = {**TYPES, "/imu": "sensor_msgs/msg/Imu"}
    messages = four_wheel_messages(seconds=1.0)
    for i in range(200):
        t = START_NS + i * 5 * MS
        half = math.radians(-(5.0 + 3.0 * math.sin(0.02 * i))) / 2  # nose up 2..8 deg
        attitude = (0.0, math.sin(half), 0.0, math.cos(half))
        messages.append(
            ("/imu", types["/imu"], t + 4 * MS, imu(t, 0.5 * math.cos(0.03 * i), attitude))
        )
    messages.sort(key=lambda m: m[2])
    reader = offline(tmp_path, messages, mapping, sinkage_offset_m=0.35)
    aligner, rows = online(messages, mapping, types, sinkage_offset_m=0.35)
    assert aligner.columns[1:4] == ["body_speed_mps", "imu_accel_x_mps2", "pitch_deg"]
    assert_rows_equal(reader, rows, aligner.columns)
    pitch = np.array([r.values["pitch_deg"] for r in rows])
    assert np.nanmin(pitch) >= 2.0 - 1e-9
    assert np.nanmax(pitch) <= 8.0 + 1e-9


# -- the user's drive: other releases' bags, streams at different rates and offsets -------------
def _online_of_bag(bag: Path, mapping: dict[str, str], how: str) -> tuple[OnlineAligner, list[Any]]:
    """The bag's mapped messages as ``terratrac replay`` publishes them, in another order."""
    aligner = OnlineAligner(parse_topic_map(mapping), USER_TYPES, sinkage_offset_m=USER_OFFSET_M)
    rows = []
    for topic, receive, msg in interleave(replayed_messages(bag), how):
        rows += aligner.add(topic, msg, receive)
    rows += aligner.flush()
    return aligner, rows


@pytest.mark.parametrize("store", ["humble", "jazzy"])
@pytest.mark.parametrize("how", ORDERS)
def test_rows_equal_the_bag_reader_however_topics_interleave(
    tmp_path: Path, store: str, how: str
) -> None:
    """50, 100 and 20 Hz streams, offset stamps, late receive times: every arrival order."""
    messages = user_drive_messages(store)
    bag = write_store_bag(tmp_path / "bag", messages, store)
    for mapping in (USER_ONE_WHEEL_MAP, USER_FOUR_WHEEL_MAP):
        reader = BagLogReader(bag, mapping, sinkage_offset_m=USER_OFFSET_M)
        aligner, rows = _online_of_bag(bag, mapping, how)
        assert_rows_equal(reader, rows, aligner.columns)
        assert aligner.late_samples == 0
        # the first row has every stream, as in the bag (no stream taken as missing)
        assert all(math.isfinite(v) for v in rows[0].values.values())


@pytest.mark.parametrize("store", ["humble", "jazzy"])
def test_starting_mid_bag_equals_the_bag_of_the_messages_received(
    tmp_path: Path, store: str
) -> None:
    """A node (re)started in the middle of a drive: as the bag from its first message on."""
    messages = user_drive_messages(store)
    mapped = [m for m in messages if m[0] in USER_TYPES]
    later = mapped[len(mapped) // 2 + 3 :]  # not on a sample's boundary
    bag = write_store_bag(tmp_path / "bag", later, store)
    reader = BagLogReader(bag, USER_FOUR_WHEEL_MAP, sinkage_offset_m=USER_OFFSET_M)
    aligner, rows = _online_of_bag(bag, USER_FOUR_WHEEL_MAP, "round_robin")
    assert_rows_equal(reader, rows, aligner.columns)
    assert rows[0].time_s == 0.0


@pytest.mark.parametrize("store", ["humble", "jazzy"])
def test_dropped_messages_equal_the_bag_without_them(tmp_path: Path, store: str) -> None:
    """100 JointState messages lost on the way: as a bag that never had them."""
    messages = user_drive_messages(store)
    js = [k for k, m in enumerate(messages) if m[0] == "/joint_states"]
    lost = set(js[200:300])
    kept = [m for k, m in enumerate(messages) if k not in lost]
    bag = write_store_bag(tmp_path / "bag", kept, store)
    for mapping in (USER_ONE_WHEEL_MAP, USER_FOUR_WHEEL_MAP):
        reader = BagLogReader(bag, mapping, sinkage_offset_m=USER_OFFSET_M)
        aligner, rows = _online_of_bag(bag, mapping, "round_robin")
        assert_rows_equal(reader, rows, aligner.columns)
        # the 1 s without joint states is longer than max_gap_s: NaN wheel speeds there
        assert np.isfinite([r.values["body_speed_mps"] for r in rows[:-1]]).all()
        speeds = [r.values[aligner.columns[2]] for r in rows]
        assert np.isnan(speeds).sum() >= 15


def test_a_topic_that_stops_releases_the_rows_after_quiet_after_s() -> None:
    """A sensor that dies: the rows wait at most QUIET_AFTER_S of timeline, then carry NaN."""
    messages = [m for m in user_drive_messages("jazzy", seconds=4.0) if m[0] in USER_TYPES]
    stop_ns = messages[0][2] + 1_000_000_000
    died = [m for m in messages if m[0] != "/odom" or m[2] < stop_ns]
    aligner = OnlineAligner(parse_topic_map(USER_ONE_WHEEL_MAP), USER_TYPES)
    rows = []
    held = 0
    for topic, msgtype, receive, msg in died:
        sent = wire(msg, msgtype) if msgtype != "sensor_msgs/msg/Range" else msg
        rows += aligner.add(topic, sent, receive)
        held = max(held, aligner.held)
    assert held <= 1 + round(QUIET_AFTER_S * 20)  # 20 Hz timeline
    speed = np.array([r.values["body_speed_mps"] for r in rows])
    assert np.isfinite(speed[:15]).all()
    assert np.isnan(speed[-40:]).all()


def test_an_origin_places_the_body_speed_odometry_live_as_offline(tmp_path: Path) -> None:
    """``--odom-origin`` without a position key: the body_speed Odometry's pose, as a bag's."""
    from terratrac.io.bag_positions import OdomOrigin

    origin = OdomOrigin(500_000.0, 4_100_000.0, -45.0)
    messages = user_drive_messages("jazzy", seconds=2.0, positions=True)
    bag = write_store_bag(tmp_path / "bag", messages, "jazzy")
    offline = BagLogReader(
        bag, USER_ONE_WHEEL_MAP, sinkage_offset_m=USER_OFFSET_M, odom_origin=origin
    )
    (chunk,) = offline
    aligner = OnlineAligner(
        parse_topic_map(USER_ONE_WHEEL_MAP),
        USER_TYPES,
        sinkage_offset_m=USER_OFFSET_M,
        odom_origin=origin,
    )
    samples = []
    for topic, receive, msg in replayed_messages(bag):
        samples += aligner.add(topic, msg, receive)
    samples += aligner.flush()
    assert aligner.columns == offline.columns
    for column in ("x_m", "y_m"):
        got = np.array([s.values[column] for s in samples])
        np.testing.assert_allclose(got, chunk.columns[column], rtol=0, atol=1e-9)


def test_an_origin_with_a_twist_body_speed_is_refused_live() -> None:
    from terratrac.errors import InputError
    from terratrac.io.bag_positions import OdomOrigin

    types = {**USER_TYPES, "/odom": "geometry_msgs/msg/TwistStamped"}
    with pytest.raises(InputError, match="body_speed '/odom' is geometry_msgs/msg/TwistStamped"):
        OnlineAligner(parse_topic_map(USER_ONE_WHEEL_MAP), types, odom_origin=OdomOrigin())
