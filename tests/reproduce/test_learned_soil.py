"""The learned-soil demo: the path's geometry, the figures against their targets, its files."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from suite_helpers import learned_soil_scores as _scores
from terratrac.io.estimates import read_estimates
from terratrac.io.writer import open_writer
from terratrac.mobility.random_field import GridField
from terratrac.mobility.soil_field import Z95
from terratrac.reproduce import learned_soil as ls
from terratrac.reproduce.learned_soil import Polyline, exact_estimates, learned_soil, true_field

L_PATH = Polyline(np.array([0.0, 30.0, 30.0]), np.array([0.0, 0.0, 40.0]))  # 30 m east, 40 north


def test_the_polyline_reads_positions_by_the_distance_along_it() -> None:
    assert L_PATH.length_m == 70.0
    x, y = L_PATH.at(np.array([-5.0, 15.0, 50.0, 99.0]))
    assert x.tolist() == [0.0, 15.0, 30.0, 30.0]  # clamped at both ends
    assert y.tolist() == [0.0, 0.0, 20.0, 40.0]


def test_the_polyline_cut_ends_at_the_distance_driven() -> None:
    cut = L_PATH.cut(45.0)
    assert cut.x_m.tolist() == [0.0, 30.0, 30.0]
    assert cut.y_m.tolist() == [0.0, 0.0, 15.0]
    assert cut.length_m == 45.0


def test_the_distance_to_the_polyline_is_to_its_nearest_segment() -> None:
    x = np.array([15.0, 33.0, -3.0, 40.0])
    y = np.array([-2.0, 20.0, -4.0, 50.0])
    # below the first leg, beside the second, beyond the start (3-4-5), beyond the end
    assert L_PATH.distance_m(x, y) == pytest.approx([2.0, 3.0, 5.0, np.hypot(10.0, 10.0)])


def test_the_truth_is_the_seeded_field_about_the_prior() -> None:
    a, b = true_field((40, 40), 5.0), true_field((40, 40), 5.0)
    np.testing.assert_array_equal(a.values, b.values)
    assert not np.array_equal(a.values, true_field((40, 40), 5.0, seed=ls.FIELD_SEED + 1).values)
    # 40 x 40 cells of 5 m hold ~45 correlation lengths squared: the mean is near mu0
    assert abs(float(np.mean(a.values)) - ls.PRIOR.ln_mean) < 3.0 * ls.PRIOR.ln_sd


def test_the_truth_is_drawn_on_fine_cells_whose_centres_include_the_grids() -> None:
    fine = true_field((4, 6), 5.0, x0_m=1002.5, y0_m=497.5)
    assert fine.values.shape == (4 * ls.TRUTH_STEP, 6 * ls.TRUTH_STEP)
    assert fine.dx_m == fine.dy_m == 5.0 / ls.TRUTH_STEP
    # the fine grid covers the 5 m cells exactly: its outer edges are theirs
    half = 0.5 * fine.dx_m
    assert (fine.x0_m - half, fine.y0_m + half) == (1000.0, 500.0)
    cells = fine.block_centres(ls.TRUTH_STEP)
    assert (cells.x0_m, cells.y0_m, cells.dx_m, cells.dy_m) == (1002.5, 497.5, 5.0, 5.0)
    assert cells.values.shape == (4, 6)


def test_exact_estimates_are_the_true_field_at_the_valid_rows_tightly_known(
    tmp_path: Path,
) -> None:
    field = GridField(np.log([[100.0, 200.0], [300.0, 400.0]]), 0.0, 10.0, 10.0, 10.0)
    cols = {
        "x_m": np.array([0.0, 10.0, 0.0, 10.0, np.nan]),  # the four cell centres, no position
        "y_m": np.array([10.0, 10.0, 0.0, 0.0, 5.0]),
        "rci_kpa": np.array([1.0, 2.0, 3.0, 4.0, 5.0]),
        "rci_kpa_lo": np.full(5, 0.5),
        "rci_kpa_hi": np.full(5, 9.0),
        "valid": np.array([True, True, False, True, True]),
        "model_mismatch": np.array([True, False, False, False, False]),
    }
    estimates = tmp_path / "estimates.parquet"
    with open_writer(estimates, list(cols)) as writer:
        writer.write(cols)
    table = read_estimates(exact_estimates(estimates, field, tmp_path / "exact.parquet"))
    assert table.valid.tolist() == [True, True, False, True, False]
    np.testing.assert_allclose(table.rci_kpa[table.valid], [100.0, 200.0, 400.0], rtol=1e-12)
    assert np.isnan(table.rci_kpa[~table.valid]).all()
    ln_sd = np.log(table.rci_hi_kpa / table.rci_lo_kpa)[table.valid] / (2.0 * Z95)
    np.testing.assert_allclose(ln_sd, ls.EXACT_LN_SD, rtol=1e-12)
    assert not table.mismatch.any()
    np.testing.assert_array_equal(table.first, cols["x_m"])


def test_every_target_is_met_by_figures_inside_them() -> None:
    assert all(met for *_, met in _scores().checks())


@pytest.mark.parametrize(
    ("changes", "missed"),
    [
        ({"on_path_median_error": 0.08}, 0),
        ({"near_reduction": 0.39}, 1),
        ({"coverage": 0.89}, 2),
        ({"coverage": 0.995}, 2),
        ({"far_max_difference": 1e-9}, 3),
        ({"brier_reduction": 0.29}, 4),
    ],
)
def test_a_figure_outside_its_target_is_missed(changes: dict[str, float], missed: int) -> None:
    checks = _scores(**changes).checks()
    assert [i for i, c in enumerate(checks) if not c[3]] == [missed]


def test_the_csv_rows_are_the_numeric_figures_with_their_targets_and_no_wall_time() -> None:
    rows = _scores().rows_for_csv()
    assert "seconds" not in rows["figure"]
    assert "range_source" not in rows["figure"]
    where = rows["figure"].index("coverage")
    assert (rows["value"][where], rows["target"][where], rows["met"][where]) == (
        0.95,
        "90-99 %",
        "true",
    )
    assert rows["target"][rows["figure"].index("rows")] == ""


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[ls.LearnedSoil, Path]:
    out = tmp_path_factory.mktemp("learned")
    return learned_soil(out, workers=1), out


@pytest.mark.slow
def test_the_demo_writes_its_tables_and_its_folder(demo: tuple[ls.LearnedSoil, Path]) -> None:
    result, out = demo
    assert [p.name for p in result.files] == [ls.SCORES_FILE, ls.RELIABILITY_FILE]
    folder = out / ls.FOLDER
    expected = {"dem.tif", "true_rci_kpa.tif", "drive.parquet", "estimates.parquet", "learned"}
    expected |= {"exact_estimates.parquet", "exact", "oracle"}
    assert expected | {"map_prior", "map_learned", "map_exact", "map_truth"} == {
        p.name for p in folder.iterdir()
    }
    with (out / ls.SCORES_FILE).open(encoding="utf-8") as f:
        figures = {row["figure"]: float(row["value"]) for row in csv.DictReader(f)}
    assert figures["rows"] == result.scores.rows
    with (out / ls.RELIABILITY_FILE).open(encoding="utf-8") as f:
        bins = list(csv.DictReader(f))
    assert len(bins) == ls.RELIABILITY_BINS
    assert sum(float(b["prior_cells"]) for b in bins) == result.scores.brier_cells


@pytest.mark.slow
def test_the_demo_learns_the_soil_near_the_path_and_keeps_the_prior_far(
    demo: tuple[ls.LearnedSoil, Path],
) -> None:
    scores = demo[0].scores
    assert scores.valid_rows > 0.99 * scores.rows
    assert scores.on_path_median_error < scores.near_error_prior
    assert scores.near_error_learned < scores.near_error_prior
    # exact estimates on the same path learn the soil near it at least as well
    assert scores.exact_near_reduction >= scores.near_reduction
    assert scores.far_cells > 0
    assert scores.far_max_difference == 0.0


@pytest.mark.slow
def test_the_demos_expected_brier_reductions_are_fractions_below_certainty(
    demo: tuple[ls.LearnedSoil, Path],
) -> None:
    scores = demo[0].scores
    # a map with data on the path, SD below the prior's there, expects some gain; none is
    # certain (the SD stays above 0 off the path)
    assert 0.0 < scores.expected_brier_reduction < 1.0
    assert 0.0 < scores.bound_brier_reduction < 1.0
