"""Tests of the reproduction job (Table II, figures, report) and its scoring helpers."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import PNG_SIGNATURE, read_table
from terratrac.errors import InputError
from terratrac.estimation.estimator import EstimateTable
from terratrac.models.brixius import paper_peak_friction, traction_peak
from terratrac.report import (
    CONTROLLER_COLUMNS,
    COVERAGE_COLUMNS,
    FIGURE_NAMES,
    MANEUVER_FIGURE_NAMES,
    MANEUVER_PRESETS,
    METHODS,
    PAPER_TABLE2,
    TABLE2_COLUMNS,
    TERRAINS,
    CoverageRow,
    ReproductionResult,
    clopper_pearson,
    coverage_rows,
    interval_coverage,
    mean_ci95,
    measure_coverage,
    reproduce,
    score_run,
    settling_time,
    terrain_change_time,
    write_simulation,
)
from terratrac.simulation import load_scenario, simulate

SEEDS = 2
DURATION_S = 12.0  # long enough to include the start and the climb of every preset
COVERAGE_RUNS = 4
VALIDATION_CASES = 4
CLIMB_TOL_DEG = 1.0  # coarse: 6 bisection steps per controller keep the fixture fast


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory: pytest.TempPathFactory) -> tuple[ReproductionResult, Path]:
    out = tmp_path_factory.mktemp("repro") / "results"  # does not exist yet: created
    result = reproduce(
        out,
        seeds=SEEDS,
        duration_s=DURATION_S,
        noise_seeds=1,
        progress=False,
        coverage_runs=COVERAGE_RUNS,
        validation_cases=VALIDATION_CASES,
        climb_tol_deg=CLIMB_TOL_DEG,
    )
    return result, out


# -- the job -------------------------------------------------------------------
def test_table2_csv_columns_and_rows(reproduced: tuple[ReproductionResult, Path]) -> None:
    _, out = reproduced
    table = read_table(out / "table2.csv")
    assert tuple(table) == TABLE2_COLUMNS
    pairs = list(zip(table["terrain"], table["method"], strict=True))
    assert pairs == [(t, m) for t in TERRAINS for m in METHODS]
    for column in ("mu_peak_error_pct", "slip_peak_error_pct"):
        values = np.asarray(table[column], dtype=float)
        assert np.all(np.isfinite(values)), column
        assert np.all(values >= 0), column
    for column in ("mu_peak_ci95_pct", "slip_peak_ci95_pct"):
        values = np.asarray(table[column], dtype=float)
        assert np.all(np.isfinite(values) & (values >= 0)), column  # 2 seeds: a CI exists
    for terrain, mu, sp in zip(
        table["terrain"],
        table["paper_mu_peak_error_pct"],
        table["paper_slip_peak_error_pct"],
        strict=True,
    ):
        assert (mu, sp) == PAPER_TABLE2[terrain]


def test_result_object(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    assert len(result.table2) == len(TERRAINS) * len(METHODS)
    with pytest.raises(AttributeError):
        result.runtime_s = 0.0  # type: ignore[misc]  # frozen
    assert result.seeds == SEEDS
    assert result.runtime_s > 0
    assert all(row.seeds == SEEDS for row in result.table2)
    assert all(0 < row.valid_fraction <= 1 for row in result.table2)
    assert math.isfinite(result.transition_change_s)
    assert result.transition_time_s >= 0
    frame = result.to_pandas()
    assert list(frame["terrain"]) == [t for t in TERRAINS for _ in METHODS]
    assert set(TABLE2_COLUMNS) <= set(frame.columns)
    assert {p.name for p in result.files} >= {*FIGURE_NAMES, "table2.csv", "table2.md"}
    assert all(p.parent == out for p in result.files)


def test_paper_regression_carries_its_model_error_on_sand(
    reproduced: tuple[ReproductionResult, Path],
) -> None:
    # eq. 6 is +30 % off the exact peak at Bn 10; the estimate cannot be better than that
    result, _ = reproduced
    row = next(r for r in result.table2 if r.terrain == "sandy" and r.method == "paper-regression")
    model_error = 100 * (paper_peak_friction(10.0) / traction_peak(10.0).mu_peak - 1)
    assert row.mu_peak_error_pct > 0.5 * model_error


def test_every_figure_is_a_png(reproduced: tuple[ReproductionResult, Path]) -> None:
    _, out = reproduced
    for name in FIGURE_NAMES:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE), name
        assert len(data) > 5000, name


def test_report_embeds_figures_and_tables(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    text = (out / "report.md").read_text(encoding="utf-8")
    for name in FIGURE_NAMES:
        assert f"]({name})" in text, name
    assert (out / "table2.md").read_text(encoding="utf-8") in text
    assert f"Runtime: {result.runtime_s:.1f} s" in text
    assert "11.43" in text
    assert "first second" in text
    md = (out / "table2.md").read_text(encoding="utf-8").splitlines()
    assert len(md) == 2 + len(result.table2)
    assert all(line.startswith("|") for line in md)
    assert not list(out.glob(".*")), "temporary files left behind"


def test_reproduce_is_deterministic(tmp_path: Path) -> None:
    kwargs = {
        "seeds": 2,
        "duration_s": 3.0,
        "noise_seeds": 1,
        "progress": False,
        "coverage_runs": 3,
        "validation_cases": 2,
        "climb_tol_deg": 4.0,
    }
    a = reproduce(tmp_path / "a", workers=1, **kwargs)  # type: ignore[arg-type]
    b = reproduce(tmp_path / "b", workers=2, **kwargs)  # type: ignore[arg-type]
    assert [r.to_dict() for r in a.table2] == [r.to_dict() for r in b.table2]
    for name in ("table2.csv", "coverage.csv", "controllers.csv", "validation.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_reproduce_refuses_missing_parent(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        reproduce(tmp_path / "missing" / "out", seeds=1, progress=False)
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"seeds": 0},
        {"seeds": 1.5},
        {"duration_s": 0.5},
        {"workers": 0},
        {"coverage_runs": 0},
        {"coverage_runs": True},
        {"validation_cases": 0},
        {"climb_tol_deg": 0.0},
        {"climb_tol_deg": math.nan},
    ],
)
def test_reproduce_rejects_bad_arguments(tmp_path: Path, kwargs: dict[str, object]) -> None:
    with pytest.raises(InputError):
        reproduce(tmp_path / "out", progress=False, **kwargs)  # type: ignore[arg-type]
    assert not (tmp_path / "out").exists()


def test_reproduce_refuses_a_file(tmp_path: Path) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(InputError, match="not a directory"):
        reproduce(target, seeds=1, progress=False)


# -- scoring helpers -------------------------------------------------------------
def test_mean_ci95_student_t() -> None:
    mean, half, n = mean_ci95([1.0, 2.0, 3.0, math.nan])
    assert n == 3
    assert mean == pytest.approx(2.0)
    # t_{0.975, 2} = 4.302653 (tables), s = 1, sqrt(3)
    assert half == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)
    assert math.isnan(mean_ci95([5.0])[1])
    assert math.isnan(mean_ci95([])[0])


def _table(**cols: np.ndarray) -> EstimateTable:
    return EstimateTable(columns=dict(cols))


def test_score_run_mape_after_first_second_valid_only() -> None:
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    log = {
        "time_s": t,
        "true_mu_peak": np.full(5, 0.5),
        "true_slip_peak": np.full(5, 0.4),
    }
    table = _table(
        time_s=t,
        mu_peak=np.array([9.0, 9.0, 0.55, 0.45, 9.0]),  # 10 % off where scored
        slip_peak=np.array([9.0, 9.0, 0.4, 0.44, 9.0]),  # 0 and 10 %
        mobility_number=np.full(5, 30.0),
        valid=np.array([True, True, True, True, False]),
        used=np.array([True, True, True, False, False]),
    )
    s = score_run(log, table)
    assert s["exact/mu"] == pytest.approx(10.0)
    assert s["exact/slip"] == pytest.approx(5.0)
    assert s["valid_fraction"] == pytest.approx(2 / 3)
    assert s["used_fraction"] == pytest.approx(1 / 3)
    assert s["samples"] == 2
    expected = 100 * abs(paper_peak_friction(30.0) - 0.5) / 0.5
    assert s["paper-regression/mu"] == pytest.approx(expected)


def test_settling_time() -> None:
    t = np.arange(10) * 0.1
    truth = np.full(10, 1.0)
    est = np.array([2.0, 2.0, 2.0, 1.2, 1.01, 0.9, 1.02, 1.0, 1.0, 1.0])
    assert settling_time(t, est, truth, 0.2) == pytest.approx(0.4)  # inside from t = 0.6
    assert settling_time(t, truth, truth, 0.2) == 0.0
    est[-1] = math.nan
    assert math.isnan(settling_time(t, est, truth, 0.2))
    assert math.isnan(settling_time(t, truth, truth, math.nan))


def test_terrain_change_time_of_transition_preset() -> None:
    result = simulate(load_scenario("transition", duration_s=8.0))
    change = terrain_change_time(result.time_s, result.true_rci_kpa)
    assert 4.5 < change < 6.0  # the preset's comment: about 5.1 s
    assert math.isnan(terrain_change_time(result.time_s[:10], result.true_rci_kpa[:10]))


# -- simulation output ---------------------------------------------------------------
def test_write_simulation_log_and_plot(tmp_path: Path) -> None:
    result = simulate(load_scenario("firm", duration_s=3.0, noise_mode="sensor"))
    summary = write_simulation(result, tmp_path / "run.parquet", tmp_path / "run.png")
    assert summary["samples"] == result.time_s.size
    assert (tmp_path / "run.png").read_bytes().startswith(PNG_SIGNATURE)
    table = read_table(tmp_path / "run.parquet")
    assert "slip" not in table  # sensor mode: the estimator computes slip from the speeds
    assert np.allclose(table["sinkage_m"], result.sinkage_m)


def test_write_simulation_leaves_nothing_on_bad_log(tmp_path: Path) -> None:
    result = simulate(load_scenario("firm", duration_s=1.0))
    with pytest.raises(InputError):
        write_simulation(result, tmp_path / "run.txt", tmp_path / "run.png")
    assert list(tmp_path.iterdir()) == []


def test_report_numbers_are_not_hard_coded(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    text = (out / "report.md").read_text(encoding="utf-8")
    row = next(r for r in result.table2 if r.terrain == "firm" and r.method == "exact")
    assert re.search(rf"\b{row.mu_peak_error_pct:.2f} %", text)


# -- coverage of the 95 % interval -----------------------------------------------------
def test_coverage_csv_and_report_section(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    table = read_table(out / "coverage.csv")
    assert tuple(table) == COVERAGE_COLUMNS
    assert list(table["terrain"]) == list(TERRAINS)
    assert list(table["runs"]) == [COVERAGE_RUNS] * len(TERRAINS)
    for row in result.coverage:
        assert 0.0 <= row.final_sample_ci95_lo <= row.final_sample_coverage
        assert row.final_sample_coverage <= row.final_sample_ci95_hi <= 1.0
        assert 0.0 <= row.pooled_coverage <= 1.0
        assert row.final_sample_runs <= row.runs
        assert row.scored_samples > 0
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "## Coverage of the 95 % interval of mu_p" in text
    assert f"simulated {COVERAGE_RUNS} times" in text
    sandy = result.coverage[0]
    assert f"{100 * sandy.pooled_coverage:.2f} %" in text


def test_coverage_counts_one_run() -> None:
    t = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5])
    truth = np.full(6, 0.5)
    log = {"time_s": t, "true_mu_peak": truth}
    table = _table(
        mu_peak=np.array([0.5, 0.5, 0.5, 0.6, 0.5, 0.52]),
        mu_peak_lo=np.array([0.4, 0.4, 0.45, 0.55, np.nan, 0.51]),
        mu_peak_hi=np.array([0.6, 0.6, 0.55, 0.65, 0.55, 0.54]),
        valid=np.array([True, True, True, True, True, True]),
    )
    c = interval_coverage(log, table)
    # scored: t >= 1 (4 samples); covered: t = 1.0 only (0.55 misses, NaN bound misses, 0.51 > 0.5)
    assert (c["scored"], c["covered"]) == (4.0, 1.0)
    assert (c["final_scored"], c["final_covered"]) == (1.0, 0.0)
    assert c["final_abs_error_pct"] == pytest.approx(4.0)
    assert c["final_half_width_pct"] == pytest.approx(3.0)
    table.columns["valid"] = np.array([True, True, True, True, True, False])
    c = interval_coverage(log, table)
    assert c["final_scored"] == 0.0
    assert math.isnan(c["final_abs_error_pct"])


def test_clopper_pearson_closed_forms() -> None:
    # k = 0: hi = 1 - (alpha/2)^(1/n); k = n: lo = (alpha/2)^(1/n)
    assert clopper_pearson(0, 10) == pytest.approx((0.0, 1 - 0.025 ** (1 / 10)))
    assert clopper_pearson(10, 10) == pytest.approx((0.025 ** (1 / 10), 1.0))
    lo, hi = clopper_pearson(190, 200)
    assert lo < 0.95 < hi
    assert all(math.isnan(x) for x in clopper_pearson(0, 0))


def test_coverage_rows_of_a_calibrated_interval() -> None:
    # synthetic runs whose final estimate is truth + N(0, s) with the interval +-1.96 s:
    # the final-sample coverage is Binomial(n, 0.95) / n, sd sqrt(0.95 * 0.05 / n) = 0.011
    # for n = 400; 4 sd (0.044) is a tolerance that a correct count misses with p < 1e-4
    rng = np.random.default_rng(7)
    n = 400
    runs = []
    for _ in range(n):
        e = rng.standard_normal(50)
        inside = np.abs(e) <= 1.959963984540054
        runs.append(
            {
                "scored": 50.0,
                "covered": float(np.count_nonzero(inside)),
                "final_scored": 1.0,
                "final_covered": float(inside[-1]),
                "final_abs_error_pct": abs(float(e[-1])),
                "final_half_width_pct": 1.96,
            }
        )
    (row,) = coverage_rows({"synthetic": runs})
    assert row.runs == n
    assert row.final_sample_runs == n
    assert abs(row.final_sample_coverage - 0.95) < 4 * math.sqrt(0.95 * 0.05 / n)
    # pooled over 20000 independent samples here: sd 0.0015
    assert abs(row.pooled_coverage - 0.95) < 4 * math.sqrt(0.95 * 0.05 / (50 * n))
    assert row.pooled_ci95_lo < row.pooled_coverage < row.pooled_ci95_hi
    assert row.final_sample_ci95_lo < row.final_sample_coverage < row.final_sample_ci95_hi


# Tolerances of the estimator's coverage on 10 short runs per terrain:
# * final sample: one Bernoulli trial per run. If the interval covers with p = 0.95,
#   P(at most 6 of 10 covered) = 0.001, so at least 7 of 10 must be covered (a 0.1 %
#   false-alarm rate per terrain). Over-coverage (10 of 10 has probability 0.60 at
#   p = 0.95) cannot be detected with 10 runs and is not tested.
# * pooled: the samples of one run are strongly correlated, so the binomial spread over
#   samples does not apply; the run is the unit. The per-run coverage of 12 s sandy runs
#   has a standard deviation of about 0.05 over seeds (firm 0.02), so the mean of 10 runs
#   has about 0.016; 4 of those below 0.95 is 0.885.
COVERAGE_TEST_RUNS = 10
COVERAGE_TEST_DURATION_S = 12.0


@pytest.fixture(scope="module")
def short_coverage() -> dict[str, CoverageRow]:
    rows = measure_coverage(COVERAGE_TEST_RUNS, duration_s=COVERAGE_TEST_DURATION_S, workers=1)
    return {r.terrain: r for r in rows}


@pytest.mark.parametrize("terrain", TERRAINS)
def test_estimator_interval_covers_on_short_runs(
    short_coverage: dict[str, CoverageRow], terrain: str
) -> None:
    row = short_coverage[terrain]
    assert row.runs == COVERAGE_TEST_RUNS
    assert row.final_sample_runs == COVERAGE_TEST_RUNS
    assert row.final_sample_coverage >= 0.7
    assert row.pooled_coverage >= 0.885


def test_grass_final_sample_covered_on_full_runs() -> None:
    # The grass preset ends with a slow-down whose braking slip lies inside the slip
    # noise; the estimator's deceleration gate keeps those samples out of the fit.
    (row,) = measure_coverage(COVERAGE_TEST_RUNS, terrains=("grass",), workers=1)
    assert row.final_sample_coverage >= 0.7  # same binomial bound as above


# -- maneuverability section --------------------------------------------------------------
def test_maneuverability_files(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    for name in MANEUVER_FIGURE_NAMES:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE), name
        assert len(data) > 5000, name
    table = read_table(out / "controllers.csv")
    assert tuple(table) == CONTROLLER_COLUMNS
    pairs = list(zip(table["scenario"], table["controller"], strict=True))
    assert pairs == [(p, c) for p in MANEUVER_PRESETS for c in ("velocity", "traction")]
    for column in ("distance_m", "energy_per_m_j", "steepest_sandy_slope_deg"):
        assert np.all(np.asarray(table[column], dtype=float) > 0), column
    validation = read_table(out / "validation.csv")
    assert len(validation["rci_kpa"]) == VALIDATION_CASES
    assert result.controllers is not None
    assert result.controllers.climb is not None
    assert result.controllers.climb.tol_deg == CLIMB_TOL_DEG
    assert result.validation is not None
    assert len(result.validation.cases) == VALIDATION_CASES


def test_report_has_maneuverability_sections(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    text = (out / "report.md").read_text(encoding="utf-8")
    for heading in (
        "## Maneuverability: velocity control against traction control",
        "### Steepest sandy slope",
        "### Go/no-go chart",
        "### Traversability validation",
    ):
        assert heading in text, heading
    for preset in MANEUVER_PRESETS:
        assert f"### {preset}" in text
    assert result.controllers is not None
    climb = result.controllers.climb
    assert climb is not None
    assert f"| physical limit (traverse) | {climb.physical_limit_deg:.3f} |" in text
    assert f"| traction control | {climb.traction_deg:.3f} |" in text
    v = result.validation
    assert v is not None
    agree = sum(c.agrees for c in v.cases)
    assert f"**{agree} of {VALIDATION_CASES} (" in text
    assert f"**{v.controller} control**" in text
    assert text.index("## Coverage") < text.index("## Maneuverability") < text.index("## Files")
    summary = result.to_dict()
    assert summary["validation"]["cases"] == VALIDATION_CASES
    assert len(summary["coverage"]) == len(TERRAINS)
    assert len(summary["controllers"]["runs"]) == 2 * len(MANEUVER_PRESETS)
