"""The live node's speed in a real ROS 2 graph: processing, latency, memory.

Run with ``.venv/bin/python bench/node_bench.py [SECONDS]`` (default 20 s a rate); ``make
bench`` runs it too (skipped without the ``ros`` extra). For each rate (100 Hz and
1 kHz) a four-wheel drive of ``four_wheel_sandy`` is published live by a probe process
(one burst a sample: the sinkage Range of the front-left wheel, which is the timeline,
a JointState with the four wheels' speeds and torques, the Odometry), reliable, at the
rate, into ``terratrac node`` (both routes on the front-left wheel, the torque route on
the others; ``--input-qos replay``), and the probe subscribes to ``/terratrac/estimate``:

* processing: the node's own work per sample, median and 99th percentile (its
  ``--stats``), and the callback with the publication of its outputs;
* latency: from the probe's publishing of a sample's burst (the last inputs that
  sample needs: the other streams at or after its stamp) to the probe's receiving of
  its estimate, median and 99th percentile, on the probe's monotonic clock;
* the middleware's floor, in the same run and graph: a Python echo node (rclpy, its
  executor, one subscription republishing what it gets) answers a JointState the probe
  sends right after each burst; the round trip from that publication to the echo's
  arrival is the least any Python node's answer can take here, and the node's latency
  is printed beside it, as the difference and the ratio;
* samples lost: bursts published against estimates received (a burst the middleware
  refused to take, its reliable history full because the node fell behind, is lost too);
* memory: the node's resident set size a quarter into the run (after its warm-up:
  numba's LLVM, the middleware) against at the end.

First, without a graph (also alone: ``bench/node_bench.py in-process``), the node's
per-sample work in one process: the same messages fed to a
:class:`~terratrac.ros.node.LiveEstimator` (the aligner, the estimator's step, the
statuses' texts, the torque limits), the median time a sample of each of five repeats.

The isolated domain (a random ``ROS_DOMAIN_ID``, localhost discovery) keeps it away from
any other graph. Targets: processing p99 <= 1 ms, latency p99 <= 5 ms at 100 Hz, no
sample lost at 1 kHz.
"""

from __future__ import annotations

import json
import math
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

JOINTS = ("wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr")
POSITIONS = ("fl", "fr", "rl", "rr")
ECHO_IN, ECHO_OUT = "/terratrac_bench/echo_in", "/terratrac_bench/echo_out"
PROCESSING_TARGET_MS = 1.0
LATENCY_TARGET_MS = 5.0


def _percentile(values: list[float], q: float) -> float:
    if not values:
        return math.nan
    ordered = sorted(values)
    return ordered[max(0, math.ceil(q * len(ordered)) - 1)]


def _rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return math.nan


START_NS = 1_765_000_000_000_000_000
"""The first sample's stamp [ns]."""
NODE_MAP = {
    "sinkage_fl": "/sinkage_fl",
    "wheels": "/joint_states:" + ",".join(JOINTS),
    "body_speed": "/odom",
}
"""The node's topic map (``--map``): both routes on the front-left wheel, torques on all."""
SINKAGE_OFFSET_M = 0.4
"""The Range's distance [m] over undisturbed ground (``--sinkage-offset-m``)."""


