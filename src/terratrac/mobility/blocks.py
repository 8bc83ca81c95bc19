"""One block of a mobility map: slopes, the cells' answers, area statistics and a preview.

:func:`map_block` is what every chunk of ``terratrac map`` computes, wherever
it runs (a local thread, a local process, a ``dask.distributed`` worker): the
block's elevations with a halo of one cell and its soil in, the layers and
the block's statistics out. It is a pure function of its inputs (NumPy and
the compiled cells of :class:`~terratrac.mobility.cells.MobilityModel`), so a
map is the same bit for bit on any scheduler and any chunking. The job that
reads the rasters, schedules the blocks and writes the GeoTIFFs is
:mod:`terratrac.maps`.

Statistics are kept per block, as area sums and an area histogram of the
speed made good (:data:`SPEED_BIN_MPS` bins), so that the whole map's shares,
mean speed and the speed exceeded on 90 % of the GO area (NRMM's "speed made
good" summaries) follow from adding blocks in a fixed order
(:func:`combine_statistics`), never holding the map in memory. Areas are the
cells' areas on the ground: ``dx_m dy_m`` of each row (a geographic cell
shrinks with the cosine of its latitude).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from terratrac.errors import InputError
from terratrac.jit import compiled
from terratrac.mobility._cells import LIMIT_NAMES, TOP_SPEED, run_statistics
from terratrac.mobility.cells import CriticalTable, MobilityModel, SpeedTable
from terratrac.mobility.slope import Slopes, extend_edges, metres_per_degree, slopes_deg
from terratrac.results import Result

SPEED_BIN_MPS = 0.001
"""Bin width [m/s] of the speed histogram behind the speed exceeded on 90 % of the GO area."""

F64 = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class GridGeometry:
    """How a DEM's rows and columns lie on the ground (from its CRS and transform).

    Attributes
    ----------
    geographic
        Longitude and latitude in degrees (spacing by latitude), else projected.
    cell_x, cell_y
        Cell size east and north [CRS units], > 0.
    top_y
        y of the grid's north edge [CRS units] (latitude for a geographic CRS).
    linear_unit_m
        Metres per CRS unit (projected); unused for geographic.
    semi_major_m, inverse_flattening
        The CRS's ellipsoid (geographic).
    elevation_unit_m
        Metres per unit of the DEM's values.
    """

    geographic: bool
    cell_x: float
    cell_y: float
    top_y: float
    linear_unit_m: float = 1.0
    semi_major_m: float = 6378137.0
    inverse_flattening: float = 298.257223563
    elevation_unit_m: float = 1.0

    def spacing_m(self, row0: int, rows: int) -> tuple[F64, F64]:
        """East and north cell spacing [m] of rows ``row0 .. row0 + rows - 1`` (one value a row).

        Parameters
        ----------
        row0
            First row.
        rows
            Number of rows.

        Returns
        -------
        tuple of numpy.ndarray
            ``(dx_m, dy_m)``, each of length ``rows``.
        """
        if not self.geographic:
            unit = self.linear_unit_m
            return np.full(rows, self.cell_x * unit), np.full(rows, self.cell_y * unit)
        latitude = self.top_y - self.cell_y * (row0 + np.arange(rows) + 0.5)
        north, east = metres_per_degree(latitude, self.semi_major_m, self.inverse_flattening)
        return east * self.cell_x, north * self.cell_y


@dataclass(frozen=True, slots=True)
class SoilClasses:
    """RCI of each soil class: mean and standard deviation [kPa].

    Attributes
    ----------
    codes
        Class codes of the soil-class raster, increasing.
    rci_kpa
        Mean RCI of each class [kPa], > 0.
    rci_sd_kpa
        Standard deviation of each class's RCI [kPa], >= 0.
    names
        Names of the classes.
    """

    codes: NDArray[np.int64]
    rci_kpa: F64
    rci_sd_kpa: F64
    names: tuple[str, ...]

    def lookup(self, codes: F64, row0: int, col0: int) -> tuple[F64, F64]:
        """Mean and standard deviation of the RCI of every cell from its class code.

        Parameters
        ----------
        codes
            Class codes of a block (NaN: nodata).
        row0, col0
            The block's first row and column, for the message.

        Returns
        -------
        tuple of numpy.ndarray
            ``(rci_kpa, rci_sd_kpa)``, NaN where the code is.

        Raises
        ------
        InputError
            A code that is not in the table (the first one, with its cell).
        """
        valid = ~np.isnan(codes)
        keys = np.where(valid, codes, self.codes[0]).astype(np.int64)
        index = np.clip(np.searchsorted(self.codes, keys), 0, self.codes.size - 1)
        unknown = valid & (self.codes[index] != keys)
        if unknown.any():
            r, c = (int(v[0]) for v in np.nonzero(unknown))
            known = ", ".join(str(int(k)) for k in self.codes)
            raise InputError(
                f"soil class {keys[r, c]} at row {row0 + r}, column {col0 + c} is not in the "
                f"class table (classes: {known})"
            )
        mean = np.where(valid, self.rci_kpa[index], np.nan)
        sd = np.where(valid, self.rci_sd_kpa[index], np.nan)
        return mean, sd


@dataclass(frozen=True, slots=True)
class MapSettings:
    """Everything a block needs besides its data (the same for every block).

    Attributes
    ----------
    model
        The robot, payload, speed and traction form.
    table
        The speed table (:meth:`~terratrac.mobility.cells.MobilityModel.speed_table`).
    heading_deg
        Compass heading [deg], or None for the worst over all headings (each
        cell driven up and down its steepest slope).
    geometry
        The grid on the ground.
    preview_stride
        Keep one cell in this many along each axis for the previews.
    probability
        Compute P(go) (the soil has a spread).
    critical
        The critical-RCI table of P(go)
        (:meth:`~terratrac.mobility.cells.MobilityModel.critical_table`), or None: exact.
    """

    model: MobilityModel
    table: SpeedTable
    heading_deg: float | None
    geometry: GridGeometry
    preview_stride: int = 1
    probability: bool = False
    critical: CriticalTable | None = None


@dataclass(slots=True)
class BlockStatistics:
    """Area sums of one block (or of several, :func:`combine_statistics`).

    Attributes
    ----------
    cells, valid_cells
        All cells, and those with an answer (a slope and a soil).
    area_m2, go_area_m2
        Ground area of the valid and of the GO cells [m^2].
    limit_area_m2
        Area of the valid cells by deciding limit (traction, motor, immobile) [m^2].
    speed_area_m2s
        Sum of speed made good times area over the GO cells [m^3/s].
    p_go_area_m2
        Sum of P(go) times area over the valid cells [m^2] (0 without spread).
    speed_histogram_m2
        GO area in bins of :data:`SPEED_BIN_MPS` of the speed made good [m^2].
    """

    cells: int = 0
    valid_cells: int = 0
    area_m2: float = 0.0
    go_area_m2: float = 0.0
    limit_area_m2: F64 = field(default_factory=lambda: np.zeros(len(LIMIT_NAMES)))
    speed_area_m2s: float = 0.0
    p_go_area_m2: float = 0.0
    speed_histogram_m2: F64 = field(default_factory=lambda: np.zeros(0))

    def add(self, other: BlockStatistics) -> None:
        """Add another block's sums to these (in place)."""
        self.cells += other.cells
        self.valid_cells += other.valid_cells
        self.area_m2 += other.area_m2
        self.go_area_m2 += other.go_area_m2
        self.limit_area_m2 = self.limit_area_m2 + other.limit_area_m2
        self.speed_area_m2s += other.speed_area_m2s
        self.p_go_area_m2 += other.p_go_area_m2
        a, b = self.speed_histogram_m2, other.speed_histogram_m2
        size = max(a.size, b.size)
        self.speed_histogram_m2 = np.pad(a, (0, size - a.size)) + np.pad(b, (0, size - b.size))


