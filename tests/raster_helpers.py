"""Helpers for the raster tests (io, maps, CLI): small GeoTIFFs written with rasterio."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rasterio
from rasterio.transform import Affine

GEO = (0.001, 0.0, -84.4, 0.0, -0.002, 36.7)  # 0.001 deg columns, 0.002 deg rows, NW corner
UTM = (30.0, 0.0, 500_000.0, 0.0, -30.0, 4_000_000.0)


def write_tif(
    path: Path,
    data: np.ndarray,
    *,
    crs: str | None = "EPSG:4326",
    transform: tuple[float, ...] = GEO,
    nodata: float | None = None,
) -> Path:
    bands = data if data.ndim == 3 else data[np.newaxis]
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=bands.shape[2],
        height=bands.shape[1],
        count=bands.shape[0],
        dtype=bands.dtype,
        crs=crs,
        transform=Affine(*transform),
        nodata=nodata,
    ) as dataset:
        dataset.write(bands)
    return path


def jacksboro_subset(folder: Path, *, row0: int = 120, col0: int = 150) -> Path:
    """A 40 x 48 window of the Jacksboro DEM (EPSG:4326, 3 arc-seconds) around its ridges."""
    from terratrac.io.sample_dem import jacksboro_dem

    return jacksboro_dem(folder / "subset.tif", window=(row0, col0, 40, 48))


def drive_estimates(n: int = 600) -> dict[str, np.ndarray]:
    """Estimates of a 150 m drive across the 40 x 40 cells of 5 m at (500000, 4000200) (UTM 33N).

    Its RCI varies along x (``200 exp(0.3 sin((x - 500000) / 20))`` kPa), every row valid
    and unflagged, with a 95 % interval of a factor 0.85.
    """
    t = np.linspace(0.0, 1.0, n)
    x = 500_020.0 + 150.0 * t
    y = 4_000_100.0 + 30.0 * np.sin(6.0 * t)
    rci = np.exp(np.log(200.0) + 0.3 * np.sin((x - 500_000.0) / 20.0))
    return {
        "time_s": 100.0 * t,
        "rci_kpa": rci,
        "rci_kpa_lo": rci * 0.85,
        "rci_kpa_hi": rci / 0.85,
        "valid": np.ones(n, bool),
        "model_mismatch": np.zeros(n, bool),
        "x_m": x,
        "y_m": y,
    }
