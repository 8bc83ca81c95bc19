"""Tests of the soil-map job: estimates with positions in, the log-normal RCI rasters out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio

from cli_helpers import write_table
from raster_helpers import drive_estimates, write_tif
from terratrac.errors import InputError
from terratrac.mobility.cells import log_normal_parameters
from terratrac.mobility.soil_field import SoilField, SoilPrior, measurements, thin
from terratrac.soil_map import SoilMapRequest, estimate_lag_rows, soil_map

PRIOR = SoilPrior(300.0, 150.0)
UTM_DEM = (5.0, 0.0, 500_000.0, 0.0, -5.0, 4_000_200.0)  # 40 x 40 cells of 5 m


def _dem(tmp_path: Path, *, crs="EPSG:32633", transform=UTM_DEM) -> Path:
    return write_tif(tmp_path / "dem.tif", np.full((40, 40), 100.0), crs=crs, transform=transform)


def _request(tmp_path, estimates, dem, **kwargs):
    return SoilMapRequest(
        estimates=tuple(estimates), dem=dem, out_dir=tmp_path / "soil", prior=PRIOR, **kwargs
    )


def test_the_rasters_read_as_a_log_normal_are_the_kriged_posterior(tmp_path):
    cols = drive_estimates()
    est = tmp_path / "est.csv"
    write_table(est, cols)
    summary = soil_map(_request(tmp_path, [est], _dem(tmp_path), range_m=25.0, workers=1))
    with rasterio.open(tmp_path / "soil" / "rci_kpa.tif") as f:
        mean = f.read(1)
        transform = f.transform
    with rasterio.open(tmp_path / "soil" / "rci_sd_kpa.tif") as f:
        sd = f.read(1)
    mu, sigma = log_normal_parameters(mean, sd)  # what terratrac map does with the two rasters
    points = thin(
        measurements(
            cols["x_m"],
            cols["y_m"],
            cols["rci_kpa"],
            cols["rci_kpa_lo"],
            cols["rci_kpa_hi"],
            cols["valid"],
            cols["model_mismatch"],
            shared_sd=summary.model_discrepancy,
        ),
        summary.step_m,
    )
    centres = np.arange(40) + 0.5
    gx = transform.c + transform.a * centres
    gy = transform.f + transform.e * centres
    want_mu, want_sigma = SoilField(points, PRIOR, 25.0).predict_ln(*np.meshgrid(gx, gy))
    # exp / log1p / sqrt round trip of float64: ~1e-15 relative, 1e-12 absolute in ln
    np.testing.assert_allclose(mu, want_mu, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sigma, want_sigma, rtol=0, atol=1e-12)
    assert summary.range_source == "given"
    assert summary.points == len(points)


def test_a_geographic_dem_takes_latitude_and_longitude(tmp_path):
    dem = _dem(tmp_path, crs="EPSG:4326", transform=(0.0005, 0.0, -84.4, 0.0, -0.0005, 36.7))
    n = 300
    cols = drive_estimates(n)
    del cols["x_m"], cols["y_m"]
    cols["lat_deg"] = np.full(n, 36.69025)  # the centres of row 19
    cols["lon_deg"] = np.linspace(-84.395, -84.385, n)
    cols["rci_kpa"] = np.full(n, 80.0)
    cols["rci_kpa_lo"], cols["rci_kpa_hi"] = np.full(n, 75.0), np.full(n, 85.0)
    est = tmp_path / "est.parquet"
    write_table(est, cols)
    # intervals narrower than the estimator's model discrepancy: each row's error its own,
    # so that the drive's value is the estimates' (a shared error would take part of their
    # offset from the prior)
    soil_map(_request(tmp_path, [est], dem, range_m=20.0, model_discrepancy=0.0, workers=1))
    with rasterio.open(tmp_path / "soil" / "rci_kpa.tif") as f:
        row, col = f.index(-84.39, 36.69025)
        values = f.read(1)
    assert values[row, col] == pytest.approx(80.0, rel=0.05)  # on the drive: the estimates
    assert values[-1, -1] == pytest.approx(PRIOR.rci_kpa, rel=1e-6)  # 1.5 km away: the prior


def test_x_and_y_in_a_geographic_crs_are_refused(tmp_path):
    dem = _dem(tmp_path, crs="EPSG:4326", transform=(0.0005, 0.0, -84.4, 0.0, -0.0005, 36.7))
    est = tmp_path / "est.csv"
    write_table(est, drive_estimates())
    with pytest.raises(InputError, match="geographic: give --crs"):
        soil_map(_request(tmp_path, [est], dem))
    assert not (tmp_path / "soil").exists()


def test_positions_in_another_crs_are_moved_onto_the_dem(tmp_path):
    dem = _dem(tmp_path, crs="EPSG:4326", transform=(0.0005, 0.0, 15.0, 0.0, -0.0005, 0.01))
    cols = drive_estimates(200)
    cols["x_m"] = np.linspace(500_100.0, 500_200.0, 200)  # UTM 33N: 15 deg E is x 500 km
    cols["y_m"] = np.full(200, 500.0)
    est = tmp_path / "est.csv"
    write_table(est, cols)
    summary = soil_map(_request(tmp_path, [est], dem, crs="EPSG:32633", range_m=10.0))
    assert summary.measurements == 200


def test_a_position_outside_the_dem_is_refused_naming_its_line(tmp_path):
    cols = drive_estimates()
    cols["x_m"][7] = 600_000.0
    est = tmp_path / "est.csv"
    write_table(est, cols)
    with pytest.raises(InputError, match="outside the DEM") as info:
        soil_map(_request(tmp_path, [est], _dem(tmp_path)))
    assert "line 9" in str(info.value)
    assert not (tmp_path / "soil").exists()


def test_estimates_without_a_valid_row_are_refused(tmp_path):
    cols = drive_estimates()
    cols["valid"][:] = False
    est = tmp_path / "est.csv"
    write_table(est, cols)
    with pytest.raises(InputError, match="no valid estimate"):
        soil_map(_request(tmp_path, [est], _dem(tmp_path)))


def test_two_drives_are_kriged_together(tmp_path):
    first, second = drive_estimates(300), drive_estimates(300)
    second["y_m"] = second["y_m"] + 50.0
    paths = [tmp_path / "a.csv", tmp_path / "b.csv"]
    for path, cols in zip(paths, (first, second), strict=True):
        write_table(path, cols)
    summary = soil_map(_request(tmp_path, paths, _dem(tmp_path), range_m=20.0))
    assert summary.measurements == 600
    assert summary.rows == 600


def test_the_length_fit_and_the_blocks_run_with_one_blas_thread(tmp_path, monkeypatch):
    from threadpoolctl import threadpool_info

    import terratrac.mobility.soil_field as field

    seen: list[int] = []
    fit = field.fit_range_m

    def recording_fit(*args, **kwargs):
        seen.extend(p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas")
        return fit(*args, **kwargs)

    monkeypatch.setattr(field, "fit_range_m", recording_fit)
    est = tmp_path / "est.csv"
    write_table(est, drive_estimates())
    soil_map(_request(tmp_path, [est], _dem(tmp_path), workers=2))
    assert seen  # numpy's BLAS is there
    assert set(seen) == {1}


def test_the_summary_gives_the_lengths_mixed_about_a_fitted_one(tmp_path):
    est = tmp_path / "est.csv"
    write_table(est, drive_estimates())
    summary = soil_map(_request(tmp_path, [est], _dem(tmp_path), workers=1))
    assert summary.range_source == "fitted"
    assert len(summary.ranges_m) == 3
    assert summary.ranges_m[1] == summary.range_m
    assert sum(summary.range_weights) == pytest.approx(1.0)


def test_the_summary_gives_a_given_length_alone(tmp_path):
    est = tmp_path / "est.csv"
    write_table(est, drive_estimates())
    summary = soil_map(_request(tmp_path, [est], _dem(tmp_path), range_m=25.0, workers=1))
    assert (summary.ranges_m, summary.range_weights) == ([25.0], [1.0])


def test_the_estimates_lag_is_the_mean_age_of_the_estimators_slow_filter():
    from terratrac.estimation import EstimatorConfig

    # the weights (1 - l) l^k of the samples k rows back, summed by hand over 20,000 rows
    k = np.arange(20_000)
    for forgetting in (0.99, 0.995):
        weights = (1.0 - forgetting) * forgetting**k
        lag = estimate_lag_rows(EstimatorConfig(slow_forgetting=forgetting))
        assert lag == pytest.approx(np.sum(k * weights), rel=1e-9)


def test_without_a_slow_filter_the_lag_is_the_fast_filters():
    from terratrac.estimation import EstimatorConfig

    lag = estimate_lag_rows(EstimatorConfig(slow_forgetting=None, forgetting=0.93))
    assert lag == pytest.approx(0.93 / 0.07, rel=1e-12)


def test_the_summary_gives_the_lag_and_the_shared_error_it_ran_with(tmp_path):
    est = tmp_path / "est.csv"
    write_table(est, drive_estimates())
    request = _request(
        tmp_path, [est], _dem(tmp_path), range_m=25.0, lag_rows=3.0, model_discrepancy=0.02
    )
    summary = soil_map(request)
    assert (summary.lag_rows, summary.model_discrepancy) == (3.0, 0.02)
