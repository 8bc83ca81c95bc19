"""Isolation of the ROS 2 graph tests: an own domain, localhost discovery, logs in tmp.

Every test process (replay, recorder, node) gets :func:`ros_env`: a
``ROS_DOMAIN_ID`` drawn once per test run (1..100), so that two test runs on
one machine (several agents, CI) rarely share a graph, and one of its own for
each of the run's pytest-xdist workers (``ros_helpers.domain_id``: the run's draw plus
the worker's number), so that two workers never do,
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` so that no other host is ever
seen, and ``ROS_LOG_DIR`` in the session's temporary directory. Graph
participants run in separate processes (subprocess), never in pytest's own.
The tests skip, with the reason, where the ``ros`` extra is not installed.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path

import pytest

pytest.importorskip(
    "rclpy", reason="the ros extra is not installed: pip install -e '.[ros]' in the checkout"
)

from ros_helpers import Recorder, domain_id


@pytest.fixture(scope="session")
def ros_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Environment of every graph process of this test session (see the module docstring)."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id(os.environ))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_LOG_DIR"] = str(tmp_path_factory.mktemp("ros_log"))
    env.pop("ROS_STATIC_PEERS", None)
    env.pop("RMW_IMPLEMENTATION", None)
    return env


@pytest.fixture
def recorder(ros_env: dict[str, str], tmp_path: Path) -> Iterator[type[Recorder]]:
    """Start recorders with ``recorder(topics, expect=N)``; every one is stopped afterwards."""
    started: list[Recorder] = []

    class Started(Recorder):
        def __init__(self, topics: Sequence[str], *, expect: int, timeout_s: float = 60.0):
            name = f"recorded_{len(started)}.json"
            super().__init__(ros_env, tmp_path / name, topics, expect=expect, timeout_s=timeout_s)
            started.append(self)

    yield Started
    for each in started:
        each.stop()
