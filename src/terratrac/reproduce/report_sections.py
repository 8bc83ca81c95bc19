"""The report's sections on the suites beyond the paper, and the helpers every section uses.

:func:`mismatch_section` (the estimator against truths it does not contain),
:func:`routes_section` (the torque route and four wheels) and :func:`maps_section`
(mobility maps of a real DEM), :func:`net_route_section` (the net-traction route,
probed and unprobed) and :func:`learned_soil_section` (the soil learned from a drive
over a random soil), each filled from its ``templates/*.md`` with one
run's rows; the Bekker-Wong rows are described only when the run computed them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cache
from importlib.resources import files
from string import Template

import numpy as np

from terratrac.reproduce import learned_soil as ls
from terratrac.reproduce.mismatch import (
    BEKKER,
    CONDITIONS,
    DEFAULT_SEEDS,
    SLOPE_MARGIN,
    TargetCheck,
    go_no_go_slopes,
    pooled_confidently_wrong,
    target_checks,
    upper_bound,
)
from terratrac.reproduce.net_route import (
    ACCEL_BIAS_MPS2,
    COVERAGE_PCT,
    MASS_SCALE,
    NET_CONTROLLERS,
    PITCH_BIAS_DEG,
    PROBED_MEDIAN_PCT,
    PROBED_OBSERVED_PCT,
    PROBED_P95_PCT,
    PROBED_SLIP_PCT,
    RCI_RANGE_KPA,
    SCENARIO,
    SLIP_TOLERANCE,
    TORQUE_SCALE,
    UNPROBED_OBSERVED_PCT,
    WRONG_MARGIN,
    NetRouteRow,
    net_route_row,
    net_route_target_checks,
)
from terratrac.reproduce.net_route_bekker import BekkerNetReport
from terratrac.reproduce.results import (
    CoverageRow,
    MismatchRow,
    Table2Row,
)
from terratrac.reproduce.routes import (
    BEKKER_FUSED,
    BEKKER_MU_TARGET_PCT,
    BEKKER_TORQUE,
    ROUTE_CONDITIONS,
    FailingWheel,
    route_target_checks,
)
from terratrac.reproduce.tables import (
    fmt,
    markdown_table,
    mismatch_markdown,
    pct,
)
from terratrac.reproduce.tasks import (
    TERRAINS,
)
from terratrac.reproduce.terrain_maps import DEM_FILE, TerrainMap
from terratrac.simulation import load_scenario
from terratrac.simulation.probe import ProbeConfig


@cache
def template(name: str) -> Template:
    """Return the report template ``templates/<name>.md`` (package data)."""
    text = files("terratrac.reproduce").joinpath("templates", f"{name}.md").read_text("utf-8")
    return Template(text)


def fill(name: str, values: Mapping[str, object]) -> str:
    """Return the template ``name`` with every ``$key`` replaced by ``str(values[key])``."""
    return template(name).substitute({k: str(v) for k, v in values.items()})


def and_list(items: Sequence[str]) -> str:
    """Join as ``a, b and c``."""
    return ", ".join(items[:-1]) + " and " + items[-1] if len(items) > 1 else "".join(items)


def error_ci(row: Table2Row, which: str) -> str:
    """Return ``which``'s (``mu_peak``, ``slip_peak``) error of a row as ``x % (± ci)``."""
    mean = getattr(row, f"{which}_error_pct")
    ci = getattr(row, f"{which}_ci95_pct")
    return f"{fmt(mean)} % (± {fmt(ci)})"


def table2_row(rows: Sequence[Table2Row], terrain: str, method: str) -> Table2Row:
    """Return the row of one terrain and method."""
    return next(r for r in rows if r.terrain == terrain and r.method == method)


def _target_misses(rows: Sequence[MismatchRow]) -> str:
    """Name every missed target of the suite, grouped by condition, with its measured number."""
    misses: dict[str, dict[str, list[str]]] = {}
    for c in target_checks(rows):
        if not c.passed:
            misses.setdefault(c.condition, {}).setdefault(c.terrain, []).append(c.measured)
    if not misses:
        return "None is missed."
    parts = [
        f"{name} on "
        + and_list([f"{terrain} ({'; '.join(found)})" for terrain, found in by_terrain.items()])
        for name, by_terrain in misses.items()
    ]
    return "Missed: " + "; ".join(parts) + "."


