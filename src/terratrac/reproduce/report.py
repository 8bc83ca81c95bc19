"""The reproduction's Markdown report: templates in ``templates/`` filled with this run's numbers.

The prose lives in ``terratrac/reproduce/templates/*.md`` (package data) as
:class:`string.Template` text; this module computes every ``$name`` the
templates use from the results of one run (:class:`ReportInputs`), so every
number in the report comes from the run that writes it. ``report.md`` is the
document, the other templates are its repeated parts (one Fig. 9-11 section per
terrain, one section per maneuver preset and controller, one coverage verdict
per terrain, the validation). Paragraphs are separated by one blank line;
an empty part drops out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from terratrac.models.brixius import (
    PAPER_MU_A,
    PAPER_MU_B,
    PAPER_SLIP_A,
    PAPER_SLIP_B,
    PeakModelFit,
    mobility_number,
    paper_peak_friction,
    traction_peak,
)
from terratrac.plotting.go_no_go import GoNoGoMarks
from terratrac.plotting.traction_vs_weight import BestWeight
from terratrac.reproduce.controller_study import (
    PROBE_SLIP,
    ControllerComparison,
    ControllerRuns,
    ProbeCost,
)
from terratrac.reproduce.learned_soil import (
    FIGURE_FILE,
    RELIABILITY_FIGURE,
    RELIABILITY_FILE,
    SCORES_FILE,
    LearnedSoilScores,
)
from terratrac.reproduce.mismatch import (
    BEKKER,
)
from terratrac.reproduce.net_route import NET_ROUTE_FILE, NetRouteRow
from terratrac.reproduce.net_route_bekker import NET_BEKKER_FILE, BekkerNetReport
from terratrac.reproduce.report_sections import (
    and_list,
    bekker_soils,
    error_ci,
    fill,
    learned_soil_misses,
    learned_soil_section,
    maps_section,
    mismatch_section,
    net_route_bekker_section,
    net_route_section,
    routes_section,
    table2_row,
)
from terratrac.reproduce.results import (
    METHODS,
    PAPER_TABLE2,
    CoverageRow,
    EstimationSummary,
    MismatchRow,
    NoiseSweepRow,
    Table2Row,
    TransitionScore,
)
from terratrac.reproduce.routes import (
    BEKKER_TORQUE,
    FailingWheel,
)
from terratrac.reproduce.scoring import SCORE_START_S, SETTLE_TOLERANCE, clopper_pearson
from terratrac.reproduce.single_wheel import (
    SINGLE_WHEEL_FILE,
    SingleWheelComparison,
)
from terratrac.reproduce.single_wheel_report import single_wheel_markdown
from terratrac.reproduce.tables import (
    coverage_markdown,
    coverage_verdict,
    fmt,
    markdown_table,
    pct,
    table2_markdown,
)
from terratrac.reproduce.tasks import (
    CLIMB_TEST,
    COVERAGE_TARGET,
    FIG13_RCI_KPA,
    FIGURE_FORM,
    FRICTION_CURVE_BNS,
    GO_NO_GO_RCI_KPA,
    MANEUVER_PRESETS,
    NOISE_FACTORS,
    SIMULATION_FORM,
    TERRAINS,
)
from terratrac.reproduce.terrain_maps import TerrainMap
from terratrac.reproduce.traversability_validation import (
    GENEROUS_POWER_W,
    GENEROUS_TORQUE_NM,
    VALIDATION_TEST,
    TraversabilityValidation,
)
from terratrac.robot import Robot
from terratrac.simulation import SimulationResult, load_scenario
from terratrac.simulation.controllers import CONTROLLERS, SPIN_SLIP, ControllerKind

TABLE_FILES: tuple[str, ...] = (
    "table2.csv",
    "table2.md",
    "table2_paper.csv",
    "table2_paper.md",
    "noise_sweep.csv",
    "coverage.csv",
    "mismatch.csv",
    "routes.csv",
    NET_ROUTE_FILE,
    NET_BEKKER_FILE,
    "controllers.csv",
    "validation.csv",
    SINGLE_WHEEL_FILE,
    SCORES_FILE,
    RELIABILITY_FILE,
)
"""Table files of the reproduction, in the order they are written."""

ESTIMATION_FIGURES: Mapping[str, tuple[str, int]] = {
    "grass": ("fig09_grass.png", 9),
    "firm": ("fig10_firm.png", 10),
    "sandy": ("fig11_sandy.png", 11),
}
"""Terrain -> (file, number) of the paper's Fig. 9-11, in the paper's order."""

TERRAIN_LABELS: Mapping[str, str] = {
    "sandy": "sandy soil",
    "firm": "firm soil",
    "grass": "grass-covered soil",
}
"""Terrain preset -> its name in the paper."""

MANEUVER_FIGURE_NAMES: tuple[str, ...] = (
    *(f"maneuver_{p}.png" for p in MANEUVER_PRESETS),
    "go_no_go.png",
)
"""Figure files of the maneuverability section."""

FIGURE_NAMES: tuple[str, ...] = (
    "fig03_friction_slip.png",
    "fig04_peak_models.png",
    *(name for name, _ in ESTIMATION_FIGURES.values()),
    "fig12_envelope.png",
    "fig13_traction_vs_weight.png",
    "noise_sweep.png",
    "transition.png",
    *MANEUVER_FIGURE_NAMES,
    FIGURE_FILE,
    RELIABILITY_FIGURE,
)
"""Figure files :func:`terratrac.reproduce.reproduce` writes."""

REPORT_FILE = "report.md"
"""The report's file name."""

