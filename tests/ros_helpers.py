"""Helpers of the ROS 2 graph tests: the recorder subprocess and the replay subprocess."""

from __future__ import annotations

import json
import random
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

HERE = Path(__file__).parent
RECORDER = HERE / "ros" / "recorder.py"
#: Longest wait [s] for a child's start-up (rclpy import, DDS discovery) on a loaded 2-core box.
STARTUP_TIMEOUT_S = 30.0


def domain_id(environ: Mapping[str, str]) -> int:
    """Return this test process's ``ROS_DOMAIN_ID`` (1..100).

    Under pytest-xdist, every worker of a run sees the run's id
    (``PYTEST_XDIST_TESTRUNUID``, random hex) and its own name (``gw0``, ``gw1``, ...):
    the run's draw is ``uid mod 100`` and worker ``gwK`` takes ``K`` after it, so the
    workers' domains differ as long as there are at most 100. Without xdist, a draw.
    """
    uid = environ.get("PYTEST_XDIST_TESTRUNUID")
    worker = environ.get("PYTEST_XDIST_WORKER", "")
    if uid is None or not worker.startswith("gw"):
        return random.SystemRandom().randint(1, 100)
    return 1 + (int(uid, 16) + int(worker[2:])) % 100


class Recorder:
    """A running ``recorder.py`` subprocess: subscribes, then writes what it got to JSON."""

    def __init__(
        self,
        env: dict[str, str],
        out: Path,
        topics: Sequence[str],
        *,
        expect: int,
        timeout_s: float = 60.0,
    ) -> None:
        self.out = out
        options = ["--expect", str(expect), "--timeout", str(timeout_s)]
        self.proc = subprocess.Popen(
            [sys.executable, str(RECORDER), str(out), *topics, *options],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    def wait_ready(self) -> None:
        """Block until the recorder's subscriptions exist (it prints ``ready``)."""
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()
        assert line.strip() == "ready", (line, self.proc.stderr.read() if self.proc.stderr else "")

    def result(self, timeout_s: float = 60.0) -> list[dict[str, object]]:
        """Wait for the recorder to finish and return the messages it got."""
        self.proc.wait(timeout=timeout_s)
        err = self.proc.stderr.read() if self.proc.stderr else ""
        assert self.proc.returncode == 0, err
        rows: list[dict[str, object]] = json.loads(self.out.read_text())
        return rows

    def stop(self) -> None:
        """End the recorder if it still runs (its own process id only)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def replay_process(env: dict[str, str], *args: object, cwd: Path) -> subprocess.Popen[str]:
    """Start ``python -m terratrac replay ARGS`` as a subprocess of the test."""
    return subprocess.Popen(
        [sys.executable, "-m", "terratrac", "replay", *(str(a) for a in args)],
        env=env,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_stderr_line(proc: subprocess.Popen[str], prefix: str, timeout_s: float) -> list[str]:
    """Read a process's stderr until a line starts with ``prefix``; return the lines read.

    What a signal test waits for before it signals, instead of sleeping a time that a loaded
    machine may not keep to.
    """
    import select

    assert proc.stderr is not None
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ready, _, _ = select.select([proc.stderr], [], [], 0.1)
        if not ready:
            continue
        line = proc.stderr.readline()
        if not line:  # the process ended
            break
        lines.append(line.rstrip("\n"))
        if line.startswith(prefix):
            return lines
    proc.kill()
    pytest.fail(f"no stderr line starting {prefix!r} within {timeout_s} s: {lines}")


def finish(proc: subprocess.Popen[str], timeout_s: float = 60.0) -> tuple[int, str, str, float]:
    """Wait for a process; return its exit code, stdout, stderr and the wait [s]."""
    start = time.monotonic()
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"process did not end within {timeout_s} s: {err}")
    return proc.returncode, out, err, time.monotonic() - start


# -- a bag's messages as a live node gets them ---------------------------------------------------
#: The mapped topics of the user's drive (io_bag_helpers.user_drive_messages) and their types.
USER_TYPES = {
    "/odom": "nav_msgs/msg/Odometry",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/sinkage": "sensor_msgs/msg/Range",
}
#: The same with the positions of the user's drive (``user_drive_messages(positions=True)``).
USER_POSITION_TYPES = {**USER_TYPES, "/fix": "sensor_msgs/msg/NavSatFix"}
#: (topic, receive_ns, message)
Message = tuple[str, int, Any]


def replayed_messages(bag: Path, types: dict[str, str] = USER_TYPES) -> list[Message]:
    """The bag's messages of ``types`` as ``terratrac replay`` publishes them (rclpy), in order."""
    from io_bag_helpers import read_bag_messages
    from terratrac.ros.replay import REPLAYED_TYPES

    return [
        (topic, receive, REPLAYED_TYPES[types[topic]](msg))
        for topic, receive, msg in read_bag_messages(bag)
        if topic in types
    ]


ORDERS = ("receive", "round_robin", "timeline_last", "shuffled")
"""How the topics' deliveries interleave (:func:`interleave`)."""


def interleave(messages: list[Message], how: str, seed: int = 5) -> list[Message]:
    """The messages in another arrival order, each topic's own order kept."""
    if how == "receive":
        return list(messages)
    queues: dict[str, list[Message]] = {}
    for m in messages:
        queues.setdefault(m[0], []).append(m)
    if how == "timeline_last":  # every other topic delivered whole before the timeline
        timeline = queues.pop("/sinkage")
        return [m for q in queues.values() for m in q] + timeline
    out: list[Message] = []
    if how == "round_robin":  # an executor taking one message of each topic in turn
        while any(queues.values()):
            out += [queue.pop(0) for queue in queues.values() if queue]
        return out
    rng = np.random.default_rng(seed)  # "shuffled": any interleaving
    while any(queues.values()):
        ready = [q for q in queues.values() if q]
        out.append(ready[int(rng.integers(len(ready)))].pop(0))
    return out
