"""The demo's real DEM: matplotlib's sample of the Jacksboro fault (Tennessee) as a GeoTIFF.

:func:`jacksboro_dem` writes it (or a window of it) north-up in EPSG:4326 for
``terratrac reproduce``'s mobility maps and the tests; :func:`jacksboro_utm_dem`
writes a square of it resampled onto fine UTM cells (the learned-soil demo).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import cast

import numpy as np
from numpy.typing import NDArray

from terratrac.io.atomic import atomic_path
from terratrac.io.raster import TILE_SIZE

__all__ = ["UTM_EPSG", "jacksboro_dem", "jacksboro_utm_dem"]


def jacksboro_dem(path: str | Path, *, window: tuple[int, int, int, int] | None = None) -> Path:
    """Write matplotlib's real DEM of the Jacksboro fault (Tennessee) as a GeoTIFF in EPSG:4326.

    The DEM is matplotlib's sample ``jacksboro_fault_dem.npz``: 344 x 403
    int16 elevations [m], 3 arc-second cells (``dx = dy = 1/1200`` deg,
    about 74 m east-west and 93 m north-south there), from 236 to 1076 m.

    Its bounds need care. ``xmin`` and ``xmax`` are the cell edges:
    403 dx = xmax - xmin (-84.41375 to -84.07792 deg). The keys ``ymin``
    and ``ymax`` are swapped: ``ymin`` = 36.73292 is the larger latitude, and
    344 dy = ymin - ymax, so they are the north and south edges. Row 0 is the
    **northern** edge: matplotlib's own example (``topographic_hillshading``)
    draws the array with ``imshow``'s default ``origin="upper"`` (row 0 at the
    top, i.e. north, in a map); and the terrain says so too: with row 0 north,
    the dominant strike of the relief in the north-east of the tile (the
    Pine Mountain block) runs north-east (about N47E), the Appalachian grain
    of the Valley and Ridge (Pine Mountain strikes about N50E), while reading
    row 0 as south would mirror it to about N133E. The tests check this
    strike.

    The GeoTIFF is north-up: transform (dx, 0, xmin, 0, -dy, north edge),
    nodata -32768 (the file has none), written atomically.

    Parameters
    ----------
    path
        The GeoTIFF to write.
    window
        ``(row0, col0, height, width)``: write only these cells (a small real
        DEM for tests), on the same grid (the origin moves with ``row0``, ``col0``).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        The sample's numbers are not what the reasoning above relies on, or
        the window is not inside the DEM.
    """
    elevation, dx, dy, west, north = _sample()
    height, width = elevation.shape
    if window is not None:
        row0, col0, rows, cols = window
        if (
            row0 < 0
            or col0 < 0
            or rows < 1
            or cols < 1
            or row0 + rows > height
            or col0 + cols > width
        ):
            raise ValueError(f"window {window} is not inside the {height} x {width} DEM")
        elevation = elevation[row0 : row0 + rows, col0 : col0 + cols]
        west, north = west + col0 * dx, north - row0 * dy
    return _write_dem(
        Path(path),
        elevation.astype(np.int16),
        nodata=-32768,
        crs_epsg=4326,
        transform=(dx, 0.0, west, 0.0, -dy, north),
        source="matplotlib sample data jacksboro_fault_dem.npz (Jacksboro fault, Tennessee)",
    )


def _sample() -> tuple[NDArray[np.generic], float, float, float, float]:
    """Return the sample's elevations [m], ``dx``, ``dy`` [deg] and its west and north edges."""
    from matplotlib import cbook

    sample = cast(
        Mapping[str, NDArray[np.generic]], cbook.get_sample_data("jacksboro_fault_dem.npz")
    )
    elevation = np.asarray(sample["elevation"])
    dx, dy = float(sample["dx"]), float(sample["dy"])
    west, east = float(sample["xmin"]), float(sample["xmax"])
    north, south = float(sample["ymin"]), float(sample["ymax"])  # the labels are swapped
    height, width = elevation.shape
    # cell edges: the spans are whole numbers of cells (to the float round-off of 1/1200 deg)
    if not (
        math.isclose(width * dx, east - west, rel_tol=1e-9)
        and math.isclose(height * dy, north - south, rel_tol=1e-9)
    ):
        raise ValueError("the Jacksboro sample's bounds are not its cells' edges")
    return elevation, dx, dy, west, north