FIG12_REGION: Mapping[str, str] = {
    "paper": (
        "each terrain allows the square |F_T1|, |F_T2| <= mu_p W_axle of the paper's eq. 17 "
        "(the paper's form: braking mirrors driving)"
    ),
    "physical": (
        "each terrain allows driving forces up to mu_p W_axle and braking forces down to the "
        "locked wheel's NT W_axle (the physical form: the motion resistance adds to a braking "
        "force, so the braking end lies beyond -mu_p W_axle)"
    ),
}
"""How Fig. 12's region reads under each traction form (``tasks.FIGURE_FORM``)."""

FIG03_BRAKING: Mapping[str, str] = {
    "paper": "the braking side (S < 0) is the paper's odd mirror of the driving side",
    "physical": (
        "the braking side (S < 0) is the physical form's: the motion resistance adds to the "
        "braking force, which grows with |S| up to the locked wheel (squares)"
    ),
}
"""How Fig. 3's braking side reads under each traction form (``tasks.FIGURE_FORM``)."""


@dataclass(frozen=True, slots=True)
class Timings:
    """Wall time of the parts of the job [s]."""

    runs_s: float
    comparison_s: float
    validation_s: float
    mismatch_s: float = math.nan
    net_route_s: float = math.nan


@dataclass(frozen=True, slots=True)
class ReportInputs:
    """Everything the report quotes, from one run of the reproduction.

    Attributes
    ----------
    table2, sweep, coverage
        The rows of Table II (physical form), the noise sweep and the coverage.
    mismatch, mismatch_seeds
        The rows of the mismatch suite and its seeds per row.
    table2_paper
        The rows of Table II simulated under the paper's form.
    seeds, noise_seeds, workers
        Settings of the run.
    duration_s
        Run length of the terrain presets [s] (None: the presets').
    fit
        The refit of Fig. 4.
    estimation
        Terrain -> summary of its seed-0 run (Fig. 9-11).
    envelope_limits
        Terrain -> largest axle force of Fig. 12 [kN].
    best_weight
        The best weight of Fig. 13.
    robot
        The simulated robot.
    transition
        Seed 0 of the transition preset.
    transitions
        All seeds of the transition preset.
    transition_mean_s, transition_ci95_s
        Mean and 95 % half-width of the settling time over seeds [s].
    comparison, maneuvers
        The controller comparison and its runs.
    go_no_go
        The marks of the go/no-go chart.
    validation
        The traversability validation.
    runtime_s
        Wall time of the runs, tables and figures [s].
    timings
        Wall time of the parts [s].
    single_wheel
        The measured single-wheel tests against the estimator's route (None: skipped).
    single_wheel_skipped
        Why they were skipped ("" when they were not).
    bekker_skipped
        Why the Bekker-Wong truth was skipped, when the suites have no row of it.
    net_route
        The net-traction route's rows, one per controller (none: not run).
    net_route_bekker
        The net-traction route on Bekker-Wong soils (None: not run).
    learned_soil, learned_soil_grid
        The learned-soil demo's figures (None: not run) and its DEM's grid in words.
    probe_cost
        The slip probe against plain traction control (None: not run).
    """

    table2: Sequence[Table2Row]
    table2_paper: Sequence[Table2Row]
    sweep: Sequence[NoiseSweepRow]
    coverage: Sequence[CoverageRow]
    mismatch: Sequence[MismatchRow]
    mismatch_seeds: int
    seeds: int
    noise_seeds: int
    workers: int
    duration_s: float | None
    fit: PeakModelFit
    estimation: Mapping[str, EstimationSummary]
    envelope_limits: Mapping[str, float]
    best_weight: BestWeight
    robot: Robot
    transition: TransitionScore
    transitions: Sequence[TransitionScore]
    transition_mean_s: float
    transition_ci95_s: float
    comparison: ControllerComparison
    maneuvers: ControllerRuns
    go_no_go: GoNoGoMarks
    validation: TraversabilityValidation
    runtime_s: float
    timings: Timings
    single_wheel: SingleWheelComparison | None = None
    single_wheel_skipped: str = "not run"
    routes: Sequence[MismatchRow] = ()
    failing_wheel: FailingWheel | None = None
    net_route: Sequence[NetRouteRow] = ()
    net_route_bekker: BekkerNetReport | None = None
    maps: Sequence[TerrainMap] = ()
    bekker_skipped: str = "not run"
    learned_soil: LearnedSoilScores | None = None
    learned_soil_grid: str = ""
    probe_cost: ProbeCost | None = None


def _paragraphs(text: str) -> str:
    """Normalize to paragraphs separated by one blank line, ending with one newline."""
    parts = [p.strip() for p in text.split("\n\n")]
    return "\n\n".join(p for p in parts if p) + "\n"


