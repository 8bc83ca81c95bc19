r"""Slopes of a digital elevation model: along a heading and steepest, in any CRS.

A DEM is a north-up grid of elevations. The slope of a cell comes from the
central differences of its four neighbours,

.. math:: \frac{\partial z}{\partial x} = \frac{z_{i,j+1} - z_{i,j-1}}{2\,\Delta x_i},
          \qquad
          \frac{\partial z}{\partial y} = \frac{z_{i-1,j} - z_{i+1,j}}{2\,\Delta y_i}

(x east, y north; row ``i - 1`` is north of row ``i``), exact for a plane. The
slope along a compass heading theta (clockwise from north) is
``atan(dz/dx sin(theta) + dz/dy cos(theta))``, positive uphill; the steepest
slope is ``atan(|grad z|)``. At the raster's edge the missing neighbour is the
linear extrapolation ``2 z_edge - z_inner`` (the difference becomes one-sided);
a NaN elevation (nodata) makes its own slopes and its four neighbours' NaN.

The spacings are metres on the ground:

* projected CRS: the cell size times the CRS's linear unit (metres per unit),
  the same for every row. The projection's scale factor (0.9996 on a UTM
  central meridian) and the grid convergence (headings are grid headings) are
  not corrected;
* geographic CRS (longitude, latitude in degrees): one degree is
  ``pi / 180 M(phi)`` metres north and ``pi / 180 N(phi) cos(phi)`` metres
  east at latitude phi, with the meridional and prime-vertical radii of
  curvature of the CRS's ellipsoid (:func:`metres_per_degree`), evaluated at
  each row's centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.results import Result

WGS84_SEMI_MAJOR_M = 6378137.0
"""Semi-major axis of the WGS 84 ellipsoid [m] (NIMA TR8350.2, table 3.1)."""

WGS84_INVERSE_FLATTENING = 298.257223563
"""Inverse flattening of the WGS 84 ellipsoid [-] (NIMA TR8350.2, table 3.1)."""


def metres_per_degree(
    latitude_deg: ArrayLike,
    semi_major_m: float = WGS84_SEMI_MAJOR_M,
    inverse_flattening: float = WGS84_INVERSE_FLATTENING,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Metres per degree of latitude (north) and of longitude (east) at a latitude.

    With ``e^2 = f (2 - f)`` and ``w = 1 - e^2 sin^2(phi)``: the meridional radius
    of curvature ``M = a (1 - e^2) / w^{3/2}`` and the prime-vertical radius
    ``N = a / sqrt(w)``; one degree spans ``pi/180 M`` north and
    ``pi/180 N cos(phi)`` east (the local lengths of an arc-degree on the
    ellipsoid). A sphere is ``inverse_flattening = inf``.

    Parameters
    ----------
    latitude_deg
        Geodetic latitude phi [deg].
    semi_major_m
        Semi-major axis a [m].
    inverse_flattening
        1 / f [-] (``inf`` for a sphere).

    Returns
    -------
    tuple of numpy.ndarray
        ``(m_per_deg_north, m_per_deg_east)`` [m/deg].

    Examples
    --------
    At the equator one degree of longitude is ``pi/180 a`` (111,319.49 m):

    >>> north, east = metres_per_degree(0.0)
    >>> round(float(east), 2), round(float(north), 2)
    (111319.49, 110574.28)
    """
    phi = np.radians(np.asarray(latitude_deg, dtype=float))
    f = 0.0 if math.isinf(inverse_flattening) else 1.0 / inverse_flattening
    e2 = f * (2.0 - f)
    w = 1.0 - e2 * np.sin(phi) ** 2
    per_rad = math.pi / 180.0
    north = per_rad * semi_major_m * (1.0 - e2) / w**1.5
    east = per_rad * semi_major_m / np.sqrt(w) * np.cos(phi)
    return north, east


@dataclass(frozen=True, slots=True)
class Slopes(Result):
    """Slopes of the cells of a DEM block (:func:`slopes_deg`).

    Attributes
    ----------
    along_deg
        Slope along the heading [deg], positive uphill (NaN without a heading).
    steepest_deg
        Steepest slope [deg], >= 0.
    """

    along_deg: NDArray[np.float64]
    steepest_deg: NDArray[np.float64]


