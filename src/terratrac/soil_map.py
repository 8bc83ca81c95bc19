"""Layer 4 job: a soil map learned from a drive (``terratrac soil-map``), over a DEM's grid.

:func:`soil_map` reads one or more outputs of ``terratrac estimate`` (their RCI, 95 %
interval, flags and positions, :func:`~terratrac.io.estimates.read_estimates`), puts
the positions on the DEM's grid and in metres, and krige ln RCI about a log-normal
prior (:mod:`terratrac.mobility.soil_field`: measurement noise from each estimate's
interval, its ``model_discrepancy`` part an error shared by the drive's rows, thinning
along the path, the correlation length fitted or given). It writes,
on the DEM's grid (:class:`~terratrac.io.raster.RasterOutputs`: tiled GeoTIFFs, never a
partial folder), ``rci_kpa.tif`` and ``rci_sd_kpa.tif``: the mean and standard
deviation of the log-normal whose ln is the kriged posterior, which
``terratrac map --rci-raster rci_kpa.tif --rci-sd-raster rci_sd_kpa.tif`` reads back
as that very log-normal; and ``soil_map.json``, the summary.

Positions: ``x_m`` and ``y_m`` in the projected CRS ``crs`` (default: the DEM's), or
``lat_deg`` and ``lon_deg`` (WGS 84), transformed to the DEM's CRS with pyproj. The
distances of the kriging are metres: a projected DEM's coordinates times its linear
unit, a geographic DEM's through an azimuthal equidistant projection about its centre.

The cells are kriged in blocks of ``chunk`` x ``chunk`` (one :func:`dask.delayed` task
each, on local threads or on a ``dask.distributed`` cluster, as ``terratrac map``'s
blocks: :func:`~terratrac.scheduler.compute_in_batches`). Every cell gets a value,
nodata cells of the DEM too (the soil does not need an elevation).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from terratrac.errors import InputError
from terratrac.io.grid_frames import MetricFrame, predict_cells
from terratrac.mobility.soil_field import (
    DEFAULT_STEP_M,
    MODEL_DISCREPANCY_LN,
    Measurements,
    SoilField,
    SoilPrior,
    learn_soil,
    measurements,
)
from terratrac.results import JsonValue, Result, json_value

if TYPE_CHECKING:  # pragma: no cover - typing only
    from dask.delayed import Delayed

    from terratrac.estimation import EstimatorConfig
    from terratrac.io.estimates import EstimateTable
    from terratrac.io.raster import LayerSpec, RasterGrid

__all__ = [
    "DEFAULT_SOIL_CHUNK",
    "SOIL_MAP_FILES",
    "SoilMapRequest",
    "SoilMapSummary",
    "estimate_lag_rows",
    "soil_map",
]

DEFAULT_SOIL_CHUNK = 512
"""Block size of the kriging [cells] (two 256-cell tiles of the GeoTIFFs a side)."""

SUMMARY_FILE = "soil_map.json"
"""The soil map's summary in its folder."""

SOIL_MAP_FILES = frozenset({"rci_kpa.tif", "rci_sd_kpa.tif", SUMMARY_FILE})
"""Every file a soil map writes (what it owns in its folder)."""


@dataclass(frozen=True)
class SoilMapRequest:
    """What to learn a soil map from and where to write it.

    Attributes
    ----------
    estimates
        Outputs of ``terratrac estimate`` with positions (CSV or Parquet).
    dem
        The DEM whose grid the map is on (with a CRS).
    out_dir
        The output folder.
    prior
        The soil far from the drive (log-normal).
    range_m
        The correlation length [m]; None fits it (or uses the default).
    step_m
        Thinning step along the path [m] (widened to keep at most
        :data:`~terratrac.mobility.soil_field.MAX_FIT_POINTS` points).
    model_discrepancy
        The estimator's ``model_discrepancy`` the estimates were made with [-], >= 0:
        the part of each interval's ln-SD shared by all the rows of a file (one error
        of the drive, :func:`~terratrac.mobility.soil_field.measurements`); 0: every
        row's error its own.
    lag_rows
        Rows by which an estimate lags the soil under the wheel (:func:`estimate_lag_rows`
        of the estimator's settings): each is placed where the wheel was that many rows
        earlier; 0: at its own row.
    crs
        CRS of the ``x_m``, ``y_m`` columns (anything pyproj reads); None: the DEM's.
    chunk
        Block size [cells].
    workers
        Local threads (None: the machine's cores).
    scheduler
        ``tcp://HOST:PORT`` of a dask.distributed scheduler, or None (local threads).
    progress
        A progress bar on terminals.
    """

    estimates: tuple[Path, ...]
    dem: Path
    out_dir: Path
    prior: SoilPrior
    range_m: float | None = None
    step_m: float = DEFAULT_STEP_M
    model_discrepancy: float = MODEL_DISCREPANCY_LN
    lag_rows: float = 0.0
    crs: str | None = None
    chunk: int = DEFAULT_SOIL_CHUNK
    workers: int | None = None
    scheduler: str | None = None
    progress: bool = False