def eq6_error_pct(bn: float) -> float:
    """Relative error of the paper's eq. 6 against the exact mu_p of eq. 5 at ``bn`` [%]."""
    return 100.0 * (float(paper_peak_friction(bn)) / float(traction_peak(bn).mu_peak) - 1.0)


def zero_traction_bn() -> float:
    """Mobility number below which the exact mu_p of eq. 5 is negative (bias-ply) [-]."""
    from scipy.optimize import brentq

    return float(brentq(lambda b: float(traction_peak(b).mu_peak), 0.5, 50.0, xtol=1e-10))


def _table2_values(inp: ReportInputs) -> dict[str, object]:
    ex = {t: table2_row(inp.table2, t, "exact") for t in TERRAINS}
    pr = {t: table2_row(inp.table2, t, "paper-regression") for t in TERRAINS}
    sandy_ratio = pr["sandy"].mu_peak_error_pct / max(ex["sandy"].mu_peak_error_pct, 1e-12)
    px = {t: table2_row(inp.table2_paper, t, "exact") for t in TERRAINS}
    pp = {t: table2_row(inp.table2_paper, t, "paper-regression") for t in TERRAINS}
    values: dict[str, object] = {
        "table2": table2_markdown(inp.table2),
        "table2_paper": table2_markdown(inp.table2_paper),
        "form_rows": markdown_table(
            (
                "terrain",
                "exact, physical [%]",
                "exact, paper's form [%]",
                "paper-regression, physical [%]",
                "paper-regression, paper's form [%]",
                "paper's Table II [%]",
            ),
            [
                (
                    t,
                    error_ci(ex[t], "mu_peak"),
                    error_ci(px[t], "mu_peak"),
                    error_ci(pr[t], "mu_peak"),
                    error_ci(pp[t], "mu_peak"),
                    f"{PAPER_TABLE2[t][0]:g}",
                )
                for t in TERRAINS
            ],
        ),
        "paper_valid": ", ".join(f"{pct(px[t].valid_fraction)} on {t}" for t in TERRAINS),
        "valid_table": markdown_table(
            ("terrain", "valid (scored) samples", "samples used by the filter", "seeds scored"),
            [
                (t, pct(ex[t].valid_fraction), pct(ex[t].used_fraction), str(ex[t].seeds))
                for t in TERRAINS
            ],
        ),
        "exact_worst": max(TERRAINS, key=lambda t: ex[t].mu_peak_error_pct),
        "paper_worst": max(TERRAINS, key=lambda t: pr[t].mu_peak_error_pct),
        "paper_table2_mu": ", ".join(f"{PAPER_TABLE2[t][0]:g}" for t in TERRAINS),
        "paper_table2_sp": and_list([f"{PAPER_TABLE2[t][1]:g}" for t in TERRAINS]),
        "eq6_mu_bn10": f"{float(paper_peak_friction(10.0)):.3f}",
        "exact_mu_bn10": f"{float(traction_peak(10.0).mu_peak):.3f}",
        "eq6_error_bn10": f"{eq6_error_pct(10.0):+.1f}",
        "sandy_error_ratio": f"{sandy_ratio:.1f}",
    }
    for t in TERRAINS:
        for which, key in (("mu_peak", "mu"), ("slip_peak", "sp")):
            values[f"exact_{t}_{key}"] = error_ci(ex[t], which)
            values[f"paper_{t}_{key}"] = error_ci(pr[t], which)
    return values


