"""The reproduction job (``terratrac reproduce``) and the coverage measurement.

:func:`reproduce` runs every task of :func:`~terratrac.reproduce.tasks.reproduction_tasks`
(Table II, the noise sweep, the coverage, the transition), the mismatch suite
(:mod:`terratrac.reproduce.mismatch`), the routes (:mod:`terratrac.reproduce.routes`,
:mod:`terratrac.reproduce.net_route`), the controller comparison and the
traversability validation, then writes the tables, the
figures and the report, each file atomically.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from pathlib import Path

from terratrac.errors import InputError
from terratrac.io.atomic import write_text
from terratrac.io.single_wheel import SHARED_DATA_ENV
from terratrac.io.soils import SoilSet, check_soil_set, load_bekker_soils
from terratrac.models.bekker import BekkerSoil
from terratrac.models.brixius import TractionForm
from terratrac.plotting.envelope import plot_envelopes
from terratrac.plotting.estimation import plot_estimation
from terratrac.plotting.friction import plot_friction_curves
from terratrac.plotting.go_no_go import plot_go_no_go
from terratrac.plotting.learned_soil import plot_reliability, plot_soil_panels
from terratrac.plotting.maneuver import plot_maneuver
from terratrac.plotting.noise_sweep import plot_noise_sweep
from terratrac.plotting.peak_models import plot_peak_models
from terratrac.plotting.traction_vs_weight import plot_traction_vs_weight
from terratrac.plotting.transition import plot_transition
from terratrac.reproduce.controller_study import (
    compare_controllers,
    controller_runs,
    probe_cost,
)
from terratrac.reproduce.learned_soil import (
    BRIER_M,
    FIGURE_FILE,
    RELIABILITY_FIGURE,
    learned_soil,
)
from terratrac.reproduce.mismatch import (
    REPORT_SEEDS,
    bekker_rows,
    mismatch_rows,
)
from terratrac.reproduce.net_route import NET_ROUTE_COLUMNS, NET_ROUTE_FILE, net_route_rows
from terratrac.reproduce.net_route import REPORT_SEEDS as NET_REPORT_SEEDS
from terratrac.reproduce.net_route_bekker import (
    NET_BEKKER_FILE,
    BekkerNetReport,
    bekker_net_for_report,
)
from terratrac.reproduce.net_route_bekker import REPORT_SEEDS as BEKKER_NET_REPORT_SEEDS
from terratrac.reproduce.report import (
    ESTIMATION_FIGURES,
    REPORT_FILE,
    TERRAIN_LABELS,
    ReportInputs,
    Timings,
    report_markdown,
)
from terratrac.reproduce.results import (
    CoverageCounts,
    CoverageRow,
    EstimationSummary,
    NoiseSweepRow,
    ReproductionResult,
    RunScore,
    TransitionScore,
)
from terratrac.reproduce.routes import failing_wheel, route_rows
from terratrac.reproduce.scoring import (
    SCORE_START_S,
    SETTLE_TOLERANCE,
    coverage_rows,
    estimation_summary,
    mean_ci95,
    noise_sweep_rows,
    table2_rows,
)
from terratrac.reproduce.single_wheel import (
    SINGLE_WHEEL_COLUMNS,
    SINGLE_WHEEL_FILE,
    single_wheel_for_report,
)
from terratrac.reproduce.tables import (
    COVERAGE_COLUMNS,
    MISMATCH_COLUMNS,
    NOISE_SWEEP_COLUMNS,
    TABLE2_COLUMNS,
    controller_table,
    table2_markdown,
    write_rows,
    write_table,
)
from terratrac.reproduce.tasks import (
    CLIMB_TEST,
    CLIMB_TOL_DEG,
    COMPARISON_PRESETS,
    COVERAGE_RUNS,
    DEFAULT_SEEDS,
    FIG13_RCI_KPA,
    FIGURE_FORM,
    FRICTION_CURVE_BNS,
    GO_NO_GO_RCI_KPA,
    MANEUVER_PRESETS,
    NOISE_FACTORS,
    NOISE_SWEEP_SEEDS,
    PROBE_PRESET,
    SIMULATION_FORM,
    TABLE2_FORMS,
    TERRAINS,
    TRANSITION,
    VALIDATION_CASES,
    VALIDATION_CONTROLLER,
    VALIDATION_SEED,
    RunTask,
    estimated_run,
    reproduction_tasks,
    run_tasks,
    transition_score,
)
from terratrac.reproduce.terrain_maps import MAPS_DIR, jacksboro_maps
from terratrac.reproduce.traversability_validation import (
    VALIDATION_TEST,
    validate_traversability,
)
from terratrac.simulation import load_scenario


def _check_count(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"{name} must be an integer >= 1, got {value!r}")


def _bekker_soils(soil_set: SoilSet) -> tuple[tuple[BekkerSoil, ...], str]:
    """Return the Bekker-Wong truth's soils from the shared data, or none and why."""
    try:
        return load_bekker_soils(soil_set=soil_set), ""
    except InputError as error:
        return (), (
            f"its soil table {error.source} cannot be read ({error.message}; set "
            f"{SHARED_DATA_ENV} to the shared data folder)"
        )