def _side_by_side(
    rows: Sequence[MismatchRow], table2: Sequence[Table2Row], coverage: Sequence[CoverageRow]
) -> str:
    """Table II's error and the coverage (the paper's world) next to the suite's, per terrain."""
    body = []
    for terrain in TERRAINS:
        ex = table2_row(table2, terrain, "exact")
        cov = next((c for c in coverage if c.terrain == terrain), None)
        mine = [r for r in rows if r.terrain == terrain and r.condition != "paper"]
        errors = [r for r in mine if math.isfinite(r.mu_peak_error_pct)]
        covs = [r for r in mine if math.isfinite(r.coverage_pct)]
        worst = max(errors, key=lambda r: r.mu_peak_error_pct) if errors else None
        lowest = min(covs, key=lambda r: r.coverage_pct) if covs else None
        wrong, asked, _ = pooled_confidently_wrong(mine)
        body.append(
            (
                terrain,
                error_ci(ex, "mu_peak"),
                pct(cov.pooled_coverage, 1) if cov is not None else "n/a",
                fmt(float(np.median([r.mu_peak_error_pct for r in errors])) if errors else math.nan)
                + " %",
                f"{fmt(worst.mu_peak_error_pct)} % ({worst.condition})" if worst else "n/a",
                f"{fmt(lowest.coverage_pct, 1)} % ({lowest.condition})" if lowest else "n/a",
                f"{wrong} of {asked}",
            )
        )
    header = (
        "terrain",
        "Table II mu_p error",
        "coverage (paper's world)",
        "suite: median mu_p error",
        "suite: largest mu_p error",
        "suite: lowest coverage",
        "suite: confidently wrong",
    )
    return markdown_table(header, body)


def _margin_slopes() -> str:
    """Describe the go/no-go slopes on each preset's soil and the soils whose limit they are."""
    from terratrac.mobility import critical_rci_kpa

    parts = []
    for terrain in TERRAINS:
        sc = load_scenario(terrain)
        rci = float(sc.terrain.rci_kpa(0.0))
        limit, can, cannot = go_no_go_slopes(sc.robot, rci)
        ratios = [
            critical_rci_kpa(sc.robot, slope) / rci if math.isfinite(slope) else math.nan
            for slope in (can, cannot)
        ]
        where = f"the limit on a soil of {fmt(ratios[0])}"
        if math.isinf(ratios[1]):
            where += " times that RCI and on no soil (the drive binds)"
        else:
            where += f" and {fmt(ratios[1])} times that RCI"
        parts.append(
            f"on {terrain} (RCI {rci:g} kPa) {fmt(can, 1)} and {fmt(cannot, 1)} deg around "
            f"{fmt(limit, 1)} deg, {where}"
        )
    return "; ".join(parts)


def bekker_soils(rows: Sequence[MismatchRow], conditions: Sequence[str]) -> list[str]:
    """Return the soils of the rows of the Bekker-Wong ``conditions`` (none: not computed)."""
    return list(dict.fromkeys(r.terrain for r in rows if r.condition in conditions))


BEKKER_MISSES = (
    "On the Bekker-Wong rig the torque is the wheel's gross traction, which eq. 3 fits, but "
    "its motion resistance (compaction, in Bekker's terms) is far above eq. 4's at the Bn the "
    "amplitude gives, so the torque route's peak is far too high while the sinkage route's, "
    "through eq. 8, is far too low: the routes disagree, the flag is up, and the widened "
    "interval holds the truth only where it is wide enough. Telling the two apart needs the "
    "net traction itself (a drawbar pull, or the body's force balance from its acceleration "
    "and pitch): the net-traction route does that on four-wheel drives (next section), but "
    "the rig has no body to balance."
)
"""What the Bekker-Wong rows of the routes show (said only when they were computed)."""