def _figure_values(inp: ReportInputs) -> dict[str, object]:
    fit = inp.fit
    robot = inp.robot
    n = robot.wheels
    tire = robot.tire
    zero_bn = zero_traction_bn()
    bn_per_kn = float(
        mobility_number(
            FIG13_RCI_KPA,
            tire.width_m,
            tire.diameter_m,
            1.0,
            tire.section_height_m,
            tire.deflection_m,
        )
    )
    sections = []
    for terrain, (name, number) in ESTIMATION_FIGURES.items():
        s = inp.estimation[terrain]
        sections.append(
            fill(
                "estimation_figure",
                {
                    "number": number,
                    "label": TERRAIN_LABELS[terrain],
                    "file": name,
                    "terrain": terrain,
                    "static_bn": f"{s.static_bn:.1f}",
                    "est_bn_median": f"{s.est_bn_median:.1f}",
                    "raw_fraction_pct": f"{100 * s.raw_fraction:.0f}",
                    "raw_bn_rms_pct": f"{s.raw_bn_rms_pct:.1f}",
                    "est_bn_rms_pct": f"{s.est_bn_rms_pct:.2f}",
                    "est_bn_rms_all_pct": f"{s.est_bn_rms_all_pct:.2f}",
                    "est_mu_median": f"{s.est_mu_median:.3f}",
                    "true_mu_static": f"{s.true_mu_static:.3f}",
                },
            )
        )
    seed0_rows = [
        (
            t,
            fmt(inp.estimation[t].static_bn, 1),
            fmt(inp.estimation[t].est_bn_median, 1),
            fmt(inp.estimation[t].raw_bn_rms_pct, 1) + " %",
            fmt(inp.estimation[t].est_bn_rms_pct, 2) + " %",
            fmt(inp.estimation[t].est_bn_rms_all_pct, 2) + " %",
            fmt(inp.estimation[t].true_mu_static, 3),
            fmt(inp.estimation[t].est_mu_median, 3),
        )
        for t in TERRAINS
    ]
    peaks = [traction_peak(b) for b in FRICTION_CURVE_BNS]
    return {
        "curve_bns": and_list([f"{b:g}" for b in FRICTION_CURVE_BNS]),
        "curve_peaks": ", ".join(
            f"Bn {b:g}: mu_p {float(p.mu_peak):.3f} at S_p {float(p.slip_peak):.3f}"
            for b, p in zip(FRICTION_CURVE_BNS, peaks, strict=True)
        ),
        "fit_bn_min": f"{fit.bn_min:g}",
        "fit_bn_max": f"{fit.bn_max:g}",
        "fit_mu_a": f"{fit.mu_a:.4f}",
        "fit_mu_b": f"{fit.mu_b:.4f}",
        "fit_slip_a": f"{fit.slip_a:.4f}",
        "fit_slip_b": f"{fit.slip_b:.4f}",
        "paper_mu_a": f"{PAPER_MU_A:g}",
        "paper_mu_b": f"{PAPER_MU_B:g}",
        "paper_slip_a": f"{PAPER_SLIP_A:g}",
        "paper_slip_b": f"{PAPER_SLIP_B:g}",
        "fit_error_mu": f"{100 * fit.max_rel_error_mu:.1f}",
        "fit_error_slip": f"{100 * fit.max_rel_error_slip:.1f}",
        "eq6_errors": ", ".join(
            f"{eq6_error_pct(b):+.1f} % at Bn = {b:g}" for b in (10.0, 30.0, 100.0)
        ),
        "estimation_sections": "\n\n".join(sections),
        "seed0_table": markdown_table(
            (
                "terrain",
                "static Bn",
                "median est. Bn",
                "raw Bn RMS error",
                "filtered Bn RMS error (same samples)",
                "filtered Bn RMS error (all valid)",
                "true mu_p (static)",
                "median est. mu_p",
            ),
            seed0_rows,
        ),
        "axle_wheels": n // 2,
        "wheel_load_kn": f"{robot.wheel_load_kn:.3f}",
        "envelope_limits": ", ".join(f"{inp.envelope_limits[t]:.2f} kN on {t}" for t in TERRAINS),
        "wheels": n,
        "fig13_rci_kpa": f"{FIG13_RCI_KPA:g}",
        "best_traction_kn": f"{inp.best_weight.traction_kn:.2f}",
        "best_weight_kn": f"{inp.best_weight.weight_kn:.2f}",
        "best_mass_kg": f"{1000 * inp.best_weight.weight_kn / 9.80665:.0f}",
        "robot_weight_kn": f"{n * robot.wheel_load_kn:.2f}",
        "zero_traction_weight_kn": fmt(n * bn_per_kn / zero_bn),
        "zero_traction_bn": fmt(zero_bn),
        "fig12_region": FIG12_REGION[FIGURE_FORM],
        "fig03_braking": FIG03_BRAKING[FIGURE_FORM],
        "figure_form": FIGURE_FORM,
        "simulation_form": SIMULATION_FORM,
    }


def _sweep_values(inp: ReportInputs, slip_noise: float) -> dict[str, object]:
    def point(terrain: str, method: str, factor: float) -> NoiseSweepRow:
        return next(
            x
            for x in inp.sweep
            if x.terrain == terrain and x.method == method and x.noise_factor == factor
        )

    lowest, highest = NOISE_FACTORS[0], NOISE_FACTORS[-1]

    def span(method: str) -> str:
        return ", ".join(
            f"from {fmt(point(t, method, lowest).mu_peak_error_pct)} to "
            f"{fmt(point(t, method, highest).mu_peak_error_pct)} % on {t}"
            for t in TERRAINS
        )

    rows = [
        (
            terrain,
            method,
            *(
                f"{fmt(point(terrain, method, f).mu_peak_error_pct)} ± "
                f"{fmt(point(terrain, method, f).mu_peak_ci95_pct)}"
                for f in NOISE_FACTORS
            ),
        )
        for terrain in TERRAINS
        for method in METHODS
    ]
    header = ("terrain", "method", *[f"{f:g}x ({f * slip_noise:g})" for f in NOISE_FACTORS])
    return {
        "noise_factors": ", ".join(f"{f:g}" for f in NOISE_FACTORS),
        "noise_seeds": inp.noise_seeds,
        "sweep_exact_range": span("exact"),
        "sweep_paper_range": span("paper-regression"),
        "sweep_table": markdown_table(header, rows),
    }