def _prepare_dir(out_dir: Path) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError("exists and is not a directory", source=str(out_dir))
    parent = out_dir.absolute().parent
    if not parent.is_dir():
        raise InputError(f"parent directory '{out_dir.parent}' does not exist", source=str(out_dir))
    try:
        out_dir.mkdir(exist_ok=True)
    except OSError as err:
        raise InputError(f"cannot create directory: {err.strerror}", source=str(out_dir)) from None
    if not os.access(out_dir, os.W_OK):
        raise InputError("directory is not writable", source=str(out_dir))


def _score(result: RunScore | TransitionScore) -> RunScore:
    if not isinstance(result, RunScore):  # pragma: no cover - programming error
        msg = "expected the score of a terrain run"
        raise TypeError(msg)
    return result


def _coverage(result: RunScore | TransitionScore) -> CoverageCounts:
    coverage = _score(result).coverage
    if coverage is None:  # pragma: no cover - programming error
        msg = "expected a run at the presets' noise (with coverage counts)"
        raise TypeError(msg)
    return coverage


def _transition(result: RunScore | TransitionScore) -> TransitionScore:
    if not isinstance(result, TransitionScore):  # pragma: no cover - programming error
        msg = "expected the score of a transition run"
        raise TypeError(msg)
    return result


def measure_coverage(
    runs: int = COVERAGE_RUNS,
    *,
    terrains: Sequence[str] = TERRAINS,
    duration_s: float | None = None,
    workers: int = 2,
    progress: bool = False,
) -> tuple[CoverageRow, ...]:
    """Measure the coverage of the estimator's 95 % interval of mu_p over simulated runs.

    Each terrain preset is simulated ``runs`` times in the ``paper`` noise mode
    (noise seeds 0 .. runs-1), the estimator runs in paper mode
    (:meth:`~terratrac.estimation.settings.EstimatorConfig.paper_mode`), and
    :func:`~terratrac.reproduce.scoring.interval_coverage` counts the covered
    samples (:func:`~terratrac.reproduce.scoring.coverage_rows`).
    :func:`reproduce` does the same on the runs it shares with Table II.

    Parameters
    ----------
    runs
        Runs per terrain, >= 1.
    terrains
        Scenario presets.
    duration_s
        Override the presets' run length [s].
    workers
        Processes (1: in this process). Results do not depend on it.
    progress
        Show a progress bar on stderr (only if it is a terminal).

    Returns
    -------
    tuple of CoverageRow
        One row per terrain.

    Raises
    ------
    InputError
        Bad ``runs`` or ``workers``.
    """
    _check_count("runs", runs)
    _check_count("workers", workers)
    tasks = [RunTask(t, seed, 1.0, duration_s) for t in terrains for seed in range(runs)]
    results = run_tasks(tasks, workers=workers, progress=progress)
    return coverage_rows(
        {
            t: [_coverage(results[RunTask(t, s, 1.0, duration_s)]) for s in range(runs)]
            for t in terrains
        }
    )


