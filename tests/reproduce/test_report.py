"""The report's templates, and the numbers it derives from the models against the paper."""

from __future__ import annotations

from importlib.resources import files
from string import Template
from types import SimpleNamespace

import pytest
from scipy.stats import binomtest

from suite_helpers import learned_soil_scores
from terratrac.reproduce.controller_study import ProbeCost
from terratrac.reproduce.report import (
    eq6_error_pct,
    probe_cost_text,
    validation_markdown,
    verdict,
    zero_traction_bn,
)
from terratrac.reproduce.report_sections import template
from terratrac.reproduce.results import PAPER_TABLE2, Table2Row
from terratrac.reproduce.tables import fmt, pct
from terratrac.reproduce.tasks import TERRAINS
from terratrac.reproduce.traversability_validation import TraversabilityValidation, ValidationCase

TEMPLATES = (
    "report",
    "estimation_figure",
    "maneuver_preset",
    "maneuver_controller",
    "coverage_verdict",
    "validation",
    "mismatch",
    "routes",
    "net_route",
    "net_route_bekker",
    "maps",
    "single_wheel",
    "learned_soil",
)


def test_templates_are_shipped_and_valid() -> None:
    shipped = {p.name for p in files("terratrac.reproduce").joinpath("templates").iterdir()}
    assert shipped == {f"{name}.md" for name in TEMPLATES}
    for name in TEMPLATES:
        assert isinstance(template(name), Template)
        assert template(name).is_valid(), name
        assert template(name).get_identifiers(), name


def test_eq6_error_against_the_numerical_peak(ref: SimpleNamespace) -> None:
    for bn in (10.0, 30.0, 100.0):
        mu_exact = ref.numerical_peak(bn)[0]
        eq6 = 0.932 * bn / (9.557 + bn)  # the paper's eq. 6
        assert eq6_error_pct(bn) == pytest.approx(100 * (eq6 / mu_exact - 1), abs=1e-6)


def test_zero_traction_bn_is_where_the_peak_vanishes(ref: SimpleNamespace) -> None:
    bn = zero_traction_bn()
    assert ref.numerical_peak(bn)[0] == pytest.approx(0.0, abs=1e-9)
    assert ref.numerical_peak(bn - 0.01)[0] < 0 < ref.numerical_peak(bn + 0.01)[0]


def _case(predicted: bool, simulated: bool, distance: float) -> ValidationCase:
    return ValidationCase(600.0, 20.0 + distance, 100.0, predicted, simulated, 20.0, distance)


def test_validation_section_lists_the_disagreements() -> None:
    cases = (_case(True, True, -5.0), _case(True, False, -0.3), _case(False, False, 4.0))
    text = validation_markdown(TraversabilityValidation(cases, "traction", 7))
    table_rows = [line for line in text.splitlines() if line.startswith("| 600.0 |")]
    assert len(table_rows) == 1  # one disagreement
    assert "| go | no-go | 20.00 | -0.30 |" in table_rows[0]
    ci = binomtest(2, 3).proportion_ci(confidence_level=0.95, method="exact")
    assert f"{pct(ci.low)} - {pct(ci.high)}" in text
    agreeing = TraversabilityValidation(cases[:1], "traction", 7)
    assert "|" not in validation_markdown(agreeing)  # no table without a disagreement


def test_every_template_names_what_it_measures_not_an_issue_number() -> None:
    for name in TEMPLATES:
        assert "issue" not in template(name).template.lower(), name


def test_the_report_opens_with_the_verdict() -> None:
    body = template("report").template.split("\n\n")
    assert body[0].startswith("# terratrac: reproduction of the paper's Table II")
    assert body[1].strip() == "$verdict"


EXACT = {"sandy": (0.42, 0.31), "firm": (0.27, 0.12), "grass": (0.18, 0.09)}
REGRESSION = {"sandy": (13.1, 6.2), "firm": (4.4, 1.5), "grass": (2.9, 3.3)}