def _coverage_values(inp: ReportInputs) -> dict[str, object]:
    verdicts = []
    for r in inp.coverage:
        pooled = coverage_verdict(r.pooled_coverage, COVERAGE_TARGET)
        final = coverage_verdict(r.final_sample_coverage, COVERAGE_TARGET)
        ratio = r.final_abs_error_median_pct / max(r.final_half_width_median_pct, 1e-300)
        if final == "below" and math.isfinite(ratio):
            remark = (
                f": the typical error there is {ratio:.1f} times the half-width, so the "
                "interval is too narrow for the error left at that instant (the estimate "
                "carries a bias that its interval does not account for)."
            )
        elif final == "above" and math.isfinite(ratio):
            remark = f": the typical error is {ratio:.2f} times the half-width (a wide interval)."
        else:
            remark = "."
        verdicts.append(
            fill(
                "coverage_verdict",
                {
                    "terrain": r.terrain,
                    "pooled_coverage": pct(r.pooled_coverage, 2),
                    "pooled_verdict": "(inside the target)"
                    if pooled == "yes"
                    else f"(**{pooled} the target**)",
                    "final_coverage": pct(r.final_sample_coverage, 1),
                    "final_ci95_lo": pct(r.final_sample_ci95_lo, 1),
                    "final_ci95_hi": pct(r.final_sample_ci95_hi, 1),
                    "final_verdict": "inside the target"
                    if final == "yes"
                    else f"**{final} the target**",
                    "final_error_pct": fmt(r.final_abs_error_median_pct, 3),
                    "final_half_width_pct": fmt(r.final_half_width_median_pct, 3),
                    "error_remark": remark,
                },
            )
        )
    lo, hi = COVERAGE_TARGET
    return {
        "coverage_runs": " / ".join(str(n) for n in sorted({r.runs for r in inp.coverage})),
        "coverage_length": "the presets' length"
        if inp.duration_s is None
        else f"{inp.duration_s:g} s",
        "coverage_target": f"{100 * lo:g}-{100 * hi:g}",
        "coverage_table": coverage_markdown(inp.coverage, COVERAGE_TARGET),
        "coverage_verdicts": "\n\n".join(verdicts),
    }


def _maneuver_section(
    name: str, runs: Mapping[ControllerKind, SimulationResult], cmp: ControllerComparison
) -> str:
    sentences = []
    for kind in CONTROLLERS:
        m = cmp.get(name, kind)
        max_slip = float(np.nanmax(np.max(runs[kind].trajectory.slip, axis=1)))
        if m.immobilised:
            settling = f"the robot is immobilised at {m.immobilised_s:.2f} s and the run ends there"
        elif m.time_to_target_s == math.inf:
            settling = "the speed never settles within 5 % of the final reference"
        else:
            settling = (
                f"the speed settles to the final reference {fmt(m.time_to_target_s)} s "
                "after its last change"
            )
        sentences.append(
            fill(
                "maneuver_controller",
                {
                    "controller": kind,
                    "max_slip": f"{max_slip:.3f}",
                    "spin_slip": f"{SPIN_SLIP:g}",
                    "spin_s": f"{m.slip_above_0_9_s:.2f}",
                    "past_peak_s": f"{m.time_past_peak_s:.2f}",
                    "max_torque_nm": f"{m.max_torque_nm:.0f}",
                    "max_power_w": f"{m.max_power_w:.0f}",
                    "settling": settling,
                    "energy_per_m_j": fmt(m.energy_per_m_j, 1),
                    "distance_m": f"{m.distance_m:.2f}",
                },
            ).strip()
        )
    sc = runs["velocity"].scenario
    desc = sc.description if getattr(sc, "description", "") else sc.name
    return fill(
        "maneuver_preset",
        {
            "name": name,
            "description": desc.rstrip("."),
            "controller_runs": " ".join(sentences),
            "negation": "" if cmp.traction_beats_velocity(name) else "**not** ",
        },
    )


def probe_cost_text(cost: ProbeCost | None) -> str:
    """Return the report's paragraph on what the slip probe costs ("" when not run)."""
    if cost is None:
        return ""
    base_j = cost.traction_energy_j
    extra_j = cost.probe_energy_j - base_j
    share = extra_j / base_j if base_j > 0.0 else math.nan
    return (
        f"**What the slip probe costs** (`terratrac.reproduce.controller_study.probe_cost`, "
        f"`terratrac simulate --controller probe`, the probe's defaults): on `{cost.scenario}` "
        f"the probe ran {cost.probes} times ({cost.probe_s:.2f} s under a probe) against plain "
        f"traction control. Extra motor work: {cost.energy_per_probe_j / 1000:.2f} kJ per probe, "
        f"{extra_j / 1000:.2f} kJ in all ({100 * share:+.1f} % of the traction-control run's "
        f"{base_j / 1000:.1f} kJ); time with "
        f"an axle's slip above {PROBE_SLIP:g}: {cost.probe_slip_above_0_5_s:.2f} s against "
        f"{cost.traction_slip_above_0_5_s:.2f} s; distance made good "
        f"{cost.probe_distance_m:.3f} m against {cost.traction_distance_m:.3f} m; the largest "
        f"speed error under a probe {cost.probe_max_speed_error_mps:.3f} m/s. The net-traction "
        "route needs such a probe to observe the peak (its section above)."
    )