def routes_section(
    rows: Sequence[MismatchRow],
    seeds: int,
    failing: FailingWheel | None,
    bekker_skipped: str = "not run",
) -> str:
    """Return the report's section on the torque route and the four-wheel fusion.

    Parameters
    ----------
    rows
        Rows of :func:`~terratrac.reproduce.routes.route_rows`.
    seeds
        Seeds per row.
    failing
        The failing-wheel run (:func:`~terratrac.reproduce.routes.failing_wheel`).
    bekker_skipped
        Why the Bekker-Wong rig was skipped, said when ``rows`` have none of it.

    Returns
    -------
    str
        Markdown text (empty when the suite was not run).
    """
    if not rows:
        return ""
    names = {r.condition for r in rows}
    conditions = [
        f"`{c.name}`: {c.description}"
        for c in (*ROUTE_CONDITIONS, BEKKER_TORQUE, BEKKER_FUSED)
        if c.name in names
    ]
    checks = route_target_checks(rows, failing)
    misses = [c for c in checks if not c.passed]
    miss_text = (
        "Missed: " + "; ".join(f"{c.condition} on {c.terrain}: {c.measured}" for c in misses) + "."
        if misses
        else "All are met."
    )
    if failing is None:
        failing_text = "not run."
    else:
        failing_text = (
            f"on {failing.terrain} (seed {failing.seed}) the {failing.wheel} wheel's speed is "
            f"NaN from {failing.fault_s[0]:g} s to {failing.fault_s[1]:g} s; "
            f"{failing.invalid_outputs} valid rows have a non-finite output, "
            f"{100 * failing.valid_during_fault:.0f} % of the rows during the fault are valid "
            "(the other wheels carry the estimate), and after it mu_p is "
            f"{failing.mu_after[0]:.4f} against {failing.mu_after[1]:.4f} without the fault "
            f"({100 * failing.relative_difference:.2f} %)."
        )
    soils = bekker_soils(rows, (BEKKER_TORQUE.name, BEKKER_FUSED.name))
    rig = "The Bekker-Wong rig (physics outside eq. 3-5 and 8)"
    return fill(
        "routes",
        {
            "bekker_rig": f"{rig} runs the torque route alone and fused on its soils "
            f"({and_list(soils)})."
            if soils
            else f"{rig} was skipped: {bekker_skipped}.",
            "bekker_target": f" on the Bekker-Wong truth the fused mu_p error <= "
            f"{BEKKER_MU_TARGET_PCT:g} % and the mismatch flag raised;"
            if soils
            else "",
            "bekker_misses": f" {BEKKER_MISSES}" if soils else "",
            "seeds": seeds,
            "condition_list": "; ".join(conditions),
            "routes_table": mismatch_markdown(rows),
            "failing": failing_text,
            "targets_met": sum(c.passed for c in checks),
            "targets_total": len(checks),
            "target_misses": miss_text,
        },
    )


NET_CONTROLLER_TEXT = {
    "probe": "`probe`, traction control with a slip probe past the peak every 10 s",
    "traction": "`traction`, traction control alone (the slip stays below the peak)",
    "velocity": "`velocity`, the PI speed controller (the slip stays low)",
}
"""What each controller of the net-traction suite does, in the report's words."""

NET_BENCH_SEEDS = 20
"""Seeds per controller of ``bench/net_route_bench.py`` (quoted by the report)."""


def _net_table(rows: Sequence[NetRouteRow], label: str = "controller") -> str:
    """Return the net-traction suite's rows as a Markdown table (first column ``label``)."""
    header = (
        label,
        "drives",
        "net mu_p abs. error median / p95",
        f"S_p abs. error <= {SLIP_TOLERANCE:g}",
        "coverage",
        "peak_observed",
        "confidently wrong",
        "torque scale (median)",
        "fused mu_p abs. error median / p95",
        "without the net route",
    )
    body = [
        (
            r.controller,
            str(r.seeds),
            f"{fmt(r.mu_peak_error_median_pct)} / {fmt(r.mu_peak_error_p95_pct)} %",
            f"{fmt(r.slip_peak_close_pct, 0)} %",
            f"{fmt(r.coverage_pct, 0)} %",
            f"{fmt(r.peak_observed_pct, 0)} %",
            str(r.confidently_wrong),
            fmt(r.torque_scale_median, 3),
            f"{fmt(r.fused_error_median_pct)} / {fmt(r.fused_error_p95_pct)} %",
            f"{fmt(r.without_net_error_median_pct)} / {fmt(r.without_net_error_p95_pct)} %",
        )
        for r in rows
    ]
    return markdown_table(header, body)


