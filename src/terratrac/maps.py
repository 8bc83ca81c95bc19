"""Layer 4 job: a mobility map of a DEM, in chunks, on this machine or a Dask cluster.

``terratrac map`` runs :func:`mobility_map`: where can this robot go in this
area, how fast, and how sure are we. Inputs are a DEM (a GeoTIFF in any CRS,
geographic or projected), the soil (a constant RCI, an RCI raster, or a
soil-class raster with a table of RCI per class, each with an optional
spread), the robot and payload, the map's speed and a heading (or the worst
over all headings). Outputs, in one folder that is never left partial
(:class:`~terratrac.io.raster.RasterOutputs`): one GeoTIFF per layer on the
DEM's grid with its CRS and transform, a PNG preview of each over a
hillshade, and ``summary.json`` with the NRMM-style area summaries. A map into
a folder an earlier map used replaces that map: the files a map owns
(:func:`map_files`) and does not write this time are removed, any other file
is left alone (``terratrac map`` asks for ``--overwrite`` first).

Layers (:data:`LAYERS`):

* ``slope_steepest_deg`` and (with a heading) ``slope_along_deg`` [deg],
  float64 (the per-cell slopes are exact to well below 1e-6 deg);
* ``go`` (uint8: 1 GO, 0 NO-GO, 255 nodata), ``margin`` (float64, the very
  value :func:`~terratrac.mobility.traverse` gives, to 1e-9),
  ``limit`` (uint8: 0 traction, 1 motor, 2 immobile, 255 nodata;
  :attr:`~terratrac.mobility.TraverseResult.capacity_limit`);
* ``speed_made_good_mps`` (float32): the largest steady speed that is go
  (:func:`~terratrac.mobility.speed_made_good_mps`), 0 on NO-GO cells,
  within :data:`~terratrac.mobility.cells.SPEED_TOLERANCE_MPS` of it (from a
  table for a constant soil and soil classes; for an RCI raster from a table
  over ln RCI, or exactly for each cell when the raster has fewer cells than
  the table has nodes);
* ``p_go`` (float32, only where the soil has a spread): P(go) with a
  log-normal RCI of the cell's mean and standard deviation.

How it runs. The DEM and soil rasters are opened lazily with rioxarray as
xarray + dask arrays in chunks of ``chunk`` x ``chunk`` cells. Each block is
one task (:func:`dask.delayed`): it reads its window with a halo of one cell
(for the slopes), computes :func:`~terratrac.mobility.blocks.map_block` and
returns its layers, statistics and preview samples; this process writes each
block's windows into the GeoTIFFs as it arrives and keeps only the
statistics, with at most ``2 x workers`` blocks in flight
(:func:`~terratrac.scheduler.compute_in_batches`), so memory is bounded by
the chunk size, not the raster's. By default the blocks run on a thread pool
of the local cores (the compiled kernel and GDAL release the GIL); with
``scheduler="tcp://HOST:PORT"`` on a ``dask.distributed`` cluster, whose
workers must be able to read the input paths. A block is a pure function of
its inputs, and the statistics are added in the blocks' order, so the
rasters are the same bit for bit on any scheduler.

A soil raster must be on the DEM's grid (same CRS, shape and transform): it is
refused with the ``gdalwarp`` command that puts it there, not silently
resampled. A nodata cell of the DEM or the soil has nodata in every layer (a
DEM cell next to one also has no slope); they are counted in the summary.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from terratrac.errors import InputError
from terratrac.mobility import DEFAULT_SPEED_MPS
from terratrac.mobility.blocks import (
    AreaSummary,
    BlockResult,
    BlockStatistics,
    MapSettings,
    SoilClasses,
    combine_statistics,
    map_block,
)
from terratrac.mobility.cells import (
    SPEED_TABLE_STEP_DEG,
    MobilityModel,
    SpeedTable,
    rci_nodes,
)
from terratrac.models.brixius import TractionForm
from terratrac.parallel import progress_bar
from terratrac.results import JsonValue, Result, json_value
from terratrac.robot import Robot
from terratrac.terrain import MAX_SLOPE_DEG

if TYPE_CHECKING:  # pragma: no cover - typing only
    import dask.array
    from dask.delayed import Delayed

    from terratrac.io.raster import LayerSpec, RasterGrid, RasterOutputs

DEFAULT_CHUNK = 1024
"""Block size [cells] (four 256-cell tiles of the output GeoTIFFs a side)."""

SoilKind = Literal["constant", "raster", "classes"]


@dataclass(frozen=True, slots=True)
class Soil:
    """Where the soil strength of the map comes from.

    Attributes
    ----------
    kind
        ``"constant"`` (:attr:`rci_kpa`), ``"raster"`` (an RCI raster at
        :attr:`path`) or ``"classes"`` (a soil-class raster at :attr:`path`
        with :attr:`classes`).
    rci_kpa
        Constant RCI [kPa].
    rci_sd_kpa
        Constant standard deviation of the RCI [kPa] (constant soil or an RCI
        raster without an SD raster); 0: no spread.
    path
        The RCI or soil-class raster.
    sd_path
        An RCI standard-deviation raster (with an RCI raster), or None.
    classes
        The class table (soil-class raster).
    """

    kind: SoilKind
    rci_kpa: float = math.nan
    rci_sd_kpa: float = 0.0
    path: Path | None = None
    sd_path: Path | None = None
    classes: SoilClasses | None = None

    @property
    def has_spread(self) -> bool:
        """Whether P(go) is computed: a spread is given anywhere."""
        if self.kind == "classes":
            return self.classes is not None and bool(np.any(self.classes.rci_sd_kpa > 0))
        return self.sd_path is not None or self.rci_sd_kpa > 0

    def describe(self) -> dict[str, JsonValue]:
        """Return the soil, JSON-ready (the summary's ``soil``)."""
        if self.kind == "constant":
            return {"kind": "constant", "rci_kpa": self.rci_kpa, "rci_sd_kpa": self.rci_sd_kpa}
        if self.kind == "raster":
            return {
                "kind": "raster",
                "path": str(self.path),
                "sd_path": None if self.sd_path is None else str(self.sd_path),
                "rci_sd_kpa": self.rci_sd_kpa,
            }
        classes = self.classes
        assert classes is not None
        table: dict[str, JsonValue] = {
            str(int(code)): {"name": name, "rci_kpa": float(m), "rci_sd_kpa": float(s)}
            for code, name, m, s in zip(
                classes.codes, classes.names, classes.rci_kpa, classes.rci_sd_kpa, strict=True
            )
        }
        return {"kind": "classes", "path": str(self.path), "classes": table}


@dataclass(frozen=True, slots=True)
class MapRequest:
    """One mobility map to make (:func:`mobility_map`).

    Attributes
    ----------
    dem
        The DEM raster (GeoTIFF or any single-band raster GDAL reads, with a CRS).
    out_dir
        The output folder.
    soil
        The soil.
    robot
        The robot.
    payload_kg
        Payload at the centre of gravity [kg].
    speed_mps
        The steady speed of go, margin, limit and P(go) [m/s].
    form
        ``"physical"`` or ``"paper"``.
    heading_deg
        Compass heading [deg] (0 north, 90 east), or None: the worst over all
        headings (each cell driven up and down its steepest slope).
    elevation_unit_m
        Metres per unit of the DEM's values (0.3048 for feet).
    chunk
        Block size [cells].
    workers
        Local threads (None: the machine's cores); ignored on a cluster.
    scheduler
        ``tcp://HOST:PORT`` of a ``dask.distributed`` scheduler, or None (local).
    previews
        Write the PNG previews.
    progress
        Draw a progress bar on a terminal.
    """

    dem: Path
    out_dir: Path
    soil: Soil
    robot: Robot
    payload_kg: float = 0.0
    speed_mps: float = DEFAULT_SPEED_MPS
    form: TractionForm = "physical"
    heading_deg: float | None = None
    elevation_unit_m: float = 1.0
    chunk: int = DEFAULT_CHUNK
    workers: int | None = None
    scheduler: str | None = None
    previews: bool = True
    progress: bool = True


@dataclass(frozen=True, slots=True)
class MapSummary(Result):
    """What :func:`mobility_map` made and found (``summary.json``).

    Attributes
    ----------
    dem, out_dir
        Input DEM and output folder.
    grid
        The DEM's grid (CRS, rows x columns, origin, cell size).
    robot, payload_kg, speed_mps, traction_form, heading
        The question (``heading``: degrees, or ``"worst"``).
    soil
        The soil (:meth:`Soil.describe`).
    layers
        The GeoTIFFs written (names), and ``previews`` the PNGs.
    area
        The area summaries (:class:`~terratrac.mobility.blocks.AreaSummary`).
    speed_table_tolerance_mps, speed_table_trusted_share
        The speed table's interpolation bound and the share of its intervals
        it interpolates.
    blocks, seconds, cells_per_s
        How it ran.
    """

    dem: str
    out_dir: str
    grid: str
    robot: str
    payload_kg: float
    speed_mps: float
    traction_form: str
    heading: JsonValue
    soil: dict[str, JsonValue]
    layers: list[str]
    previews: list[str]
    area: AreaSummary
    speed_table_tolerance_mps: float
    speed_table_trusted_share: float
    blocks: int
    seconds: float
    cells_per_s: float
    scheduler: str = field(default="local")

    def summary(self) -> dict[str, JsonValue]:
        """Return the summary, JSON-ready (what ``terratrac map`` prints and writes)."""
        data = self.to_dict()
        data["area"] = self.area.to_dict()
        return {k: json_value(v) for k, v in data.items()}


def layer_specs(*, heading: bool, probability: bool) -> list[LayerSpec]:
    """Return the layers of a map (module docstring).

    Parameters
    ----------
    heading
        A heading was given (``slope_along_deg`` is written).
    probability
        The soil has a spread (``p_go`` is written).

    Returns
    -------
    list of LayerSpec
        In the order of the files.
    """
    from terratrac.io.raster import CATEGORY_NODATA, GO_CATEGORIES, LIMIT_CATEGORIES, LayerSpec

    nan = math.nan
    layers = [
        LayerSpec("slope_steepest_deg", "float64", nan, "deg", "steepest slope of the cell"),
    ]
    if heading:
        layers.append(
            LayerSpec("slope_along_deg", "float64", nan, "deg", "slope along the heading, + uphill")
        )
    layers += [
        LayerSpec(
            "go", "uint8", CATEGORY_NODATA, "1", "GO/NO-GO at the map's speed", GO_CATEGORIES
        ),
        LayerSpec(
            "margin", "float64", nan, "1", "traction margin (available - required) / |required|"
        ),
        LayerSpec(
            "limit", "uint8", CATEGORY_NODATA, "1", "the limit that decides", LIMIT_CATEGORIES
        ),
        LayerSpec("speed_made_good_mps", "float32", nan, "m/s", "largest steady speed that is go"),
    ]
    if probability:
        layers.append(
            LayerSpec("p_go", "float32", nan, "1", "probability of GO over the RCI's spread")
        )
    return layers


def _block_task(
    dem: NDArray[np.float64],
    halo: tuple[bool, bool, bool, bool],
    row0: int,
    col0: int,
    soil: NDArray[np.float64] | float,
    sd: NDArray[np.float64] | float | None,
    classes: SoilClasses | None,
    settings: MapSettings,
) -> BlockResult:
    """One block (runs in a worker): the soil's arrays, then :func:`map_block`."""
    top = 1 if halo[0] else 0
    left = 1 if halo[2] else 0
    rows = dem.shape[0] - top - (1 if halo[1] else 0)
    cols = dem.shape[1] - left - (1 if halo[3] else 0)
    shape = (rows, cols)
    dem_inner = dem[top : top + rows, left : left + cols]
    missing = np.isnan(dem_inner)
    spread: NDArray[np.float64] | None
    if classes is not None:
        rci, spread = classes.lookup(np.asarray(soil, dtype=float), row0, col0)
    else:
        rci = np.broadcast_to(np.asarray(soil, dtype=float), shape).copy()
        spread = None if sd is None else np.broadcast_to(np.asarray(sd, dtype=float), shape).copy()
    rci[missing] = np.nan  # a DEM nodata cell has no soil either
    return map_block(dem, halo, row0, col0, rci, spread, settings)


def _speed_table(
    model: MobilityModel, soil: Soil, soil_array: dask.array.Array | None, client: object
) -> SpeedTable:
    """Build the speed table of the soil: its discrete RCIs, or a grid over the raster's range."""
    if soil.kind == "constant":
        return model.speed_table([soil.rci_kpa])
    if soil.kind == "classes":
        assert soil.classes is not None
        return model.speed_table(soil.classes.rci_kpa)
    import dask.array as da
    from dask.base import compute

    assert soil_array is not None
    lo_task, hi_task = da.nanmin(soil_array), da.nanmax(soil_array)
    if client is not None:
        lo, hi = client.gather(client.compute([lo_task, hi_task]))  # type: ignore[attr-defined]
    else:
        lo, hi = compute(lo_task, hi_task, scheduler="threads")  # type: ignore[no-untyped-call]
    lo, hi = float(lo), float(hi)
    if not math.isfinite(lo):
        raise InputError("the RCI raster has no valid cell", source=str(soil.path))
    if lo <= 0.0:
        raise InputError(
            f"the RCI raster has cells <= 0 kPa (smallest {lo:g})", source=str(soil.path)
        )
    if lo == hi:
        return model.speed_table([lo])
    nodes = rci_nodes(lo, hi)
    slope_nodes = round(2 * MAX_SLOPE_DEG / SPEED_TABLE_STEP_DEG) + 1
    # the table costs three exact speeds a node (nodes, slope and RCI midpoints); a raster
    # with fewer cells than that gets each cell's speed exactly (twice for the worst heading)
    if 2 * soil_array.size < 3 * nodes.size * slope_nodes:
        return SpeedTable.exact()
    return model.speed_table(nodes, discrete=False)


def _open_soil(
    request: MapRequest, grid: RasterGrid
) -> tuple[dask.array.Array | None, dask.array.Array | None]:
    from terratrac.io.raster import open_raster, require_same_grid

    soil = request.soil
    if soil.kind == "constant":
        return None, None
    assert soil.path is not None
    what = "RCI raster" if soil.kind == "raster" else "soil-class raster"
    values, soil_grid = open_raster(soil.path, chunks=request.chunk, what=what)
    require_same_grid(grid, soil_grid, what=what, path=soil.path)
    sd_values: dask.array.Array | None = None
    if soil.sd_path is not None:
        sd_raster, sd_grid = open_raster(soil.sd_path, chunks=request.chunk, what="RCI SD raster")
        require_same_grid(grid, sd_grid, what="RCI SD raster", path=soil.sd_path)
        sd_values = sd_raster.data
    soil_values: dask.array.Array = values.data
    return soil_values, sd_values


def _require_slope(grid: RasterGrid, dem: Path) -> None:
    """Refuse a DEM of one cell: a slope needs two cells along a row or a column."""
    if grid.height == 1 and grid.width == 1:
        raise InputError(
            "the DEM has 1 x 1 cells: a slope needs two cells or more along a row or a column",
            source=str(dem),
        )


def check_dem(dem: str | Path, elevation_unit_m: float | None) -> tuple[float, list[str]]:
    """Check a DEM before mapping it: its shape and the unit of its elevations.

    A DEM of one row (or one column) has slopes along that row only: the map
    takes the ground as level across it, and a note says so. One cell has no
    slope at all and is refused. The elevations' unit is ``elevation_unit_m``
    when given; otherwise the CRS's vertical unit when it has one (a compound
    CRS such as ``EPSG:2229+6360``, NAVD88 height in US survey feet; a note
    says so unless it is the metre); otherwise metres, unless the CRS's x and
    y are in another unit (a State Plane CRS in feet): a DEM on such a grid
    usually has its elevations in that unit, but the CRS does not say so, so
    it is refused until the unit is given (metres read as feet make every
    slope 3.3 times too steep, and feet read as metres 3.3 times too gentle).

    Parameters
    ----------
    dem
        The DEM raster.
    elevation_unit_m
        Metres per unit of the DEM's values as given, or None (from the CRS).

    Returns
    -------
    tuple of (float, list of str)
        Metres per unit of the DEM's values, and the notes for the user.

    Raises
    ------
    InputError
        The DEM cannot be read (:func:`~terratrac.io.raster.open_raster`), has
        one cell, or its CRS leaves the elevations' unit open.
    """
    from terratrac.io.raster import raster_grid

    path = Path(dem)
    grid = raster_grid(path, what="DEM")
    _require_slope(grid, path)
    notes = []
    if grid.height == 1 or grid.width == 1:
        line, axis = ("row", "west-east") if grid.height == 1 else ("column", "north-south")
        notes.append(
            f"{path}: the DEM is one {line} of cells: its slopes are along it ({axis}) only, "
            "the ground is taken as level across it"
        )
    if elevation_unit_m is not None:
        return elevation_unit_m, notes
    vertical = grid.vertical_unit()
    if vertical is not None:
        name, unit_m = vertical
        if unit_m != 1.0:
            notes.append(
                f"{path}: elevations taken in {name} ({unit_m:.10g} m) from the DEM's vertical "
                f"CRS ({grid.crs_name}); --elevation-unit-m overrides it"
            )
        return unit_m, notes
    if grid.is_geographic:
        return 1.0, notes
    try:
        horizontal_m = grid.linear_unit_m
    except InputError:
        return 1.0, notes  # axes the map refuses itself, with its own message
    if horizontal_m != 1.0:
        raise InputError(
            f"the DEM's CRS {grid.crs_name} is in {grid.unit_name} and says nothing of the "
            "elevations' unit: give --elevation-unit-m "
            f"({horizontal_m:.10g} if they are in {grid.unit_name} too, 1 if in metres)",
            source=str(path),
        )
    return 1.0, notes


def mobility_map(request: MapRequest) -> MapSummary:
    """Make a mobility map (module docstring) and return its summary.

    Parameters
    ----------
    request
        What to map and where to write it.

    Returns
    -------
    MapSummary
        Also written as ``summary.json`` in the output folder.

    Raises
    ------
    InputError
        A bad DEM or soil raster (no CRS, rotated, another grid, unreadable, no
        valid cell, a DEM of one cell), a soil class without an RCI, a non-positive RCI, an
        unreachable scheduler; nothing is written then.
    """
    from terratrac.io.grid_frames import grid_geometry
    from terratrac.io.raster import RasterOutputs, open_raster
    from terratrac.plotting.mobility_map import preview_stride
    from terratrac.scheduler import dask_client

    started = time.perf_counter()
    _bound_gdal_cache()
    dem, grid = open_raster(request.dem, chunks=request.chunk, what="DEM")
    _require_slope(grid, request.dem)
    soil_array, sd_array = _open_soil(request, grid)
    model = MobilityModel(request.robot, request.payload_kg, request.speed_mps, request.form)
    probability = request.soil.has_spread
    layers = layer_specs(heading=request.heading_deg is not None, probability=probability)
    stride = (
        preview_stride(grid.height, grid.width)
        if request.previews
        else max(grid.height, grid.width)
    )
    with dask_client(request.scheduler) as client:
        table = _speed_table(model, request.soil, soil_array, client)
        settings = MapSettings(
            model=model,
            table=table,
            heading_deg=request.heading_deg,
            geometry=grid_geometry(grid, request.elevation_unit_m),
            preview_stride=stride,
            probability=probability,
            critical=model.critical_table() if probability else None,
        )
        tasks = _tasks(dem.data, soil_array, sd_array, request, settings)
        statistics: dict[int, BlockStatistics] = {}
        preview_rows = -(-grid.height // stride)
        preview_cols = -(-grid.width // stride)
        previews: dict[str, NDArray[np.generic]] = {}
        with RasterOutputs(request.out_dir, grid, layers, replaces=map_files()) as outputs:

            def write(index: int, value: object) -> None:
                assert isinstance(value, BlockResult)
                for name, values in value.layers.items():
                    outputs.write(name, value.row0, value.col0, values)
                statistics[index] = value.statistics
                pr, pc = -(-value.row0 // stride), -(-value.col0 // stride)
                for name, values in value.preview.items():
                    if name not in previews:
                        fill = 255 if values.dtype == np.uint8 else np.nan
                        previews[name] = np.full((preview_rows, preview_cols), fill, values.dtype)
                    h, w = values.shape
                    previews[name][pr : pr + h, pc : pc + w] = values

            run_blocks(tasks, client, request.workers, write, progress=request.progress, desc="map")
            area = combine_statistics(
                [statistics[i] for i in range(len(tasks))], probability=probability
            )
            if area.valid_cells == 0:
                raise InputError(
                    "no cell of the DEM has an answer (all nodata)", source=str(request.dem)
                )
            seconds = time.perf_counter() - started
            names = [spec.name for spec in layers]
            pngs = (
                _write_previews(outputs, previews, grid, stride, request)
                if request.previews
                else []
            )
            summary = MapSummary(
                dem=str(request.dem),
                out_dir=str(request.out_dir),
                grid=grid.describe(),
                robot=request.robot.name,
                payload_kg=request.payload_kg,
                speed_mps=request.speed_mps,
                traction_form=request.form,
                heading="worst" if request.heading_deg is None else request.heading_deg,
                soil=request.soil.describe(),
                layers=names,
                previews=pngs,
                area=area,
                speed_table_tolerance_mps=table.tolerance_mps,
                speed_table_trusted_share=table.trusted_share,
                blocks=len(tasks),
                seconds=seconds,
                cells_per_s=grid.width * grid.height / seconds,
                scheduler=request.scheduler or "local",
            )
            text = json.dumps(summary.summary(), indent=2, allow_nan=False) + "\n"
            outputs.add_file(SUMMARY_FILE).write_text(text, encoding="utf-8")
    return summary


GDAL_CACHE_MB = 256
"""GDAL's block cache for a map [MB], unless ``GDAL_CACHEMAX`` is set: GDAL's default is 5 %
of the machine's memory (1.2 GB here), which the tiles of the output GeoTIFFs fill on a
large raster (a 20,000 x 20,000 map peaked at 2.26 GB with it, ``bench/map_bench.py``)."""


def _bound_gdal_cache() -> None:
    """Cap GDAL's block cache at :data:`GDAL_CACHE_MB` unless the user set ``GDAL_CACHEMAX``."""
    if "GDAL_CACHEMAX" in os.environ:
        return
    from rasterio.env import set_gdal_config

    set_gdal_config("GDAL_CACHEMAX", GDAL_CACHE_MB)


def run_blocks(
    tasks: list[Delayed],
    client: object,
    workers: int | None,
    on_result: Callable[[int, object], None],
    *,
    progress: bool,
    desc: str,
) -> None:
    """Compute a job's blocks, two per worker in flight, with a progress bar over them.

    Parameters
    ----------
    tasks
        One :func:`dask.delayed` task per block.
    client
        A ``dask.distributed`` client, or None for local threads.
    workers
        Local threads (None: the machine's cores).
    on_result
        ``on_result(index, value)`` in this process as each block arrives.
    progress, desc
        Whether to show the bar (on terminals), and its label.
    """
    from terratrac.scheduler import compute_in_batches

    local = workers or os.cpu_count() or 1
    bar = progress_bar(len(tasks), progress=progress, desc=desc, unit="block")

    def counted(index: int, value: object) -> None:
        on_result(index, value)
        bar.update(1)

    try:
        compute_in_batches(
            tasks,
            client=client,  # type: ignore[arg-type]
            local="threads",
            workers=local,
            batch=2 * local if client is None else 2 * _cluster_threads(client),
            on_result=counted,
        )
    finally:
        bar.close()


def _cluster_threads(client: object) -> int:
    """Threads of a cluster's workers (for the window of blocks in flight), at least 1."""
    info = client.scheduler_info()  # type: ignore[attr-defined]
    threads = sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values())
    return max(threads, 1)


def _tasks(
    dem: dask.array.Array,
    soil: dask.array.Array | None,
    sd: dask.array.Array | None,
    request: MapRequest,
    settings: MapSettings,
) -> list[Delayed]:
    """One delayed :func:`_block_task` per block, with the DEM's window and a one-cell halo."""
    from dask.delayed import delayed

    height, width = dem.shape
    chunk = request.chunk
    task = delayed(_block_task, pure=True)
    tasks: list[Delayed] = []
    classes = request.soil.classes if request.soil.kind == "classes" else None
    constant = request.soil.rci_kpa
    constant_sd: float | None = request.soil.rci_sd_kpa if settings.probability else None
    for r0 in range(0, height, chunk):
        r1 = min(r0 + chunk, height)
        for c0 in range(0, width, chunk):
            c1 = min(c0 + chunk, width)
            halo = (r0 > 0, r1 < height, c0 > 0, c1 < width)
            window = dem[max(r0 - 1, 0) : min(r1 + 1, height), max(c0 - 1, 0) : min(c1 + 1, width)]
            soil_block: object = constant if soil is None else soil[r0:r1, c0:c1]
            sd_block: object = constant_sd if sd is None else sd[r0:r1, c0:c1]
            tasks.append(task(window, halo, r0, c0, soil_block, sd_block, classes, settings))
    return tasks


PREVIEWS: Mapping[str, tuple[str, str, str, str]] = {
    "go": ("go", "", "GO / NO-GO", ""),
    "limit": ("limit", "", "limit that decides", ""),
    "margin": ("continuous", "1", "traction margin", "RdYlGn"),
    "speed_made_good_mps": ("continuous", "m/s", "speed made good", "viridis"),
    "slope_steepest_deg": ("continuous", "deg", "steepest slope", "magma_r"),
    "slope_along_deg": ("continuous", "deg", "slope along the heading", "coolwarm"),
    "p_go": ("continuous", "1", "P(go)", "RdYlGn"),
}
"""Preview of each layer: kind, units, label, colour map."""

SUMMARY_FILE = "summary.json"
"""The map's summary in its folder."""


def map_files() -> frozenset[str]:
    """Return the name of every file a map can write in its folder (what a map owns there).

    Each layer's GeoTIFF (with a heading and a spread, so every layer), its PNG
    preview, and :data:`SUMMARY_FILE`. A new map into a used folder removes
    those of them it does not write (an earlier map's ``p_go.tif``, say), and
    never touches another file.

    Returns
    -------
    frozenset of str
        Plain file names.
    """
    layers = layer_specs(heading=True, probability=True)
    previews = {f"{name}.png" for name in PREVIEWS}
    return frozenset({spec.filename for spec in layers} | previews | {SUMMARY_FILE})


def _write_previews(
    outputs: RasterOutputs,
    previews: dict[str, NDArray[np.generic]],
    grid: RasterGrid,
    stride: int,
    request: MapRequest,
) -> list[str]:
    """Draw each layer's preview over the hillshade; return the file names."""
    from terratrac.plotting.mobility_map import plot_map_layer

    dx_m, dy_m = grid.cell_size_m()
    elevation = previews["elevation_m"].astype(float)
    heading = (
        "worst heading" if request.heading_deg is None else f"heading {request.heading_deg:g} deg"
    )
    soil = request.soil
    source = Path(soil.path).name if soil.path is not None else ""
    soil_text = f"RCI {soil.rci_kpa:g} kPa" if soil.kind == "constant" else f"soil from {source}"
    title_base = (
        f"{request.robot.name} robot + {request.payload_kg:g} kg, {soil_text}, "
        f"{request.speed_mps:g} m/s, {heading}"
    )
    axis_unit = "deg" if grid.is_geographic else grid.unit_name
    files = []
    for name, values in previews.items():
        if name == "elevation_m":
            continue
        kind, units, label, cmap = PREVIEWS[name]
        layer = values.astype(float)
        vmin = vmax = None
        if name == "margin":
            finite = layer[np.isfinite(layer)]
            vmax = (
                float(np.clip(np.percentile(np.abs(finite), 95), 0.1, 10.0)) if finite.size else 1.0
            )
            vmin = -vmax
            layer = np.clip(layer, vmin, vmax)
        elif name == "p_go":
            vmin, vmax = 0.0, 1.0
        path = outputs.add_file(f"{name}.png")
        plot_map_layer(
            elevation,
            layer,
            kind=kind,  # type: ignore[arg-type]
            extent=grid.extent(),
            dx_m=dx_m * stride,
            dy_m=dy_m * stride,
            title=f"{label}: {title_base}",
            path=path,
            units=units,
            label=label,
            axis_unit=axis_unit,
            cmap=cmap or "viridis",
            vmin=vmin,
            vmax=vmax,
        )
        files.append(path.name)
    return files


def load_soil_classes(path: str | Path) -> SoilClasses:
    """Read a soil-class table: the RCI (mean and standard deviation) of each class code.

    The file is TOML with one ``[[class]]`` table per class::

        [[class]]
        code = 1            # the value of the class in the soil-class raster (integer)
        name = "dry sand"   # optional
        rci_kpa = 200.0     # mean rating cone index [kPa], > 0
        rci_sd_kpa = 60.0   # its standard deviation [kPa], >= 0 (optional, default 0)

    Parameters
    ----------
    path
        The table.

    Returns
    -------
    SoilClasses
        Sorted by code.

    Raises
    ------
    InputError
        Unreadable TOML, no class, a repeated or non-integer code, a missing or
        non-positive ``rci_kpa``, a negative ``rci_sd_kpa``, an unknown key.
    """
    import tomllib

    source = str(path)
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError("soil-class table not found", source=source) from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"soil-class table cannot be read: {exc}", source=source) from None
    entries = data.get("class")
    unknown = set(data) - {"class"}
    if unknown:
        raise InputError(
            f"unknown key(s) {sorted(unknown)} (expected [[class]] tables)", source=source
        )
    if not isinstance(entries, list) or not entries:
        raise InputError("no [[class]] table (code, name, rci_kpa, rci_sd_kpa)", source=source)
    rows: list[tuple[int, str, float, float]] = []
    for k, entry in enumerate(entries, start=1):
        where = f"class {k}"
        extra = set(entry) - {"code", "name", "rci_kpa", "rci_sd_kpa"}
        if extra:
            raise InputError(f"{where}: unknown key(s) {sorted(extra)}", source=source)
        code = entry.get("code")
        if isinstance(code, bool) or not isinstance(code, int):
            raise InputError(f"{where}: code must be an integer, got {code!r}", source=source)
        mean = entry.get("rci_kpa")
        sd = entry.get("rci_sd_kpa", 0.0)
        if isinstance(mean, bool) or not isinstance(mean, int | float) or not mean > 0:
            raise InputError(
                f"{where} (code {code}): rci_kpa must be > 0, got {mean!r}", source=source
            )
        if isinstance(sd, bool) or not isinstance(sd, int | float) or not sd >= 0:
            raise InputError(
                f"{where} (code {code}): rci_sd_kpa must be >= 0, got {sd!r}", source=source
            )
        rows.append((code, str(entry.get("name", f"class {code}")), float(mean), float(sd)))
    codes = [r[0] for r in rows]
    if len(set(codes)) != len(codes):
        raise InputError(f"class codes repeat: {sorted(codes)}", source=source)
    rows.sort()
    return SoilClasses(
        codes=np.array([r[0] for r in rows], dtype=np.int64),
        rci_kpa=np.array([r[2] for r in rows]),
        rci_sd_kpa=np.array([r[3] for r in rows]),
        names=tuple(r[1] for r in rows),
    )