def _maneuver_values(inp: ReportInputs) -> dict[str, object]:
    cmp = inp.comparison
    climb = cmp.climb
    if climb is None:  # pragma: no cover - the job always bisects
        msg = "the report needs the climb limits of the comparison"
        raise ValueError(msg)
    header = (
        "preset",
        "controller",
        "time to target [s]",
        "distance [m]",
        "motor energy per metre [J/m]",
        "slip > 0.9 [s]",
        "past true S_p [s]",
        "max torque [N m]",
        "max wheel power [W]",
        "immobilised",
        "traction better?",
    )

    def verdict(scenario: str) -> str:
        if not cmp.get(scenario, "velocity").saturated:
            return "velocity does not saturate"
        return "yes" if cmp.traction_beats_velocity(scenario) else "**no**"

    body = [
        (
            r.scenario,
            r.controller,
            "never (inf)" if r.time_to_target_s == math.inf else fmt(r.time_to_target_s),
            fmt(r.distance_m),
            fmt(r.energy_per_m_j, 1),
            fmt(r.slip_above_0_9_s),
            fmt(r.time_past_peak_s),
            fmt(r.max_torque_nm, 0),
            fmt(r.max_power_w, 0),
            "no" if r.immobilised_s is None else f"at {r.immobilised_s:.2f} s",
            verdict(r.scenario) if r.controller == "traction" else "",
        )
        for r in cmp.runs
    ]
    saturating = [n for n in cmp.scenarios if cmp.get(n, "velocity").saturated]
    better = [n for n in saturating if cmp.traction_beats_velocity(n)]
    calm = [n for n in cmp.scenarios if n not in saturating]
    ratios = {
        n: cmp.get(n, "traction").energy_per_m_j / cmp.get(n, "velocity").energy_per_m_j
        for n in saturating
    }
    immobile = [f"{r.scenario} ({r.controller})" for r in cmp.runs if r.immobilised]
    climb_rows = [
        ("physical limit (traverse)", fmt(climb.physical_limit_deg, 3), ""),
        (
            "velocity control",
            fmt(climb.velocity_deg, 3),
            f"{100 * climb.relative_error('velocity'):+.2f} %",
        ),
        (
            "traction control",
            fmt(climb.traction_deg, 3),
            f"{100 * climb.relative_error('traction'):+.2f} %",
        ),
    ]
    test = CLIMB_TEST
    go = inp.go_no_go
    return {
        "spin_slip": f"{SPIN_SLIP:g}",
        "controller_table": markdown_table(header, body),
        "better_count": len(better),
        "saturating_count": len(saturating),
        "better_presets": f" ({', '.join(better)})" if better else "",
        "calm_presets": and_list(calm) if calm else "none",
        "energy_ratios": ", ".join(f"{n}: {r:.3g}" for n, r in ratios.items()),
        "immobilised_runs": and_list(immobile) if immobile else "none",
        "max_power_w": f"{inp.robot.max_wheel_power_w:g}",
        "max_torque_nm": f"{inp.robot.max_wheel_torque_nm:g}",
        "max_speed_radps": f"{inp.robot.max_wheel_speed_radps:g}",
        "maneuver_sections": "\n\n".join(
            _maneuver_section(name, inp.maneuvers[name], cmp)
            for name in MANEUVER_PRESETS
            if name in cmp.scenarios
        ),
        "climb_rci_kpa": f"{climb.rci_kpa:g}",
        "climb_speed_mps": f"{test.speed_mps:g}",
        "climb_slope_length_m": f"{test.slope_length_m:g}",
        "climb_approach_m": f"{test.approach_m:g}",
        "climb_threshold_mps": f"{test.threshold_mps:g}",
        "climb_tol_deg": f"{climb.tol_deg:g}",
        "climb_table": markdown_table(
            ("", "steepest slope [deg]", "against the limit"), climb_rows
        ),
        "traction_slope_deg": fmt(climb.traction_deg, 2),
        "probe_cost": probe_cost_text(inp.probe_cost),
        "traction_slope_error": f"{100 * climb.relative_error('traction'):+.2f}",
        "physical_limit_deg": fmt(climb.physical_limit_deg, 2),
        "velocity_slope_deg": fmt(climb.velocity_deg, 2),
        "velocity_slope_error": f"{100 * climb.relative_error('velocity'):+.2f}",
        "go_speed_mps": f"{VALIDATION_TEST.speed_mps:g}",
        "go_rci_min_slope_deg": f"{go.rci_min_slope_deg:.1f}",
        "go_rci_min_kpa": f"{GO_NO_GO_RCI_KPA[0]:g}",
        "go_rci_max_slope_deg": f"{go.rci_max_slope_deg:.1f}",
        "go_rci_max_kpa": f"{GO_NO_GO_RCI_KPA[1]:g}",
        "go_terrain_slopes": ", ".join(f"{t} {go.terrain_slope_deg[t]:.1f} deg" for t in TERRAINS),
        "validation_section": validation_markdown(inp.validation),
    }


