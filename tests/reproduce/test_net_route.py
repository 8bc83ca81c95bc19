"""The net-traction route's suite: one drive scored, the drives pooled, the targets checked."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from terratrac.reproduce.net_route import (
    COVERAGE_PCT,
    PROBED_MEDIAN_PCT,
    SLIP_TOLERANCE,
    NetDrive,
    net_drive,
    net_route_row,
    net_route_target_checks,
)


def _drive(seed: int, error: float, **changes: object) -> NetDrive:
    base = NetDrive(
        controller="probe",
        seed=seed,
        rci_kpa=200.0,
        mu_peak_error=error,
        slip_peak_error=0.0,
        true_slip_peak=0.44,
        covered=True,
        peak_observed=True,
        confidently_wrong=False,
        torque_scale=0.95,
        fused_error=error,
        without_net_error=2 * error,
    )
    return dataclasses.replace(base, **changes)  # type: ignore[arg-type]


def test_a_probed_drive_observes_the_peak_and_covers_the_truth() -> None:
    drive = net_drive(1, "probe")
    assert drive.peak_observed
    assert drive.covered
    assert abs(drive.mu_peak_error) <= PROBED_MEDIAN_PCT / 100


def test_a_speed_controlled_drive_does_not_claim_the_peak_observed() -> None:
    drive = net_drive(1, "velocity")
    assert not drive.peak_observed
    assert drive.covered
    assert not drive.confidently_wrong


def test_the_row_pools_absolute_errors_in_percent() -> None:
    drives = [_drive(1, 0.01), _drive(2, -0.03), _drive(3, 0.02)]
    row = net_route_row("probe", drives)
    assert row.seeds == 3
    assert row.probed
    assert row.mu_peak_error_median_pct == pytest.approx(2.0)
    assert row.mu_peak_error_p95_pct == pytest.approx(np.percentile([1.0, 3.0, 2.0], 95))
    assert row.without_net_error_median_pct == pytest.approx(4.0)


def test_the_row_counts_shares_and_wrong_intervals() -> None:
    drives = [
        _drive(1, 0.0, covered=False, slip_peak_error=2 * SLIP_TOLERANCE),
        _drive(2, 0.0, peak_observed=False, confidently_wrong=True),
    ]
    row = net_route_row("traction", drives)
    assert not row.probed
    assert row.coverage_pct == pytest.approx(50.0)
    assert row.slip_peak_close_pct == pytest.approx(50.0)
    assert row.peak_observed_pct == pytest.approx(50.0)
    assert row.confidently_wrong == 1


def test_an_unprobed_row_claiming_the_peak_misses_its_target() -> None:
    row = net_route_row("velocity", [_drive(1, 0.0)])
    failed = [c.target for c in net_route_target_checks([row]) if not c.passed]
    assert failed == ["peak_observed on <= 5 %"]


def test_a_probed_row_within_its_targets_passes_them_all() -> None:
    row = net_route_row("probe", [_drive(1, 0.01), _drive(2, 0.02)])
    checks = net_route_target_checks([row])
    assert all(c.passed for c in checks)
    assert f"coverage >= {COVERAGE_PCT:g} %" in [c.target for c in checks]


def test_the_rows_summary_names_the_controller_and_its_scores() -> None:
    row = net_route_row("probe", [_drive(1, 0.01, covered=False), _drive(2, -0.03)])
    line = row.summary()
    assert line.startswith("probe: 2 drives, |mu_p err| median 2.00 %")
    assert "coverage 50 %" in line
