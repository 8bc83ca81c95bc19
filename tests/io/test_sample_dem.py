"""The demo DEM: matplotlib's Jacksboro sample as a GeoTIFF, its grid, values and orientation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyproj
import pytest
import rasterio
from matplotlib import cbook

from terratrac.io.raster import open_raster
from terratrac.io.sample_dem import jacksboro_dem


@pytest.fixture(scope="module")
def jacksboro(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return jacksboro_dem(tmp_path_factory.mktemp("dem") / "jacksboro.tif")


def test_jacksboro_grid_and_values(jacksboro: Path) -> None:
    values, grid = open_raster(jacksboro, chunks=256, what="DEM")
    assert (grid.height, grid.width) == (344, 403)
    assert grid.crs.to_epsg() == 4326
    # the npz's numbers: xmin, xmax are the west and east edges; "ymin" (36.7329) is the north
    # edge and "ymax" (36.4462) the south one; 1e-9 deg (0.1 mm) covers the float sums
    assert grid.bounds() == pytest.approx(
        (-84.41375, 36.44625, -84.07791666666667, 36.73291666666667), abs=1e-9
    )
    assert grid.cell_size() == pytest.approx((1 / 1200, 1 / 1200), rel=1e-12)  # 3 arc-seconds
    elevation = values.values
    assert (np.nanmin(elevation), np.nanmax(elevation)) == (236.0, 1076.0)
    assert not np.isnan(elevation).any()
    with rasterio.open(jacksboro) as dataset:
        assert dataset.nodata == -32768
        assert dataset.dtypes[0] == "int16"
    # row 0 of the GeoTIFF (the north) is row 0 of matplotlib's array, as its example draws it
    sample = cbook.get_sample_data("jacksboro_fault_dem.npz")
    np.testing.assert_array_equal(elevation, sample["elevation"])


def test_a_jacksboro_window_is_on_the_same_grid(tmp_path: Path, jacksboro: Path) -> None:
    path = jacksboro_dem(tmp_path / "sub.tif", window=(100, 200, 12, 20))
    values, grid = open_raster(path, chunks=256, what="DEM")
    _, full = open_raster(jacksboro, chunks=256, what="DEM")
    assert (grid.height, grid.width) == (12, 20)
    # the origin moves by whole cells: 200 columns east and 100 rows south of the full DEM's
    left, _, _, top = full.bounds()
    assert grid.transform[2] == pytest.approx(left + 200 / 1200, abs=1e-12)
    assert grid.transform[5] == pytest.approx(top - 100 / 1200, abs=1e-12)
    sample = cbook.get_sample_data("jacksboro_fault_dem.npz")
    np.testing.assert_array_equal(values.values, sample["elevation"][100:112, 200:220])
    with pytest.raises(ValueError, match="not inside"):
        jacksboro_dem(tmp_path / "bad.tif", window=(340, 0, 5, 5))


def test_jacksboro_ridges_strike_north_east(jacksboro: Path) -> None:
    # The Appalachian Valley and Ridge grain strikes north-east (Pine Mountain, in the north-east
    # of the tile, about N50E). The dominant strike of the relief there is the direction
    # perpendicular to the principal axis of the gradients' structure tensor, with x east and
    # y north in metres. Read north-up it is ~N47E; a south-up reading (rows flipped) would
    # mirror it to ~N133E, a west-east flip too. 30..65 deg accepts the grain's spread.
    values, grid = open_raster(jacksboro, chunks=512, what="DEM")
    block = values.values[0:150, 230:]  # north-east quarter
    lat = float(np.mean(grid.row_centres_y()[0:150]))
    geod = pyproj.Geod(ellps="WGS84")
    dx_m = geod.inv(-84.2, lat, -84.2 + grid.cell_size()[0], lat)[2]
    dy_m = geod.inv(-84.2, lat, -84.2, lat + grid.cell_size()[1])[2]
    d_row, d_col = np.gradient(block)
    east = d_col / dx_m
    north = -d_row / dy_m  # row numbers grow southward
    tensor = np.array([[np.sum(east * east), np.sum(east * north)], [0.0, np.sum(north * north)]])
    tensor[1, 0] = tensor[0, 1]
    _, vectors = np.linalg.eigh(tensor)
    gradient_east, gradient_north = vectors[:, 1]
    strike_east, strike_north = -gradient_north, gradient_east
    strike_deg = np.degrees(np.arctan2(strike_east, strike_north)) % 180.0
    assert 30.0 < strike_deg < 65.0
    # the Cumberland Mountains (west of the Jacksboro fault) stand above the valley to the east
    elevation = values.values
    assert np.mean(elevation[:, :100]) > np.mean(elevation[:, -100:]) + 100.0


def test_the_utm_square_is_on_the_fine_grid_asked_for(tmp_path: Path) -> None:
    from terratrac.io.sample_dem import UTM_EPSG, jacksboro_utm_dem

    path = jacksboro_utm_dem(tmp_path / "utm.tif", (-84.265, 36.63), 40, 5.0)
    values, grid = open_raster(path, chunks=256, what="DEM")
    assert (grid.height, grid.width) == (40, 40)
    assert grid.crs.to_epsg() == UTM_EPSG
    assert grid.cell_size() == pytest.approx((5.0, 5.0))
    left, bottom, right, top = grid.bounds()
    centre = pyproj.Transformer.from_crs(UTM_EPSG, 4326, always_xy=True).transform(
        (left + right) / 2, (bottom + top) / 2
    )
    assert centre == pytest.approx((-84.265, 36.63), abs=1e-9)
    elevation = values.values
    assert np.isfinite(elevation).all()
    assert 236.0 <= np.min(elevation) <= np.max(elevation) <= 1076.0  # inside the sample's range


def test_the_utm_square_is_the_sample_between_its_cells(tmp_path: Path) -> None:
    from terratrac.io.sample_dem import jacksboro_utm_dem

    # one fine cell at the centre of a sample cell: bilinear resampling gives that cell's value
    sample = cbook.get_sample_data("jacksboro_fault_dem.npz")
    row, col = 120, 200
    lon = float(sample["xmin"]) + (col + 0.5) / 1200
    lat = float(sample["ymin"]) - (row + 0.5) / 1200
    with rasterio.open(jacksboro_utm_dem(tmp_path / "one.tif", (lon, lat), 1, 1.0)) as f:
        value = float(f.read(1)[0, 0])
    assert value == pytest.approx(float(sample["elevation"][row, col]), abs=0.5)


def test_a_utm_square_beyond_the_sample_is_refused(tmp_path: Path) -> None:
    from terratrac.io.sample_dem import jacksboro_utm_dem

    with pytest.raises(ValueError, match="not inside the Jacksboro sample"):
        jacksboro_utm_dem(tmp_path / "out.tif", (-84.41, 36.72), 400, 5.0)
    assert not (tmp_path / "out.tif").exists()