def validation_markdown(v: TraversabilityValidation) -> str:
    """Return the report's section on the traversability validation.

    Parameters
    ----------
    v
        The validation.

    Returns
    -------
    str
        Markdown text: the agreement with its exact (Clopper-Pearson) 95 %
        interval and a table of the disagreeing cases, if any.
    """
    n = len(v.cases)
    agree = sum(c.agrees for c in v.cases)
    lo, hi = clopper_pearson(agree, n)
    dis = v.disagreements
    pred_go = sum(c.predicted_go for c in v.cases)
    table = ""
    if not dis:
        text = "There are no disagreements. The full case list is `validation.csv`."
    else:
        text = (
            f"{len(dis)} disagreement{'s' if len(dis) > 1 else ''}, the farthest "
            f"{v.max_disagreement_deg:.2f} deg from the predicted limit (all cases: "
            "`validation.csv`):"
        )
        rows = [
            (
                fmt(c.rci_kpa, 1),
                fmt(c.slope_deg),
                fmt(c.payload_kg, 1),
                "go" if c.predicted_go else "no-go",
                "go" if c.simulated_go else "no-go",
                fmt(c.predicted_limit_deg),
                f"{c.distance_deg:+.2f}",
                "yes" if c.blown_up else "",
            )
            for c in dis
        ]
        header = (
            "RCI [kPa]",
            "slope [deg]",
            "payload [kg]",
            "predicted",
            "simulated",
            "predicted limit [deg]",
            "slope - limit [deg]",
            "blow-up",
        )
        table = markdown_table(header, rows)
    return fill(
        "validation",
        {
            "cases": n,
            "seed": v.seed,
            "predicted_go": pred_go,
            "predicted_no_go": n - pred_go,
            "slope_length_m": f"{VALIDATION_TEST.slope_length_m:g}",
            "speed_mps": f"{VALIDATION_TEST.speed_mps:g}",
            "threshold_mps": f"{VALIDATION_TEST.threshold_mps:g}",
            "controller": v.controller,
            "drive_torque_nm": f"{GENEROUS_TORQUE_NM:g}",
            "drive_power_kw": f"{GENEROUS_POWER_W / 1000:g}",
            "agree": agree,
            "agreement": pct(v.agreement, 1),
            "agreement_lo": pct(lo, 1),
            "agreement_hi": pct(hi, 1),
            "blown_up": sum(c.blown_up for c in v.cases),
            "disagreements": text,
            "disagreement_table": table,
        },
    )


def _accuracy(rows: Mapping[str, Table2Row], which: str) -> float:
    """100 % minus the mean of the three terrains' errors: the paper's "accuracy" [%]."""
    return 100.0 - sum(getattr(rows[t], f"{which}_error_pct") for t in TERRAINS) / len(TERRAINS)


def verdict(inp: ReportInputs) -> str:
    """Return the report's opening: what this run reproduced, against the paper, in numbers.

    Parameters
    ----------
    inp
        The results of the run the report opens.

    Returns
    -------
    str
        One paragraph: Table II's errors of mu_p and S_p (exact peak and the paper's
        regressions) against the paper's, as accuracies, the coverage of the interval,
        and which comparisons beyond the paper were computed or skipped, and why.
    """
    ex = {t: table2_row(inp.table2, t, "exact") for t in TERRAINS}
    pr = {t: table2_row(inp.table2, t, "paper-regression") for t in TERRAINS}

    def errors(rows: Mapping[str, Table2Row], which: str) -> str:
        return and_list([f"{fmt(getattr(rows[t], f'{which}_error_pct'))} %" for t in TERRAINS])

    def paper(index: int) -> str:
        return and_list([f"{PAPER_TABLE2[t][index]:g} %" for t in TERRAINS])

    paper_acc = [100.0 - sum(v[i] for v in PAPER_TABLE2.values()) / len(TERRAINS) for i in (0, 1)]
    lo, hi = COVERAGE_TARGET
    covers = and_list([pct(r.pooled_coverage, 1) for r in inp.coverage])
    inside = sum(lo <= r.pooled_coverage <= hi for r in inp.coverage)
    skipped = []
    if inp.single_wheel is None:
        skipped.append(f"the measured single-wheel tests, as {inp.single_wheel_skipped}")
    if not bekker_soils((*inp.mismatch, *inp.routes), (BEKKER.name, BEKKER_TORQUE.name)):
        skipped.append(f"the Bekker-Wong truth, as {inp.bekker_skipped}")
    beyond = (
        "Beyond the paper, the estimator was also run against truths it does not contain, "
        "on four wheels through the torque and the net-traction routes, against the measured "
        "single-wheel tests and on the Bekker-Wong truth (sections below)."
        if not skipped
        else "Beyond the paper, the estimator was also run against truths it does not "
        "contain and on four wheels through the torque and the net-traction routes (sections "
        "below). Skipped: " + "; ".join(skipped) + "."
    )
    return (
        f"**Verdict.** Table II is reproduced on the paper's three terrains ({inp.seeds} "
        f"seeds each). The error of mu_p on sand, firm soil and grass is {errors(ex, 'mu_peak')} "
        f"with terratrac's exact peak of eq. 5 and {errors(pr, 'mu_peak')} with the paper's "
        f"regressions (eq. 6-7), against the paper's {paper(0)}; that of S_p is "
        f"{errors(ex, 'slip_peak')} (exact) and {errors(pr, 'slip_peak')} (regressions), "
        f"against {paper(1)}. As the paper's accuracy (100 % "
        f"minus the mean error): mu_p {_accuracy(ex, 'mu_peak'):.1f} % (exact) and "
        f"{_accuracy(pr, 'mu_peak'):.1f} % (regressions) against its {paper_acc[0]:.0f} %, S_p "
        f"{_accuracy(ex, 'slip_peak'):.1f} % and {_accuracy(pr, 'slip_peak'):.1f} % against "
        f"{paper_acc[1]:.0f} %. The 95 % interval of mu_p covers the truth in {covers} of the "
        f"scored samples ({inside} of {len(inp.coverage)} terrains inside the "
        f"{100 * lo:g}-{100 * hi:g} % target). These logs follow the estimator's own models "
        f"(a best case). {beyond}{_learned_soil_verdict(inp.learned_soil)}"
    )