def _run(*, single_wheel: object, bekker: bool) -> SimpleNamespace:
    """What :func:`verdict` reads of one run (the rest of ReportInputs is not used)."""
    table2 = [
        Table2Row(t, m, e[t][0], 0.1, e[t][1], 0.1, *PAPER_TABLE2[t], "physical", 1.0, 1.0, 4)
        for t in TERRAINS
        for m, e in (("exact", EXACT), ("paper-regression", REGRESSION))
    ]
    coverage = [
        SimpleNamespace(terrain=t, pooled_coverage=c)
        for t, c in zip(TERRAINS, (0.95, 0.96, 0.9), strict=True)
    ]
    rig = [SimpleNamespace(condition="bekker_wong", terrain="GRC-1")] if bekker else []
    return SimpleNamespace(
        seeds=4,
        table2=table2,
        coverage=coverage,
        single_wheel=single_wheel,
        single_wheel_skipped="the measured single-wheel data are not at /x",
        mismatch=rig,
        routes=[],
        bekker_skipped="its soil parameters cannot be read",
        learned_soil=None,
    )


def test_the_verdict_quotes_this_runs_errors_against_the_papers() -> None:
    text = verdict(_run(single_wheel=object(), bekker=True))
    assert text.startswith("**Verdict.** Table II is reproduced on the paper's three terrains")
    exact_mu = ", ".join(f"{fmt(EXACT[t][0])} %" for t in TERRAINS[:2])
    assert f"{exact_mu} and {fmt(EXACT['grass'][0])} % with terratrac's exact peak" in text
    paper_mu = f"{PAPER_TABLE2['sandy'][0]:g} %, {PAPER_TABLE2['firm'][0]:g} % and "
    assert f"against the paper's {paper_mu}{PAPER_TABLE2['grass'][0]:g} %" in text
    accuracy = 100 - sum(v[0] for v in EXACT.values()) / 3
    assert f"mu_p {accuracy:.1f} % (exact)" in text
    assert "2 of 3 terrains inside the 93-97 % target" in text
    assert "against the measured single-wheel tests and on the Bekker-Wong truth" in text
    assert "skipped" not in text.lower()


def test_the_verdict_names_what_was_skipped_and_why() -> None:
    text = verdict(_run(single_wheel=None, bekker=False))
    assert "Skipped: the measured single-wheel tests, as the measured single-wheel data " in text
    assert "the Bekker-Wong truth, as its soil parameters cannot be read." in text


def test_the_verdict_counts_the_learned_soil_targets_and_names_the_missed() -> None:
    run = _run(single_wheel=object(), bekker=True)
    assert "learned" not in verdict(run)  # not run: nothing said
    run.learned_soil = learned_soil_scores(coverage=0.8)
    text = verdict(run)
    assert text.endswith(
        "The soil learned from a drive over a random soil meets 4 of 5 targets. Missed: 95 % "
        "interval coverage within 40 m (80.0 %, target 90-99 %)."
    )


def _probe_cost(probes: int = 3) -> ProbeCost:
    return ProbeCost(
        scenario="sandy",
        probes=probes,
        probe_s=4.0,
        traction_distance_m=31.25,
        probe_distance_m=31.24,
        traction_energy_j=60_000.0,
        probe_energy_j=75_000.0,
        traction_slip_above_0_5_s=0.0,
        probe_slip_above_0_5_s=2.8,
        probe_max_speed_error_mps=0.025,
    )


def test_the_probe_cost_paragraph_gives_the_extra_work_per_probe_and_its_share() -> None:
    # 15 kJ more over 3 probes: 5 kJ a probe, +25 % of the 60 kJ run
    text = probe_cost_text(_probe_cost())
    assert "5.00 kJ per probe, 15.00 kJ in all (+25.0 % of the traction-control run's 60.0 kJ)" in (
        text
    )
    assert "2.80 s against 0.00 s" in text
    assert "31.240 m against 31.250 m" in text


def test_no_probe_cost_paragraph_when_the_probe_did_not_run() -> None:
    assert probe_cost_text(None) == ""
