"""The reproduction job end to end, on a reduced run (slow: it simulates ~40 runs)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import PNG_SIGNATURE, read_table
from terratrac.errors import InputError
from terratrac.reproduce import ReproductionResult, measure_coverage, reproduce
from terratrac.reproduce.controller_study import compare_controllers
from terratrac.reproduce.learned_soil import FOLDER as LEARNED_SOIL_DIR
from terratrac.reproduce.mismatch import CONDITIONS
from terratrac.reproduce.net_route import NET_CONTROLLERS, NET_ROUTE_COLUMNS, NET_ROUTE_FILE
from terratrac.reproduce.net_route_bekker import NET_BEKKER_FILE
from terratrac.reproduce.report import FIGURE_NAMES, REPORT_FILE, TABLE_FILES
from terratrac.reproduce.results import METHODS, CoverageRow
from terratrac.reproduce.tables import (
    CONTROLLER_COLUMNS,
    COVERAGE_COLUMNS,
    MISMATCH_COLUMNS,
    NOISE_SWEEP_COLUMNS,
    TABLE2_COLUMNS,
)
from terratrac.reproduce.tasks import CLIMB_TEST, COMPARISON_PRESETS, TABLE2_FORMS, TERRAINS
from terratrac.reproduce.terrain_maps import DEM_FILE, MAP_SOILS, MAPS_DIR

SEEDS = 2
DURATION_S = 12.0  # long enough to include the start and the climb of every preset
COVERAGE_RUNS = 4
VALIDATION_CASES = 4
CLIMB_TOL_DEG = 1.0  # coarse: 6 bisection steps per controller keep the fixture fast
MISMATCH_SEEDS = 1
NET_SEEDS = 1
BEKKER_NET_SEEDS = 0  # skipped here (the CLI test runs them): they double the fixture's time
REDUCED = {
    "seeds": SEEDS,
    "duration_s": DURATION_S,
    "noise_seeds": 1,
    "progress": False,
    "coverage_runs": COVERAGE_RUNS,
    "validation_cases": VALIDATION_CASES,
    "climb_tol_deg": CLIMB_TOL_DEG,
    "mismatch_seeds": MISMATCH_SEEDS,
    "net_seeds": NET_SEEDS,
    "bekker_net_seeds": BEKKER_NET_SEEDS,
}
"""The reduced reproduction every slow test here reads (the fixture's, on two workers)."""


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory: pytest.TempPathFactory) -> tuple[ReproductionResult, Path]:
    out = tmp_path_factory.mktemp("repro") / "results"  # does not exist yet: created
    result = reproduce(out, workers=2, **REDUCED)  # type: ignore[arg-type]
    return result, out


@pytest.mark.slow
def test_files_written_and_nothing_else(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    names = [p.name for p in result.files]
    assert names == [*TABLE_FILES, *FIGURE_NAMES, REPORT_FILE]
    assert sorted(p.name for p in out.iterdir()) == sorted([*names, MAPS_DIR, LEARNED_SOIL_DIR])
    maps = out / MAPS_DIR
    assert sorted(p.name for p in maps.iterdir()) == sorted([DEM_FILE, *MAP_SOILS])
    for soil in MAP_SOILS:
        assert (maps / soil / "summary.json").is_file()
        assert (maps / soil / "go.png").read_bytes().startswith(PNG_SIGNATURE)
        assert not [p for p in (maps / soil).iterdir() if p.name.startswith(".")]
    for name in FIGURE_NAMES:
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE), name
        assert len(data) > 5000, name


