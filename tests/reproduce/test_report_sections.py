"""The report's suite sections: the Bekker-Wong rows described only when they were computed."""

from __future__ import annotations

from suite_helpers import learned_soil_scores, paper_world
from terratrac.reproduce.mismatch import BEKKER, CONDITIONS, upper_bound
from terratrac.reproduce.net_route import NetRouteRow
from terratrac.reproduce.net_route_bekker import BekkerNetReport
from terratrac.reproduce.report_sections import (
    BEKKER_MISSES,
    learned_soil_section,
    mismatch_section,
    net_route_bekker_section,
    net_route_section,
    routes_section,
)
from terratrac.reproduce.results import MismatchRow
from terratrac.reproduce.routes import BEKKER_FUSED, BEKKER_TORQUE, ROUTE_CONDITIONS
from terratrac.reproduce.tasks import TERRAINS

SOILS = ("GRC-1", "ES-3")  # two soils' names, as the shared table gives them
SKIPPED = "its soil parameters (/x/soil_simulants.csv) cannot be read: cannot read"


def _row(condition: str, terrain: str, identifiable: bool) -> MismatchRow:
    return MismatchRow(
        condition=condition,
        terrain=terrain,
        identifiable=identifiable,
        seeds=4,
        mu_peak_error_pct=1.0,
        mu_peak_ci95_pct=0.1,
        slip_peak_error_pct=0.5,
        coverage_pct=95.0,
        coverage_lo_pct=93.0,
        coverage_hi_pct=97.0,
        final_runs=4,
        final_covered=4,
        final_coverage_lo_pct=40.0,
        final_coverage_hi_pct=100.0,
        flagged_pct=0.0,
        flagged_lo_pct=0.0,
        flagged_hi_pct=0.0,
        go_runs=4,
        wrong_go=0,
        wrong_no_go=0,
        confidently_wrong=0,
        confidently_wrong_hi_pct=100 * upper_bound(0, 4),
        valid_fraction=1.0,
    )


def _suite(bekker: bool) -> list[MismatchRow]:
    rows = [_row(c.name, t, c.identifiable) for c in CONDITIONS for t in TERRAINS]
    return rows + ([_row(BEKKER.name, s, False) for s in SOILS] if bekker else [])


def _routes(bekker: bool) -> list[MismatchRow]:
    rows = [_row(c.name, t, True) for c in ROUTE_CONDITIONS for t in TERRAINS]
    rig = (BEKKER_TORQUE, BEKKER_FUSED) if bekker else ()
    return rows + [_row(c.name, s, False) for c in rig for s in SOILS]


def test_the_suite_describes_the_bekker_wong_truth_on_the_soils_it_ran() -> None:
    text = mismatch_section(_suite(bekker=True), 4, *paper_world(4), bekker_skipped="unused")
    assert f"the Bekker-Wong truth on its soils instead: {SOILS[0]} and {SOILS[1]}" in text
    assert "skipped" not in text
    assert all(f"| {BEKKER.name} | no | {soil} |" in text for soil in SOILS)


def test_the_suite_says_the_bekker_wong_truth_was_skipped_and_why() -> None:
    text = mismatch_section(_suite(bekker=False), 4, *paper_world(4), bekker_skipped=SKIPPED)
    assert f"the Bekker-Wong truth was skipped: {SKIPPED}" in text
    assert "on its soils instead" not in text
    assert f"| {BEKKER.name} | no |" not in text
    assert "issue" not in text.lower()


def test_the_routes_describe_the_bekker_wong_rig_only_when_it_ran() -> None:
    ran = routes_section(_routes(bekker=True), 4, None, bekker_skipped="unused")
    assert f"runs the torque route alone and fused on its soils ({SOILS[0]} and {SOILS[1]})" in ran
    assert "on the Bekker-Wong truth the fused mu_p error <= 5 %" in ran
    assert BEKKER_MISSES in ran
    skipped = routes_section(_routes(bekker=False), 4, None, bekker_skipped=SKIPPED)
    assert f"The Bekker-Wong rig (physics outside eq. 3-5 and 8) was skipped: {SKIPPED}." in skipped
    assert "on the Bekker-Wong truth" not in skipped
    assert BEKKER_MISSES not in skipped
    assert "$" not in skipped
    assert "issue" not in (ran + skipped).lower()


def _net_row(controller: str, observed_pct: float) -> NetRouteRow:
    return NetRouteRow(
        controller=controller,
        probed=controller == "probe",
        seeds=3,
        mu_peak_error_median_pct=1.0,
        mu_peak_error_p95_pct=2.0,
        slip_peak_close_pct=100.0,
        coverage_pct=100.0,
        peak_observed_pct=observed_pct,
        confidently_wrong=0,
        torque_scale_median=0.952,
        fused_error_median_pct=1.0,
        fused_error_p95_pct=2.0,
        without_net_error_median_pct=6.0,
        without_net_error_p95_pct=7.0,
    )


def test_the_net_route_section_is_empty_when_not_run() -> None:
    assert net_route_section(()) == ""


def test_the_net_route_section_tabulates_each_controller_and_meets_its_targets() -> None:
    text = net_route_section([_net_row("probe", 100.0), _net_row("velocity", 0.0)])
    rows = [line.split(" | ")[0][2:] for line in text.splitlines() if line.startswith("| ")]
    assert rows[1:] == ["probe", "velocity"]
    assert "All are met." in text


def test_the_net_route_section_names_a_missed_target() -> None:
    text = net_route_section([_net_row("velocity", 100.0)])
    assert "Missed: velocity: peak_observed on <= 5 % (on 100 %)." in text


def test_the_bekker_net_section_is_empty_when_not_run_and_one_line_when_skipped() -> None:
    assert net_route_bekker_section(None) == ""
    skipped = net_route_bekker_section(BekkerNetReport((), (), (), 1, "no data at /x"))
    assert skipped == "The net-traction route on Bekker-Wong soils was skipped: no data at /x."


def test_the_learned_soil_section_is_empty_when_the_demo_did_not_run() -> None:
    assert learned_soil_section(None) == ""


def test_the_learned_soil_section_names_each_missed_target_with_its_figure() -> None:
    text = learned_soil_section(learned_soil_scores(coverage=0.8, brier_reduction=0.1), "a grid")
    assert "Missed: 95 % interval coverage within 40 m (80.0 %, target 90-99 %); Brier" in text
    assert "10.0 % (0.100 against 0.200; exact estimates 55.0 %; expected over the prior's " in text
    assert "48.0 % by the learned map's own uncertainty, 53.0 % for exact estimates" in text
    assert "| 95 % interval coverage within 40 m | 200 | 80.0 % | 90-99 % | **no** |" in text
    assert "$" not in text


def test_the_learned_soil_section_says_when_every_target_is_met() -> None:
    assert "Every target is met." in learned_soil_section(learned_soil_scores(), "a grid")
