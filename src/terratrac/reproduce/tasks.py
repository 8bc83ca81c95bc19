"""The runs the reproduction does: which presets, seeds and noise levels, and one run's work.

A :class:`RunTask` names one simulation-and-estimation run (a scenario preset,
a noise seed, a slip-noise factor, an optional run length); :func:`run_task`
simulates it, runs the estimator as ``terratrac estimate`` would and scores it
(:mod:`terratrac.reproduce.scoring`). :func:`run_tasks` maps it over worker
processes (:func:`terratrac.parallel.parallel_map`). The constants below are
the reproduction's settings; the report quotes them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from terratrac.estimation import (
    EstimateTable,
    EstimatorConfig,
    Mounting,
    log_layout,
    make_estimator,
)
from terratrac.models.arrays import FloatArray, as_float
from terratrac.models.brixius import TractionForm
from terratrac.parallel import parallel_map
from terratrac.reproduce.controller_study import PRESETS
from terratrac.reproduce.results import RunScore, TransitionScore
from terratrac.reproduce.scoring import (
    interval_coverage,
    score_run,
    settling_time,
    terrain_change_time,
)
from terratrac.simulation import Scenario, load_scenario, simulate
from terratrac.simulation.climb import ClimbTest
from terratrac.simulation.controllers import ControllerKind

TERRAINS: tuple[str, ...] = ("sandy", "firm", "grass")
"""Scenario presets of Table II, in the paper's column order."""

SIMULATION_FORM: TractionForm = "physical"
"""Traction form of every simulation of the reproduction but Table II's second copy."""

TABLE2_FORMS: tuple[TractionForm, ...] = ("physical", "paper")
"""Traction forms Table II is simulated under: the physical default (``table2.csv``)
and the paper's eq. 16 with mu W and the mirrored braking of eq. 5
(``table2_paper.csv``)."""

FIGURE_FORM: TractionForm = "physical"
"""Traction form of the braking branch of Fig. 3 and the braking end of Fig. 12
(the report's text follows it); their driving sides are the same in both forms."""

TRANSITION = "transition"
"""Scenario preset of the terrain-transition study (grass to sand)."""

DEFAULT_SEEDS = 20
"""Noise seeds per terrain for Table II."""

NOISE_FACTORS: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0)
"""Slip-noise levels of the noise sweep, as multiples of the scenario's ``slip_noise``."""

NOISE_SWEEP_SEEDS = 5
"""Seeds per terrain and noise level in the noise sweep (at most the Table II seeds)."""

COVERAGE_RUNS = 200
"""Simulated runs per terrain of the interval-coverage measurement (seeds 0 .. N-1)."""


COVERAGE_TARGET: tuple[float, float] = (0.93, 0.97)
"""Range the coverage of the estimator's nominal 95 % interval of mu_p should fall in."""

MANEUVER_PRESETS: tuple[str, ...] = PRESETS
"""Scenario presets of the maneuverability section with a figure each (velocity against
traction control where the velocity controller saturates)."""

COMPARISON_PRESETS: tuple[str, ...] = (*TERRAINS, "transition", *MANEUVER_PRESETS)
"""Every closed-loop scenario preset, in the comparison table of the report."""

PROBE_PRESET = "sandy"
"""Scenario of the slip probe's cost against plain traction control (its climb needs traction)."""

CLIMB_TOL_DEG = 0.05
"""Bisection tolerance [deg] of the steepest sandy slope climbed (the report's default)."""

CLIMB_TEST = ClimbTest()
"""Climb of the steepest-slope bisection: sand (RCI 200 kPa), 1 m/s, 20 m of slope."""

VALIDATION_CASES = 60
"""Random cases of the traversability validation in the report."""

VALIDATION_CONTROLLER: ControllerKind = "traction"
"""Controller of the simulated climbs of the traversability validation in the report."""