@dataclass(frozen=True, slots=True)
class BlockResult:
    """Layers, statistics and preview samples of one block (:func:`map_block`).

    Attributes
    ----------
    row0, col0
        The block's first row and column in the DEM's grid.
    layers
        Layer name -> values of the block's cells.
    statistics
        The block's area sums.
    preview
        Layer name (and ``elevation_m``) -> the block's cells on the preview's
        stride (rows and columns that are multiples of the stride in the grid).
    """

    row0: int
    col0: int
    layers: dict[str, NDArray[np.generic]]
    statistics: BlockStatistics
    preview: dict[str, NDArray[np.generic]]


def _on_stride(
    values: NDArray[np.generic], row0: int, col0: int, stride: int
) -> NDArray[np.generic]:
    return values[(-row0) % stride :: stride, (-col0) % stride :: stride]


def block_slopes(
    elevation: F64,
    halo: tuple[bool, bool, bool, bool],
    row0: int,
    geometry: GridGeometry,
    heading_deg: float | None,
) -> tuple[F64, Slopes, tuple[F64, F64]]:
    """Return a block's slopes: its padded elevations [m], slopes and cell spacing [m].

    Parameters
    ----------
    elevation, halo
        As :func:`map_block`'s; a side without a halo is extended linearly
        (:func:`~terratrac.mobility.slope.extend_edges`).
    row0
        The block's first row in the DEM's grid (a geographic cell's width by latitude).
    geometry
        The grid on the ground.
    heading_deg
        Compass heading [deg] of the slope along, or None (steepest only).

    Returns
    -------
    tuple
        The elevations [m] padded by one cell, the
        :class:`~terratrac.mobility.slope.Slopes` of the inner cells, and the
        spacing ``(dx_m, dy_m)`` of its rows [m].
    """
    missing = (not halo[0], not halo[1], not halo[2], not halo[3])
    z = extend_edges(np.asarray(elevation, dtype=float), missing)
    z = z * geometry.elevation_unit_m
    spacing = geometry.spacing_m(row0, z.shape[0] - 2)
    return z, slopes_deg(z, spacing[0], spacing[1], heading_deg), spacing