def _missed(checks: Sequence[TargetCheck]) -> str:
    """Return the sentence naming the missed targets with their measured figures."""
    misses = [c for c in checks if not c.passed]
    if not misses:
        return "All are met."
    return "Missed: " + "; ".join(f"{c.condition}: {c.target} ({c.measured})" for c in misses) + "."


def net_route_section(rows: Sequence[NetRouteRow]) -> str:
    """Return the report's section on the net-traction route, probed and unprobed.

    Parameters
    ----------
    rows
        Rows of :func:`~terratrac.reproduce.net_route.net_route_rows` (one per controller).

    Returns
    -------
    str
        Markdown text (empty when the suite was not run): the drives and their sensor
        errors, the table, every target with the missed ones named, what it says.
    """
    if not rows:
        return ""
    checks = net_route_target_checks(rows)
    lo, hi = RCI_RANGE_KPA
    names = [r.controller for r in rows]
    return fill(
        "net_route",
        {
            "bench_seeds": NET_BENCH_SEEDS,
            "scenario": SCENARIO,
            "rci_range": f"{lo:g}-{hi:g}",
            "torque_pct": f"{100 * (TORQUE_SCALE - 1):g}",
            "torque_scale": f"{TORQUE_SCALE:g}",
            "kappa_true": f"{1 / TORQUE_SCALE:.3f}",
            "pitch_deg": f"{PITCH_BIAS_DEG:g}",
            "accel_bias": f"{ACCEL_BIAS_MPS2:.4f}",
            "mass_pct": f"{100 * (MASS_SCALE - 1):g}",
            "seeds": rows[0].seeds,
            "controller_list": "; ".join(
                NET_CONTROLLER_TEXT[c] for c in NET_CONTROLLERS if c in names
            ),
            "wrong_pct": f"{100 * WRONG_MARGIN:g}",
            "net_table": _net_table(rows),
            "probed_median": f"{PROBED_MEDIAN_PCT:g}",
            "probed_p95": f"{PROBED_P95_PCT:g}",
            "slip_tol": f"{SLIP_TOLERANCE:g}",
            "probed_slip": f"{PROBED_SLIP_PCT:g}",
            "coverage": f"{COVERAGE_PCT:g}",
            "probed_observed": f"{PROBED_OBSERVED_PCT:g}",
            "unprobed_observed": f"{UNPROBED_OBSERVED_PCT:g}",
            "targets_met": sum(c.passed for c in checks),
            "targets_total": len(checks),
            "target_misses": _missed(checks),
        },
    )


def _share(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f} %"


