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
    FIGURE_NAMES,
    METHODS,
    PAPER_TABLE2,
    TABLE2_COLUMNS,
    TERRAINS,
    ReproductionResult,
    mean_ci95,
    reproduce,
    score_run,
    settling_time,
    terrain_change_time,
    write_simulation,
)
from terratrac.simulation import load_scenario, simulate

SEEDS = 2
DURATION_S = 12.0  # long enough to include the start and the climb of every preset


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory: pytest.TempPathFactory) -> tuple[ReproductionResult, Path]:
    out = tmp_path_factory.mktemp("repro") / "results"  # does not exist yet: created
    result = reproduce(out, seeds=SEEDS, duration_s=DURATION_S, noise_seeds=1, progress=False)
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
    kwargs = {"seeds": 2, "duration_s": 3.0, "noise_seeds": 1, "progress": False}
    a = reproduce(tmp_path / "a", **kwargs)  # type: ignore[arg-type]
    b = reproduce(tmp_path / "b", workers=2, **kwargs)  # type: ignore[arg-type]
    assert [r.to_dict() for r in a.table2] == [r.to_dict() for r in b.table2]
    assert (tmp_path / "a" / "table2.csv").read_bytes() == (
        tmp_path / "b" / "table2.csv"
    ).read_bytes()


def test_reproduce_refuses_missing_parent(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        reproduce(tmp_path / "missing" / "out", seeds=1, progress=False)
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize(
    "kwargs", [{"seeds": 0}, {"seeds": 1.5}, {"duration_s": 0.5}, {"workers": 0}]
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
