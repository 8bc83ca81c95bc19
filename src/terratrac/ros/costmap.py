"""The live node's costmap and soil map: P(go) and the learned RCI in a window around the robot.

With a DEM (``terratrac node --dem DEM.tif --prior-rci-kpa M --prior-rci-sd-kpa S``) the
node learns the soil as it drives, with the very steps of ``terratrac soil-map``
(:func:`~terratrac.mobility.soil_field.learn_soil`: each valid estimate a measurement of
ln RCI at the robot's position, thinned along the path, kriged about the log-normal
prior; :func:`~terratrac.io.grid_frames.predict_cells` on the window's cells), and
publishes, at ``rate_hz``:

``~/costmap`` (``nav_msgs/OccupancyGrid``)
    ``cells`` x ``cells`` cells of ``resolution`` (default: the DEM's cell size)
    around the robot; cost ``round(100 (1 - P(go)))`` in 0..100 (:func:`costs_of`),
    P(go) of the worst heading with the cell's log-normal RCI (as ``terratrac map``'s
    ``p_go``, :meth:`~terratrac.mobility.cells.MobilityModel.probability_go`), and -1
    for a cell off the DEM, on its nodata, or whose soil is not predicted yet.
``~/soil_map`` (``std_msgs/Float32MultiArray``)
    The same window in the same tick: the log-normal RCI's mean and SD [kPa]
    (``layout.dim``: ``layer`` 2 (``rci_kpa``, ``rci_sd_kpa``), ``row`` and
    ``column`` in the costmap's order), NaN where the costmap has -1.

The window (:func:`window_at`). The map frame (``frame_id``, default ``map``) is the
DEM's CRS: x east and y north in its units (a projected CRS: a geographic DEM is
refused). The window is snapped to a lattice of ``resolution`` from the DEM's
lower-left corner (on the DEM's cells when ``resolution`` is the cell size), with the
robot's cell at row and column ``cells // 2``; ``info.origin`` is the window's
lower-left corner with the identity orientation, and the data are row-major from
there: row 0 is the southernmost, each row runs west to east
(``data[row * cells + column]``), as nav2 reads an OccupancyGrid. nav2's global
costmap lives in the ``map`` frame: a static layer (``map_topic:
/terratrac/costmap``, ``map_subscribe_transient_local: False``) or a costmap filter
subscribes to it.

The robot's position is the newest message on ``pose_topic`` (``nav_msgs/Odometry``,
``geometry_msgs/PoseStamped`` or ``PoseWithCovarianceStamped``, its position in the map
frame); each estimate row is a measurement at the position held when it is made.

The work per tick (:class:`LiveCostmap`): the kriging (done again only when new
thinned points arrived or the window moved; on a lattice of the window's cells,
:func:`soil_lattice_for`, the others interpolated) and the window's P(go) run on one
worker thread, never in the estimator's callbacks; the tick publishes the newest finished
window, moved onto the robot's current window (the cells it has not predicted yet are
-1).
"""

from __future__ import annotations