def extend_edges(
    elevation_m: NDArray[np.float64],
    sides: tuple[bool, bool, bool, bool] = (True, True, True, True),
) -> NDArray[np.float64]:
    """Pad a raster by one cell with the linear extrapolation ``2 z_edge - z_inner``.

    Central differences at the padded edge are then the one-sided differences.
    Along an axis of one cell the padding repeats it (a zero difference).

    Parameters
    ----------
    elevation_m
        Elevations [m], 2-D.
    sides
        Which of (top, bottom, left, right) to pad (a map block pads only the
        sides on the raster's edge; the others carry the neighbours' halo).

    Returns
    -------
    numpy.ndarray
        One more row or column for each padded side.
    """
    z = np.asarray(elevation_m, dtype=float)
    top, bottom, left, right = sides
    for axis, before, after in ((0, top, bottom), (1, left, right)):
        width = [(0, 0), (0, 0)]
        width[axis] = (int(before), int(after))
        if z.shape[axis] < 2:
            z = np.pad(z, width, mode="edge")
        else:
            z = np.pad(z, width, mode="reflect", reflect_type="odd")
    return z


def slopes_deg(
    padded_elevation_m: NDArray[np.float64],
    dx_m: ArrayLike,
    dy_m: ArrayLike,
    heading_deg: float | None,
) -> Slopes:
    """Slope along a heading and steepest slope of every inner cell of a padded block [deg].

    Parameters
    ----------
    padded_elevation_m
        Elevations [m] of the block with a halo of one cell on each side
        (neighbouring blocks' cells, or :func:`extend_edges` at the raster's
        edge), shape ``(rows + 2, cols + 2)``; NaN for nodata.
    dx_m, dy_m
        East and north cell spacing [m]: scalars, or one value per inner row
        (geographic CRS, :func:`metres_per_degree`), > 0.
    heading_deg
        Compass heading theta [deg] (0 north, 90 east), or None for the
        steepest slope alone (``along_deg`` NaN).

    Returns
    -------
    Slopes
        Arrays of shape ``(rows, cols)``.

    Examples
    --------
    A plane rising 1 m per 10 m eastwards: 5.71 deg heading east, -5.71 deg west:

    >>> z = np.array([[0.0, 1.0, 2.0]] * 3)
    >>> s = slopes_deg(extend_edges(z), 10.0, 10.0, 90.0)
    >>> round(float(s.along_deg[1, 1]), 2), round(float(s.steepest_deg[1, 1]), 2)
    (5.71, 5.71)
    """
    z = np.asarray(padded_elevation_m, dtype=float)
    rows = z.shape[0] - 2
    dx = np.asarray(dx_m, dtype=float).reshape(-1, 1) if np.ndim(dx_m) else float(dx_m)  # type: ignore[arg-type]
    dy = np.asarray(dy_m, dtype=float).reshape(-1, 1) if np.ndim(dy_m) else float(dy_m)  # type: ignore[arg-type]
    if np.ndim(dx) and np.shape(dx)[0] != rows:
        msg = f"dx_m has {np.shape(dx)[0]} rows, the block {rows}"
        raise ValueError(msg)
    dz_dx = (z[1:-1, 2:] - z[1:-1, :-2]) / (2.0 * dx)
    dz_dy = (z[:-2, 1:-1] - z[2:, 1:-1]) / (2.0 * dy)
    centre_missing = np.isnan(z[1:-1, 1:-1])
    dz_dx[centre_missing] = np.nan  # a nodata cell has no slope of its own either
    steepest = np.degrees(np.arctan(np.hypot(dz_dx, dz_dy)))
    if heading_deg is None:
        along = np.full_like(steepest, np.nan)
    else:
        theta = math.radians(heading_deg)
        along = np.degrees(np.arctan(dz_dx * math.sin(theta) + dz_dy * math.cos(theta)))
    return Slopes(along_deg=along, steepest_deg=steepest)
