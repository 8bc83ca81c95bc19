"""``terratrac node`` in a real ROS 2 graph, against ``terratrac estimate`` on the same messages.

Three processes per test, on an isolated graph (a random ``ROS_DOMAIN_ID`` per
session, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``): the node; a publisher
that sends a bag's messages with their original stamps (reliable, paced); a
recorder of ``/terratrac/estimate`` and ``/terratrac/wheel_torque_limit``.
The reference is :func:`terratrac.jobs.estimate_log` on the bag itself, which
the node never sees. The node's streaming estimator and the batch agree to a
few ulps of ``exp`` (:class:`~terratrac.estimation.fusion.DriveEstimator`), the
numbers travel as ``repr(float)`` (exact), and the alignment is the same
code (:mod:`terratrac.io.bag_align`, ``tests/ros/test_align.py``): every number
agrees to 1e-9 relative, the agreement the node promises, with room for those
ulps. "The same messages" is what the node received: after a restart or lost
messages the reference is ``estimate`` on the bag of what it got.

Run as a script, this file is the publisher (``publish``) or the recorder
(``record``) of the tests.
"""

from __future__ import annotations

import dataclasses
import json
import math
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

HERE = Path(__file__).resolve()
REPO = HERE.parents[2]
EXAMPLE_BAG = REPO / "src" / "terratrac" / "data" / "example_bag"
# the example bag's /wheel_load is a Float64, stamped with its receive time: live, that
# is the node's clock, not the bag's (offline it is the bag's), so it is left out here
EXAMPLE_MAP = {
    "sinkage": "/sinkage_laser",
    "body_speed": "/ground_speed",
    "wheel_speed": "/joint_states:front_left_wheel",
}
JOINTS = ("J_fl", "J_fr", "J_rl", "J_rr")
FOUR_MAP = {
    "body_speed": "/odom",
    "wheels": "/joint_states:" + ",".join(JOINTS),
    "sinkage_fl": "/sinkage_fl",
}
RTOL = 1e-9
NODE = "terratrac"


# -- the child processes -----------------------------------------------------------------------
def _to_rclpy(msg: Any) -> Any:
    """A rosbags message as the rclpy message of the same type, field by field."""
    from terratrac.ros.graph import message_class

    out = message_class(msg.__msgtype__)()
    for name in out.get_fields_and_field_types():
        if not hasattr(msg, name):  # Kilted's Range.variance, absent from Humble bags
            continue
        value = getattr(msg, name)
        if dataclasses.is_dataclass(value):
            value = _to_rclpy(value)
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        setattr(out, name, value)
    return out


WARMUP_SHIFT_NS = 1000 * 1_000_000_000
"""The warm-up's stamps are this far after the log's: the log then jumps back (a restart)."""


def _publish(bag: str, speed: float, repeat: int, pause_s: float, warm: str) -> None:
    """Publish a bag's messages in receive order at ``speed`` times their pace, ``repeat`` times.

    A best-effort reader drops what arrives before it has matched the writer,
    which on a loaded machine takes up to a discovery period (seen: 0.8-1.6 s
    of a log lost). So the log's first messages are first sent stamped
    :data:`WARMUP_SHIFT_NS` later, over and over, until the recorder has an
    estimate (the file ``warm``); then, after a pause, the log itself: its
    stamps jump back, and the node restarts as for a replay starting again.
    """
    import rclpy
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from terratrac.ros.graph import message_class, replay_qos

    rclpy.init()
    node = rclpy.create_node("tt_test_publisher")
    # reliable, keep all (terratrac replay's): a slow reader holds the writer back, it is
    # never overtaken, so every message reaches a node whose inputs are reliable too
    qos = replay_qos()
    with AnyReader([Path(bag)], default_typestore=get_typestore(Stores.LATEST)) as reader:
        raw_messages = [
            (c.topic, receive, reader.deserialize(raw, c.msgtype))
            for c, receive, raw in reader.messages()
        ]
        types = {c.topic: c.msgtype for c in reader.connections}
    messages = [(t, r, _to_rclpy(m)) for t, r, m in raw_messages]
    warmup = []
    for topic, receive, msg in raw_messages[:200]:
        shifted = _to_rclpy(msg)
        if hasattr(shifted, "header"):
            stamp = receive + WARMUP_SHIFT_NS
            shifted.header.stamp.sec, shifted.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        warmup.append((topic, receive, shifted))
    pubs = {t: node.create_publisher(message_class(m), t, qos) for t, m in types.items()}

    def send(batch: list[tuple[str, int, Any]]) -> None:
        start, first = time.monotonic(), batch[0][1]
        for topic, receive, msg in batch:
            wait = start + (receive - first) / 1e9 / speed - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            pubs[topic].publish(msg)

    deadline = time.monotonic() + 60
    while not Path(warm).exists():
        if time.monotonic() > deadline:
            sys.exit("the node never answered the warm-up")
        send(warmup)
    time.sleep(pause_s)
    for _ in range(repeat):
        send(messages)
        time.sleep(pause_s)
    node.destroy_node()
    rclpy.shutdown()