@dataclass(frozen=True)
class SoilMapSummary(Result):
    """What a soil map did (``soil_map.json``, and what ``terratrac soil-map`` prints).

    Attributes
    ----------
    estimates
        The estimate files read.
    dem, out_dir
        The DEM and the output folder.
    grid
        The DEM's grid in words.
    prior_rci_kpa, prior_rci_sd_kpa
        The prior's mean and SD [kPa].
    rows
        Rows read; ``measurements``: valid rows with a position and an interval.
    mismatch_rows
        Valid rows with a position flagged ``model_mismatch`` (their noise inflated).
    points
        Points after thinning; ``step_m`` the thinning step [m].
    model_discrepancy, lag_rows
        The ln-SD of each drive's shared error [-] and the estimates' lag [rows] (the
        request's).
    range_m, range_source, range_note
        The correlation length [m], ``given``, ``fitted`` or ``default``, and why.
    ranges_m, range_weights
        The lengths the kriging mixed [m] and their weights: a fitted length's
        uncertainty (:func:`~terratrac.mobility.soil_field.length_mixture`), else
        ``[range_m]`` and ``[1.0]``.
    layers
        The GeoTIFFs written.
    seconds
        Wall time [s].
    """

    estimates: list[str]
    dem: str
    out_dir: str
    grid: str
    prior_rci_kpa: float
    prior_rci_sd_kpa: float
    rows: int
    measurements: int
    mismatch_rows: int
    points: int
    step_m: float
    model_discrepancy: float
    lag_rows: float
    range_m: float
    range_source: str
    range_note: str
    ranges_m: list[float]
    range_weights: list[float]
    layers: list[str]
    blocks: int
    seconds: float
    scheduler: str

    def summary(self) -> dict[str, JsonValue]:
        """Return the summary as plain JSON values."""
        out = json_value(self.to_dict())
        assert isinstance(out, dict)
        return out


def estimate_lag_rows(config: EstimatorConfig) -> float:
    """Return the rows by which the estimator's estimate lags the soil under the wheel.

    The estimate is its slow filter's (the fast one's without it) recursive least
    squares with forgetting ``lambda``: a weighted mean of the samples ``k`` rows back
    with weights ``(1 - lambda) lambda^k``, whose mean age is ``lambda / (1 - lambda)``
    rows (99 at the default 0.99: 1.8 m at 1.8 m/s and 100 Hz; on the learned-soil
    demo's drives the unflagged rows' estimates are closest to the truth 1.5 m behind
    them, in steps of 0.5 m, on each of four seeds). 0 for ``lambda = 1`` (no
    forgetting: no position to place the estimate at).

    Parameters
    ----------
    config
        The settings ``terratrac estimate`` ran with.

    Returns
    -------
    float
        The mean age [rows], for :class:`SoilMapRequest`'s ``lag_rows``.

    Examples
    --------
    >>> from terratrac.estimation import EstimatorConfig
    >>> round(estimate_lag_rows(EstimatorConfig()), 6)
    99.0
    """
    forgetting = config.slow_forgetting or config.forgetting
    return forgetting / (1.0 - forgetting) if forgetting < 1.0 else 0.0


def layer_specs() -> list[LayerSpec]:
    """Return the two GeoTIFFs of a soil map: the log-normal RCI's mean and standard deviation."""
    from terratrac.io.raster import LayerSpec

    return [
        LayerSpec(
            "rci_kpa",
            "float64",
            math.nan,
            "kPa",
            "RCI learned from the drive: mean of the log-normal exp(kriged ln RCI)",
        ),
        LayerSpec(
            "rci_sd_kpa",
            "float64",
            math.nan,
            "kPa",
            "RCI learned from the drive: standard deviation of that log-normal",
        ),
    ]