import math
import threading
from array import array
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from terratrac.errors import InputError
from terratrac.io.grid_frames import MetricFrame, grid_geometry, predict_cells
from terratrac.mobility import DEFAULT_SPEED_MPS
from terratrac.mobility.blocks import block_slopes
from terratrac.mobility.cells import MobilityModel, log_normal_moments, log_normal_parameters
from terratrac.mobility.soil_field import (
    DEFAULT_RANGE_M,
    DEFAULT_STEP_M,
    MODEL_DISCREPANCY_LN,
    LearnedSoil,
    Measurements,
    RangeFit,
    SoilField,
    SoilPrior,
    learn_soil,
    measurements,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    import dask.array

    from terratrac.io.raster import RasterGrid
    from terratrac.robot import Robot

__all__ = [
    "COST_UNKNOWN",
    "LATTICE_RANGES",
    "POSE_TYPES",
    "CostmapPublisher",
    "CostmapSettings",
    "LiveCostmap",
    "LiveSoil",
    "Window",
    "WindowMaps",
    "check_dem",
    "costs_of",
    "soil_lattice_for",
    "window_at",
]

F64 = NDArray[np.float64]

COST_UNKNOWN = -1
"""OccupancyGrid's value of an unknown cell (off the DEM, nodata, not predicted yet)."""

POSE_TYPES = (
    "nav_msgs/msg/Odometry",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PoseWithCovarianceStamped",
)
"""Message types of the robot's position (``pose.pose.position`` or ``pose.position``)."""


@dataclass(frozen=True)
class CostmapSettings:
    """What the costmap and soil map of the node run with (``terratrac node --dem``).

    Attributes
    ----------
    dem
        The DEM (projected CRS): the map frame's coordinates and the slopes.
    prior
        The soil far from the drive (log-normal).
    pose_topic
        The robot's position in the map frame (:data:`POSE_TYPES`).
    range_m
        Correlation length [m]; None: fitted as ``terratrac soil-map`` does, again
        each time the thinned points doubled (:class:`LiveSoil`).
    step_m
        Thinning step [m] (widened as ``terratrac soil-map`` widens it).
    model_discrepancy, lag_rows
        The ln-SD of the intervals shared by all the drive's rows [-] and the rows by
        which an estimate lags the soil under the wheel (as ``terratrac soil-map
        --model-discrepancy --lag-rows``).
    frame_id
        The costmap's frame.
    cells
        Window size [cells] a side.
    resolution
        Cell size [CRS units], or None: the DEM's (its x cell size).
    rate_hz
        Publication rate [Hz].
    soil_lattice
        Krige every this many cells of the window and interpolate between
        (:meth:`LiveCostmap.soil_of`); 1: every cell, as ``terratrac soil-map``;
        None: :func:`soil_lattice_for` the field's (shortest) correlation length.
    payload_kg, speed_mps
        The payload and the speed of P(go) (``terratrac map``'s defaults).
    """

    dem: Path
    prior: SoilPrior
    pose_topic: str
    range_m: float | None = None
    step_m: float = DEFAULT_STEP_M
    model_discrepancy: float = MODEL_DISCREPANCY_LN
    lag_rows: float = 0.0
    frame_id: str = "map"
    cells: int = 200
    resolution: float | None = None
    rate_hz: float = 1.0
    soil_lattice: int | None = None
    payload_kg: float = 0.0
    speed_mps: float = DEFAULT_SPEED_MPS


def costs_of(p_go: F64) -> NDArray[np.int8]:
    """Return OccupancyGrid costs of P(go): ``round(100 (1 - P))`` in 0..100, -1 where NaN.

    Examples
    --------
    >>> costs_of(np.array([1.0, 0.5, 0.004, np.nan])).tolist()
    [0, 50, 100, -1]
    """
    p = np.asarray(p_go, dtype=float)
    known = np.isfinite(p)
    cost = np.rint(100.0 * (1.0 - np.clip(np.where(known, p, 0.0), 0.0, 1.0)))
    return np.where(known, cost, COST_UNKNOWN).astype(np.int8)


@dataclass(frozen=True)
class Window:
    """A square window of the map frame and where its cells fall on the DEM.

    Attributes
    ----------
    origin_x, origin_y
        Lower-left corner [CRS units] (the OccupancyGrid's origin).
    resolution
        Cell size [CRS units].
    cells
        Cells a side.
    dem_rows, dem_cols
        The DEM's row of each window row (row 0 south) and column of each window
        column; -1 off the DEM.
    """

    origin_x: float
    origin_y: float
    resolution: float
    cells: int
    dem_rows: NDArray[np.intp]
    dem_cols: NDArray[np.intp]

    @property
    def key(self) -> tuple[float, float, float, int]:
        """What identifies the window (origin, resolution, size)."""
        return (self.origin_x, self.origin_y, self.resolution, self.cells)

    @property
    def centres_x(self) -> F64:
        """X of the columns' centres [CRS units], west to east."""
        return self.origin_x + (np.arange(self.cells) + 0.5) * self.resolution

    @property
    def centres_y(self) -> F64:
        """Y of the rows' centres [CRS units], south to north."""
        return self.origin_y + (np.arange(self.cells) + 0.5) * self.resolution

    @property
    def inside(self) -> NDArray[np.bool_]:
        """Which cells lie on the DEM, ``(cells, cells)``."""
        return (self.dem_rows >= 0)[:, None] & (self.dem_cols >= 0)[None, :]


LATTICE_RANGES = 0.4
"""Widest spacing of a window's kriged nodes [correlation lengths] (:func:`soil_lattice_for`):
on a 200 x 200 window of 1 m cells with a length of 20 m (8 cells), the interpolated RCI is
within 4.5 % of every cell's kriging and no cost is more than 2 off, and an update with ~500
points takes 25-30 ms p99 against 0.75 s for every cell (``bench/costmap_bench.py``)."""


def soil_lattice_for(range_m: float, cell_m: float) -> int:
    """Return the default lattice [cells]: nodes at most :data:`LATTICE_RANGES` lengths apart.

    Parameters
    ----------
    range_m
        The field's correlation length [m].
    cell_m
        The window's cell size [m].

    Returns
    -------
    int
        ``max(1, floor(LATTICE_RANGES range_m / cell_m))``.

    Examples
    --------
    >>> soil_lattice_for(20.0, 1.0), soil_lattice_for(20.0, 5.0)
    (8, 1)
    """
    return max(1, math.floor(LATTICE_RANGES * range_m / cell_m))


def check_dem(path: Path) -> RasterGrid:
    """Return the grid of a costmap's DEM, refusing one the map frame cannot be.

    Raises
    ------
    InputError
        An unreadable DEM, one without a CRS or rotated
        (:func:`~terratrac.io.raster.raster_grid`), or a geographic one (the map
        frame is metric).
    """
    from terratrac.io.raster import raster_grid

    grid = raster_grid(path, what="DEM")
    if grid.is_geographic:
        raise InputError(
            f"the costmap's map frame is metric and the DEM's CRS ({grid.crs_name}) is "
            "geographic: give a DEM in a projected CRS (gdalwarp -t_srs EPSG:326xx)",
            source=str(path),
        )
    return grid


def window_at(grid: RasterGrid, x: float, y: float, cells: int, resolution: float) -> Window:
    """Return the window of ``cells`` x ``cells`` around a position (module docstring).

    Parameters
    ----------
    grid
        The DEM's grid (north up).
    x, y
        The robot's position [CRS units].
    cells
        Window size [cells].
    resolution
        Cell size [CRS units].

    Returns
    -------
    Window
        Snapped to the lattice of ``resolution`` from the DEM's lower-left corner, the
        robot's cell at row and column ``cells // 2``.
    """
    left, bottom, _, top = grid.bounds()
    cell_x, cell_y = grid.cell_size()
    half = cells // 2
    origin_x = left + (math.floor((x - left) / resolution) - half) * resolution
    origin_y = bottom + (math.floor((y - bottom) / resolution) - half) * resolution
    steps = (np.arange(cells) + 0.5) * resolution
    cols = np.floor((origin_x + steps - left) / cell_x).astype(np.intp)
    rows = np.floor((top - (origin_y + steps)) / cell_y).astype(np.intp)
    cols[(cols < 0) | (cols >= grid.width)] = -1
    rows[(rows < 0) | (rows >= grid.height)] = -1
    return Window(origin_x, origin_y, resolution, cells, rows, cols)


class LiveSoil:
    """The soil learned live: estimate rows at positions in, the field of ``soil-map`` out.

    The rows are kept as they come (the measurements of one drive, in order);
    :meth:`learn` runs :func:`~terratrac.mobility.soil_field.learn_soil` on all of
    them, as ``terratrac soil-map`` does on an estimate file of the same rows. With
    no correlation length given it is fitted at the first learn and again each
    time the thinned points doubled; in between the last fit is used (its lengths and
    their weights).

    Parameters
    ----------
    grid
        The DEM's grid (projected).
    prior
        The soil far from the drive.
    range_m, step_m, model_discrepancy, lag_rows
        As :class:`CostmapSettings`.
    """

    def __init__(
        self,
        grid: RasterGrid,
        prior: SoilPrior,
        *,
        range_m: float | None = None,
        step_m: float = DEFAULT_STEP_M,
        model_discrepancy: float = MODEL_DISCREPANCY_LN,
        lag_rows: float = 0.0,
    ) -> None:
        self.frame = MetricFrame.of(grid)
        self.prior = prior
        self.range_m = range_m
        self.step_m = step_m
        self.model_discrepancy = model_discrepancy
        self.lag_rows = lag_rows
        self._columns = tuple(array("d") for _ in range(7))
        self._lock = threading.Lock()  # rows come in the executor's thread, are read in the worker
        self._fitted: tuple[RangeFit, int] | None = None  # (the fit, thinned points at it)
        self.learned: LearnedSoil | None = None

    def __len__(self) -> int:
        return len(self._columns[0])

    def add(self, x: float, y: float, row: Mapping[str, float | bool | str]) -> None:
        """Note one estimate row at a position [CRS units] (O(1), in the estimator's thread)."""
        values = (
            x,
            y,
            float(row["rci_kpa"]),
            float(row["rci_kpa_lo"]),
            float(row["rci_kpa_hi"]),
            float(bool(row["valid"])),
            float(bool(row["model_mismatch"])),
        )
        with self._lock:
            for column, value in zip(self._columns, values, strict=True):
                column.append(value)

    def measurements(self, rows: int | None = None) -> Measurements:
        """Return the measurements of the first ``rows`` rows (all by default), in metres."""
        with self._lock:
            n = len(self) if rows is None else rows
            x, y, rci, lo, hi, valid, mismatch = (
                np.frombuffer(c, dtype=float, count=n).copy() for c in self._columns
            )
        mx, my = self.frame.to_metric(x, y)
        return measurements(
            mx,
            my,
            rci,
            lo,
            hi,
            valid.astype(bool),
            mismatch.astype(bool),
            shared_sd=self.model_discrepancy,
            lag_rows=self.lag_rows,
        )

    def learn(self, rows: int | None = None) -> SoilField:
        """Learn the field from the first ``rows`` rows (class docstring); the prior without any."""
        points = self.measurements(rows)
        if not len(points):
            return SoilField(points, self.prior, self.range_m or DEFAULT_RANGE_M)
        length: float | RangeFit | None = self.range_m
        if length is None and self._fitted is not None:
            length = self._fitted[0]
        learned = learn_soil([points], self.prior, step_m=self.step_m, range_m=length)
        if self.range_m is None and (
            self._fitted is None or len(learned.points) >= 2 * self._fitted[1]
        ):
            if self._fitted is not None:  # doubled: fit the length again
                learned = learn_soil([points], self.prior, step_m=self.step_m)
            self._fitted = (learned.fit, len(learned.points))
        self.learned = learned
        return learned.field


@dataclass(frozen=True)
class WindowMaps:
    """One window's maps (:meth:`LiveCostmap.compute`).

    Attributes
    ----------
    window
        The window.
    cost
        OccupancyGrid costs ``(cells, cells)``, row 0 south.
    rci_kpa, rci_sd_kpa
        The log-normal RCI's mean and SD [kPa], NaN where ``cost`` is -1.
    """

    window: Window
    cost: NDArray[np.int8]
    rci_kpa: NDArray[np.float32]
    rci_sd_kpa: NDArray[np.float32]

    def moved_to(self, window: Window) -> WindowMaps:
        """Return these maps on another window of the same lattice (-1 and NaN where new)."""
        if window.key == self.window.key:
            return self
        cost = np.full((window.cells, window.cells), COST_UNKNOWN, dtype=np.int8)
        mean = np.full(cost.shape, np.nan, dtype=np.float32)
        sd = np.full(cost.shape, np.nan, dtype=np.float32)
        if window.resolution == self.window.resolution:
            shift_c = round((window.origin_x - self.window.origin_x) / window.resolution)
            shift_r = round((window.origin_y - self.window.origin_y) / window.resolution)
            n, m = window.cells, self.window.cells
            r0, r1 = max(0, -shift_r), min(n, m - shift_r)
            c0, c1 = max(0, -shift_c), min(n, m - shift_c)
            if r0 < r1 and c0 < c1:
                rows = slice(r0 + shift_r, r1 + shift_r)
                cols = slice(c0 + shift_c, c1 + shift_c)
                cost[r0:r1, c0:c1] = self.cost[rows, cols]
                mean[r0:r1, c0:c1] = self.rci_kpa[rows, cols]
                sd[r0:r1, c0:c1] = self.rci_sd_kpa[rows, cols]
        return WindowMaps(window, cost, mean, sd)


class LiveCostmap:
    """The costmap and soil map of the node, without rclpy (module docstring).

    Parameters
    ----------
    settings
        DEM, prior, window and rate.
    robot
        The robot of P(go).

    Raises
    ------
    InputError
        A DEM that cannot be read, without a CRS, geographic or rotated.
    """

    def __init__(self, settings: CostmapSettings, robot: Robot) -> None:
        from terratrac.io.raster import open_raster

        check_dem(settings.dem)
        dem, grid = open_raster(settings.dem, chunks=1024, what="DEM")
        self.settings = settings
        self.grid = grid
        self._dem: dask.array.Array = dem.data
        vertical = grid.vertical_unit()
        self._geometry = grid_geometry(grid, 1.0 if vertical is None else vertical[1])
        self.resolution = settings.resolution or grid.cell_size()[0]
        self.model = MobilityModel(robot, settings.payload_kg, settings.speed_mps)
        self._critical = self.model.critical_table()
        self._slopes: tuple[int, int, int, int, F64] | None = None
        from threadpoolctl import ThreadpoolController

        self._blas = ThreadpoolController()
        self.soil = LiveSoil(
            grid,
            settings.prior,
            range_m=settings.range_m,
            step_m=settings.step_m,
            model_discrepancy=settings.model_discrepancy,
            lag_rows=settings.lag_rows,
        )
        self._field: SoilField | None = None
        self._points = 0  # thinned points of the field
        self._last: tuple[SoilField, WindowMaps] | None = None  # the newest maps and their field
        #: the rows the current field was learned from (-1: none learned yet)
        self.learned_rows = -1

    def window_at(self, x: float, y: float) -> Window:
        """Return the window around a position [CRS units] (:func:`window_at`)."""
        return window_at(self.grid, x, y, self.settings.cells, self.resolution)

    def field(self, rows: int | None = None) -> SoilField:
        """Return the field of the first ``rows`` rows: a new one only when thinned points came.

        The rows are thinned again when rows came (cheap); the field changes only when
        that gave another number of thinned points (rows within the last step of path,
        a robot at rest, leave it), so that the window is kriged again only then.
        """
        n = len(self.soil) if rows is None else rows
        if self._field is None or n != self.learned_rows:
            field = self.soil.learn(n)
            learned = self.soil.learned
            points = 0 if learned is None else len(learned.points)
            if self._field is None or points != self._points:
                self._field, self._points = field, points
            self.learned_rows = n
        return self._field

    def _steepest_over(self, r0: int, r1: int, c0: int, c1: int) -> tuple[int, int, F64]:
        """Return the first row, first column and steepest slopes [deg] of cells covering these.

        The slopes of a region a window wider on each side are kept (a cell's slope is
        the same in any block: its neighbours, or the DEM's extended edge), and read
        again only when the window leaves it.
        """
        cached = self._slopes
        if cached is not None:
            top, bottom, left, right, steepest = cached
            if top <= r0 and r1 <= bottom and left <= c0 and c1 <= right:
                return top, left, steepest
        height, width = self.grid.height, self.grid.width
        top, bottom = max(0, 2 * r0 - r1), min(height, 2 * r1 - r0)
        left, right = max(0, 2 * c0 - c1), min(width, 2 * c1 - c0)
        halo = (top > 0, bottom < height, left > 0, right < width)
        block = self._dem[top - halo[0] : bottom + halo[1], left - halo[2] : right + halo[3]]
        elevation = np.asarray(block.compute(scheduler="synchronous"), dtype=float)
        _, slopes, _ = block_slopes(elevation, halo, top, self._geometry, None)
        self._slopes = (top, bottom, left, right, slopes.steepest_deg)
        return top, left, slopes.steepest_deg

    def one_blas_thread(self) -> Any:
        """Return a context with one BLAS thread (the kriging's: see :meth:`compute`)."""
        return self._blas.limit(limits=1, user_api="blas")

    def p_go(self, window: Window, rci_kpa: F64, rci_sd_kpa: F64) -> F64:
        """P(go) of the window's cells of a soil (NaN off the DEM and on its nodata)."""
        out = np.full((window.cells, window.cells), np.nan)
        rows, cols = window.dem_rows, window.dem_cols
        on_rows, on_cols = rows[rows >= 0], cols[cols >= 0]
        if not (on_rows.size and on_cols.size):
            return out
        r0, r1 = int(on_rows.min()), int(on_rows.max()) + 1
        c0, c1 = int(on_cols.min()), int(on_cols.max()) + 1
        top, left, steepest = self._steepest_over(r0, r1, c0, c1)
        wr = np.flatnonzero(rows >= 0)
        wc = np.flatnonzero(cols >= 0)
        sub = np.ix_(wr, wc)
        slope = steepest[np.ix_(rows[wr] - top, cols[wc] - left)]
        out[sub] = self.model.probability_go(
            slope, rci_kpa[sub], rci_sd_kpa[sub], both_ways=True, table=self._critical
        )
        return out

    def soil_of(self, window: Window, field: SoilField) -> tuple[F64, F64]:
        """Return the log-normal RCI's mean and SD [kPa] of the window's cells.

        With a lattice (``soil_lattice``, or :func:`soil_lattice_for` the field's
        shortest length) of 1 each cell is kriged at its centre
        (:func:`~terratrac.io.grid_frames.predict_cells`, as ``terratrac soil-map``);
        with ``k`` > 1 the cells of every ``k``-th row and column (and the last) are,
        and the others get the bilinear interpolation of their ln-space mean and SD
        (the kriged field is smooth on the scale of its correlation length).
        """
        xs, ys = window.centres_x, window.centres_y
        k = self.settings.soil_lattice or soil_lattice_for(
            field.shortest_m, window.resolution * self.soil.frame.unit_m
        )
        if k == 1:
            return predict_cells(field, self.soil.frame, xs, ys)
        nodes = np.unique(np.r_[np.arange(0, window.cells, k), window.cells - 1])
        mean, sd = predict_cells(field, self.soil.frame, xs[nodes], ys[nodes])
        weights = _linear_weights(nodes, window.cells)  # bilinear: W v W^T
        mu, sigma = (weights @ v @ weights.T for v in log_normal_parameters(mean, sd))
        return log_normal_moments(mu, sigma)

    def compute(self, window: Window, rows: int | None = None) -> WindowMaps:
        """Return the window's costmap and soil map from the first ``rows`` rows (all by default).

        The soil is the field of :meth:`field` (:meth:`soil_of`, with one BLAS
        thread), P(go) that of :meth:`p_go`; a cell off the DEM or on its nodata has
        -1 and NaN. The same window of the same field (no new thinned point) is the
        last maps again.
        """
        # one BLAS thread: OpenBLAS's threads spinning against the estimator and each other
        # on a busy machine made a 500-point Cholesky 40 times slower (bench/costmap_bench.py)
        with self.one_blas_thread():
            field = self.field(rows)
            last = self._last
            if last is not None and last[0] is field and last[1].window.key == window.key:
                return last[1]  # no new thinned point, the same window
            mean, sd = self.soil_of(window, field)
        p_go = self.p_go(window, mean, sd)
        known = np.isfinite(p_go)
        maps = WindowMaps(
            window,
            costs_of(p_go),
            np.where(known, mean, np.nan).astype(np.float32),
            np.where(known, sd, np.nan).astype(np.float32),
        )
        self._last = (field, maps)
        return maps


def pose_position(msgtype: str, topic: str) -> Callable[[Any], tuple[float, float]]:
    """Return the reader of ``(x, y)`` of a pose message type (:data:`POSE_TYPES`).

    Raises
    ------
    InputError
        Another message type, naming the topic.
    """
    if msgtype not in POSE_TYPES:
        raise InputError(
            f"the robot's position topic {topic} is {msgtype}; it must be one of "
            f"{', '.join(POSE_TYPES)}",
            source="--pose-topic",
        )
    if msgtype == "geometry_msgs/msg/PoseStamped":
        return lambda msg: (float(msg.pose.position.x), float(msg.pose.position.y))
    return lambda msg: (float(msg.pose.pose.position.x), float(msg.pose.pose.position.y))


def _linear_weights(nodes: NDArray[np.intp], cells: int) -> F64:
    """Return the ``(cells, nodes)`` weights of linear interpolation from the nodes' indices."""
    at = np.arange(cells, dtype=float)
    right = np.clip(np.searchsorted(nodes, at, side="right"), 1, nodes.size - 1)
    left = right - 1
    t = (at - nodes[left]) / (nodes[right] - nodes[left])
    weights = np.zeros((cells, nodes.size))
    weights[np.arange(cells), left] = 1.0 - t
    weights[np.arange(cells), right] += t
    return weights


class CostmapPublisher:
    """The rclpy side of the costmap (:mod:`terratrac.ros.node` starts it).

    Subscribes to the pose topic, notes each estimate row at the held position
    (:meth:`add`), and on a timer of ``rate_hz`` hands the window's computation to
    one worker thread and publishes the newest finished window on ``~/costmap``
    and ``~/soil_map``.

    Parameters
    ----------
    node
        The rclpy node.
    costmap
        The computation.
    pose_msgtype
        The pose topic's message type.
    record
        Called with ``("tick", seconds)`` of each tick's own work (the timer's callback)
        and ``("compute", seconds)`` of each window computed on the worker.
    """

    def __init__(
        self,
        node: Any,
        costmap: LiveCostmap,
        pose_msgtype: str,
        record: Callable[[str, float], None],
    ) -> None:
        from terratrac.ros.graph import message_class, output_qos, sensor_qos

        settings = costmap.settings
        read = pose_position(pose_msgtype, settings.pose_topic)
        self.costmap = costmap
        self.position: tuple[float, float] | None = None
        self.latest: WindowMaps | None = None
        self._record = record
        self._clock = node.get_clock()
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="terratrac-costmap")
        self._job: Future[WindowMaps] | None = None
        self._grid_cls = message_class("nav_msgs/msg/OccupancyGrid")
        self._array_cls = message_class("std_msgs/msg/Float32MultiArray")
        self._dim_cls = message_class("std_msgs/msg/MultiArrayDimension")
        self._costmap_pub = node.create_publisher(self._grid_cls, "~/costmap", output_qos())
        self._soil_pub = node.create_publisher(self._array_cls, "~/soil_map", output_qos())

        def on_pose(msg: Any) -> None:
            self.position = read(msg)

        node.create_subscription(
            message_class(pose_msgtype), settings.pose_topic, on_pose, sensor_qos()
        )
        node.create_timer(1.0 / settings.rate_hz, self.tick)

    def add(self, row: Mapping[str, float | bool | str]) -> None:
        """Note an estimate row at the held position (none yet: the row is not a measurement)."""
        if self.position is not None:
            self.costmap.soil.add(self.position[0], self.position[1], row)

    def tick(self) -> None:
        """Start the window's computation when the worker is free; publish the newest maps."""
        import time

        start = time.perf_counter()
        if self.position is None:
            return
        window = self.costmap.window_at(*self.position)
        job = self._job
        if job is not None and job.done():
            self.latest = job.result()
            self._job = job = None
        rows = len(self.costmap.soil)
        if job is None and (
            self.latest is None
            or self.latest.window.key != window.key
            or rows != self.costmap.learned_rows
        ):
            self._job = self._pool.submit(self._compute, window, rows)
        if self.latest is not None:
            self.publish(self.latest.moved_to(window))
        self._record("tick", time.perf_counter() - start)

    def _compute(self, window: Window, rows: int) -> WindowMaps:
        import time

        start = time.perf_counter()
        maps = self.costmap.compute(window, rows)
        self._record("compute", time.perf_counter() - start)
        return maps

    def publish(self, maps: WindowMaps) -> None:
        """Publish one window's ``~/costmap`` and ``~/soil_map`` (module docstring)."""
        window = maps.window
        grid = self._grid_cls()
        grid.header.frame_id = self.costmap.settings.frame_id
        grid.header.stamp = self._clock.now().to_msg()
        info = grid.info
        info.map_load_time = grid.header.stamp
        info.resolution = float(window.resolution)
        info.width = info.height = window.cells
        info.origin.position.x = window.origin_x
        info.origin.position.y = window.origin_y
        info.origin.orientation.w = 1.0
        grid.data = array("b", maps.cost.tobytes())
        self._costmap_pub.publish(grid)
        soil = self._array_cls()
        n = window.cells
        soil.layout.dim = [
            self._dim_cls(label="layer:rci_kpa,rci_sd_kpa", size=2, stride=2 * n * n),
            self._dim_cls(label="row", size=n, stride=n * n),
            self._dim_cls(label="column", size=n, stride=n),
        ]
        soil.data = array("f", np.stack([maps.rci_kpa, maps.rci_sd_kpa]).tobytes())
        self._soil_pub.publish(soil)

    def close(self) -> None:
        """Stop the worker (a running computation finishes)."""
        self._pool.shutdown(wait=True, cancel_futures=True)