def _record(
    out: str, expected: int, before_ns: int, timeout_s: float, gates: Sequence[str] = ()
) -> None:
    """Record the node's outputs until ``expected`` of each stamped before ``before_ns`` arrived.

    Writes ``out.warm`` at its first estimate (the end of the publisher's warm-up). Once
    its estimate subscription is matched to the node's publisher, it also subscribes to
    each ``TYPE=TOPIC`` of ``gates`` (the replayed topics): a replay that waits for two
    subscribers a topic then starts only when nothing the node publishes can be missed.
    """
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from terratrac.ros.graph import message_class, stamp_ns

    rclpy.init()
    node = rclpy.create_node("tt_test_recorder")
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_ALL, depth=0, reliability=ReliabilityPolicy.RELIABLE
    )
    estimates: list[dict[str, Any]] = []
    limits: list[dict[str, Any]] = []

    def on_estimate(msg: Any) -> None:
        estimates.append(
            {
                "stamp_ns": stamp_ns(msg.header.stamp),
                "status": [
                    {
                        "name": s.name,
                        "level": int.from_bytes(s.level, "little"),
                        "message": s.message,
                        "values": {kv.key: kv.value for kv in s.values},
                    }
                    for s in msg.status
                ],
            }
        )

    def on_limit(msg: Any) -> None:
        limits.append(
            {
                "stamp_ns": stamp_ns(msg.header.stamp),
                "name": list(msg.name),
                "effort": list(msg.effort),
            }
        )

    diag = message_class("diagnostic_msgs/msg/DiagnosticArray")
    joint_state = message_class("sensor_msgs/msg/JointState")
    subscriptions = (
        node.create_subscription(diag, f"/{NODE}/estimate", on_estimate, qos),
        node.create_subscription(joint_state, f"/{NODE}/wheel_torque_limit", on_limit, qos),
    )
    deadline = time.monotonic() + timeout_s
    warm = Path(out + ".warm")
    gated: list[Any] = []

    def count(items: list[dict[str, Any]]) -> int:
        return sum(m["stamp_ns"] < before_ns for m in items)

    while (count(estimates) < expected or count(limits) < expected) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
        if estimates and not warm.exists():
            warm.write_text("")
        if gates and not gated and subscriptions[0].get_publisher_count():
            for gate in gates:
                msgtype, _, topic = gate.partition("=")
                gated.append(
                    node.create_subscription(message_class(msgtype), topic, lambda _m: None, qos)
                )
    Path(out).write_text(json.dumps({"estimates": estimates, "limits": limits}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":  # pragma: no cover - the tests' child processes
    role, *rest = sys.argv[1:]
    if role == "publish":
        _publish(rest[0], float(rest[1]), int(rest[2]), float(rest[3]), rest[4])
    else:
        _record(rest[0], int(rest[1]), int(rest[2]), float(rest[3]), rest[4:])
    sys.exit(0)


# -- fixtures ------------------------------------------------------------------------------------
# ros_env (conftest.py): an own ROS_DOMAIN_ID per session, localhost discovery, logs in tmp
def _terratrac() -> list[str]:
    return [sys.executable, "-m", "terratrac"]


def _run_graph(
    tmp_path: Path,
    env: dict[str, str],
    bag: Path,
    mapping: dict[str, str],
    expected: int,
    *,
    flags: tuple[str, ...] = (),
    speed: float = 2.0,
    repeat: int = 1,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run recorder, node and publisher; stop the node with SIGINT; return recording and stats.

    The recording keeps the messages of the log (not of the warm-up), in arrival order.
    """
    record = tmp_path / "record.json"
    stats = tmp_path / "stats.json"
    before_ns = 2**62  # any log stamp; the warm-up's are WARMUP_SHIFT_NS later
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        before_ns = max(int(r) for _, r, _ in reader.messages()) + WARMUP_SHIFT_NS // 2
    recorder = subprocess.Popen(
        [sys.executable, str(HERE), "record", str(record), str(expected), str(before_ns), "150"],
        env=env,
    )
    node_cmd = [*_terratrac(), "node", "--stats", str(stats)]
    for key, topic in mapping.items():
        node_cmd += ["--map", f"{key}={topic}"]
    node = subprocess.Popen([*node_cmd, *flags], env=env, stdout=subprocess.PIPE, text=True)
    publisher = subprocess.Popen(
        [
            sys.executable,
            str(HERE),
            "publish",
            str(bag),
            str(speed),
            str(repeat),
            "1.0",
            f"{record}.warm",
        ],
        env=env,
    )
    try:
        assert publisher.wait(timeout=180) == 0
        assert recorder.wait(timeout=180) == 0
        node.send_signal(signal.SIGINT)
        node_out, _ = node.communicate(timeout=10)
        assert node.returncode == 130, node_out  # a clean stop by SIGINT (128 + 2)
    finally:
        for proc in (publisher, recorder, node):
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    recorded = json.loads(record.read_text())
    for kind in ("estimates", "limits"):
        recorded[kind] = [m for m in recorded[kind] if m["stamp_ns"] < before_ns]
    return recorded, json.loads(stats.read_text())


def _offline(tmp_path: Path, bag: Path, mapping: dict[str, str], **kw: Any) -> dict[str, Any]:
    """``terratrac estimate`` of the bag (the library call), as columns."""
    import pyarrow.parquet as pq

    from terratrac.jobs import estimate_log
    from terratrac.robot import load_robot

    out = tmp_path / "offline.parquet"
    estimate_log(bag, out, load_robot("default"), topics=mapping, **kw)
    return pq.read_table(out).to_pydict()


def _assert_equal(recorded: list[dict[str, Any]], table: dict[str, Any]) -> int:
    """Every key of every status equals the offline column (numbers to RTOL); return how many."""
    n = len(table["time_s"])
    assert len(recorded) == n
    compared = 0
    for k, message in enumerate(recorded):
        for status in message["status"]:
            for key, text in status["values"].items():
                want = table[key][k]
                if isinstance(want, float):
                    got = float(text)
                    assert (math.isnan(got) and math.isnan(want)) or math.isclose(
                        got, want, rel_tol=RTOL, abs_tol=1e-300
                    ), (k, key, got, want)
                else:
                    assert text == str(want), (k, key, text, want)
                compared += 1
    return compared


# -- tests ---------------------------------------------------------------------------------------
def test_example_bag_live_equals_estimate(tmp_path: Path, ros_env: dict[str, str]) -> None:
    """The paper's one-wheel estimator, live, against ``estimate`` on the example bag.

    The inputs are reliable (``--input-qos replay``, as from ``terratrac replay``): with
    the default best-effort inputs a loaded machine drops some (1168 of 1201 estimates
    seen), and a dropped input changes every estimate after it. Reliable, the node gets
    every message however slow the machine, and every estimate is compared.
    """
    table = _offline(tmp_path, EXAMPLE_BAG, EXAMPLE_MAP, sinkage_offset_m=0.35)
    n = len(table["time_s"])
    flags = ("--sinkage-offset-m", "0.35", "--input-qos", "replay")
    record, stats = _run_graph(tmp_path, ros_env, EXAMPLE_BAG, EXAMPLE_MAP, n, flags=flags)
    assert _assert_equal(record["estimates"], table) > 10 * n
    assert stats["samples"] >= n  # and the warm-up's
    assert stats["restarts"] == 1  # from the warm-up's stamps back to the log's
    # the stamps are the timeline's: time_s since the first one
    stamps = np.array([m["stamp_ns"] for m in record["estimates"]])
    np.testing.assert_allclose((stamps - stamps[0]) / 1e9, table["time_s"], rtol=0, atol=1e-12)
    # the levels: OK exactly when valid and not flagged, ERROR only without an estimate
    for k, message in enumerate(record["estimates"]):
        soil = message["status"][0]
        assert soil["name"] == "terratrac/soil"
        ok = table["valid"][k] and not table["model_mismatch"][k]
        assert (soil["level"] == 0) == ok
        assert soil["level"] != 2 or math.isnan(table["rci_kpa"][k])
        assert soil["message"] == table["reason"][k]
    assert {s["name"] for s in record["estimates"][-1]["status"]} == {
        "terratrac/soil",
        "terratrac/front_left_wheel",
    }
    # r times max traction, in N (the default robot's drive does not cap it here)
    efforts = np.array([m["effort"][0] for m in record["limits"]])
    np.testing.assert_allclose(
        efforts, 0.35 * 1000 * np.asarray(table["max_traction_kn"]), rtol=RTOL
    )
    assert record["limits"][0]["name"] == ["front_left_wheel"]


def _four_wheel_bag(tmp_path: Path) -> Path:
    """A simulated four-wheel drive as a bag, with faults: NaN readings and a 1 s odometry dropout.

    ``/sinkage_fl`` (Range, range = 0.4 m - sinkage) is the timeline at
    100 Hz; ``/joint_states`` carries every wheel's speed and torque 3 ms
    later; ``/odom`` runs at 50 Hz, 5 ms later, and is silent from 4 to 5 s.
    """
    import pyarrow.csv as pacsv

    from io_bag_helpers import joint_state_efforts, odometry, range_msg, write_bag

    log = tmp_path / "run.csv"
    subprocess.run(
        [
            *_terratrac(),
            "simulate",
            "--terrain",
            "four_wheel_sandy",
            "--duration-s",
            "8",
            "--log-torque",
            "--log-wheels",
            "all",
            "--noise",
            "sensor",
            "--out",
            str(log),
        ],
        check=True,
        capture_output=True,
    )
    cols = pacsv.read_csv(log).to_pydict()
    start = 1_765_000_000_000_000_000
    messages = []
    for i, t_s in enumerate(cols["time_s"]):
        t = start + round(t_s * 1e9)
        sinkage = math.nan if i == 250 else cols["sinkage_m_fl"][i]
        messages.append(
            ("/sinkage_fl", "sensor_msgs/msg/Range", t + 1, range_msg(t, 0.4 - sinkage))
        )
        speeds = [cols[f"wheel_speed_radps_{p}"][i] for p in ("fl", "fr", "rl", "rr")]
        torques = [cols[f"wheel_torque_nm_{p}"][i] for p in ("fl", "fr", "rl", "rr")]
        if 300 <= i < 306:
            torques[2] = math.nan
        js = t + 3_000_000
        messages.append(
            (
                "/joint_states",
                "sensor_msgs/msg/JointState",
                js,
                joint_state_efforts(js, JOINTS, speeds, torques),
            )
        )
        if i % 2 == 0 and not 400 <= i < 500:
            od = t + 5_000_000
            messages.append(
                ("/odom", "nav_msgs/msg/Odometry", od, odometry(od, cols["body_speed_mps"][i]))
            )
    return write_bag(tmp_path / "four_wheel_bag", sorted(messages, key=lambda m: m[2]))


def test_four_wheels_faults_and_restart_live_equal_estimate(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """Both routes on four wheels, through NaNs and a dropout, twice (a restart): as offline.

    The map and the sinkage offset come from a ROS parameter file, not from flags;
    the inputs are reliable (``--input-qos replay``), as from ``terratrac replay``.
    """
    bag = _four_wheel_bag(tmp_path)
    table = _offline(tmp_path, bag, FOUR_MAP, sinkage_offset_m=0.4)
    n = len(table["time_s"])
    params = tmp_path / "node.yaml"
    lines = [f"{NODE}:", "  ros__parameters:", "    sinkage_offset_m: 0.4", "    map:"]
    lines += [f"      {key}: {topic}" for key, topic in FOUR_MAP.items()]
    params.write_text("\n".join(lines) + "\n")
    record, stats = _run_graph(
        tmp_path,
        ros_env,
        bag,
        {},
        2 * n,
        flags=("--input-qos", "replay", "--ros-args", "--params-file", str(params)),
        repeat=2,
    )
    assert stats["restarts"] == 2  # the warm-up to the log, the log's end to its start
    estimates = record["estimates"]
    assert len(estimates) == 2 * n
    # the faults reach the estimate: NaN speed in the dropout, a NaN-torque wheel flagged
    assert any(math.isnan(v) for v in table["rci_kpa"][:20])
    for run in (estimates[:n], estimates[n:]):
        assert _assert_equal(run, table) > 50 * n
        names = [s["name"] for s in run[-1]["status"]]
        assert names == ["terratrac/soil", *(f"terratrac/{j}" for j in JOINTS)]
    # the torque limit: r times each wheel's max traction [kN -> N] (no drive limit reached)
    limits = record["limits"]
    assert limits[0]["name"] == list(JOINTS)
    for run in (limits[:n], limits[n:]):
        got = np.array([m["effort"] for m in run])
        want = np.column_stack(
            [
                0.35 * 1000 * np.asarray(table[f"max_traction_kn_{p}"])
                for p in ("fl", "fr", "rl", "rr")
            ]
        )
        np.testing.assert_allclose(got, want, rtol=RTOL)
        assert np.isfinite(got[-1]).all()


def test_torque_limit_is_capped_by_the_drive() -> None:
    """A weak drive: r times max traction is cut to the drive's torque at the wheel's speed."""
    from terratrac.estimation import EstimatorConfig
    from terratrac.models.motor import limited_torque_nm
    from terratrac.robot import load_robot
    from terratrac.ros.align import AlignedSample
    from terratrac.ros.node import LiveEstimator, NodeSettings

    robot = load_robot("default").with_overrides(max_wheel_torque_nm=100.0)
    settings = NodeSettings(robot, EstimatorConfig(), FOUR_MAP)
    types = {
        "/odom": "nav_msgs/msg/Odometry",
        "/joint_states": "sensor_msgs/msg/JointState",
        "/sinkage_fl": "sensor_msgs/msg/Range",
    }
    live = LiveEstimator(settings, types)
    speeds = {"fl": 1.0, "fr": 20.0, "rl": 29.5, "rr": -1.0}  # below, at the power limit, fading
    values = {f"wheel_speed_radps_{p}": w for p, w in speeds.items()}
    sample = AlignedSample(0, 0.0, values)
    got = live.torque_limits_nm([0.8] * 4, sample)  # 280 N m wanted by each wheel
    want = limited_torque_nm(
        np.full(4, 280.0),
        np.array(list(speeds.values())),
        robot.max_wheel_torque_nm,
        robot.max_wheel_power_w,
        robot.max_wheel_speed_radps,
    )
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert got[0] == 100.0  # the peak torque
    assert got[2] < 100.0  # power and top speed


def test_bad_parameter_is_one_line_and_exit_2(tmp_path: Path, ros_env: dict[str, str]) -> None:
    """A misspelt ROS parameter: the nearest name, exit 2, no traceback."""
    proc = subprocess.run(
        [
            *_terratrac(),
            "node",
            "--map",
            "sinkage=/s",
            "--map",
            "slip=/slip",
            "--ros-args",
            "-p",
            "slip_nosie:=0.01",
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 2
    assert "slip_noise" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("signum", "delay_s"), [(signal.SIGTERM, 0.3), (signal.SIGINT, 0.3), (signal.SIGTERM, 2.5)]
)
def test_stops_on_signals_also_during_start_up(
    ros_env: dict[str, str], signum: int, delay_s: float
) -> None:
    """SIGTERM or SIGINT while importing rclpy, or while waiting for its topics: 128 + signal."""
    proc = subprocess.Popen(
        [*_terratrac(), "node", "--map", "sinkage=/nobody", "--map", "slip=/no_slip"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(delay_s)
    proc.send_signal(signum)
    # the node waits for topics nobody publishes: only the signal ends it (how fast:
    # bench/response_bench.py); the timeout is a hang guard
    _, err = proc.communicate(timeout=60)
    # 128 + signal from the node's handlers; before Python has installed them (the
    # interpreter still importing), the default action ends it by the signal itself
    assert proc.returncode in (128 + signum, -signum), err
    assert "Traceback" not in err


_PARAM_CLIENT = """
import sys, rclpy
from rclpy.parameter_client import AsyncParameterClient
rclpy.init()
node = rclpy.create_node("tt_test_params")
client = AsyncParameterClient(node, "/terratrac")
assert client.wait_for_services(timeout_sec=30.0)
future = client.get_parameters(sys.argv[1:])
rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
for value in future.result().values:
    print(repr(value.double_value if value.type == 3 else value.string_value))
"""


def test_settings_are_ros_parameters(ros_env: dict[str, str]) -> None:
    """``ros2 param get /terratrac slip_noise`` (here its service) reads the value in use."""
    node = subprocess.Popen(
        [
            *_terratrac(),
            "node",
            "--map",
            "sinkage=/nobody",
            "--map",
            "slip=/no_slip",
            "--slip-noise",
            "0.02",
            "--ros-args",
            "-p",
            "model_discrepancy:=0.07",
        ],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        got = subprocess.run(
            [
                sys.executable,
                "-c",
                _PARAM_CLIENT,
                "slip_noise",
                "model_discrepancy",
                "map.slip",
                "robot",
            ],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=90,
            check=True,
        ).stdout.split()
    finally:
        node.send_signal(signal.SIGINT)
        node.communicate(timeout=10)
    # a flag and a parameter (which wins over the flag's default), the map, a default
    assert got == ["0.02", "0.07", "'/no_slip'", "'default'"]


# -- the node's per-sample work against estimate, on other releases' bags (no graph) --------------
def _live_rows(
    bag: Path, mapping: dict[str, str], how: str, **settings_kw: Any
) -> tuple[Any, list[dict[str, Any]]]:
    """The bag's messages, as ``terratrac replay`` publishes them, through the node's work.

    Each row is the estimate with the soil's status (its positions, if any) after it.
    """
    from io_bag_helpers import USER_OFFSET_M
    from ros_helpers import USER_POSITION_TYPES, USER_TYPES, interleave, replayed_messages
    from terratrac.estimation import EstimatorConfig
    from terratrac.robot import load_robot
    from terratrac.ros.node import LiveEstimator, NodeSettings

    settings = NodeSettings(
        load_robot("default"),
        EstimatorConfig(),
        mapping,
        sinkage_offset_m=USER_OFFSET_M,
        **settings_kw,
    )
    types = USER_POSITION_TYPES if "gps" in mapping else USER_TYPES
    live = LiveEstimator(settings, types)

    def row(sample: Any) -> dict[str, Any]:
        estimate = dict(live.step(sample))
        soil = live.statuses(estimate, sample)[0]
        return estimate | {k: float(v) for k, v in soil.values if k not in estimate}

    rows = []
    for topic, receive, msg in interleave(replayed_messages(bag, types), how):
        rows += [row(s) for s in live.aligner.add(topic, msg, receive)]
    rows += [row(s) for s in live.aligner.flush()]
    return live, rows


def _assert_rows_equal(rows: list[dict[str, Any]], table: dict[str, Any]) -> int:
    """Every column of every row equals the offline one (numbers to RTOL); return how many."""
    assert len(rows) == len(table["time_s"])
    compared = 0
    for k, row in enumerate(rows):
        for key, got in row.items():
            want = table[key][k]
            if isinstance(want, float):
                assert (math.isnan(got) and math.isnan(want)) or math.isclose(
                    got, want, rel_tol=RTOL, abs_tol=1e-300
                ), (k, key, got, want)
            else:
                assert str(got) == str(want), (k, key, got, want)
            compared += 1
    return compared


def _user_maps() -> dict[str, dict[str, str]]:
    from io_bag_helpers import USER_FOUR_WHEEL_MAP, USER_ONE_WHEEL_MAP

    return {"one_wheel": USER_ONE_WHEEL_MAP, "four_wheels": USER_FOUR_WHEEL_MAP}


@pytest.mark.parametrize("store", ["humble", "jazzy"])
@pytest.mark.parametrize("wheels", ["one_wheel", "four_wheels"])
def test_live_estimates_equal_estimate_on_other_releases_bags(
    tmp_path: Path, store: str, wheels: str
) -> None:
    """50, 100 and 20 Hz streams with offsets, delivered one per topic in turn: as offline."""
    from io_bag_helpers import USER_OFFSET_M, user_drive_messages, write_store_bag

    mapping = _user_maps()[wheels]
    bag = write_store_bag(tmp_path / "bag", user_drive_messages(store), store)
    table = _offline(tmp_path, bag, mapping, sinkage_offset_m=USER_OFFSET_M)
    live, rows = _live_rows(bag, mapping, "round_robin")
    assert _assert_rows_equal(rows, table) > 25 * len(rows)
    assert math.isfinite(rows[0]["slip"])  # the first sample has its streams
    if "wheels" in mapping:  # the four-wheel estimator, the laser on the front-left wheel
        assert [w.position for w in live.layout.per_wheel] == ["fl", "fr", "rl", "rr"]
        assert "sinkage_m_fl" in live.aligner.columns
        assert "mu_peak_fl" in rows[-1]


@pytest.mark.parametrize("store", ["humble", "jazzy"])
def test_live_positions_equal_estimate_on_other_releases_bags(tmp_path: Path, store: str) -> None:
    """The odometry's pose on the map and a 5 Hz GPS with a lost fix: the soil's status
    carries the positions ``estimate`` writes, and every other column is unchanged."""
    from io_bag_helpers import (
        USER_FOUR_WHEEL_MAP,
        USER_OFFSET_M,
        user_drive_messages,
        write_store_bag,
    )
    from terratrac.io.bag_positions import OdomOrigin

    mapping = {**USER_FOUR_WHEEL_MAP, "gps": "/fix"}
    origin = OdomOrigin(500_000.0, 4_100_000.0, 30.0)
    bag = write_store_bag(tmp_path / "bag", user_drive_messages(store, positions=True), store)
    table = _offline(tmp_path, bag, mapping, sinkage_offset_m=USER_OFFSET_M, odom_origin=origin)
    live, rows = _live_rows(bag, mapping, "shuffled", odom_origin=origin)
    assert _assert_rows_equal(rows, table) > 25 * len(rows)
    positions = ("x_m", "y_m", "lat_deg", "lon_deg")
    assert all(k in rows[0] for k in positions)
    assert np.isfinite([rows[len(rows) // 2][k] for k in positions]).all()
    assert live.aligner.no_fix_messages == 1
    # the estimate is that of the map without positions
    plain = _offline(tmp_path, bag, USER_FOUR_WHEEL_MAP, sinkage_offset_m=USER_OFFSET_M)
    for column, values in plain.items():
        np.testing.assert_array_equal(table[column], values, err_msg=column)


@pytest.mark.parametrize("store", ["humble", "jazzy"])
def test_restarted_node_missing_messages_equals_estimate_of_what_it_received(
    tmp_path: Path, store: str
) -> None:
    """Started mid-bag and 100 joint states lost: as estimate on the bag of the rest."""
    from io_bag_helpers import USER_OFFSET_M, user_drive_messages, write_store_bag

    messages = user_drive_messages(store)
    js = [k for k, m in enumerate(messages) if m[0] == "/joint_states"]
    lost = set(js[350:450])
    received = [m for k, m in enumerate(messages[len(messages) // 3 :]) if k not in lost]
    bag = write_store_bag(tmp_path / "bag", received, store)
    for mapping in _user_maps().values():
        table = _offline(tmp_path, bag, mapping, sinkage_offset_m=USER_OFFSET_M)
        _, rows = _live_rows(bag, mapping, "shuffled")
        assert _assert_rows_equal(rows, table) > 25 * len(rows)


# -- terratrac replay --rate 0 into a fresh node, in a real graph ---------------------------------
def _bag_topic_types(bag: Path, mapping: dict[str, str]) -> dict[str, str]:
    """The message type of each mapped topic of ``bag`` (topic -> ``pkg/msg/Type``)."""
    from rosbags.highlevel import AnyReader

    from terratrac.io.bag_topics import parse_topic_map

    wanted = {spec.topic for spec in parse_topic_map(mapping).values()}
    with AnyReader([bag]) as reader:
        return {c.topic: c.msgtype for c in reader.connections if c.topic in wanted}


def _replay_into_fresh_node(
    tmp_path: Path,
    env: dict[str, str],
    bag: Path,
    mapping: dict[str, str],
    n: int,
    node_flags: tuple[str, ...] = (),
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """Recorder, ``terratrac node`` without QoS flags, ``terratrac replay --rate 0`` without flags.

    The node stops by itself after ``n`` samples (``--max-samples``): a lost
    sample leaves it waiting, and the test fails on the timeout with the count.
    Returns the recording, the node's stats and the replay's summary.
    """
    from io_bag_helpers import USER_OFFSET_M
    from ros_helpers import finish, replay_process

    record, stats = tmp_path / "record.json", tmp_path / "stats.json"
    gates = [f"{t}={topic}" for topic, t in _bag_topic_types(bag, mapping).items()]
    recorder = subprocess.Popen(
        [sys.executable, str(HERE), "record", str(record), str(n), str(2**62), "150", *gates],
        env=env,
    )
    flags = [arg for key, topic in mapping.items() for arg in ("--map", f"{key}={topic}")]
    limits = ["--sinkage-offset-m", str(USER_OFFSET_M), "--max-samples", str(n), *node_flags]
    node = subprocess.Popen(
        [*_terratrac(), "node", *flags, *limits, "--stats", str(stats)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # a replay at rate 0 is over in seconds: what the node published before the recorder
        # matched it would be lost (seen on a loaded machine: 0 recorded). The recorder is
        # the second subscriber of each replayed topic once it has matched the node.
        replay = replay_process(
            env, bag, *flags, "--rate", "0", "--wait-for-subscribers", "2", "--json", cwd=tmp_path
        )
        code, replayed, err, _ = finish(replay, timeout_s=150)
        assert code == 0, err
        try:
            node.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            node.send_signal(signal.SIGINT)
            node.communicate(timeout=20)
            pytest.fail(f"the node got {json.loads(stats.read_text())['samples']} of {n} samples")
        assert node.returncode == 0
        assert recorder.wait(timeout=150) == 0
    finally:
        for proc in (recorder, node):
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return json.loads(record.read_text()), json.loads(stats.read_text()), json.loads(replayed)


@pytest.mark.parametrize(("store", "wheels"), [("humble", "one_wheel"), ("jazzy", "four_wheels")])
def test_replay_at_rate_0_delivers_every_sample_into_a_fresh_node(
    tmp_path: Path, ros_env: dict[str, str], store: str, wheels: str
) -> None:
    """A bag terratrac did not write, as fast as possible: every sample, each as estimate's."""
    from io_bag_helpers import USER_OFFSET_M, user_drive_messages, write_store_bag

    mapping = _user_maps()[wheels]
    bag = write_store_bag(tmp_path / "bag", user_drive_messages(store), store)
    table = _offline(tmp_path, bag, mapping, sinkage_offset_m=USER_OFFSET_M)
    n = len(table["time_s"])
    record, stats, replay = _replay_into_fresh_node(tmp_path, ros_env, bag, mapping, n)
    assert stats["samples"] == n
    assert replay["published"] == sum(replay["messages"].values())
    assert "/imu" not in replay["messages"]
    assert _assert_equal(record["estimates"], table) > 25 * n


def test_replay_of_positions_into_a_fresh_node_publishes_estimates_positions(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """The odometry's pose on the map and a NavSatFix, replayed: the soil's status carries
    the x_m, y_m, lat_deg, lon_deg that ``estimate`` writes, every sample."""
    from io_bag_helpers import USER_OFFSET_M, user_drive_messages, write_store_bag
    from terratrac.io.bag_positions import OdomOrigin

    mapping = {**_user_maps()["one_wheel"], "gps": "/fix"}
    origin = "500000,4100000,90"
    bag = write_store_bag(tmp_path / "bag", user_drive_messages("humble", positions=True), "humble")
    table = _offline(
        tmp_path,
        bag,
        mapping,
        sinkage_offset_m=USER_OFFSET_M,
        odom_origin=OdomOrigin.parse(origin),
    )
    n = len(table["time_s"])
    record, stats, replay = _replay_into_fresh_node(
        tmp_path, ros_env, bag, mapping, n, ("--odom-origin", origin)
    )
    assert stats["samples"] == n
    assert replay["messages"]["/fix"] == 31
    soil = record["estimates"][n // 2]["status"][0]["values"]
    assert {"x_m", "y_m", "lat_deg", "lon_deg"} <= set(soil)
    assert _assert_equal(record["estimates"], table) > 25 * n


def test_a_node_restarted_mid_bag_equals_estimate_of_what_it_received(
    tmp_path: Path, ros_env: dict[str, str]
) -> None:
    """Two nodes, one after the other, each given part of a drive (the second missing 100 joint
    states): each equals ``estimate`` on the bag of the messages it received."""
    from io_bag_helpers import USER_OFFSET_M, user_drive_messages, write_store_bag

    messages = user_drive_messages("jazzy")
    mapping = _user_maps()["four_wheels"]
    cut = len(messages) // 2 + 7
    js = [k for k, m in enumerate(messages) if m[0] == "/joint_states" and k > cut]
    lost = set(js[50:150])
    parts = (messages[:cut], [m for k, m in enumerate(messages) if k >= cut and k not in lost])
    for k, part in enumerate(parts):
        bag = write_store_bag(tmp_path / f"part{k}", part, "jazzy")
        run = tmp_path / f"run{k}"
        run.mkdir()
        table = _offline(run, bag, mapping, sinkage_offset_m=USER_OFFSET_M)
        n = len(table["time_s"])
        record, stats, _ = _replay_into_fresh_node(run, ros_env, bag, mapping, n)
        assert stats["samples"] == n
        assert _assert_equal(record["estimates"], table) > 25 * n


def test_stats_give_the_costmaps_times_only_with_a_costmap() -> None:
    from terratrac.ros.node import NodeStats

    plain = NodeStats()
    plain.record(0.002, 0.001, 1)
    assert not any(key.startswith("costmap") for key in plain.to_dict())
    stats = NodeStats()
    for seconds in (0.010, 0.030, 0.020):
        stats.record_costmap("compute", seconds)
    stats.record_costmap("tick", 0.0001)
    out = stats.to_dict()
    assert out["costmap_compute_ms_median"] == pytest.approx(20.0)
    assert out["costmap_compute_ms_p99"] == pytest.approx(30.0)
    assert out["costmap_tick_ms_p99"] == pytest.approx(0.1)


# -- when to probe: the distance driven without an observed peak (no graph) --------------------
IMU_MAP = {"body_speed": "/odom", "wheels": "/joint_states:fl,fr,rl,rr", "imu": "/imu"}
IMU_TYPES = {
    "/odom": "nav_msgs/msg/Odometry",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/imu": "sensor_msgs/msg/Imu",
}


def _imu_drive(controller: str, probe_after_m: float) -> tuple[Any, dict[str, Any], list[Any]]:
    """A simulated four-wheel drive with the IMU, sample by sample through the node's work.

    Returns the node, the log and per sample ``(peak_observed, distance, soil status)``.
    """
    from terratrac.estimation import EstimatorConfig
    from terratrac.ros.align import AlignedSample
    from terratrac.ros.node import LiveEstimator, NodeSettings
    from terratrac.simulation import load_scenario
    from terratrac.simulation.controllers import run

    scenario = load_scenario("four_wheel_sandy").with_overrides(seed=1, log_imu=True)
    log = run(scenario, controller).log_columns()  # type: ignore[arg-type]
    settings = NodeSettings(scenario.robot, EstimatorConfig(), IMU_MAP, probe_after_m=probe_after_m)
    live = LiveEstimator(settings, IMU_TYPES)
    names = live.aligner.columns[1:]
    out = []
    for i, t in enumerate(log["time_s"]):
        sample = AlignedSample(i, float(t), {c: float(log[c][i]) for c in names})
        row = live.step(sample)
        soil = dict(live.statuses(row, sample)[0].values)
        out.append((bool(row["peak_observed"]), live.distance_since_peak_m, soil))
    return live, log, out


def test_a_drive_below_the_peak_says_probe_due_once_it_has_driven_the_distance() -> None:
    _, log, rows = _imu_drive("velocity", probe_after_m=10.0)
    assert not any(observed for observed, _, _ in rows)
    t, v = log["time_s"], log["body_speed_mps"]
    driven = np.concatenate([[0.0], np.cumsum(np.abs(v[1:]) * np.diff(t))])
    distance = np.array([d for _, d, _ in rows])
    np.testing.assert_allclose(distance, driven, rtol=1e-9, atol=1e-12)
    due = np.array([soil["probe_due"] == "True" for _, _, soil in rows])
    np.testing.assert_array_equal(due, driven >= 10.0)
    assert due[-1]
    assert float(rows[-1][2]["distance_since_peak_m"]) == distance[-1]


def test_an_observed_peak_resets_the_distance_and_the_probe() -> None:
    _, _, rows = _imu_drive("probe", probe_after_m=10.0)
    at_peak = [(d, soil) for observed, d, soil in rows if observed]
    assert at_peak  # the probe passes the peak
    assert all(d == 0.0 and soil["probe_due"] == "False" for d, soil in at_peak)


def test_a_restart_forgets_the_distance() -> None:
    from terratrac.ros.align import AlignedSample

    live, log, _ = _imu_drive("velocity", probe_after_m=10.0)
    assert live.distance_since_peak_m > 0.0
    names = live.aligner.columns[1:]
    live.step(AlignedSample(0, 0.0, {c: float(log[c][0]) for c in names}, restart=True))
    assert live.distance_since_peak_m == 0.0


def test_a_map_without_the_imu_has_no_probe_keys() -> None:
    from terratrac.estimation import EstimatorConfig
    from terratrac.robot import load_robot
    from terratrac.ros.node import LiveEstimator, NodeSettings

    types = {
        "/odom": "nav_msgs/msg/Odometry",
        "/joint_states": "sensor_msgs/msg/JointState",
        "/sinkage_fl": "sensor_msgs/msg/Range",
    }
    live = LiveEstimator(NodeSettings(load_robot("default"), EstimatorConfig(), FOUR_MAP), types)
    live.warm_up()
    keys = {k for k, _ in live.warm_statuses[0].values}
    assert not live.has_net_route
    assert not keys & {"distance_since_peak_m", "probe_due"}


def test_freezing_the_start_up_keeps_its_objects_out_of_the_collectors_passes() -> None:
    import gc

    from terratrac.ros.node import freeze_start_up

    made = {id(o): o for o in ([k] for k in range(1000))}  # objects the collector tracks
    try:
        assert freeze_start_up() == gc.get_freeze_count() >= len(made)
        assert not any(id(o) in made for o in gc.get_objects())
    finally:
        gc.unfreeze()


def test_format_values_equals_format_value_of_each_value() -> None:
    from terratrac.ros.node import format_value, format_values

    values = [0.1, -0.0, math.nan, math.inf, 1e-300, True, False, "ok", 3, np.float64(2.5)]
    assert format_values(values) == [format_value(v) for v in values]
