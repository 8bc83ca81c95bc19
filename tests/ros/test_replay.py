"""``terratrac replay`` in a real ROS 2 graph: every message, its stamp and values, its pace.

A bag is written with rosbags (the io tests' writers), ``terratrac replay``
runs as a subprocess, and ``recorder.py`` (another subprocess) writes what it
received. The expected values come from the messages written to the bag, not
from the replay's code.
"""

from __future__ import annotations

import signal
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from cli_helpers import run_cli
from io_bag_helpers import (
    TYPESTORE,
    float64,
    header,
    imu,
    joint_state_efforts,
    nav_sat_fix,
    odometry,
    range_msg,
)
from ros_helpers import STARTUP_TIMEOUT_S, finish, replay_process, wait_for_stderr_line

HUMBLE = get_typestore(Stores.ROS2_HUMBLE)
START_NS = 1_765_000_000_000_000_000
JOINTS = ["fl_wheel", "fr_wheel", "rl_wheel", "rr_wheel"]
MAP = [
    "--map", "body_speed=/odom",
    "--map", "wheels=/joint_states:" + ",".join(JOINTS),
    "--map", "sinkage_fl=/sinkage",
    "--map", "load_fl=/wheel_load",
]  # fmt: skip
RECORDED = [
    "nav_msgs/msg/Odometry=/odom",
    "sensor_msgs/msg/JointState=/joint_states",
    "sensor_msgs/msg/Range=/sinkage",
    "std_msgs/msg/Float64=/wheel_load",
]


def humble_range(stamp_ns: int, value: float) -> Any:
    """A sensor_msgs/Range as Humble defines it: no ``variance`` field."""
    return HUMBLE.types["sensor_msgs/msg/Range"](
        header=HUMBLE.types["std_msgs/msg/Header"](
            stamp=HUMBLE.types["builtin_interfaces/msg/Time"](
                sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
            ),
            frame_id="laser",
        ),
        radiation_type=1,
        field_of_view=0.01,
        min_range=0.0,
        max_range=1.0,
        range=value,
    )


def speed(i: int) -> float:
    return 0.5 + 1e-3 * i


def wheel_speeds(i: int) -> list[float]:
    return [1.5 + 1e-4 * i + 0.1 * k for k in range(4)]


def torques(i: int) -> list[float]:
    return [20.0 + 1e-3 * i - k for k in range(4)]


def sinkage(i: int) -> float:
    return 0.01 + 1e-5 * i


def load(i: int) -> float:
    return 2.45 + 1e-4 * i


def write_drive_bag(path: Path, n: int, period_ns: int, *, humble_range_msgs: bool) -> Path:
    """Four topics, ``n`` samples each, every value distinct; the Range in Humble's type.

    Also a topic that is not mapped (``/camera_info``-like Float64 ``/unmapped``),
    which the replay must not publish.
    """
    range_store = HUMBLE if humble_range_msgs else TYPESTORE
    with Writer(path, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        odom = writer.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=TYPESTORE)
        joints = writer.add_connection(
            "/joint_states", "sensor_msgs/msg/JointState", typestore=TYPESTORE
        )
        sink = writer.add_connection("/sinkage", "sensor_msgs/msg/Range", typestore=range_store)
        wload = writer.add_connection("/wheel_load", "std_msgs/msg/Float64", typestore=TYPESTORE)
        other = writer.add_connection("/unmapped", "std_msgs/msg/Float64", typestore=TYPESTORE)
        for i in range(n):
            t = START_NS + i * period_ns
            rng = humble_range(t, sinkage(i)) if humble_range_msgs else range_msg(t, sinkage(i))
            for connection, msgtype, msg, store in (
                (odom, "nav_msgs/msg/Odometry", odometry(t, speed(i)), TYPESTORE),
                (
                    joints,
                    "sensor_msgs/msg/JointState",
                    joint_state_efforts(t, JOINTS, wheel_speeds(i), torques(i)),
                    TYPESTORE,
                ),
                (sink, "sensor_msgs/msg/Range", rng, range_store),
                (wload, "std_msgs/msg/Float64", float64(load(i)), TYPESTORE),
                (other, "std_msgs/msg/Float64", float64(-1.0), TYPESTORE),
            ):
                writer.write(connection, t, store.serialize_cdr(msg, msgtype))
    return path