def _learned_soil_verdict(scores: LearnedSoilScores | None) -> str:
    """Return the verdict's sentence on the soil learned from a drive (empty when not run)."""
    if scores is None:
        return ""
    checks = scores.checks()
    met = sum(c[3] for c in checks)
    return (
        f" The soil learned from a drive over a random soil meets {met} of {len(checks)} "
        f"targets. {learned_soil_misses(scores)}"
    )


def report_values(inp: ReportInputs) -> dict[str, object]:
    """Return every ``$name`` of the ``report`` template, computed from one run.

    Parameters
    ----------
    inp
        The run's results.

    Returns
    -------
    dict
        Placeholder -> value.
    """
    sandy = load_scenario("sandy")
    noise = sandy.noise
    transitions = inp.transitions
    values: dict[str, object] = {
        "seeds": inp.seeds,
        "run_length": f"{inp.duration_s if inp.duration_s is not None else sandy.duration_s:g} s",
        "workers_text": f"{inp.workers} worker process{'es' if inp.workers > 1 else ''}",
        "runtime_s": f"{inp.runtime_s:.1f}",
        "slip_noise": f"{noise.slip_noise:g}",
        "sinkage_rel_pct": f"{100 * noise.sinkage_noise_rel:g}",
        "settle_band": f"{100 * SETTLE_TOLERANCE:g} %",
        "transition_change_s": f"{inp.transition.change_s:.2f}",
        "transition_settle_s": fmt(inp.transition.settle_s, 3),
        "transition_mean_s": fmt(inp.transition_mean_s, 3),
        "transition_ci95_s": fmt(inp.transition_ci95_s, 3),
        "transition_settled": sum(1 for r in transitions if math.isfinite(r.settle_s)),
        "score_start_s": f"{SCORE_START_S:g}",
        "paper_accuracy_mu": f"{100 - sum(v[0] for v in PAPER_TABLE2.values()) / 3:.1f}",
        "paper_accuracy_sp": f"{100 - sum(v[1] for v in PAPER_TABLE2.values()) / 3:.1f}",
        "preset_slopes": ", ".join(
            f"{t}: {max(seg.slope_deg for seg in load_scenario(t).terrain.segments):g} deg"
            for t in TERRAINS
        ),
        "time_runs_s": f"{inp.timings.runs_s:.1f}",
        "time_comparison_s": f"{inp.timings.comparison_s:.1f}",
        "time_validation_s": f"{inp.timings.validation_s:.1f}",
        "time_mismatch_s": f"{inp.timings.mismatch_s:.1f}",
        "verdict": verdict(inp),
        "mismatch_section": mismatch_section(
            inp.mismatch, inp.mismatch_seeds, inp.table2, inp.coverage, inp.bekker_skipped
        ),
        "single_wheel_section": (
            single_wheel_markdown(None, inp.single_wheel_skipped)
            if inp.single_wheel is None  # what was skipped and why: no result described
            else fill("single_wheel", {"details": single_wheel_markdown(inp.single_wheel, "")})
        ),
        "routes_section": routes_section(
            inp.routes, inp.mismatch_seeds, inp.failing_wheel, inp.bekker_skipped
        ),
        "net_route_section": net_route_section(inp.net_route),
        "net_route_bekker_section": net_route_bekker_section(inp.net_route_bekker),
        "time_net_route_s": f"{inp.timings.net_route_s:.1f}",
        "maps_section": maps_section(inp.maps),
        "learned_soil_section": learned_soil_section(inp.learned_soil, inp.learned_soil_grid),
        "file_list": ", ".join(f"`{f}`" for f in (*TABLE_FILES, *FIGURE_NAMES, REPORT_FILE)),
    }
    values |= _table2_values(inp)
    values |= _figure_values(inp)
    values |= _sweep_values(inp, noise.slip_noise)
    values |= _coverage_values(inp)
    values |= _maneuver_values(inp)
    return values


def report_markdown(inp: ReportInputs) -> str:
    """Return the report of one run: the ``report`` template filled by :func:`report_values`.

    Parameters
    ----------
    inp
        The run's results.

    Returns
    -------
    str
        The Markdown text of ``report.md``.
    """
    return _paragraphs(fill("report", report_values(inp)))