def _write_dem(
    out: Path,
    elevation: NDArray[np.generic],
    *,
    nodata: float,
    crs_epsg: int,
    transform: tuple[float, float, float, float, float, float],
    source: str,
) -> Path:
    """Write one band of elevations [m] as a tiled, deflated GeoTIFF, atomically."""
    import rasterio
    from rasterio.transform import Affine

    height, width = elevation.shape
    with (
        atomic_path(out) as tmp,
        rasterio.open(
            tmp,
            "w",
            driver="GTiff",
            width=width,
            height=height,
            count=1,
            dtype=str(elevation.dtype),
            nodata=nodata,
            crs=rasterio.crs.CRS.from_epsg(crs_epsg),
            transform=Affine(*transform),
            tiled=True,
            blockxsize=TILE_SIZE,
            blockysize=TILE_SIZE,
            compress="deflate",
        ) as dataset,
    ):
        dataset.write(elevation, 1)
        dataset.set_band_unit(1, "m")
        dataset.set_band_description(1, "elevation")
        dataset.update_tags(units="m", description="elevation", source=source)
    return out


UTM_EPSG = 32616
"""UTM zone 16N (WGS 84): the Jacksboro sample (84.41 to 84.08 deg W) lies inside it."""


def jacksboro_utm_dem(
    path: str | Path, centre_lonlat: tuple[float, float], size: int, cell_m: float
) -> Path:
    """Write a square of the Jacksboro DEM resampled onto a fine UTM grid (EPSG:32616).

    The sample (:func:`jacksboro_dem`, 3 arc-second cells of about 74 x 93 m) is
    resampled bilinearly (``rasterio.warp.reproject``) onto ``size`` x ``size``
    cells of ``cell_m`` in UTM zone 16N, north-up, centred on ``centre_lonlat``:
    a real relief on cells fine enough for a soil that varies over tens of metres.

    Parameters
    ----------
    path
        The GeoTIFF to write (float32 elevations [m], nodata NaN).
    centre_lonlat
        ``(lon, lat)`` of the square's centre [deg].
    size
        Cells a side, >= 1.
    cell_m
        Cell size [m], > 0.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        The square is not inside the sample (a cell would be nodata), or a bad size.
    """
    import pyproj
    from rasterio.crs import CRS
    from rasterio.transform import Affine
    from rasterio.warp import Resampling, reproject

    if size < 1 or not cell_m > 0:
        raise ValueError(f"size must be >= 1 and cell_m > 0, got {size!r}, {cell_m!r}")
    elevation, dx, dy, west, north = _sample()
    to_utm = pyproj.Transformer.from_crs(4326, UTM_EPSG, always_xy=True)
    east_m, north_m = to_utm.transform(*centre_lonlat)
    half = 0.5 * size * cell_m
    transform = (cell_m, 0.0, east_m - half, 0.0, -cell_m, north_m + half)
    out = np.full((size, size), np.nan, dtype=np.float32)
    reproject(
        source=elevation.astype(np.float32),
        destination=out,
        src_transform=Affine(dx, 0.0, west, 0.0, -dy, north),
        src_crs=CRS.from_epsg(4326),
        src_nodata=-32768.0,
        dst_transform=Affine(*transform),
        dst_crs=CRS.from_epsg(UTM_EPSG),
        dst_nodata=np.nan,
        resampling=Resampling.bilinear,
    )
    if not np.isfinite(out).all():
        raise ValueError(
            f"the {size} x {size} square of {cell_m:g} m cells at {centre_lonlat} "
            "is not inside the Jacksboro sample"
        )
    return _write_dem(
        Path(path),
        out,
        nodata=math.nan,
        crs_epsg=UTM_EPSG,
        transform=transform,
        source="matplotlib sample data jacksboro_fault_dem.npz resampled bilinearly to UTM 16N",
    )