def _on_grid(
    table: EstimateTable, grid: RasterGrid, crs: str | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the table's positions in the DEM's CRS (pyproj), as ``(x, y)``."""
    import pyproj

    target = grid.crs
    if table.kind == "latlon":
        source = pyproj.CRS.from_epsg(4326)
        lon, lat = table.second, table.first
        if target.equals(source, ignore_axis_order=True):
            return lon.copy(), lat.copy()
        move = pyproj.Transformer.from_crs(source, target, always_xy=True)
        x, y = move.transform(lon, lat)
        return np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    try:
        source = pyproj.CRS.from_user_input(crs) if crs is not None else target
    except pyproj.exceptions.CRSError as exc:
        raise InputError(f"not a CRS pyproj knows: {exc}", source=f"--crs {crs}") from None
    if source.is_geographic:
        where = f"--crs {crs}" if crs is not None else f"the DEM's CRS ({grid.crs_name})"
        raise InputError(
            f"x_m and y_m are metres in a projected CRS, and {where} is geographic: give "
            "--crs (the log's projected CRS, e.g. EPSG:32633), or lat_deg and lon_deg columns",
            source=table.source,
        )
    unit = float(source.axis_info[0].unit_conversion_factor or 1.0)
    x, y = table.first / unit, table.second / unit
    if source.equals(target, ignore_axis_order=True):
        return x, y
    move = pyproj.Transformer.from_crs(source, target, always_xy=True)
    gx, gy = move.transform(x, y)
    return np.asarray(gx, dtype=float), np.asarray(gy, dtype=float)


def _check_inside(
    table: EstimateTable,
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    usable: NDArray[np.bool_],
    grid: RasterGrid,
    dem: Path,
) -> None:
    """Refuse a usable row whose position is outside the DEM, naming its line and position."""
    left, bottom, right, top = grid.bounds()
    outside = usable & ~((x >= left) & (x <= right) & (y >= bottom) & (y <= top))
    if not outside.any():
        return
    row = int(np.flatnonzero(outside)[0])
    a, b = table.names
    raise InputError(
        f"{table.where(row)}: the position {a}={table.first[row]:.10g}, "
        f"{b}={table.second[row]:.10g} is outside the DEM {dem} (x {left:.10g} to "
        f"{right:.10g}, y {bottom:.10g} to {top:.10g} in {grid.crs_name}; "
        f"{int(outside.sum())} rows are); is the CRS of the positions right (--crs)?",
        source=table.source,
    )


@dataclass(frozen=True)
class _Drive:
    """One estimate file's measurements in metres, and its counts."""

    points: Measurements
    rows: int
    mismatch_rows: int


def _read_drive(
    path: Path, grid: RasterGrid, frame: MetricFrame, request: SoilMapRequest
) -> _Drive:
    """Read one estimate file, check its positions, and return its measurements in metres."""
    from terratrac.io.estimates import read_estimates

    table = read_estimates(path)
    x, y = _on_grid(table, grid, request.crs)
    usable = table.valid & np.isfinite(x) & np.isfinite(y)
    _check_inside(table, x, y, usable, grid, request.dem)
    mx, my = frame.to_metric(x, y)
    points = measurements(
        mx,
        my,
        table.rci_kpa,
        table.rci_lo_kpa,
        table.rci_hi_kpa,
        table.valid,
        table.mismatch,
        shared_sd=request.model_discrepancy,
        lag_rows=request.lag_rows,
    )
    kept = usable & np.isfinite(table.rci_lo_kpa) & np.isfinite(table.rci_hi_kpa)
    return _Drive(points, int(table.rci_kpa.size), int(np.sum(kept & table.mismatch)))


def _block_task(
    field: SoilField,
    frame: MetricFrame,
    xs: NDArray[np.float64],
    ys: NDArray[np.float64],
    row0: int,
    col0: int,
) -> tuple[int, int, NDArray[np.float64], NDArray[np.float64]]:
    """Krige one block of cells: its centres in metres, the log-normal mean and SD [kPa]."""
    mean, sd = predict_cells(field, frame, xs, ys)
    return row0, col0, mean, sd


def _tasks(field: SoilField, frame: MetricFrame, grid: RasterGrid, chunk: int) -> list[Delayed]:
    """One delayed :func:`_block_task` per block of ``chunk`` x ``chunk`` cells."""
    from dask.delayed import delayed

    task = delayed(_block_task, pure=True)
    xs, ys = grid.col_centres_x(), grid.row_centres_y()
    tasks: list[Delayed] = []
    for r0 in range(0, grid.height, chunk):
        for c0 in range(0, grid.width, chunk):
            block_x = xs[c0 : c0 + chunk]
            block_y = ys[r0 : r0 + chunk]
            tasks.append(task(field, frame, block_x, block_y, r0, c0))
    return tasks


def soil_map(request: SoilMapRequest) -> SoilMapSummary:
    """Learn a soil map from estimates (module docstring) and return its summary.

    Parameters
    ----------
    request
        What to learn it from and where to write it.

    Returns
    -------
    SoilMapSummary
        Also written as ``soil_map.json`` in the output folder.

    Raises
    ------
    InputError
        A bad DEM (no CRS, rotated, unreadable), an estimate file without the
        estimate's columns or positions, a position outside the DEM, x_m and y_m
        in a geographic CRS, no valid estimate with a position in any file, an
        unreachable scheduler; nothing is written then.
    """
    from threadpoolctl import threadpool_limits

    from terratrac.io.raster import RasterOutputs, raster_grid
    from terratrac.maps import run_blocks
    from terratrac.scheduler import dask_client

    started = time.perf_counter()
    grid = raster_grid(request.dem, what="DEM")
    frame = MetricFrame.of(grid)
    drives = [_read_drive(path, grid, frame, request) for path in request.estimates]
    measured = [d.points for d in drives]
    if not any(len(m) for m in measured):
        names = ", ".join(str(p) for p in request.estimates)
        raise InputError(
            "no valid estimate with a position and a finite interval (valid is false, or "
            "x_m/y_m, rci_kpa_lo or rci_kpa_hi are empty, on every row)",
            source=names,
        )
    # one BLAS thread: the blocks run on `workers` threads already, and a multi-threaded
    # BLAS under them (or beside other processes) oversubscribes the cores (a 910-point
    # Cholesky took 0.46 s with two OpenBLAS threads on a busy 2-core machine, 0.015 s
    # with one)
    with threadpool_limits(limits=1, user_api="blas"):
        learned = learn_soil(
            measured, request.prior, step_m=request.step_m, range_m=request.range_m
        )
        field, fit, step, points = learned.field, learned.fit, learned.step_m, learned.points
        layers = layer_specs()
        with dask_client(request.scheduler) as client:
            tasks = _tasks(field, frame, grid, request.chunk)
            with RasterOutputs(request.out_dir, grid, layers, replaces=SOIL_MAP_FILES) as outputs:

                def write(index: int, value: object) -> None:
                    del index
                    assert isinstance(value, tuple)
                    row0, col0, mean, sd = value
                    outputs.write("rci_kpa", row0, col0, mean)
                    outputs.write("rci_sd_kpa", row0, col0, sd)

                run_blocks(
                    tasks,
                    client,
                    request.workers,
                    write,
                    progress=request.progress,
                    desc="soil map",
                )
                summary = SoilMapSummary(
                    estimates=[str(p) for p in request.estimates],
                    dem=str(request.dem),
                    out_dir=str(request.out_dir),
                    grid=grid.describe(),
                    prior_rci_kpa=request.prior.rci_kpa,
                    prior_rci_sd_kpa=request.prior.rci_sd_kpa,
                    rows=sum(d.rows for d in drives),
                    measurements=sum(len(m) for m in measured),
                    mismatch_rows=sum(d.mismatch_rows for d in drives),
                    points=len(points),
                    step_m=step,
                    model_discrepancy=request.model_discrepancy,
                    lag_rows=request.lag_rows,
                    range_m=fit.range_m,
                    range_source=fit.source,
                    range_note=fit.note,
                    ranges_m=[length for length, _ in fit.mixture],
                    range_weights=[weight for _, weight in fit.mixture],
                    layers=[spec.filename for spec in layers],
                    blocks=len(tasks),
                    seconds=time.perf_counter() - started,
                    scheduler=request.scheduler or "local",
                )
                text = json.dumps(summary.summary(), indent=2, allow_nan=False) + "\n"
                outputs.add_file(SUMMARY_FILE).write_text(text, encoding="utf-8")
    return summary
