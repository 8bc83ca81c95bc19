"""Tests of the net route's drives on Bekker-Wong soils (reproduce/net_route_bekker.py)."""

from __future__ import annotations

import math

import pytest

from single_wheel_helpers import needs_shared_soils
from terratrac.reproduce.net_route import NetDrive, net_route_row, net_scenario
from terratrac.reproduce.net_route_bekker import (
    LOAD_RANGE,
    PUBLISHED_CASE,
    BekkerNetReport,
    bekker_drive,
    bekker_net_for_report,
    bekker_net_soils,
    bekker_scenario,
)
from terratrac.simulation.rig_calibration import RIG_CALIBRATIONS


@pytest.fixture(scope="module")
def soils():
    return bekker_net_soils()


@needs_shared_soils
def test_the_soils_are_every_calibrated_test_then_the_published_ding_soil(soils):
    labels = [s.label for s in soils]
    assert labels == [f"{c.case} calibrated" for c in RIG_CALIBRATIONS] + [
        f"{PUBLISHED_CASE} published"
    ]


@needs_shared_soils
def test_a_grousered_test_wheel_enters_with_its_effective_radius(soils):
    lugged = next(s for s in soils if s.label.startswith("ding2011_lug10"))
    smooth = next(s for s in soils if s.label.startswith("ding2011_smooth"))
    assert lugged.radius_m == pytest.approx(smooth.radius_m + 0.01)


@needs_shared_soils
def test_a_drive_is_the_net_routes_drive_level_on_the_soils_law(soils):
    soil = soils[0]
    sc = bekker_scenario(3, soil)
    base = net_scenario(3)
    assert all(s.slope_deg == 0.0 for s in sc.terrain.segments)
    assert sc.speed_profile == base.speed_profile
    assert sc.noise == base.noise
    law = sc.ground.traction
    assert law is not None
    assert law.soil == soil.soil
    lo, hi = LOAD_RANGE
    assert lo * soil.load_kn <= law.load_kn <= hi * soil.load_kn


@needs_shared_soils
@pytest.mark.slow
def test_the_net_routes_interval_covers_the_tables_peak_on_probed_drives(soils):
    # Ding 2011's lugged wheel, calibrated: a drawbar-pull peak at S 0.38 that the probe passes
    soil = next(s for s in soils if s.label == "ding2011_lug10_w80 calibrated")
    drives = [bekker_drive(seed, "probe", soil) for seed in (1, 2)]
    assert all(d.peak_observed for d in drives)
    assert all(d.covered for d in drives)


def _drive(
    controller: str, seed: int, error: float, slip_peak: float = 0.4, *, observed: bool = True
) -> NetDrive:
    return NetDrive(
        controller=controller,
        seed=seed,
        rci_kpa=math.nan,
        mu_peak_error=error,
        slip_peak_error=0.0,
        true_slip_peak=slip_peak,
        covered=math.isfinite(error),
        peak_observed=controller == "probe" and observed,
        confidently_wrong=False,
        torque_scale=0.95,
        fused_error=error,
        without_net_error=error,
    )


def _report(
    errors: dict[str, list[list[float]]], slip_peaks: tuple[float, float] = (0.4, 0.4)
) -> BekkerNetReport:
    """A report of drives with the given errors: controller -> soil -> seeds.

    A probed drive on a soil whose S_p (``slip_peaks``, per soil) is past 0.6 does not
    observe the peak.
    """
    soils = ("soil a", "soil b")
    drives = tuple(
        _drive(c, k + 1, e, slip_peaks[j], observed=slip_peaks[j] <= 0.6)
        for c, per_soil in errors.items()
        for j, seeds in enumerate(per_soil)
        for k, e in enumerate(seeds)
    )
    rows = tuple(net_route_row(c, [d for d in drives if d.controller == c]) for c in errors)
    return BekkerNetReport(rows, drives, soils, 2, "")


def test_a_report_reads_each_controllers_drives_on_each_soil() -> None:
    report = _report({"probe": [[0.01, 0.02], [0.03, 0.04]], "velocity": [[0.1, 0.2], [0.3, 0.4]]})
    assert [d.mu_peak_error for d in report.of(0, 1)] == [0.03, 0.04]
    assert [d.mu_peak_error for d in report.of(1, 0)] == [0.1, 0.2]


def test_a_soil_where_some_drive_gave_no_estimate_is_left_out_of_the_pooled_rows() -> None:
    nan = math.nan
    report = _report({"probe": [[0.01, 0.02], [0.03, 0.04]], "velocity": [[0.1, 0.2], [nan, 0.4]]})
    assert report.soils_with_estimates() == (0,)
    probe, velocity = report.rows_on((0,))
    assert probe.seeds == velocity.seeds == 2
    assert probe.mu_peak_error_median_pct == pytest.approx(1.5)  # |0.01|, |0.02| in %
    assert velocity.mu_peak_error_median_pct == pytest.approx(15.0)


def test_probed_drives_on_a_soil_peaking_past_the_probes_depth_are_scored_as_unpassed() -> None:
    errors = {"probe": [[0.01, 0.02], [0.1, 0.12]], "velocity": [[0.3, 0.2], [0.3, 0.4]]}
    report = _report(errors, slip_peaks=(0.35, 0.82))
    within, past, velocity = report.rows_by_reach((0, 1), 0.6)
    assert (within.controller, within.probed, within.seeds) == (
        "probe, peak within its depth",
        True,
        2,
    )
    assert within.mu_peak_error_median_pct == pytest.approx(1.5)  # soil a's 1 and 2 %
    assert (past.controller, past.probed, past.seeds) == ("probe, peak past its depth", False, 2)
    assert past.peak_observed_pct == 0.0
    assert (velocity.controller, velocity.seeds) == ("velocity", 4)


def test_a_split_with_every_peak_within_the_depth_has_no_past_row() -> None:
    report = _report({"probe": [[0.01, 0.02], [0.03, 0.04]], "velocity": [[0.1, 0.2], [0.3, 0.4]]})
    assert [r.controller for r in report.rows_by_reach((0, 1), 0.6)] == [
        "probe, peak within its depth",
        "velocity",
    ]


def test_without_the_measured_data_the_report_says_why_and_has_no_drive(tmp_path) -> None:
    report = bekker_net_for_report(1, folder=tmp_path)
    assert report.rows == report.drives == ()
    assert str(tmp_path) in report.skipped