def map_block(
    elevation: F64,
    halo: tuple[bool, bool, bool, bool],
    row0: int,
    col0: int,
    rci_kpa: F64,
    rci_sd_kpa: F64 | None,
    settings: MapSettings,
) -> BlockResult:
    """Compute one block of a mobility map (module docstring).

    Parameters
    ----------
    elevation
        The block's elevations [DEM units] with the halo cells that exist
        (``halo``: top, bottom, left, right); NaN for nodata.
    halo
        Which sides carry a halo row or column from the neighbouring block
        (False at the raster's edge).
    row0, col0
        The block's first row and column in the DEM's grid.
    rci_kpa
        RCI of the block's cells [kPa] (NaN: nodata).
    rci_sd_kpa
        Standard deviation of the RCI [kPa], or None (no P(go)).
    settings
        The map's settings.

    Returns
    -------
    BlockResult
        Layers ``slope_steepest_deg``, ``slope_along_deg`` (with a heading),
        ``go``, ``margin``, ``limit``, ``speed_made_good_mps`` and ``p_go``
        (with a spread), the block's statistics and its preview samples.

    Raises
    ------
    InputError
        A non-positive RCI, or a negative standard deviation (the first cell).
    """
    z, slopes, (dx_m, dy_m) = block_slopes(
        elevation, halo, row0, settings.geometry, settings.heading_deg
    )
    rows, cols = z.shape[0] - 2, z.shape[1] - 2
    rci = np.asarray(rci_kpa, dtype=float)
    if rci.shape != (rows, cols):
        msg = f"the soil block is {rci.shape}, the DEM block {(rows, cols)}"
        raise ValueError(msg)
    _check_positive(rci, row0, col0, "RCI", strict=True)
    both_ways = settings.heading_deg is None
    asked = slopes.steepest_deg if both_ways else slopes.along_deg
    model = settings.model
    answers = model.cells(asked, rci, both_ways=both_ways, table=settings.table)
    layers: dict[str, NDArray[np.generic]] = {"slope_steepest_deg": slopes.steepest_deg}
    if not both_ways:
        layers["slope_along_deg"] = slopes.along_deg
    layers.update(
        go=answers.go,
        margin=answers.margin,
        limit=answers.limit,
        speed_made_good_mps=answers.speed_made_good_mps,
    )
    p_go = None
    if settings.probability and rci_sd_kpa is not None:
        sd = np.asarray(rci_sd_kpa, dtype=float)
        _check_positive(sd, row0, col0, "RCI standard deviation", strict=False)
        p_go = model.probability_go(asked, rci, sd, both_ways=both_ways, table=settings.critical)
        layers["p_go"] = p_go
    top_speed = float(model.parameters[TOP_SPEED])
    statistics = _statistics(
        answers.go, answers.limit, answers.speed_made_good_mps, p_go, dx_m * dy_m, top_speed
    )
    stride = settings.preview_stride
    preview = {name: _on_stride(values, row0, col0, stride) for name, values in layers.items()}
    preview["elevation_m"] = _on_stride(z[1:-1, 1:-1], row0, col0, stride)
    return BlockResult(row0, col0, layers, statistics, preview)