@pytest.mark.slow
def test_tables_have_their_columns_and_rows(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    assert TABLE2_FORMS == ("physical", "paper")
    for name, rows, form in (
        ("table2.csv", result.table2, "physical"),
        ("table2_paper.csv", result.table2_paper, "paper"),
    ):
        table = read_table(out / name)
        assert tuple(table) == TABLE2_COLUMNS
        assert list(zip(table["terrain"], table["method"], strict=True)) == [
            (t, m) for t in TERRAINS for m in METHODS
        ]
        assert list(table["traction_form"]) == [form] * len(rows)
        for column in TABLE2_COLUMNS[2:-1]:
            values = np.asarray(table[column], dtype=float)
            assert np.all(np.isfinite(values) & (values >= 0)), column  # 2 seeds: a CI exists
        np.testing.assert_array_equal(
            table["mu_peak_error_pct"], [r.mu_peak_error_pct for r in rows]
        )
    # different simulations: the forms' runs are not the same numbers
    assert [r.mu_peak_error_pct for r in result.table2] != [
        r.mu_peak_error_pct for r in result.table2_paper
    ]
    assert tuple(read_table(out / "noise_sweep.csv")) == NOISE_SWEEP_COLUMNS
    coverage = read_table(out / "coverage.csv")
    assert tuple(coverage) == COVERAGE_COLUMNS
    assert list(coverage["runs"]) == [COVERAGE_RUNS] * len(TERRAINS)
    controllers = read_table(out / "controllers.csv")
    assert tuple(controllers) == CONTROLLER_COLUMNS
    assert list(zip(controllers["scenario"], controllers["controller"], strict=True)) == [
        (p, c) for p in COMPARISON_PRESETS for c in ("velocity", "traction")
    ]
    assert len(read_table(out / "validation.csv")["rci_kpa"]) == VALIDATION_CASES
    report = (out / REPORT_FILE).read_text(encoding="utf-8")
    assert (out / "table2.md").read_text(encoding="utf-8") in report
    assert (out / "table2_paper.md").read_text(encoding="utf-8") in report


@pytest.mark.slow
def test_mismatch_csv_is_the_suite_and_the_report_has_its_section(
    reproduced: tuple[ReproductionResult, Path],
) -> None:
    result, out = reproduced
    table = read_table(out / "mismatch.csv")
    assert tuple(table) == MISMATCH_COLUMNS
    # the conditions on the presets, then the Bekker-Wong rows where the soil table is there
    cells = list(zip(table["condition"], table["terrain"], strict=True))
    grid = [(c.name, t) for c in CONDITIONS for t in TERRAINS]
    assert cells[: len(grid)] == grid
    assert all(c == "bekker_wong" for c, _ in cells[len(grid) :])
    assert set(table["seeds"]) == {MISMATCH_SEEDS} == {result.mismatch_seeds}
    # an empty cell (no valid estimate in any run of a row) reads back as None
    errors = [np.nan if v is None else v for v in table["mu_peak_error_pct"]]
    np.testing.assert_array_equal(errors, [r.mu_peak_error_pct for r in result.mismatch])
    report = (out / REPORT_FILE).read_text(encoding="utf-8")
    assert "## Estimator against truths it does not contain" in report
    assert "best case without model mismatch" in report


@pytest.mark.slow
def test_net_route_bekker_csv_of_no_seeds_has_no_row_and_the_report_says_why(
    reproduced: tuple[ReproductionResult, Path],
) -> None:
    _, out = reproduced  # with bekker_net_seeds 0: the header only, and the report says so
    table = read_table(out / NET_BEKKER_FILE)
    assert tuple(table) == NET_ROUTE_COLUMNS
    assert all(len(column) == 0 for column in table.values())
    report = (out / REPORT_FILE).read_text(encoding="utf-8")
    assert "Bekker-Wong soils was skipped: not asked for (bekker_net_seeds 0)." in report


@pytest.mark.slow
def test_net_route_csv_has_one_row_per_controller_and_the_report_its_section(
    reproduced: tuple[ReproductionResult, Path],
) -> None:
    _, out = reproduced
    table = read_table(out / NET_ROUTE_FILE)
    assert tuple(table) == NET_ROUTE_COLUMNS
    assert list(table["controller"]) == list(NET_CONTROLLERS)
    assert set(table["seeds"]) == {NET_SEEDS}
    report = (out / REPORT_FILE).read_text(encoding="utf-8")
    assert "## The net-traction route" in report


@pytest.mark.slow
def test_report_embeds_every_figure_and_has_no_placeholder(
    reproduced: tuple[ReproductionResult, Path],
) -> None:
    _, out = reproduced
    text = (out / REPORT_FILE).read_text(encoding="utf-8")
    for name in FIGURE_NAMES:
        assert f"]({name})" in text, name
    assert "$" not in text
    assert "\n\n\n" not in text
    assert text.endswith(".\n")


@pytest.mark.slow
def test_coverage_rows_are_consistent(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, _ = reproduced
    for row in result.coverage:
        assert 0.0 <= row.final_sample_ci95_lo <= row.final_sample_coverage
        assert row.final_sample_coverage <= row.final_sample_ci95_hi <= 1.0
        assert 0.0 <= row.pooled_coverage <= 1.0
        assert row.final_sample_runs <= row.runs
        assert row.scored_samples > 0


@pytest.mark.slow
def test_the_comparison_is_compare_controllers(
    reproduced: tuple[ReproductionResult, Path],
) -> None:
    result, _ = reproduced
    again = compare_controllers(COMPARISON_PRESETS, climb_test=CLIMB_TEST, tol_deg=CLIMB_TOL_DEG)
    assert result.controllers == again


@pytest.mark.slow
def test_summary_is_json_ready(reproduced: tuple[ReproductionResult, Path]) -> None:
    result, out = reproduced
    summary = result.to_dict()
    assert list(summary) == [
        "out_dir",
        "seeds",
        "runtime_s",
        "transition_time_s",
        "transition_time_mean_s",
        "transition_time_ci95_s",
        "transition_change_s",
        "table2",
        "table2_paper",
        "noise_sweep",
        "coverage",
        "mismatch",
        "mismatch_seeds",
        "controllers",
        "validation",
        "files",
    ]
    assert json.loads(json.dumps(summary)) is not None
    assert summary["out_dir"] == str(out)
    assert summary["validation"]["cases"] == VALIDATION_CASES
    assert len(summary["controllers"]["runs"]) == 2 * len(COMPARISON_PRESETS)
    frame = result.to_pandas()
    assert list(frame.columns)[: len(TABLE2_COLUMNS)] == list(TABLE2_COLUMNS)
    assert len(frame) == len(result.table2)
    assert math.isfinite(result.transition_change_s)


@pytest.mark.slow
def test_results_do_not_depend_on_workers(
    reproduced: tuple[ReproductionResult, Path], tmp_path: Path
) -> None:
    _, two = reproduced  # on two workers
    (tmp_path / "one").mkdir()  # an existing directory is reused
    reproduce(tmp_path / "one", workers=1, **REDUCED)  # type: ignore[arg-type]
    for name in TABLE_FILES:
        assert (tmp_path / "one" / name).read_bytes() == (two / name).read_bytes(), name


def test_refuses_missing_parent(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        reproduce(tmp_path / "missing" / "out", seeds=1, progress=False)
    assert not (tmp_path / "missing").exists()


def test_refuses_a_file(tmp_path: Path) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(InputError, match="not a directory"):
        reproduce(target, seeds=1, progress=False)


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
        {"mismatch_seeds": 0},
        {"net_seeds": 0},
        {"bekker_net_seeds": -1},
        {"climb_tol_deg": 0.0},
        {"climb_tol_deg": math.nan},
        {"bekker_soils": "fitted"},
    ],
)
def test_rejects_bad_arguments(tmp_path: Path, kwargs: dict[str, object]) -> None:
    with pytest.raises(InputError):
        reproduce(tmp_path / "out", progress=False, **kwargs)  # type: ignore[arg-type]
    assert not (tmp_path / "out").exists()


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


@pytest.mark.slow
@pytest.mark.parametrize("terrain", TERRAINS)
def test_estimator_interval_covers_on_short_runs(
    short_coverage: dict[str, CoverageRow], terrain: str
) -> None:
    row = short_coverage[terrain]
    assert row.runs == COVERAGE_TEST_RUNS
    assert row.final_sample_runs == COVERAGE_TEST_RUNS
    assert row.final_sample_coverage >= 0.7
    assert row.pooled_coverage >= 0.885


@pytest.mark.slow
def test_grass_final_sample_covered_on_full_runs() -> None:
    # The grass preset ends with a slow-down whose braking slip lies inside the slip
    # noise; the estimator's deceleration gate keeps those samples out of the fit.
    (row,) = measure_coverage(COVERAGE_TEST_RUNS, terrains=("grass",), workers=1)
    assert row.final_sample_coverage >= 0.7  # same binomial bound as above
