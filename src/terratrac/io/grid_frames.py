"""How a raster grid's cells lie in metres: the kriging's metric frame, the slopes' geometry.

Both the offline jobs (``terratrac soil-map``, ``terratrac map``) and the live node's
costmap and soil map (:mod:`terratrac.ros.costmap`) put a DEM's cells in metres the same
way, with the functions here:

- :class:`MetricFrame`: a grid's coordinates to metres for the kriging of ln RCI
  (:mod:`terratrac.mobility.soil_field`): a projected CRS's coordinates times its
  linear unit, a geographic CRS's through an azimuthal equidistant projection about
  the grid's centre; :func:`predict_cells` krige the cells of a window of the grid;
- :func:`grid_geometry`: the grid's cell spacing on the ground for the slopes
  (:class:`~terratrac.mobility.blocks.GridGeometry`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from terratrac.mobility.blocks import GridGeometry

if TYPE_CHECKING:  # pragma: no cover - typing only
    from terratrac.io.raster import RasterGrid
    from terratrac.mobility.soil_field import SoilField

__all__ = ["MetricFrame", "grid_geometry", "predict_cells"]


@dataclass(frozen=True)
class MetricFrame:
    """Metres from a grid's CRS: a projected CRS's unit, or a local azimuthal equidistant.

    Attributes
    ----------
    crs_wkt
        The grid's CRS.
    geographic
        Whether it is geographic (degrees).
    unit_m
        Metres per unit of a projected CRS.
    centre
        ``(lon, lat)`` of the projection's centre [deg] (geographic only).
    """

    crs_wkt: str
    geographic: bool
    unit_m: float
    centre: tuple[float, float]

    @staticmethod
    def of(grid: RasterGrid) -> MetricFrame:
        """Return the frame of a grid (centred on the grid for a geographic CRS)."""
        left, bottom, right, top = grid.bounds()
        unit = 1.0 if grid.is_geographic else grid.linear_unit_m
        centre = ((left + right) / 2.0, (bottom + top) / 2.0)
        return MetricFrame(grid.crs_wkt, grid.is_geographic, unit, centre)

    def to_metric(
        self, x: NDArray[np.float64], y: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Coordinates in the grid's CRS to metres (any equal shapes)."""
        if not self.geographic:
            return x * self.unit_m, y * self.unit_m
        import pyproj

        lon0, lat0 = self.centre
        local = pyproj.CRS.from_proj4(f"+proj=aeqd +lat_0={lat0!r} +lon_0={lon0!r} +units=m")
        to_local = pyproj.Transformer.from_crs(
            pyproj.CRS.from_wkt(self.crs_wkt), local, always_xy=True
        )
        east, north = to_local.transform(x, y)
        return np.asarray(east, dtype=float), np.asarray(north, dtype=float)


def predict_cells(
    field: SoilField, frame: MetricFrame, xs: NDArray[np.float64], ys: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Krige the cells of a window: the log-normal RCI's mean and SD [kPa] at their centres.

    Parameters
    ----------
    field
        The kriged ln RCI (:func:`~terratrac.mobility.soil_field.learn_soil`).
    frame
        The grid's metric frame (the field's positions are in it).
    xs, ys
        The window's column centres x and row centres y [CRS units].

    Returns
    -------
    tuple of numpy.ndarray
        Mean and SD [kPa], ``(ys.size, xs.size)`` (rows as ``ys``).
    """
    gx, gy = np.meshgrid(xs, ys)
    mx, my = frame.to_metric(gx, gy)
    return field.predict_kpa(mx, my)


def grid_geometry(grid: RasterGrid, elevation_unit_m: float) -> GridGeometry:
    """Return how a grid's rows and columns lie on the ground, for its slopes.

    Parameters
    ----------
    grid
        A north-up grid.
    elevation_unit_m
        Metres per unit of the DEM's values.

    Returns
    -------
    GridGeometry
        Projected: the cell size times the CRS's linear unit; geographic: the
        CRS's ellipsoid, for a spacing by latitude.
    """
    cell_x, cell_y = grid.cell_size()
    top_y = grid.transform[5]
    if grid.is_geographic:
        semi_major_m, inverse_flattening = grid.ellipsoid()
        return GridGeometry(
            True,
            cell_x,
            cell_y,
            top_y,
            semi_major_m=semi_major_m,
            inverse_flattening=inverse_flattening,
            elevation_unit_m=elevation_unit_m,
        )
    return GridGeometry(
        False,
        cell_x,
        cell_y,
        top_y,
        linear_unit_m=grid.linear_unit_m,
        elevation_unit_m=elevation_unit_m,
    )