def reproduce(
    out_dir: str | Path,
    seeds: int = DEFAULT_SEEDS,
    *,
    duration_s: float | None = None,
    noise_seeds: int = NOISE_SWEEP_SEEDS,
    workers: int = 2,
    progress: bool = True,
    coverage_runs: int = COVERAGE_RUNS,
    validation_cases: int = VALIDATION_CASES,
    climb_tol_deg: float = CLIMB_TOL_DEG,
    mismatch_seeds: int = REPORT_SEEDS,
    bekker_soils: SoilSet = "published",
    net_seeds: int = NET_REPORT_SEEDS,
    bekker_net_seeds: int = BEKKER_NET_REPORT_SEEDS,
) -> ReproductionResult:
    """Reproduce the paper's Table II and figures, plus a noise sweep and a transition study.

    Writes into ``out_dir``: ``table2.csv`` and ``table2.md`` (Table II with the
    simulator's default physical form), ``table2_paper.csv`` and
    ``table2_paper.md`` (the same runs' seeds simulated with the paper's form:
    eq. 16 with mu W and the mirrored braking of eq. 5), ``noise_sweep.csv``,
    ``coverage.csv``, ``mismatch.csv`` (the estimator against truths it does not
    contain, :func:`~terratrac.reproduce.mismatch.mismatch_rows`), ``routes.csv`` (the
    torque route and the four-wheel fusion), ``net_route.csv`` (the net-traction route
    on probed and unprobed drives, :func:`~terratrac.reproduce.net_route.net_route_rows`),
    ``net_route_bekker.csv`` (the same on Bekker-Wong soils,
    :func:`~terratrac.reproduce.net_route_bekker.bekker_net_for_report`),
    ``controllers.csv``,
    ``validation.csv``, ``single_wheel.csv`` (the measured single-wheel tests
    against the estimator's route, when the shared data folder exists; a header
    only otherwise), the figures of
    :data:`~terratrac.reproduce.report.FIGURE_NAMES` and ``report.md`` (each
    file atomically).

    Besides the paper's results the report has the coverage of the estimator's
    95 % interval of mu_p (on ``coverage_runs`` runs per terrain, the first
    ``seeds`` of them shared with Table II), the mismatch suite (the estimator
    against truths it does not contain, ``mismatch_seeds`` seeds per condition
    and terrain, next to Table II's best case) and a maneuverability section:
    velocity against traction control on the maneuver presets
    (:func:`~terratrac.reproduce.controller_study.compare_controllers`), the
    go/no-go chart and the traversability validation
    (:func:`~terratrac.reproduce.traversability_validation.validate_traversability`),
    and the soil learned from a drive over a random soil
    (:func:`~terratrac.reproduce.learned_soil.learned_soil`: ``learned_soil.csv``,
    ``learned_soil_reliability.csv``, its two figures and the ``learned_soil/`` folder).

    Parameters
    ----------
    out_dir
        Output directory; created if missing (its parent must exist).
    seeds
        Noise seeds per terrain (0 .. seeds-1), >= 1.
    duration_s
        Override the run length of the terrain scenarios [s] (default: the
        presets' 26 s). The transition run keeps its own length.
    noise_seeds
        Seeds per terrain and noise level in the noise sweep (at most ``seeds``).
    workers
        Processes for the runs, the two bisections and the validation (1: in
        this process). Results do not depend on it.
    progress
        Show a progress bar over the runs on stderr (only if it is a terminal).
    coverage_runs
        Runs per terrain of the coverage measurement (seeds 0 .. N-1), >= 1.
    validation_cases
        Random cases of the traversability validation, >= 1.
    climb_tol_deg
        Bisection tolerance of the steepest sandy slope [deg], > 0.
    mismatch_seeds
        Seeds per condition and terrain of the mismatch suite, >= 1 (the default
        :data:`~terratrac.reproduce.mismatch.REPORT_SEEDS` keeps ``make demo``
        short; ``bench/mismatch_bench.py`` runs 30).
    bekker_soils
        The Bekker-Wong truth's soils: ``"published"`` (plate and shear-box
        parameters, the default) or ``"calibrated"`` (fitted to the measured
        single-wheel tests, :mod:`terratrac.simulation.rig_calibration`; the rows'
        terrain is then ``"<soil> calibrated"``).
    net_seeds
        Drives per controller of the net-traction suite, >= 1 (the default
        :data:`~terratrac.reproduce.net_route.REPORT_SEEDS` keeps ``make demo``
        short; ``bench/net_route_bench.py`` runs 20).
    bekker_net_seeds
        Drives per soil and controller of the net-traction route on Bekker-Wong
        soils, >= 0 (0 skips them; skipped with the reason where the measured
        single-wheel data are absent; ``bench/net_route_bekker_bench.py`` runs more).

    Returns
    -------
    ReproductionResult
        Table II, noise sweep, transition time, coverage, controller comparison,
        validation, runtime and the files written.

    Raises
    ------
    InputError
        Bad ``seeds``, ``duration_s``, ``workers``, ``coverage_runs``,
        ``validation_cases``, ``climb_tol_deg``, ``mismatch_seeds``,
        ``bekker_soils``, ``net_seeds`` or ``bekker_net_seeds``; ``out_dir`` not creatable.
    """
    start = time.perf_counter()
    _check_count("seeds", seeds)
    _check_count("workers", workers)
    if duration_s is not None and not (math.isfinite(duration_s) and duration_s > SCORE_START_S):
        raise InputError(f"duration_s must be above {SCORE_START_S} s, got {duration_s}")
    _check_count("coverage_runs", coverage_runs)
    _check_count("validation_cases", validation_cases)
    _check_count("mismatch_seeds", mismatch_seeds)
    _check_count("net_seeds", net_seeds)
    if bekker_net_seeds != 0:  # 0 skips the Bekker-Wong drives
        _check_count("bekker_net_seeds", bekker_net_seeds)
    check_soil_set(bekker_soils)
    if not (isinstance(climb_tol_deg, int | float) and 0 < climb_tol_deg < 10):
        raise InputError(f"climb_tol_deg must be in (0, 10) deg, got {climb_tol_deg!r}")
    out_dir = Path(out_dir)
    _prepare_dir(out_dir)
    n_noise = max(1, min(noise_seeds, seeds))

    # every run, each once: Table II and coverage (factor 1), the sweep, the transition
    tasks = reproduction_tasks(seeds, coverage_runs, n_noise, duration_s)
    results = run_tasks(tasks, workers=workers, progress=progress)

    def scores(
        terrain: str, factor: float, count: int, form: TractionForm = SIMULATION_FORM
    ) -> list[RunScore]:
        return [
            _score(results[RunTask(terrain, s, factor, duration_s, form)]) for s in range(count)
        ]

    tables = {
        form: table2_rows({t: scores(t, 1.0, seeds, form) for t in TERRAINS}, form)
        for form in TABLE2_FORMS
    }
    table2 = tables[SIMULATION_FORM]
    table2_paper = tables["paper"]
    sweep: list[NoiseSweepRow] = []
    for terrain in TERRAINS:
        base = load_scenario(terrain).noise.slip_noise
        for factor in NOISE_FACTORS:
            sweep += noise_sweep_rows(
                terrain, factor, base * factor, scores(terrain, factor, n_noise)
            )
    transitions = [_transition(results[RunTask(TRANSITION, s)]) for s in range(seeds)]
    settle_mean, settle_ci, _ = mean_ci95(r.settle_s for r in transitions)
    coverage = coverage_rows(
        {t: [_coverage(r) for r in scores(t, 1.0, coverage_runs)] for t in TERRAINS}
    )
    t_runs = time.perf_counter() - start

    # the estimator against truths it does not contain
    t0 = time.perf_counter()
    mismatch = mismatch_rows(
        seeds=mismatch_seeds, duration_s=duration_s, workers=workers, progress=progress
    )
    # the Bekker-Wong truth on two published soils, when the shared data are there
    soils, bekker_skipped = _bekker_soils(bekker_soils)
    mismatch = (
        *mismatch,
        *bekker_rows(soils, seeds=mismatch_seeds, workers=workers, progress=progress),
    )
    # the torque route and the four-wheel fusion, and a failing wheel
    routes = route_rows(
        seeds=mismatch_seeds, workers=workers, progress=progress, bekker=bool(soils), soils=soils
    )
    failing = failing_wheel()
    t_mismatch = time.perf_counter() - t0
    # the net-traction route on probed and unprobed drives with the sensor errors
    t0 = time.perf_counter()
    net_route = net_route_rows(net_seeds, workers=workers, progress=progress)
    # and on Bekker-Wong soils (the measured single-wheel tests' calibrations)
    net_bekker = (
        bekker_net_for_report(bekker_net_seeds, workers=workers)
        if bekker_net_seeds
        else BekkerNetReport((), (), (), 0, "not asked for (bekker_net_seeds 0)")
    )
    t_net = time.perf_counter() - t0
    # mobility maps of a real DEM
    _, maps = jacksboro_maps(
        out_dir / MAPS_DIR,
        load_scenario(TERRAINS[0]).robot,
        speed_mps=VALIDATION_TEST.speed_mps,
        workers=workers,
    )
    # the soil learned from a drive over a random soil, scored against it
    learned = learned_soil(out_dir, workers=workers)

    # maneuverability: controllers on the presets, steepest climb, validation of traverse
    t0 = time.perf_counter()
    maneuvers = controller_runs(COMPARISON_PRESETS)
    comparison = compare_controllers(
        climb_test=CLIMB_TEST, tol_deg=climb_tol_deg, workers=workers, runs=maneuvers
    )
    probing = probe_cost(PROBE_PRESET)  # the slip probe against traction control
    t_cmp = time.perf_counter() - t0
    t0 = time.perf_counter()
    validation = validate_traversability(
        validation_cases,
        seed=VALIDATION_SEED,
        controller=VALIDATION_CONTROLLER,
        processes=workers,
    )
    t_val = time.perf_counter() - t0

    files: list[Path] = []

    def path(name: str) -> Path:
        p = out_dir / name
        files.append(p)
        return p

    write_rows(path("table2.csv"), TABLE2_COLUMNS, table2)
    write_text(path("table2.md"), table2_markdown(table2))
    write_rows(path("table2_paper.csv"), TABLE2_COLUMNS, table2_paper)
    write_text(path("table2_paper.md"), table2_markdown(table2_paper))
    write_rows(path("noise_sweep.csv"), NOISE_SWEEP_COLUMNS, sweep)
    write_rows(path("coverage.csv"), COVERAGE_COLUMNS, coverage)
    write_rows(path("mismatch.csv"), MISMATCH_COLUMNS, mismatch)
    write_rows(path("routes.csv"), MISMATCH_COLUMNS, routes)
    write_rows(path(NET_ROUTE_FILE), NET_ROUTE_COLUMNS, net_route)
    write_rows(path(NET_BEKKER_FILE), NET_ROUTE_COLUMNS, net_bekker.rows)
    write_table(path("controllers.csv"), controller_table(comparison))
    write_table(path("validation.csv"), validation.columns())
    single_wheel, single_wheel_skipped = single_wheel_for_report()
    wheels = single_wheel.wheels if single_wheel is not None else ()
    write_rows(path(SINGLE_WHEEL_FILE), SINGLE_WHEEL_COLUMNS, wheels)
    files += list(learned.files)  # learned_soil.csv, learned_soil_reliability.csv

    # figures
    plot_friction_curves(FRICTION_CURVE_BNS, path("fig03_friction_slip.png"), form=FIGURE_FORM)
    fit = plot_peak_models(path("fig04_peak_models.png"))
    estimation: dict[str, EstimationSummary] = {}
    robot = load_scenario(TERRAINS[0]).robot
    for terrain, (name, number) in ESTIMATION_FIGURES.items():
        run = estimated_run(RunTask(terrain, 0, 1.0, duration_s))
        robot = run.scenario.robot
        plot_estimation(
            robot,
            run.log,
            run.table,
            path(name),
            f"Fig. {number}: {TERRAIN_LABELS[terrain]} "
            f"(RCI {run.log['true_rci_kpa'][0]:g} kPa), seed 0",
        )
        estimation[terrain] = estimation_summary(robot, run.log, run.table)
    envelope_mu = {t: (estimation[t].est_mu_median, estimation[t].true_mu_static) for t in TERRAINS}
    limits = plot_envelopes(
        robot, envelope_mu, path("fig12_envelope.png"), labels=TERRAIN_LABELS, form=FIGURE_FORM
    )
    best = plot_traction_vs_weight(robot, path("fig13_traction_vs_weight.png"), FIG13_RCI_KPA)
    plot_noise_sweep(sweep, path("noise_sweep.png"))
    trun = estimated_run(RunTask(TRANSITION, 0))  # the runs kept no log: this one is drawn
    transition = transition_score(trun)
    plot_transition(
        trun.log,
        trun.table,
        transition.change_s,
        transition.settle_s,
        path("transition.png"),
        tolerance=SETTLE_TOLERANCE,
    )
    for name in MANEUVER_PRESETS:
        plot_maneuver(
            maneuvers[name],
            path(f"maneuver_{name}.png"),
            f"{name}: velocity (PI) control against traction control",
        )
    go_no_go = plot_go_no_go(
        robot,
        path("go_no_go.png"),
        rci_range_kpa=GO_NO_GO_RCI_KPA,
        speed_mps=VALIDATION_TEST.speed_mps,
        terrains=TERRAINS,
    )

    plot_soil_panels(
        learned.rci_kpa,
        learned.go,
        (learned.path.x_m, learned.path.y_m),
        learned.extent,
        path(FIGURE_FILE),
    )
    plot_reliability(
        learned.reliability,
        path(RELIABILITY_FIGURE),
        f"P(go) within {BRIER_M:g} m of the path against the true GO/NO-GO",
    )

    runtime = time.perf_counter() - start
    report = report_markdown(
        ReportInputs(
            table2=table2,
            table2_paper=table2_paper,
            sweep=sweep,
            coverage=coverage,
            mismatch=mismatch,
            mismatch_seeds=mismatch_seeds,
            seeds=seeds,
            noise_seeds=n_noise,
            workers=workers,
            duration_s=duration_s,
            fit=fit,
            estimation=estimation,
            envelope_limits=limits,
            best_weight=best,
            robot=robot,
            transition=transition,
            transitions=transitions,
            transition_mean_s=settle_mean,
            transition_ci95_s=settle_ci,
            comparison=comparison,
            probe_cost=probing,
            maneuvers=maneuvers,
            go_no_go=go_no_go,
            validation=validation,
            runtime_s=runtime,
            timings=Timings(t_runs, t_cmp, t_val, t_mismatch, t_net),
            single_wheel=single_wheel,
            single_wheel_skipped=single_wheel_skipped,
            routes=routes,
            failing_wheel=failing,
            net_route=net_route,
            net_route_bekker=net_bekker,
            maps=maps,
            bekker_skipped=bekker_skipped,
            learned_soil=learned.scores,
            learned_soil_grid=learned.grid,
        )
    )
    write_text(path(REPORT_FILE), report)
    return ReproductionResult(
        out_dir=out_dir,
        seeds=seeds,
        runtime_s=runtime,
        transition_time_s=transition.settle_s,
        transition_time_mean_s=settle_mean,
        transition_time_ci95_s=settle_ci,
        transition_change_s=transition.change_s,
        table2=table2,
        table2_paper=table2_paper,
        noise_sweep=tuple(sweep),
        coverage=coverage,
        mismatch=mismatch,
        mismatch_seeds=mismatch_seeds,
        controllers=comparison,
        validation=validation,
        files=tuple(files),
    )