def _check_positive(values: F64, row0: int, col0: int, what: str, *, strict: bool) -> None:
    bad = (values <= 0.0) if strict else (values < 0.0)
    bad &= ~np.isnan(values)
    if bad.any():
        r, c = (int(v[0]) for v in np.nonzero(bad))
        relation = "> 0" if strict else ">= 0"
        raise InputError(
            f"{what} must be {relation}: {values[r, c]:g} kPa at row {row0 + r}, column {col0 + c}"
        )


def _statistics(
    go: NDArray[np.uint8],
    limit: NDArray[np.uint8],
    speed_mps: F64,
    p_go: F64 | None,
    row_area_m2: F64,
    top_speed_mps: float,
) -> BlockStatistics:
    """Area sums of a block (:func:`~terratrac.mobility._cells.run_statistics`)."""
    sums = np.zeros(8)
    histogram = np.zeros(int(top_speed_mps / SPEED_BIN_MPS) + 2)
    cols = go.shape[1]
    compiled(run_statistics)(
        np.ascontiguousarray(go).ravel(),
        np.ascontiguousarray(limit).ravel(),
        np.ascontiguousarray(speed_mps).ravel(),
        np.zeros(1) if p_go is None else np.ascontiguousarray(p_go).ravel(),
        p_go is not None,
        np.ascontiguousarray(row_area_m2, dtype=float),
        int(cols),
        SPEED_BIN_MPS,
        sums,
        histogram,
    )
    return BlockStatistics(
        cells=int(go.size),
        valid_cells=int(sums[0]),
        area_m2=float(sums[1]),
        go_area_m2=float(sums[2]),
        limit_area_m2=sums[3:6].copy(),
        speed_area_m2s=float(sums[6]),
        p_go_area_m2=float(sums[7]),
        speed_histogram_m2=histogram,
    )


@dataclass(frozen=True, slots=True)
class AreaSummary(Result):
    """NRMM-style summaries of a map (:func:`combine_statistics`).

    Attributes
    ----------
    cells, valid_cells, nodata_cells
        Cells of the grid, with an answer, and without (nodata in the DEM or
        the soil, or a nodata neighbour of the DEM).
    area_km2
        Ground area of the valid cells [km^2].
    go_share
        Share of that area that is GO [-].
    limit_share
        Share of the valid area by deciding limit ``{traction, motor, immobile}`` [-].
    mean_speed_made_good_mps
        Area-weighted mean speed made good over the GO area [m/s] (None: no GO area).
    speed_made_good_p90_mps
        The speed made good exceeded on 90 % of the GO area [m/s] (to
        :data:`SPEED_BIN_MPS`; None: no GO area).
    expected_go_share
        Area-weighted mean P(go) over the valid area [-] (None without spread).
    """

    cells: int
    valid_cells: int
    nodata_cells: int
    area_km2: float
    go_share: float | None
    limit_share: dict[str, float]
    mean_speed_made_good_mps: float | None
    speed_made_good_p90_mps: float | None
    expected_go_share: float | None


def combine_statistics(blocks: Sequence[BlockStatistics], *, probability: bool) -> AreaSummary:
    """Add blocks' statistics in their order and summarise the map's area.

    Parameters
    ----------
    blocks
        The blocks' statistics, in a fixed order (the blocks' order in the grid),
        so that the sums are the same floats on any scheduler.
    probability
        P(go) was computed.

    Returns
    -------
    AreaSummary
        The shares, the mean speed and the speed exceeded on 90 % of the GO area.
    """
    total = BlockStatistics()
    for block in blocks:
        total.add(block)
    area = total.area_m2
    share = {
        name: (float(total.limit_area_m2[k] / area) if area > 0 else 0.0)
        for k, name in enumerate(LIMIT_NAMES)
    }
    go_area = total.go_area_m2
    mean_speed = total.speed_area_m2s / go_area if go_area > 0 else None
    p90 = None
    if go_area > 0:
        # exceeded on 90 % of the GO area: the area below it is 10 %
        cumulative = np.cumsum(total.speed_histogram_m2)
        k = int(np.searchsorted(cumulative, 0.1 * go_area, side="left"))
        p90 = k * SPEED_BIN_MPS
    return AreaSummary(
        cells=total.cells,
        valid_cells=total.valid_cells,
        nodata_cells=total.cells - total.valid_cells,
        area_km2=area / 1e6,
        go_share=go_area / area if area > 0 else None,
        limit_share=share,
        mean_speed_made_good_mps=mean_speed,
        speed_made_good_p90_mps=p90,
        expected_go_share=(total.p_go_area_m2 / area if area > 0 else None)
        if probability
        else None,
    )
