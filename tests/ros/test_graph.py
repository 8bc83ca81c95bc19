"""What the ROS 2 faces share: a missing extra is one line that says how to install it."""

from __future__ import annotations

import sys

import pytest

from terratrac.ros.graph import RosUnavailableError, message_class, require_rclpy

CHECKOUT_INSTALL = "pip install -e '.[ros]' in the terratrac checkout"


def test_a_missing_rclpy_says_to_install_the_extra_from_the_checkout(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "rclpy", None)  # import rclpy now raises ImportError
    with pytest.raises(RosUnavailableError) as info:
        require_rclpy()
    assert CHECKOUT_INSTALL in str(info.value)
    assert "terratrac[ros]" not in str(info.value)  # not on a package index


def test_a_missing_message_package_says_to_install_the_extra_from_the_checkout(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "sensor_msgs.msg", None)
    with pytest.raises(RosUnavailableError, match="sensor_msgs/msg/Range is not installed") as info:
        message_class("sensor_msgs/msg/Range")
    assert CHECKOUT_INSTALL in str(info.value)


def test_results_keep_all_only_when_every_input_is_a_replays() -> None:
    pytest.importorskip("rclpy")
    from rclpy.qos import HistoryPolicy, ReliabilityPolicy

    from terratrac.ros.graph import OUTPUT_DEPTH, results_qos

    replayed = results_qos(["replay", "replay"])
    assert replayed.history == HistoryPolicy.KEEP_ALL
    assert replayed.reliability == ReliabilityPolicy.RELIABLE
    for names in (["replay", "sensor"], ["sensor"], []):
        live = results_qos(names)
        assert (live.history, live.depth) == (HistoryPolicy.KEEP_LAST, OUTPUT_DEPTH)
        assert live.reliability == ReliabilityPolicy.RELIABLE
