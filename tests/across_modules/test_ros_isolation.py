"""The ROS graph tests' isolation: each pytest-xdist worker of a run on a domain of its own."""

from __future__ import annotations

from ros_helpers import domain_id

UID = "9f0c3a5e2b7d4c1e8a6f0b2d4c6e8a01"


def test_workers_of_one_run_get_distinct_domains() -> None:
    ids = {
        domain_id({"PYTEST_XDIST_TESTRUNUID": UID, "PYTEST_XDIST_WORKER": f"gw{k}"})
        for k in range(100)
    }
    assert len(ids) == 100


def test_every_domain_is_within_1_to_100() -> None:
    ids = [
        domain_id({"PYTEST_XDIST_TESTRUNUID": f"{u:032x}", "PYTEST_XDIST_WORKER": "gw1"})
        for u in range(300)
    ]
    assert min(ids) == 1
    assert max(ids) == 100


def test_the_run_id_moves_the_domains() -> None:
    first = domain_id({"PYTEST_XDIST_TESTRUNUID": UID, "PYTEST_XDIST_WORKER": "gw0"})
    other = domain_id({"PYTEST_XDIST_TESTRUNUID": UID[:-1] + "2", "PYTEST_XDIST_WORKER": "gw0"})
    assert other == first + 1


def test_without_xdist_the_domain_is_a_draw_within_1_to_100() -> None:
    assert all(1 <= domain_id({}) <= 100 for _ in range(200))