VALIDATION_SEED = 20240605
"""Seed of the validation's case draw (that of ``bench/control_bench.py``)."""

GO_NO_GO_RCI_KPA: tuple[float, float] = (150.0, 2500.0)
"""RCI range [kPa] of the go/no-go chart (that of the validation's case draw)."""

FIG13_RCI_KPA = 200.0
"""Soil of Fig. 13 (sandy) [kPa]."""

FRICTION_CURVE_BNS: tuple[float, ...] = (10.0, 15.0, 30.0, 50.0, 100.0)
"""Mobility numbers of the friction-slip curves of Fig. 3 (the paper draws 15 and 50)."""


@dataclass(frozen=True, slots=True)
class RunTask:
    """One simulation-and-estimation run (picklable, for the process pool).

    Attributes
    ----------
    scenario
        Scenario preset.
    seed
        Noise seed.
    noise_factor
        Slip noise as a multiple of the preset's; the estimator is told the
        scaled level (``slip_noise``), as a user would configure it.
    duration_s
        Run length [s] (None: the preset's).
    traction_form
        Traction form of the simulation (:data:`~terratrac.models.brixius.TractionForm`).
    """

    scenario: str
    seed: int
    noise_factor: float = 1.0
    duration_s: float | None = None
    traction_form: TractionForm = SIMULATION_FORM


def task_scenario(task: RunTask) -> tuple[Scenario, EstimatorConfig]:
    """Return the scenario of a task and the estimator settings to run on it.

    Parameters
    ----------
    task
        The run.

    Returns
    -------
    tuple of (Scenario, EstimatorConfig)
        The preset at the task's seed, length, slip noise and traction form; the
        estimator in paper mode (:meth:`EstimatorConfig.paper_mode`: the noise
        as configured, no model discrepancy, the estimator's own world, which is
        what these logs are) with ``slip_noise`` set to that noise. The mismatch
        suite (:mod:`terratrac.reproduce.mismatch`) runs the defaults instead.
    """
    scenario = load_scenario(task.scenario, duration_s=task.duration_s, seed=task.seed)
    if scenario.traction_form != task.traction_form:
        scenario = replace(scenario, traction_form=task.traction_form)
    config = EstimatorConfig.paper_mode()
    if task.noise_factor != 1.0:
        sigma = scenario.noise.slip_noise * task.noise_factor
        scenario = replace(scenario, noise=replace(scenario.noise, slip_noise=sigma))
        config = replace(config, slip_noise=sigma)
    return scenario, config


def estimate_log(
    scenario: Scenario,
    log: Mapping[str, FloatArray],
    config: EstimatorConfig,
    mounting: Mounting | None = None,
) -> EstimateTable:
    """Run the estimator on a simulated log, as ``terratrac estimate`` would.

    The log's one wheel is read by its sinkage route
    (:func:`~terratrac.estimation.make_estimator` of its sinkage, load and slip
    columns: the noisy ``slip`` column if present, else the wheel speed).

    Parameters
    ----------
    scenario
        The simulated scenario (its robot).
    log
        The log columns.
    config
        Estimator settings.
    mounting
        How the sinkage sensor rides (the passes N of eq. 8; default: one pass).

    Returns
    -------
    EstimateTable
        The per-sample estimates.
    """
    slip = "slip" if "slip" in log else "wheel_speed_radps"
    layout = log_layout(
        ("time_s", "sinkage_m", "body_speed_mps", "wheel_load_kn", slip), mounting=mounting
    )
    return make_estimator(scenario.robot, config, layout).update_many(log["time_s"], log)


@dataclass(frozen=True, slots=True)
class EstimatedRun:
    """A simulated log and the estimator's output on it."""

    scenario: Scenario
    log: dict[str, FloatArray]
    table: EstimateTable