def by_topic(rows: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        out.setdefault(row["topic"], []).append(row)
    return out


def test_rate_0_delivers_every_message_with_its_stamp_and_values(
    tmp_path: Path, recorder: Any, ros_env: dict[str, str]
) -> None:
    n = 300  # 4 mapped topics: 1,200 messages
    bag = write_drive_bag(tmp_path / "bag", n, 10_000_000, humble_range_msgs=True)
    rec = recorder(RECORDED, expect=4 * n)
    rec.wait_ready()
    proc = replay_process(ros_env, bag, *MAP, "--rate", "0", "--wait-for-subscribers", "1",
                          "--json", cwd=tmp_path)  # fmt: skip
    code, out, err, _ = finish(proc)
    assert code == 0, err
    rows = rec.result()
    import json

    summary = json.loads(out)
    assert summary["published"] == 4 * n
    assert "/unmapped" not in summary["messages"]
    topics = by_topic(rows)
    assert Counter({t: len(r) for t, r in topics.items()}) == Counter(
        {"/odom": n, "/joint_states": n, "/sinkage": n, "/wheel_load": n}
    )  # none lost, none twice, nothing unmapped
    stamps = [START_NS + i * 10_000_000 for i in range(n)]
    # a reliable writer delivers in order: message i of each topic is sample i
    for topic in ("/odom", "/joint_states", "/sinkage"):
        assert [r["stamp_ns"] for r in topics[topic]] == stamps, topic
    # float64 fields exactly; Range.range is float32 in both releases
    assert [r["speed"] for r in topics["/odom"]] == [speed(i) for i in range(n)]
    assert [r["name"] for r in topics["/joint_states"]] == [JOINTS] * n
    assert [r["velocity"] for r in topics["/joint_states"]] == [wheel_speeds(i) for i in range(n)]
    assert [r["effort"] for r in topics["/joint_states"]] == [torques(i) for i in range(n)]
    expected_range = np.float32([sinkage(i) for i in range(n)]).astype(float).tolist()
    assert [r["range"] for r in topics["/sinkage"]] == expected_range
    # Humble's Range has no variance: Kilted's "unknown", 0.0
    assert {r["variance"] for r in topics["/sinkage"]} == {0.0}
    assert {r["frame_id"] for r in topics["/sinkage"]} == {"laser"}
    assert [r["data"] for r in topics["/wheel_load"]] == [load(i) for i in range(n)]


class _FakeGraph:
    """A clock, a session and publishers without a ROS graph: what the replay's loop sees.

    ``sleep`` advances the clock; each publication costs ``cost_s`` of it (a slow
    machine) and is recorded with the clock's time, so the replay's schedule is
    checked on its planned send times, not on a machine's measured ones.
    """

    def __init__(self, cost_s: float, subscribers: int = 1) -> None:
        self.now = 1000.0
        self.cost_s = cost_s
        self.subscribers = subscribers
        self.sent: list[tuple[str, float]] = []
        self.slept: list[float] = []

    def monotonic(self) -> float:
        return self.now

    # the session
    def node(self, name: str) -> _FakeGraph:
        return self

    def spin_until(self, done: Any, timeout_s: float | None = None) -> bool:
        return bool(done())

    def check(self) -> None:
        pass

    def sleep(self, seconds: float) -> None:
        self.slept.append(seconds)
        self.now += seconds

    # the node and its publishers
    def create_publisher(self, cls: Any, topic: str, qos: Any) -> Any:
        graph = self

        class Publisher:
            def get_subscription_count(self) -> int:
                return graph.subscribers

            def publish(self, message: Any) -> None:
                graph.sent.append((topic, graph.now))
                graph.now += graph.cost_s

        return Publisher()


def _replay_on(graph: _FakeGraph, monkeypatch: Any, bag: Path, rate: float, **kw: Any) -> Any:
    import contextlib
    import types

    from terratrac.ros import replay

    monkeypatch.setattr(replay, "time", types.SimpleNamespace(monotonic=graph.monotonic))
    monkeypatch.setattr(replay, "ros_session", lambda _args: contextlib.nullcontext(graph))
    monkeypatch.setattr(replay, "message_class", lambda msgtype: msgtype)
    monkeypatch.setattr(replay, "replay_qos", lambda: None)
    monkeypatch.setattr(replay, "_wait_acked", lambda session, publishers: None)
    identity = dict.fromkeys(replay.REPLAYED_TYPES, lambda message: message)
    monkeypatch.setattr(replay, "REPLAYED_TYPES", identity)
    mapping = dict(item.split("=", 1) for item in MAP[1::2])
    return replay.replay_bag(bag, mapping, rate=rate, **kw)


@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_each_message_is_sent_at_its_planned_time_from_the_stamps(
    tmp_path: Path, monkeypatch: Any, rate: float
) -> None:
    from terratrac.ros.replay import planned_send_s

    n, period_ns = 41, 50_000_000  # 2.0 s of bag at 20 Hz, four mapped topics a sample
    bag = write_drive_bag(tmp_path / "bag", n, period_ns, humble_range_msgs=False)
    graph = _FakeGraph(cost_s=0.0)
    start = graph.now
    result = _replay_on(graph, monkeypatch, bag, rate)
    assert result.published == 4 * n
    # the schedule from the stamps: sample i at i x 50 ms / rate, all four topics together
    planned = [planned_send_s(START_NS + i * period_ns, START_NS, rate) for i in range(n)]
    np.testing.assert_allclose(planned, np.arange(n) * 0.05 / rate, rtol=0, atol=1e-12)
    sent = np.array([t for _, t in graph.sent]) - start
    np.testing.assert_allclose(sent, np.repeat(planned, 4), rtol=0, atol=1e-9)
    assert [topic for topic, _ in graph.sent[:4]] == ["/odom", "/joint_states", "/sinkage",
                                                       "/wheel_load"]  # fmt: skip
    assert result.bag_duration_s == pytest.approx(2.0)


def test_a_replay_behind_its_schedule_sends_at_once_and_never_early(
    tmp_path: Path, monkeypatch: Any
) -> None:
    # each publication costs 30 ms of the clock, a sample's four 120 ms: more than the
    # 50 ms between samples, so the replay falls behind and must not wait any more
    n, period_ns = 10, 50_000_000
    bag = write_drive_bag(tmp_path / "bag", n, period_ns, humble_range_msgs=False)
    graph = _FakeGraph(cost_s=0.03)
    start = graph.now
    _replay_on(graph, monkeypatch, bag, 1.0)
    sent = np.array([t for _, t in graph.sent]) - start
    due = np.repeat(np.arange(n) * 0.05, 4)
    assert np.all(sent >= due - 1e-12)  # never before its time
    np.testing.assert_allclose(np.diff(sent), 0.03, rtol=0, atol=1e-9)  # no wait once behind
    assert graph.slept == []


def test_sigterm_during_start_up_ends_the_replay(tmp_path: Path, ros_env: dict[str, str]) -> None:
    # the replay waits for 3 readers that never come: only the signal ends it (how fast:
    # bench/response_bench.py)
    bag = write_drive_bag(tmp_path / "bag", 20, 10_000_000, humble_range_msgs=False)
    for delay_s in (0.3, 0.8, 1.5):  # Python start-up, rclpy import and init, DDS start
        proc = replay_process(ros_env, bag, *MAP, "--wait-for-subscribers", "3", cwd=tmp_path)
        time.sleep(delay_s)
        proc.send_signal(signal.SIGTERM)
        code, _, err, _ = finish(proc, timeout_s=STARTUP_TIMEOUT_S)
        # 143 once our handler is installed; killed by the signal (-15) before that
        assert code in (143, -signal.SIGTERM), (code, err)
        assert "Traceback" not in err


def test_sigint_while_waiting_for_subscribers_exits_130(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    bag = write_drive_bag(tmp_path / "bag", 20, 10_000_000, humble_range_msgs=False)
    proc = replay_process(ros_env, bag, *MAP, "--wait-for-subscribers", "3", cwd=tmp_path)
    # into the wait: its notice is out (no test subscribes), however slow the start-up
    before = wait_for_stderr_line(proc, "terratrac: waiting for", STARTUP_TIMEOUT_S)
    proc.send_signal(signal.SIGINT)
    code, _, err, _ = finish(proc, timeout_s=STARTUP_TIMEOUT_S)
    assert code == 130, err
    notice, stop = [*before, *err.strip().splitlines()]
    assert notice == (
        "terratrac: waiting for 3 subscriber(s) of the replay's QoS on "
        "/odom, /joint_states, /sinkage, /wheel_load"
    )
    assert stop == "terratrac: interrupted"


def test_sigterm_while_publishing_exits_143(tmp_path: Path, ros_env: dict[str, str]) -> None:
    bag = write_drive_bag(tmp_path / "bag", 1000, 10_000_000, humble_range_msgs=False)  # 10 s
    proc = replay_process(ros_env, bag, *MAP, "--rate", "1", "--json", cwd=tmp_path)
    time.sleep(4.0)  # start-up takes 1-3 s: publishing by now, 6 s of the bag still to go
    proc.send_signal(signal.SIGTERM)
    code, out, err, _ = finish(proc, timeout_s=STARTUP_TIMEOUT_S)
    assert code == 143, err
    assert err.strip() == "terratrac: terminated"
    assert out == ""  # no summary: stopped before the bag's end, not after it


def test_bad_input_is_one_line_exit_2(tmp_path: Path, capsys: Any) -> None:
    bag = write_drive_bag(tmp_path / "bag", 5, 10_000_000, humble_range_msgs=False)
    missing = run_cli(capsys, "replay", tmp_path / "nope", *MAP)
    assert missing.code == 2
    assert len(missing.err_lines) == 1
    assert "bag not found" in missing.err
    unknown = run_cli(capsys, "replay", bag, "--map", "sinkage=/laser", "--map", "slip=/slip")
    assert unknown.code == 2
    assert len(unknown.err_lines) == 1
    assert "no topic '/laser'" in unknown.err
    assert "/wheel_load [std_msgs/msg/Float64]" in unknown.err  # the bag's topics are listed
    wrong = run_cli(capsys, "replay", bag, "--map", "sinkage=/odom", "--map", "slip=/wheel_load")
    assert wrong.code == 2
    assert "nav_msgs/msg/Odometry, not supported for sinkage" in wrong.err
    rate = run_cli(capsys, "replay", bag, *MAP, "--rate", "-1")
    assert rate.code == 2
    assert "--rate" in rate.err


def test_header_stamps_survive_conversion() -> None:
    """The conversion keeps every nanosecond of a stamp (a round trip, no graph)."""
    from terratrac.ros.replay import REPLAYED_TYPES

    for stamp in (0, 1, 999_999_999, START_NS + 123_456_789):
        converted = REPLAYED_TYPES["std_msgs/msg/Float64"]  # no header: data only
        assert converted(float64(1.25)).data == 1.25
        odom = REPLAYED_TYPES["nav_msgs/msg/Odometry"](odometry(stamp, 0.75))
        assert odom.header.stamp.sec * 1_000_000_000 + odom.header.stamp.nanosec == stamp
        assert odom.twist.twist.linear.x == 0.75
        assert header(stamp).stamp.nanosec == odom.header.stamp.nanosec


def test_without_the_extra_the_error_is_one_line_naming_it(
    tmp_path: Path, capsys: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    bag = write_drive_bag(tmp_path / "bag", 5, 10_000_000, humble_range_msgs=False)
    monkeypatch.setitem(sys.modules, "rclpy", None)  # import rclpy now raises ImportError
    result = run_cli(capsys, "replay", bag, *MAP)
    assert result.code == 2
    assert result.err_lines == [
        "terratrac: error: ROS 2 (rclpy) is not installed (rclpy missing): "
        "pip install -e '.[ros]' in the terratrac checkout (the ros extra)"
    ]


def test_imu_conversion_keeps_the_specific_force_and_the_orientation() -> None:
    """An Imu replays with what the ``imu`` input reads: linear_acceleration.x, orientation."""
    from terratrac.io.bag_messages import imu_pitch_deg
    from terratrac.ros.replay import REPLAYED_TYPES

    half = np.radians(-6.0) / 2  # nose up 6 deg
    source = imu(START_NS + 5, 1.2, (0.0, float(np.sin(half)), 0.0, float(np.cos(half))))
    converted = REPLAYED_TYPES["sensor_msgs/msg/Imu"](source)
    assert converted.linear_acceleration.x == 1.2
    assert converted.header.stamp.nanosec == source.header.stamp.nanosec
    assert imu_pitch_deg(converted) == pytest.approx(6.0)


def test_nav_sat_fix_conversion_keeps_the_fix_and_its_status() -> None:
    """A NavSatFix replays with what the ``gps`` input reads: latitude, longitude, status."""
    from terratrac.io.bag_positions import FixCoordinate
    from terratrac.ros.replay import REPLAYED_TYPES

    for status in (0, -1):
        source = nav_sat_fix(START_NS + 7, 36.123456789, -97.987654321, status)
        converted = REPLAYED_TYPES["sensor_msgs/msg/NavSatFix"](source)
        assert converted.header.stamp.nanosec == source.header.stamp.nanosec
        assert converted.status.status == status
        got = (FixCoordinate("lat_deg")(converted), FixCoordinate("lon_deg")(converted))
        if status == 0:
            assert got == (36.123456789, -97.987654321)
        else:
            assert np.isnan(got).all()


@pytest.mark.parametrize(("rate", "waits"), [(0.0, True), (1.0, False)])
def test_as_fast_as_possible_waits_for_a_subscriber_by_default(
    tmp_path: Path, monkeypatch: Any, rate: float, waits: bool
) -> None:
    """--rate 0 into a graph without readers: it waits for one (else nothing would arrive)."""
    bag = write_drive_bag(tmp_path / "bag", 3, 10_000_000, humble_range_msgs=True)
    waited: list[list[str]] = []
    graph = _FakeGraph(cost_s=0.0, subscribers=0)
    _replay_on(graph, monkeypatch, bag, rate, on_waiting=waited.append)
    assert bool(waited) == waits
    if waits:
        assert waited[0] == ["/odom", "/joint_states", "/sinkage", "/wheel_load"]
