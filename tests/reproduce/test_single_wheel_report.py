"""The report's section on the measured single-wheel tests: its table and what it says."""

from __future__ import annotations

import dataclasses

from single_wheel_helpers import needs_shared_data
from terratrac.io.single_wheel import SHARED_DATA_ENV
from terratrac.reproduce.single_wheel import (
    NET_ERROR_TARGET,
    SingleWheelComparison,
    single_wheel_for_report,
)
from terratrac.reproduce.single_wheel_report import net_targets, single_wheel_markdown


def test_the_report_section_says_why_it_was_skipped(tmp_path):
    comparison, skipped = single_wheel_for_report(tmp_path / "absent")
    assert comparison is None
    assert str(tmp_path / "absent") in skipped
    assert SHARED_DATA_ENV in skipped
    text = single_wheel_markdown(comparison, skipped)
    assert text.startswith("Skipped: the measured single-wheel data are not at")
    assert "|" not in text  # no table


@needs_shared_data
def test_the_report_section_tabulates_the_five_wheels(comparison):
    text = single_wheel_markdown(comparison, "")
    rows = [
        line for line in text.splitlines() if line.startswith("| ") and "wheel test" not in line
    ]
    assert [r.split(" | ")[0][2:] for r in rows] == [w.case for w in comparison.wheels]
    assert "covers the measured maximum on 0 of 5 wheels" in text
    assert "`model_mismatch` is raised on 0" in text
    assert "kls1_smooth_w59, kls1_lug10_w59 it gives none" in text
    # both routes side by side, and the target's verdict as computed
    header = text.splitlines()[0]
    assert "sinkage route mu_p [95 %]" in header
    assert "torque route mu_p [95 %]" in header
    met, torque = comparison.target_met_wheels, comparison.torque_wheels
    assert f"met by the torque route on {len(met)} of {len(torque)} wheels" in text
    column = header.split(" | ").index("target met (torque route)")
    for row in rows:
        case = row.split(" | ")[0][2:]
        w = {w.case: w for w in comparison.wheels}[case]
        cells = row.split(" | ")
        assert cells[column] == ("yes" if w.torque_target_met else "no" if w.has_torque else "-")


def test_a_skipped_single_wheel_section_describes_no_result() -> None:
    text = single_wheel_markdown(None, "the measured single-wheel data are not at /x")
    assert text.startswith("Skipped: the measured single-wheel data are not at /x.")
    assert "|" not in text  # no table
    assert "sinkage and torque routes, and the offline net-traction peak, with" in text
    assert "TorqueEstimator" not in text  # no route described as run
    assert "eq. 9" not in text


@needs_shared_data
def test_the_report_section_has_the_net_traction_columns_and_their_verdict(comparison):
    text = single_wheel_markdown(comparison, "")
    header = text.splitlines()[0]
    assert "net traction, S <= 0.3: mu_p [95 %]" in header
    assert "net traction, all points: peak / observed" in header
    covered = sum(w.net_covers_mu for w in comparison.wheels)
    assert f"its interval covers it on {covered} of {len(comparison.wheels)}" in text
    assert "Net-traction targets:" in text


@needs_shared_data
def test_the_report_says_how_the_net_traction_point_is_made(comparison):
    text = single_wheel_markdown(comparison, "")
    assert "the Akaike-weighted peak of the curve families that peak below full slip" in text


@needs_shared_data
def test_a_net_traction_point_error_beyond_the_target_is_named(comparison):
    first = comparison.wheels[0]
    far = dataclasses.replace(first, net_relative_error=2 * NET_ERROR_TARGET)
    changed = SingleWheelComparison.of(comparison.source, [far, *comparison.wheels[1:]])
    _, named = net_targets(changed)
    assert first.case in named
    assert f"not met on {', '.join(named)}." in single_wheel_markdown(changed, "")


@needs_shared_data
def test_a_net_traction_interval_missing_on_two_tests_fails_the_cover_target(comparison):
    wheels = [dataclasses.replace(w, net_covers_mu=i >= 2) for i, w in enumerate(comparison.wheels)]
    met, _ = net_targets(SingleWheelComparison.of(comparison.source, wheels))
    assert not met