def _burst(cols: dict, k: int, stamp: int) -> tuple:
    """One sample's messages at ``stamp``: the Range (timeline), JointState, Odometry."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState, Range

    sec, nsec = divmod(stamp, 1_000_000_000)
    z = Range()
    z.header.stamp.sec, z.header.stamp.nanosec = sec, nsec
    z.range = float(SINKAGE_OFFSET_M - cols["sinkage_m_fl"][k])
    js = JointState()
    js.header.stamp.sec, js.header.stamp.nanosec = sec, nsec
    js.name = list(JOINTS)
    js.velocity = [float(cols[f"wheel_speed_radps_{p}"][k]) for p in POSITIONS]
    js.effort = [float(cols[f"wheel_torque_nm_{p}"][k]) for p in POSITIONS]
    od = Odometry()
    od.header.stamp.sec, od.header.stamp.nanosec = sec, nsec
    od.twist.twist.linear.x = float(cols["body_speed_mps"][k])
    return z, js, od


def in_process(samples: int = 3000, repeats: int = 5) -> list[float]:
    """The node's per-sample work without the graph: median [ms] of each repeat.

    The same messages as the probe's at 100 Hz, fed to a warmed-up
    :class:`~terratrac.ros.node.LiveEstimator` as its callbacks do (the aligner,
    the estimator's step, the statuses' texts, the torque limits), timed per
    sample; the first 200 samples of a repeat (the filters' warm-up) are left out.
    """
    from terratrac.estimation import EstimatorConfig
    from terratrac.robot import load_robot
    from terratrac.ros.node import LiveEstimator, NodeSettings
    from terratrac.simulation.scenario import load_scenario, simulate

    cols = simulate(load_scenario("four_wheel_sandy")).log_columns()
    n_log = cols["time_s"].size
    types = {  # in the order the probe publishes a sample's messages
        "/sinkage_fl": "sensor_msgs/msg/Range",
        "/joint_states": "sensor_msgs/msg/JointState",
        "/odom": "nav_msgs/msg/Odometry",
    }
    topics = tuple(types)
    bursts = [
        (stamp, list(zip(topics, _burst(cols, i % n_log, stamp), strict=True)))
        for i in range(samples)
        for stamp in [START_NS + i * 10_000_000]
    ]
    settings = NodeSettings(
        load_robot("default"), EstimatorConfig(), NODE_MAP, sinkage_offset_m=SINKAGE_OFFSET_M
    )
    medians = []
    for _ in range(repeats):
        live = LiveEstimator(settings, types)
        live.warm_up()
        times = []
        for stamp, burst in bursts:
            start = time.perf_counter()
            for topic, msg in burst:
                for sample in live.aligner.add(topic, msg, stamp):
                    row = live.step(sample)
                    live.statuses(row, sample)
                    live.torque_limits_nm(live.max_tractions_kn(row), sample)
            times.append(time.perf_counter() - start)
        medians.append(statistics.median(times[200:]) * 1e3)
    return medians


def probe(rate_hz: float, seconds: float, out: str) -> None:
    """Publish the drive at ``rate_hz`` and time every estimate that comes back."""
    import numpy as np
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from rclpy.impl.implementation_singleton import rclpy_implementation
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState, Range

    refused_error = rclpy_implementation.RCLError  # what a refused publish raises

    from terratrac.simulation.scenario import load_scenario, simulate

    cols = simulate(load_scenario("four_wheel_sandy")).log_columns()
    n_log = cols["time_s"].size
    n = int(rate_hz * seconds)
    rclpy.init()
    node = rclpy.create_node("terratrac_bench_probe")
    reliable = QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000
    )
    pub_z = node.create_publisher(Range, "/sinkage_fl", reliable)
    pub_js = node.create_publisher(JointState, "/joint_states", reliable)
    pub_od = node.create_publisher(Odometry, "/odom", reliable)
    sent: dict[int, float] = {}
    latencies: list[float] = []

    def received(msg: DiagnosticArray) -> None:
        now = time.monotonic()
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        t0 = sent.pop(stamp, None)
        if t0 is not None:
            latencies.append((now - t0) * 1e3)

    node.create_subscription(DiagnosticArray, "/terratrac/estimate", received, reliable)
    pinged: dict[int, float] = {}
    echoes: list[float] = []

    def echoed(msg: JointState) -> None:
        now = time.monotonic()
        t0 = pinged.pop(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, None)
        if t0 is not None:
            echoes.append((now - t0) * 1e3)

    pub_ping = node.create_publisher(JointState, ECHO_IN, reliable)
    node.create_subscription(JointState, ECHO_OUT, echoed, reliable)
    deadline = time.monotonic() + 60.0
    while (
        min(p.get_subscription_count() for p in (pub_z, pub_js, pub_od, pub_ping)) == 0
        or node.count_publishers("/terratrac/estimate") == 0
        or node.count_publishers(ECHO_OUT) == 0
    ) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)  # the reliable readers and writers of both sides matched
    period = 1.0 / rate_hz
    t_next = time.monotonic()
    refused = 0
    for i in range(n):
        stamp = START_NS + round(i * period * 1e9)
        sec, nsec = divmod(stamp, 1_000_000_000)
        z, js, od = _burst(cols, i % n_log, stamp)
        while time.monotonic() < t_next:
            rclpy.spin_once(node, timeout_sec=max(0.0, t_next - time.monotonic()))
        # the timeline first, the other streams after: the sample is complete with them
        try:
            pub_z.publish(z)
            pub_js.publish(js)
            pub_od.publish(od)
        except refused_error:  # the reliable writer's history stayed full: the node fell behind
            refused += 1
            t_next += period
            continue
        sent[stamp] = time.monotonic()
        ping = JointState()  # the middleware's floor: the same kind of message, echoed
        ping.header.stamp.sec, ping.header.stamp.nanosec = sec, nsec
        ping.name, ping.velocity, ping.effort = js.name, js.velocity, js.effort
        pub_ping.publish(ping)
        pinged[stamp] = time.monotonic()
        t_next += period
        rclpy.spin_once(node, timeout_sec=0.0)
    end = time.monotonic() + 5.0
    while (len(latencies) < n or len(echoes) < n) and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    record = {"published": n, "refused": refused, "latencies_ms": latencies, "echo_ms": echoes}
    Path(out).write_text(json.dumps(record))
    node.destroy_node()
    rclpy.shutdown()
    del np


def echo() -> None:
    """Republish every JointState of ECHO_IN on ECHO_OUT (a Python node, rclpy's executor)."""
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("terratrac_bench_echo")
    reliable = QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000
    )
    pub = node.create_publisher(JointState, ECHO_OUT, reliable)
    node.create_subscription(JointState, ECHO_IN, pub.publish, reliable)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def run(rate_hz: float, seconds: float) -> dict[str, float]:
    """Run node and probe at one rate; return the figures."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(101, 200))
    with tempfile.TemporaryDirectory(prefix="terratrac-node-bench-") as tmp:
        env["ROS_LOG_DIR"] = tmp
        stats = Path(tmp) / "stats.json"
        record = Path(tmp) / "probe.json"
        node_cmd = [
            sys.executable,
            "-m",
            "terratrac",
            "node",
            "--stats",
            str(stats),
            "--input-qos",
            "replay",
            *(a for key, topic in NODE_MAP.items() for a in ("--map", f"{key}={topic}")),
            "--sinkage-offset-m",
            str(SINKAGE_OFFSET_M),
        ]
        node = subprocess.Popen(
            node_cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        echo_proc = subprocess.Popen(
            [sys.executable, __file__, "echo"],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        probe_proc = subprocess.Popen(
            [sys.executable, __file__, "probe", str(rate_hz), str(seconds), str(record)], env=env
        )
        # the node's resident set over the run: after its warm-up (numba's LLVM, the
        # middleware) against the end; the probe publishes from about 3 s on
        start = time.monotonic()
        samples: list[tuple[float, float]] = []
        while probe_proc.poll() is None and time.monotonic() - start < seconds + 120:
            samples.append((time.monotonic() - start, _rss_mb(node.pid)))
            time.sleep(0.25)
        probe_proc.wait(timeout=10)
        settled = 3.0 + 0.25 * seconds
        after = [m for t, m in samples if t >= settled] or [math.nan]
        rss_start, rss_end = after[0], after[-1]
        for proc in (node, echo_proc):
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)
        got = json.loads(record.read_text())
        node_stats = json.loads(stats.read_text())
    lat = got["latencies_ms"]
    floor = got["echo_ms"]
    return {
        "rate_hz": rate_hz,
        "published": got["published"],
        "received": len(lat),
        "processing_ms_median": node_stats["processing_ms_median"],
        "processing_ms_p99": node_stats["processing_ms_p99"],
        "callback_ms_p99": node_stats["callback_ms_p99"],
        "latency_ms_median": statistics.median(lat) if lat else math.nan,
        "latency_ms_p99": _percentile(lat, 0.99),
        "floor_ms_median": statistics.median(floor) if floor else math.nan,
        "floor_ms_p99": _percentile(floor, 0.99),
        "rss_start_mb": rss_start,
        "rss_growth_mb": rss_end - rss_start,
    }


def print_in_process() -> None:
    """Print :func:`in_process`'s figure."""
    medians = in_process()
    print(
        f"in one process (no graph), four wheels: {statistics.median(medians):.3f} ms a sample,"
        f" median of {len(medians)} repeats' medians ({min(medians):.3f}-{max(medians):.3f})"
    )


def main(seconds: float = 20.0) -> None:
    try:
        import rclpy  # noqa: F401
    except ImportError:
        print("skipped: the ros extra is not installed (pip install 'terratrac[ros]')")
        return
    print_in_process()
    for rate in (100.0, 1000.0):
        r = run(rate, seconds)
        lost = r["published"] - r["received"]
        print(
            f"{rate:g} Hz, {seconds:g} s, four wheels: processing {r['processing_ms_median']:.2f}"
            f" / p99 {r['processing_ms_p99']:.2f} ms (target <= {PROCESSING_TARGET_MS:g}: "
            f"{'met' if r['processing_ms_p99'] <= PROCESSING_TARGET_MS else 'MISSED'}), callback "
            f"with publish p99 {r['callback_ms_p99']:.2f} ms; latency {r['latency_ms_median']:.2f}"
            f" / p99 {r['latency_ms_p99']:.2f} ms"
            + (
                f" (target <= {LATENCY_TARGET_MS:g}: "
                f"{'met' if r['latency_ms_p99'] <= LATENCY_TARGET_MS else 'MISSED'})"
                if rate == 100.0
                else ""
            )
            + f"; middleware floor (Python echo round trip) {r['floor_ms_median']:.2f} / p99 "
            f"{r['floor_ms_p99']:.2f} ms: the node's latency is the floor "
            f"+{r['latency_ms_median'] - r['floor_ms_median']:.2f} ms median "
            f"(x{r['latency_ms_median'] / r['floor_ms_median']:.1f}), "
            f"+{r['latency_ms_p99'] - r['floor_ms_p99']:.2f} ms p99 "
            f"(x{r['latency_ms_p99'] / r['floor_ms_p99']:.1f})"
            + f"; {lost} of {r['published']} samples lost; node RSS {r['rss_start_mb']:.0f} MB, "
            f"growth {r['rss_growth_mb']:+.1f} MB"
        )


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "probe":
        probe(float(sys.argv[2]), float(sys.argv[3]), sys.argv[4])
    elif len(sys.argv) > 1 and sys.argv[1] == "echo":
        echo()
    elif len(sys.argv) > 1 and sys.argv[1] == "in-process":
        print_in_process()
    else:
        main(float(sys.argv[1]) if len(sys.argv) > 1 else 20.0)