def estimated_run(task: RunTask) -> EstimatedRun:
    """Simulate a task and run the estimator on its log.

    Parameters
    ----------
    task
        The run.

    Returns
    -------
    EstimatedRun
        The scenario, its log columns and the estimates.
    """
    scenario, config = task_scenario(task)
    log = simulate(scenario).log_columns()
    return EstimatedRun(scenario, log, estimate_log(scenario, log, config))


def transition_score(run: EstimatedRun) -> TransitionScore:
    """Terrain-change time and settling time of mu_p of one run.

    Parameters
    ----------
    run
        An estimated run of the ``transition`` preset.

    Returns
    -------
    TransitionScore
        Change and settling times (:func:`~terratrac.reproduce.scoring.settling_time`).
    """
    t = run.log["time_s"]
    change = terrain_change_time(t, run.log["true_rci_kpa"])
    settle = settling_time(t, as_float(run.table["mu_peak"]), run.log["true_mu_peak"], change)
    return TransitionScore(change, settle)


def run_task(task: RunTask) -> RunScore | TransitionScore:
    """Simulate, estimate and score one run (module level: runs in worker processes).

    Parameters
    ----------
    task
        The run.

    Returns
    -------
    RunScore or TransitionScore
        The transition preset's settling; otherwise the Table II score, with
        the interval coverage at the presets' own noise (factor 1) and form.
    """
    run = estimated_run(task)
    if task.scenario == TRANSITION:
        return transition_score(run)
    counted = task.noise_factor == 1.0 and task.traction_form == SIMULATION_FORM
    coverage = interval_coverage(run.log, run.table) if counted else None
    return score_run(run.log, run.table, coverage=coverage)


def run_tasks(
    tasks: Sequence[RunTask], *, workers: int, progress: bool
) -> dict[RunTask, RunScore | TransitionScore]:
    """Run every task, in worker processes; results do not depend on ``workers``.

    Parameters
    ----------
    tasks
        The runs (each once).
    workers
        Processes (1: in this process).
    progress
        Show a progress bar on stderr (only if it is a terminal).

    Returns
    -------
    dict
        Task -> its score, in the order of ``tasks``.
    """
    results = parallel_map(
        run_task,
        tasks,
        workers=workers,
        chunksize=4,
        progress=progress,
        desc="reproduce",
        unit="run",
    )
    return dict(zip(tasks, results, strict=True))


def reproduction_tasks(
    seeds: int, coverage_runs: int, noise_seeds: int, duration_s: float | None
) -> list[RunTask]:
    """Every run of the reproduction, each once.

    Table II and the coverage share the runs at factor 1 (seeds 0 ..
    max(seeds, coverage_runs) - 1), the noise sweep uses seeds 0 ..
    noise_seeds - 1 at every factor of :data:`NOISE_FACTORS` (factor 1 shared),
    Table II under every other form of :data:`TABLE2_FORMS` runs seeds 0 ..
    seeds - 1 again in that form, and the transition preset runs ``seeds``
    seeds at its own length. Everything else is in :data:`SIMULATION_FORM`.

    Parameters
    ----------
    seeds
        Table II seeds per terrain.
    coverage_runs
        Coverage runs per terrain.
    noise_seeds
        Noise-sweep seeds per terrain and level.
    duration_s
        Run length of the terrain presets [s] (None: the presets').

    Returns
    -------
    list of RunTask
        Terrain by terrain (the other forms last), then the transition runs.
    """
    keys: dict[RunTask, None] = {}
    for terrain in TERRAINS:
        for seed in range(max(seeds, coverage_runs)):
            keys[RunTask(terrain, seed, 1.0, duration_s)] = None
        for factor in NOISE_FACTORS:
            for seed in range(noise_seeds):
                keys[RunTask(terrain, seed, factor, duration_s)] = None
        for form in TABLE2_FORMS:
            for seed in range(seeds):
                keys[RunTask(terrain, seed, 1.0, duration_s, form)] = None
    for seed in range(seeds):
        keys[RunTask(TRANSITION, seed)] = None
    return list(keys)
