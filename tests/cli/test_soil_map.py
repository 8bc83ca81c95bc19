"""End-to-end tests of ``terratrac soil-map``: estimates in, RCI rasters that ``map`` reads out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio

from cli_helpers import assert_bad_input, run_cli, snapshot, write_table
from raster_helpers import write_tif

UTM_DEM = (5.0, 0.0, 500_000.0, 0.0, -5.0, 4_000_200.0)  # 40 x 40 cells of 5 m
PRIOR = ("--prior-rci-kpa", "300", "--prior-rci-sd-kpa", "150")


@pytest.fixture
def inputs(tmp_path) -> tuple[Path, Path]:
    dem = write_tif(
        tmp_path / "dem.tif",
        np.full((40, 40), 100.0) + 0.2 * np.arange(40)[None, :],
        crs="EPSG:32633",
        transform=UTM_DEM,
    )
    n = 800
    t = np.linspace(0.0, 1.0, n)
    x = 500_020.0 + 150.0 * t
    rci = np.exp(np.log(200.0) + 0.3 * np.sin((x - 500_000.0) / 20.0))
    est = tmp_path / "est.csv"
    write_table(
        est,
        {
            "time_s": 100.0 * t,
            "rci_kpa": rci,
            "rci_kpa_lo": rci * 0.85,
            "rci_kpa_hi": rci / 0.85,
            "valid": np.ones(n, bool),
            "model_mismatch": np.arange(n) % 10 == 0,
            "x_m": x,
            "y_m": 4_000_100.0 + 30.0 * np.sin(6.0 * t),
        },
    )
    return dem, est


def test_soil_map_writes_the_two_rasters_and_its_summary(capsys, tmp_path, inputs):
    dem, est = inputs
    out = tmp_path / "soil"
    result = run_cli(capsys, "soil-map", est, "--dem", dem, *PRIOR, "--out", out, "--json")
    assert result.code == 0, result.err
    summary = result.json()
    assert sorted(p.name for p in out.iterdir()) == [
        "rci_kpa.tif",
        "rci_sd_kpa.tif",
        "soil_map.json",
    ]
    assert summary["measurements"] == 800
    assert summary["mismatch_rows"] == 80
    assert summary["range_source"] in {"fitted", "default"}
    with rasterio.open(out / "rci_kpa.tif") as f:
        assert (f.crs.to_epsg(), f.shape) == (32633, (40, 40))


def test_the_soil_map_feeds_map_as_its_rci_and_sd_rasters(capsys, tmp_path, inputs):
    dem, est = inputs
    soil = tmp_path / "soil"
    assert run_cli(capsys, "soil-map", est, "--dem", dem, *PRIOR, "--out", soil).code == 0
    result = run_cli(
        capsys,
        "map",
        dem,
        "--rci-raster",
        soil / "rci_kpa.tif",
        "--rci-sd-raster",
        soil / "rci_sd_kpa.tif",
        "--out",
        tmp_path / "map",
        "--no-previews",
        "--json",
    )
    assert result.code == 0, result.err
    assert "p_go" in result.json()["layers"]
    with rasterio.open(tmp_path / "map" / "p_go.tif") as f:
        p_go = f.read(1)
    assert np.all((p_go >= 0) & (p_go <= 1))


def test_a_given_range_is_used(capsys, tmp_path, inputs):
    dem, est = inputs
    args = ("soil-map", est, "--dem", dem, *PRIOR, "--range-m", "12.5", "--out", tmp_path / "s")
    summary = run_cli(capsys, *args, "--json").json()
    assert (summary["range_m"], summary["range_source"]) == (12.5, "given")


def _soil_map_with(capsys, tmp_path, inputs, flag, value):
    """Run soil-map with a 20 m length and one more option; return its summary and folder."""
    dem, est = inputs
    out = tmp_path / f"s{value}"
    args = ("soil-map", est, "--dem", dem, *PRIOR, "--range-m", "20", "--out", out)
    return run_cli(capsys, *args, flag, value, "--json").json(), out


def test_the_model_discrepancy_given_is_the_drives_shared_error(capsys, tmp_path, inputs):
    sds = {}
    for value in ("0", "0.05"):
        summary, out = _soil_map_with(capsys, tmp_path, inputs, "--model-discrepancy", value)
        assert summary["model_discrepancy"] == float(value)
        with rasterio.open(out / "rci_kpa.tif") as m, rasterio.open(out / "rci_sd_kpa.tif") as f:
            mean, sd = m.read(1)[14, 10], f.read(1)[14, 10]  # on the drive (x 52.5 m, t 0.22)
        sds[value] = np.sqrt(np.log1p((sd / mean) ** 2))  # the kriged ln-SD
    assert sds["0.05"] > sds["0"]  # the drive's shared error is not averaged away


def test_the_lag_given_moves_the_map_along_the_drive(capsys, tmp_path, inputs):
    means = {}
    for value in ("0", "40"):
        summary, out = _soil_map_with(capsys, tmp_path, inputs, "--lag-rows", value)
        assert summary["lag_rows"] == float(value)
        with rasterio.open(out / "rci_kpa.tif") as f:
            means[value] = f.read(1)
    assert not np.array_equal(means["0"], means["40"])


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--range-m", "0"),
        ("--range-m", "-3"),
        ("--prior-rci-sd-kpa", "0"),
        ("--model-discrepancy", "-0.1"),
        ("--model-discrepancy", "nan"),
        ("--lag-rows", "-1"),
    ],
)
def test_a_bad_range_prior_sd_model_discrepancy_or_lag_is_bad_input(
    capsys, tmp_path, inputs, flag, value
):
    dem, est = inputs
    options = {"--prior-rci-kpa": "300", "--prior-rci-sd-kpa": "150", flag: value}
    flags = [text for pair in options.items() for text in pair]
    before = snapshot(tmp_path)
    result = run_cli(capsys, "soil-map", est, "--dem", dem, *flags, "--out", tmp_path / "soil")
    assert_bad_input(result, mentions=[flag, value], directory=tmp_path, before=before)


def test_estimates_without_positions_are_bad_input(capsys, tmp_path, inputs):
    dem, _ = inputs
    est = tmp_path / "plain.csv"
    write_table(
        est,
        {
            "rci_kpa": np.ones(3),
            "rci_kpa_lo": np.ones(3),
            "rci_kpa_hi": np.ones(3),
            "valid": np.ones(3, bool),
            "model_mismatch": np.zeros(3, bool),
        },
    )
    before = snapshot(tmp_path)
    result = run_cli(capsys, "soil-map", est, "--dem", dem, *PRIOR, "--out", tmp_path / "soil")
    assert_bad_input(result, mentions=[str(est), "no positions"], directory=tmp_path, before=before)


def test_a_dem_without_a_crs_is_bad_input(capsys, tmp_path, inputs):
    _, est = inputs
    dem = write_tif(tmp_path / "nocrs.tif", np.zeros((8, 8)), crs=None, transform=UTM_DEM)
    before = snapshot(tmp_path)
    result = run_cli(capsys, "soil-map", est, "--dem", dem, *PRIOR, "--out", tmp_path / "soil")
    assert_bad_input(result, mentions=[str(dem), "CRS"], directory=tmp_path, before=before)


def test_a_position_outside_the_dem_is_bad_input(capsys, tmp_path, inputs):
    dem, est = inputs
    lines = est.read_text().splitlines()
    cells = lines[4].split(",")
    cells[-2] = "600000.0"
    lines[4] = ",".join(cells)
    est.write_text("\n".join(lines) + "\n")
    before = snapshot(tmp_path)
    result = run_cli(capsys, "soil-map", est, "--dem", dem, *PRIOR, "--out", tmp_path / "soil")
    assert_bad_input(
        result, mentions=[str(est), "line 5", "outside the DEM"], directory=tmp_path, before=before
    )