def _speed(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def maps_section(maps: Sequence[TerrainMap]) -> str:
    """Return the report's section on the mobility maps of the Jacksboro DEM.

    Parameters
    ----------
    maps
        The maps (:func:`~terratrac.reproduce.terrain_maps.jacksboro_maps`).

    Returns
    -------
    str
        Markdown text (empty when no map was made).
    """
    if not maps:
        return ""
    rows = []
    for m in maps:
        area = m.summary.area
        limits = " / ".join(f"{100 * area.limit_share[k]:.0f} %" for k in area.limit_share)
        rows.append(
            f"| {m.soil} | {m.rci_kpa:g} ± {m.rci_sd_kpa:g} | {_share(area.go_share)} | "
            f"{_speed(area.mean_speed_made_good_mps)} | {_speed(area.speed_made_good_p90_mps)} | "
            f"{_share(area.expected_go_share)} | {limits} | {m.summary.seconds:.1f} |"
        )
    first = maps[0]
    command = (
        f"terratrac map maps/{DEM_FILE} --rci-kpa {first.rci_kpa:g} "
        f"--rci-sd-kpa {first.rci_sd_kpa:g} --speed-mps {first.summary.speed_mps:g} "
        f"--out maps/{first.soil}"
    )
    return fill(
        "maps",
        {
            "grid": first.summary.grid,
            "robot": first.summary.robot,
            "speed": f"{first.summary.speed_mps:g}",
            "rows": "\n".join(rows),
            "tolerance": f"{first.summary.speed_table_tolerance_mps:g}",
            "trusted": f"{100 * first.summary.speed_table_trusted_share:.1f}",
            "command": command,
            "first_soil": first.soil,
        },
    )


def mismatch_section(
    rows: Sequence[MismatchRow],
    seeds: int,
    table2: Sequence[Table2Row],
    coverage: Sequence[CoverageRow],
    bekker_skipped: str = "not run",
) -> str:
    """Return the report's section on the estimator against truths it does not contain.

    Parameters
    ----------
    rows
        The mismatch suite's rows (:func:`~terratrac.reproduce.mismatch.mismatch_rows`).
    seeds
        Seeds per row.
    table2
        This run's Table II rows (physical form), put next to the suite.
    coverage
        This run's coverage rows (the paper's world).
    bekker_skipped
        Why the Bekker-Wong truth was skipped, said when ``rows`` have none of it.

    Returns
    -------
    str
        Markdown text: the plain statement that the paper-mode figures are a best
        case, the suite's table, the two side by side, the confidently wrong count
        with its binomial bounds and every missed target of the suite.
    """
    wrong, asked, bound = pooled_confidently_wrong(rows)
    w_id, a_id, _ = pooled_confidently_wrong([r for r in rows if r.identifiable])
    checks = target_checks(rows)
    names = {r.condition for r in rows}
    conditions = [f"`{c.name}`: {c.description}" for c in (*CONDITIONS, BEKKER) if c.name in names]
    passes = (
        "In the ruts the estimator is told N = 2 (`Mounting.passes`, `--passes 2`): the user "
        "knows which wheel is logged."
    )
    bench_runs = len(CONDITIONS) * len(TERRAINS) * DEFAULT_SEEDS
    soils = bekker_soils(rows, (BEKKER.name,))
    bekker_note = (
        f" (the Bekker-Wong truth on its soils instead: {and_list(soils)})"
        if soils
        else f"; the Bekker-Wong truth was skipped: {bekker_skipped}"
    )
    return fill(
        "mismatch",
        {
            "bekker_note": bekker_note,
            "condition_list": "; ".join(conditions),
            "seeds": seeds,
            "passes_note": passes,
            "margin_pct": f"{100 * SLOPE_MARGIN:g}",
            "margin_slopes": _margin_slopes(),
            "mismatch_table": mismatch_markdown(rows),
            "side_by_side": _side_by_side(rows, table2, coverage),
            "wrong": wrong,
            "asked": asked,
            "suite_bound": pct(bound, 2),
            "wrong_identifiable": w_id,
            "asked_identifiable": a_id,
            "row_bound": pct(upper_bound(0, seeds), 1),
            "bench_seeds": DEFAULT_SEEDS,
            "bench_row_bound": pct(upper_bound(0, DEFAULT_SEEDS), 1),
            "bench_suite_bound": pct(upper_bound(0, bench_runs), 2),
            "targets_met": sum(c.passed for c in checks),
            "targets_total": len(checks),
            "target_misses": _target_misses(rows),
        },
    )


def learned_soil_misses(scores: ls.LearnedSoilScores) -> str:
    """Name every missed target of the learned-soil demo with its measured figure."""
    misses = [
        f"{what} ({measured}, target {target})"
        for what, target, measured, met in scores.checks()
        if not met
    ]
    return "Missed: " + "; ".join(misses) + "." if misses else "Every target is met."


def learned_soil_section(scores: ls.LearnedSoilScores | None, grid: str = "") -> str:
    """Return the report's section on the soil learned from a drive over a random soil.

    Parameters
    ----------
    scores
        The demo's figures (:func:`~terratrac.reproduce.learned_soil.learned_soil`), or
        None when it was not run.
    grid
        The DEM's grid in words.

    Returns
    -------
    str
        Markdown text (empty when not run): the setting, the figures against their
        targets, the corrected GO/NO-GO and every missed target.
    """
    if scores is None:
        return ""
    cells = (
        scores.on_path_cells,
        scores.near_cells,
        scores.coverage_cells,
        scores.far_cells,
        scores.brier_cells,
    )
    body = [
        (what, str(n), measured, target, "yes" if met else "**no**")
        for (what, target, measured, met), n in zip(scores.checks(), cells, strict=True)
    ]
    table = markdown_table(("figure", "cells", "measured", "target", "met"), body)
    rows = table.rstrip("\n").split("\n")[2:]  # the template has the header
    return fill(
        "learned_soil",
        {
            "grid": grid,
            "prior": f"{ls.PRIOR.rci_kpa:g} ± {ls.PRIOR.rci_sd_kpa:g} kPa",
            "true_range_m": f"{ls.RANGE_M:g}",
            "seed": ls.FIELD_SEED,
            "truth_cell_m": f"{ls.CELL_M / ls.TRUTH_STEP:g}",
            "path_m": f"{scores.path_m:.0f}",
            "speed_mps": f"{ls.SPEED_MPS:g}",
            "segment_m": f"{ls.SEGMENT_M:g}",
            "rows": f"{scores.rows:,}",
            "valid_rows": f"{scores.valid_rows:,}",
            "mismatch_rows": f"{scores.mismatch_rows:,}",
            "range_m": f"{scores.range_m:.1f}",
            "range_source": scores.range_source,
            "map_speed_mps": f"{ls.MAP_SPEED_MPS:g}",
            "brier_m": f"{ls.BRIER_M:g}",
            "rows_table": "\n".join(rows),
            "corrected": pct(scores.corrected_share),
            "made_wrong": pct(scores.made_wrong_share),
            "misses": learned_soil_misses(scores),
            "seconds": f"{scores.seconds:.1f}",
        },
    )


def net_route_bekker_section(report: BekkerNetReport | None) -> str:
    """Return the report's section on the net-traction route on Bekker-Wong soils.

    Parameters
    ----------
    report
        :func:`~terratrac.reproduce.net_route_bekker.bekker_net_for_report` (None: not run).

    Returns
    -------
    str
        Markdown text: the pooled table, the probed drives per soil and the targets;
        one sentence saying why when the drives were skipped; empty when not run.
    """
    if report is None:
        return ""
    if report.skipped:
        return f"The net-traction route on Bekker-Wong soils was skipped: {report.skipped}."
    per = len(report.soils) * report.seeds
    probe = NET_CONTROLLERS.index("probe")
    probed = report.drives[probe * per : (probe + 1) * per]
    soil_rows = [
        net_route_row(soil, probed[k * report.seeds : (k + 1) * report.seeds])
        for k, soil in enumerate(report.soils)
    ]
    kept = report.soils_with_estimates()
    left = [s for j, s in enumerate(report.soils) if j not in kept]
    on_kept = report.rows_on(kept) if kept else ()
    depth = ProbeConfig().depth
    by_reach = report.rows_by_reach(kept or range(len(report.soils)), depth)
    checks = net_route_target_checks(by_reach)
    met = sum(c.passed for c in checks)
    where = (
        f"on the soils where every drive gave an estimate (not {and_list(left)})"
        if left and kept
        else "on every soil"
    )
    sentence = (
        f"Scored by whether the peak was passed, {where}, {met} of the suite's "
        f"{len(checks)} targets are met. " + _missed(checks)
    )
    return fill(
        "net_route_bekker",
        {
            "soil_list": and_list([f"`{s}`" for s in report.soils]),
            "seeds": report.seeds,
            "net_table": _net_table(report.rows),
            "kept_table": _net_table(on_kept) if left and kept else "",
            "kept_note": (
                f"Without {and_list(left)}, where some drive gave no estimate (its error is NaN "
                "above, and it is not covered):"
                if left and kept
                else ""
            ),
            "soil_table": _net_table(soil_rows, "soil (probed drives)"),
            "depth": f"{depth:g}",
            "reach_table": _net_table(by_reach, "drives"),
            "target_sentence": sentence,
        },
    )
