"""The learned-soil demo of the reproduction: a drive over a random soil, the soil map it learns.

A square of the Jacksboro DEM (:func:`~terratrac.io.sample_dem.jacksboro_utm_dem`:
:data:`SIZE_CELLS` cells of :data:`CELL_M` in UTM 16N) gets a random soil: ln RCI a
Gaussian random field about :data:`PRIOR` with the soil map's own covariance (Matérn
3/2, correlation length :data:`RANGE_M`; :func:`~terratrac.mobility.random_field.gaussian_field`,
seed :data:`FIELD_SEED`), drawn on fine cells, :data:`TRUTH_STEP` a side of each map
cell (:func:`true_field`: 1 m cells), so that the map's cells' centres are fine cells'
centres. The robot drives the polyline :data:`PATH_M`: the sandy preset's robot,
sensors and paper-mode noise, at :data:`SPEED_MPS`, on terrain segments of
:data:`SEGMENT_M` whose RCI is the fine field at each one's middle (bilinear between
the 1 m centres: 0.4 % of the field's SD) and on the level (the simulator's path has
no heading: the drive measures the soil, the map's slopes come from the DEM). The
truth the map is scored on, and the truth raster ``true_rci_kpa.tif``, are the fine
field at the map cells' centres (point values, as the kriged map's). The drive's log,
with the measured wheel's ``x_m`` and ``y_m``, goes through ``terratrac estimate``'s
job (:func:`~terratrac.jobs.estimate_log`, the default settings: the soil changes
under the wheel, which the paper mode's interval does not allow for) and ``terratrac
soil-map``'s (:func:`~terratrac.soil_map.soil_map`: the correlation length fitted, the
estimator's default ``model_discrepancy`` an error shared by the drive's rows, each estimate
placed where the wheel was its slow filter's mean age before,
:func:`~terratrac.soil_map.estimate_lag_rows`);
``terratrac map``'s job (:func:`~terratrac.maps.mobility_map`) maps P(go) and GO/NO-GO on the
prior, the learned soil and the truth.

Scored over the cells by their distance to the driven path (:func:`score`): the
median |ln RCI error| on the path, the mean |error| within :data:`NEAR_M` against the
prior's, the 95 % interval's coverage within :data:`COVERAGE_M`, the largest
difference from the prior beyond the kriging's reach, the Brier score of P(go) within
:data:`BRIER_M` and the share of cells whose GO/NO-GO the learning corrected or made
wrong (:mod:`terratrac.reproduce.scoring`). Beside them, what paths and fields allow:
the same two figures for a map of exact estimates (:func:`exact_estimates`), and the
Brier reduction expected over the prior's fields for the learned map's own SD and for
the oracle, the exact estimates kriged with the truth's correlation length
(:func:`~terratrac.reproduce.scoring.expected_brier`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from terratrac.mobility.cells import log_normal_parameters
from terratrac.mobility.random_field import GridField, gaussian_field
from terratrac.mobility.soil_field import NEIGHBOURHOOD_RANGES, NOISE_FLOOR_LN, Z95, SoilPrior
from terratrac.reproduce.scoring import (
    brier_score,
    corrected_shares,
    expected_brier,
    reliability_bins,
)
from terratrac.results import Result

F64 = NDArray[np.float64]

CENTRE_LONLAT = (-84.265, 36.63)
"""Centre of the square (lon, lat) [deg]: ridges of 10-28 deg on the north-west of the sample."""

SIZE_CELLS = 200
"""Cells a side of the square."""

CELL_M = 5.0
"""Cell size [m] (the square is 1 km a side)."""

PRIOR = SoilPrior(250.0, 80.0)
"""The soil expected before the drive (log-normal, ln-SD 0.31), and the truth's distribution."""

RANGE_M = 30.0
"""Correlation length of the true field [m] (cone-index surveys: tens of metres)."""

FIELD_SEED = 11
"""Seed of the true field (``numpy.random.default_rng``)."""

TRUTH_STEP = 5
"""Cells of the true field a side of a map cell: 1 m cells under the 5 m grid (odd, so the
map cells' centres are fine cells' centres, whose values the map is scored on). The robot
reads the fine field bilinearly: against the Matérn field of :data:`RANGE_M`, the RMS
error of the interpolation is 0.4 % of the field's SD (0.0013 in ln RCI) between 1 m
centres and 4.3 % between 5 m ones; on 910 m transects of exact Matérn values read in
:data:`SEGMENT_M` segments (8 draws), the length fitted to the segments' values is longer
by 0.018 in ln l when they are interpolated between 1 m points, by 0.18 between 5 m ones
(the likelihood's SD of ln l is 0.03)."""

PATH_M: tuple[tuple[float, float], ...] = (
    (-330.0, -280.0),
    (-90.0, -40.0),
    (90.0, -150.0),
    (330.0, 120.0),
)
"""Vertices of the driven polyline, east and north of the square's centre [m]."""

SPEED_MPS = 1.8
"""Cruise speed of the drive [m/s] (reached over :data:`RAMP_S`)."""

RAMP_S = 3.0
"""Time of the drive's ramp from rest to :data:`SPEED_MPS` [s]."""

SEGMENT_M = 0.5
"""Length of the simulator's uniform terrain segments along the path [m]."""

MAP_SPEED_MPS = 1.0
"""Speed of the P(go) maps [m/s] (that of the go/no-go chart)."""

ON_PATH_M = 0.5 * CELL_M
"""Cells whose centre is within this of the driven path are on it [m]."""

NEAR_M = 20.0
"""Distance of the mean |error| reduction [m]."""

COVERAGE_M = 40.0
"""Distance of the interval coverage [m]."""

BRIER_M = 50.0
"""Distance of the Brier score and the corrected GO/NO-GO [m]."""

RELIABILITY_BINS = 10
"""Bins of P(go) of the reliability plot."""

ON_PATH_TARGET = 0.07
"""Target: on-path median |ln RCI error| at most this [-]."""

NEAR_TARGET = 0.40
"""Target: within :data:`NEAR_M` the mean |error| at least this much below the prior's."""

COVERAGE_TARGET: tuple[float, float] = (0.90, 0.99)
"""Target range of the 95 % interval's coverage within :data:`COVERAGE_M`."""

BRIER_TARGET = 0.30
"""Target: within :data:`BRIER_M` the Brier score at least this much below the prior's."""

FOLDER = "learned_soil"
"""The demo's folder in the reproduction's output folder (DEM, truth, logs, maps)."""

SCORES_FILE = "learned_soil.csv"
"""The demo's figures (one row a figure, with its target)."""

RELIABILITY_FILE = "learned_soil_reliability.csv"
"""The reliability bins of P(go) on the prior and the learned soil."""

FIGURE_FILE = "learned_soil.png"
"""Prior, learned and true soil side by side: RCI and GO/NO-GO."""

RELIABILITY_FIGURE = "learned_soil_reliability.png"
"""The reliability plot of P(go) on the prior and the learned soil."""


@dataclass(frozen=True)
class Polyline:
    """A path through vertices in metres, read by the distance along it.

    Attributes
    ----------
    x_m, y_m
        The vertices [m].
    """

    x_m: F64
    y_m: F64

    @property
    def along_m(self) -> F64:
        """Distance along the path at each vertex [m] (0 at the first)."""
        return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(self.x_m), np.diff(self.y_m)))])

    @property
    def length_m(self) -> float:
        """Length of the path [m]."""
        return float(self.along_m[-1])

    def at(self, s_m: F64) -> tuple[F64, F64]:
        """Positions at distances along the path [m] (clamped to its ends)."""
        s = np.clip(s_m, 0.0, self.length_m)
        along = self.along_m
        return np.interp(s, along, self.x_m), np.interp(s, along, self.y_m)

    def cut(self, s_m: float) -> Polyline:
        """Return the path from its start to the distance ``s_m`` along it [m]."""
        along = self.along_m
        keep = along < s_m
        x, y = self.at(np.array([s_m]))
        return Polyline(np.append(self.x_m[keep], x), np.append(self.y_m[keep], y))

    def distance_m(self, x_m: F64, y_m: F64) -> F64:
        """Distance of points to the path [m] (to the nearest of its segments)."""
        best = np.full(np.shape(x_m), np.inf)
        for k in range(self.x_m.size - 1):
            ax, ay = self.x_m[k], self.y_m[k]
            dx, dy = self.x_m[k + 1] - ax, self.y_m[k + 1] - ay
            t = np.clip(((x_m - ax) * dx + (y_m - ay) * dy) / max(dx * dx + dy * dy, 1e-300), 0, 1)
            best = np.minimum(best, np.hypot(x_m - ax - t * dx, y_m - ay - t * dy))
        return best


@dataclass(frozen=True, slots=True)
class LearnedSoilScores(Result):
    """The demo's figures (``learned_soil.csv`` has one row of each).

    Attributes
    ----------
    path_m
        Length driven [m]; ``rows`` rows of the log, ``valid_rows`` of them valid estimates,
        ``mismatch_rows`` flagged ``model_mismatch``.
    range_m, range_source
        The soil map's correlation length [m] and how it was found (the truth's is
        :data:`RANGE_M`).
    on_path_cells, on_path_median_error
        Cells on the path and their median |ln RCI error| of the learned map [-].
    near_cells, near_error_learned, near_error_prior, near_reduction
        Within :data:`NEAR_M`: cells, the mean |ln RCI error| of the learned map and of the
        prior [-], and ``1 - learned / prior``.
    coverage_cells, coverage
        Within :data:`COVERAGE_M`: cells and the share inside the learned 95 % interval.
    far_cells, far_max_difference
        Cells beyond the kriging's reach and the largest |difference| of the learned ln
        mean and ln-SD from the prior's there [-].
    brier_cells, brier_prior, brier_learned, brier_reduction
        Within :data:`BRIER_M`: cells, Brier scores of P(go) on the prior and the learned
        soil against the true GO/NO-GO, and ``1 - learned / prior``.
    corrected_share, made_wrong_share
        Within :data:`BRIER_M`: cells whose GO/NO-GO was wrong on the prior and is right on
        the learned soil, and those right on the prior and wrong on the learned soil.
    exact_near_reduction, exact_brier_reduction
        ``near_reduction`` and ``brier_reduction`` of the reference map learned from
        exact estimates on the same drive (:func:`exact_estimates`): what this path's
        geometry allows the two figures to reach, whatever the estimator.
    expected_brier_reduction
        ``brier_reduction`` that a calibrated map with the learned map's standard
        deviation of ln RCI expects over the fields the prior allows
        (:func:`~terratrac.reproduce.scoring.expected_brier`): what the map's own
        uncertainty promises, against which ``brier_reduction`` on one field is a draw.
    bound_brier_reduction
        The same expectation for the oracle: the exact estimates kriged with the
        truth's own correlation length (:data:`RANGE_M`), calibrated by construction
        (the truth is drawn from the prior with that covariance). What a perfect
        estimator can expect on this path, over the fields the prior allows.
    seconds
        Wall time of the demo [s].
    """

    path_m: float
    rows: int
    valid_rows: int
    mismatch_rows: int
    range_m: float
    range_source: str
    on_path_cells: int
    on_path_median_error: float
    near_cells: int
    near_error_learned: float
    near_error_prior: float
    near_reduction: float
    coverage_cells: int
    coverage: float
    far_cells: int
    far_max_difference: float
    brier_cells: int
    brier_prior: float
    brier_learned: float
    brier_reduction: float
    corrected_share: float
    made_wrong_share: float
    exact_near_reduction: float
    exact_brier_reduction: float
    expected_brier_reduction: float
    bound_brier_reduction: float
    seconds: float

    def checks(self) -> tuple[tuple[str, str, str, bool], ...]:
        """Each target: what, its target, the measured figure, and whether it is met."""
        lo, hi = COVERAGE_TARGET
        return (
            (
                "on-path median absolute ln RCI error",
                f"<= {ON_PATH_TARGET:g}",
                f"{self.on_path_median_error:.3f}",
                self.on_path_median_error <= ON_PATH_TARGET,
            ),
            (
                f"mean absolute ln RCI error within {NEAR_M:g} m, below the prior's",
                f">= {100 * NEAR_TARGET:g} %",
                f"{100 * self.near_reduction:.1f} % ({self.near_error_learned:.3f} against "
                f"{self.near_error_prior:.3f}; exact estimates "
                f"{100 * self.exact_near_reduction:.1f} %)",
                self.near_reduction >= NEAR_TARGET,
            ),
            (
                f"95 % interval coverage within {COVERAGE_M:g} m",
                f"{100 * lo:g}-{100 * hi:g} %",
                f"{100 * self.coverage:.1f} %",
                lo <= self.coverage <= hi,
            ),
            (
                "beyond the kriging's reach: the prior",
                "equal",
                f"largest difference {self.far_max_difference:.2g}",
                self.far_max_difference == 0.0,
            ),
            (
                f"Brier score of P(go) within {BRIER_M:g} m, below the prior's",
                f">= {100 * BRIER_TARGET:g} %",
                f"{100 * self.brier_reduction:.1f} % ({self.brier_learned:.3f} against "
                f"{self.brier_prior:.3f}; exact estimates "
                f"{100 * self.exact_brier_reduction:.1f} %; expected over the prior's "
                f"fields: {100 * self.expected_brier_reduction:.1f} % by the learned map's "
                f"own uncertainty, {100 * self.bound_brier_reduction:.1f} % for exact "
                "estimates with the truth's correlation length)",
                self.brier_reduction >= BRIER_TARGET,
            ),
        )

    def rows_for_csv(self) -> dict[str, list[str] | list[float]]:
        """Return the figures as ``learned_soil.csv``'s columns: figure, value, target, met.

        Every numeric figure but the wall time (the correlation length's source is in
        the report).
        """
        values = self.to_dict()
        numbers = {
            k: float(v) for k, v in values.items() if isinstance(v, int | float) and k != "seconds"
        }
        names = list(numbers)
        targets = {
            "on_path_median_error": self.checks()[0],
            "near_reduction": self.checks()[1],
            "coverage": self.checks()[2],
            "far_max_difference": self.checks()[3],
            "brier_reduction": self.checks()[4],
        }
        return {
            "figure": names,
            "value": [numbers[k] for k in names],
            "target": [targets[k][1] if k in targets else "" for k in names],
            "met": [str(targets[k][3]).lower() if k in targets else "" for k in names],
        }


@dataclass(frozen=True)
class LearnedSoil:
    """The demo's scores and what its figures draw.

    Attributes
    ----------
    scores
        The figures.
    path
        The driven path [m].
    extent
        ``(left, right, bottom, top)`` of the grid [m].
    grid
        The grid in words.
    rci_kpa
        ``"prior"``, ``"learned"``, ``"truth"`` -> RCI of each cell [kPa] (the prior's
        and the learned soil's median, ``exp`` of the ln mean).
    go
        The same keys -> GO (True) of each cell.
    reliability
        ``"prior"``, ``"learned"`` -> (mean P(go), share GO, count) per bin within
        :data:`BRIER_M`.
    files
        The files written.
    """

    scores: LearnedSoilScores
    path: Polyline
    extent: tuple[float, float, float, float]
    grid: str
    rci_kpa: dict[str, F64]
    go: dict[str, NDArray[np.bool_]]
    reliability: dict[str, tuple[F64, F64, NDArray[np.int64]]]
    files: tuple[Path, ...]


def true_field(
    shape: tuple[int, int],
    cell_m: float,
    x0_m: float = 0.0,
    y0_m: float = 0.0,
    *,
    seed: int = FIELD_SEED,
) -> GridField:
    """Return the true ln RCI [ln kPa] on fine cells under a grid: the field the robot drives.

    :data:`PRIOR`'s ln mean plus the seeded field on cells of ``cell_m / TRUTH_STEP``
    covering the grid, :data:`TRUTH_STEP` a side of each of its cells; the grid's cells
    are the fine field at their centres (``true_field(...).block_centres(TRUTH_STEP)``).

    Parameters
    ----------
    shape
        ``(rows, cols)`` of the grid.
    cell_m
        The grid's cell size [m].
    x0_m, y0_m
        The centre of the grid's cell ``(0, 0)`` (its north-west one) [m].
    seed
        Seed of the field (``numpy.random.default_rng``; the demo's is :data:`FIELD_SEED`).

    Returns
    -------
    GridField
        The fine field, ``TRUTH_STEP`` times the grid's rows and columns.
    """
    fine_m = cell_m / TRUTH_STEP
    rows, cols = shape
    rng = np.random.default_rng(seed)
    draw = gaussian_field(
        (TRUTH_STEP * rows, TRUTH_STEP * cols), (fine_m, fine_m), RANGE_M, PRIOR.ln_sd, rng
    )
    half = (TRUTH_STEP // 2) * fine_m
    return GridField(PRIOR.ln_mean + draw, x0_m - half, y0_m + half, fine_m, fine_m)


def _read(path: Path) -> NDArray[np.generic]:
    import rasterio

    with rasterio.open(path) as dataset:
        return np.asarray(dataset.read(1))


def _write_like(dem: Path, out: Path, values: F64, description: str) -> Path:
    """Write one float64 band on the DEM's grid (CRS, transform), atomically."""
    import rasterio

    from terratrac.io.atomic import atomic_path

    with rasterio.open(dem) as src:
        profile = src.profile | {"dtype": "float64", "nodata": math.nan}
    with atomic_path(out) as tmp, rasterio.open(tmp, "w", **profile) as dst:
        dst.write(values, 1)
        dst.set_band_unit(1, "kPa")
        dst.set_band_description(1, description)
    return out


def _drive(field: GridField, path: Polyline, folder: Path) -> tuple[Path, Polyline, int]:
    """Simulate the drive over the field and write its log with ``x_m``, ``y_m``.

    Returns the log, the path driven (to the measured wheel's last position) and its rows.
    """
    from terratrac.io.writer import open_writer
    from terratrac.simulation import load_scenario, simulate
    from terratrac.simulation.control import SpeedProfile
    from terratrac.terrain import TerrainProfile, TerrainSegment

    count = math.ceil(path.length_m / SEGMENT_M)
    starts = np.arange(count) * SEGMENT_M
    rci = np.exp(field.at(*path.at(starts + 0.5 * SEGMENT_M)))
    terrain = TerrainProfile(
        tuple(TerrainSegment(float(s), float(r)) for s, r in zip(starts, rci, strict=True)),
        name="learned soil",
    )
    scenario = load_scenario("sandy")
    front = scenario.robot.front_axle_m
    duration = 0.5 * RAMP_S + (path.length_m - front - 1.0) / SPEED_MPS
    scenario = replace(
        scenario,
        name="learned soil",
        terrain=terrain,
        speed_profile=SpeedProfile((0.0, RAMP_S), (0.0, SPEED_MPS)),
        duration_s=duration,
    )
    result = simulate(scenario)
    wheel_m = result.trajectory.position_m + front  # the measured (front) wheel's position
    x, y = path.at(wheel_m)
    cols = result.log_columns() | {"x_m": x, "y_m": y}
    log = folder / "drive.parquet"
    with open_writer(log, list(cols)) as writer:
        writer.write(cols)
    return log, path.cut(float(wheel_m[-1])), int(wheel_m.size)


EXACT_LN_SD = NOISE_FLOOR_LN
"""ln-SD of the exact estimates' intervals [-]: the soil map's floor (1 %)."""


def exact_estimates(estimates: Path, field: GridField, out: Path) -> Path:
    """Write a drive's estimates as exact: the true soil where the wheel was, tightly known.

    The reference the demo's two path-bound figures are read against: every row the
    estimator made valid keeps its position and gets the field's RCI there, with a 95 %
    interval of ln-SD :data:`EXACT_LN_SD`, unflagged; the other rows stay invalid. A
    soil map of these rows (no lag, no shared error) is what a perfect estimator on the
    same path would give, so that the learned map's near reduction and Brier score can
    be read against what this path's geometry allows.

    Parameters
    ----------
    estimates
        The drive's ``terratrac estimate`` output (with ``x_m``, ``y_m``).
    field
        The true ln RCI (:func:`true_field`).
    out
        The exact estimates' file (Parquet).

    Returns
    -------
    Path
        ``out``.
    """
    from terratrac.io.estimates import read_estimates
    from terratrac.io.writer import open_writer

    table = read_estimates(estimates)
    x, y = table.first, table.second
    valid = table.valid & np.isfinite(x) & np.isfinite(y)
    rci = np.full(x.size, np.nan)
    rci[valid] = np.exp(field.at(x[valid], y[valid]))
    half = math.exp(Z95 * EXACT_LN_SD)
    cols = {
        "x_m": x,
        "y_m": y,
        "rci_kpa": rci,
        "rci_kpa_lo": rci / half,
        "rci_kpa_hi": rci * half,
        "valid": valid,
        "model_mismatch": np.zeros(x.size, dtype=bool),
    }
    with open_writer(out, list(cols)) as writer:
        writer.write(cols)
    return out


def learned_soil(out_dir: Path, *, workers: int = 2, seed: int = FIELD_SEED) -> LearnedSoil:
    """Run the demo (module docstring) into ``out_dir`` and score it.

    Parameters
    ----------
    out_dir
        The reproduction's output folder: the tables and figures go there, the DEM,
        the truth, the drive's log and estimates and the maps into :data:`FOLDER`.
    workers
        Local threads of the soil map and the maps.
    seed
        Seed of the true field (:func:`true_field`; the reproduction's is
        :data:`FIELD_SEED`, other seeds are for studies of the demo's spread).

    Returns
    -------
    LearnedSoil
        The scores, what the figures draw and the files written (the figures are
        drawn by :func:`terratrac.plotting.learned_soil.plot_learned_soil`).
    """
    from terratrac.estimation import EstimatorConfig
    from terratrac.io.raster import raster_grid
    from terratrac.io.sample_dem import jacksboro_utm_dem
    from terratrac.jobs import estimate_log
    from terratrac.maps import MapRequest, Soil, mobility_map
    from terratrac.reproduce.tables import write_table
    from terratrac.simulation import load_scenario
    from terratrac.soil_map import SoilMapRequest, estimate_lag_rows, soil_map

    started = time.perf_counter()
    folder = Path(out_dir) / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    dem = jacksboro_utm_dem(folder / "dem.tif", CENTRE_LONLAT, SIZE_CELLS, CELL_M)
    grid = raster_grid(dem, what="DEM")
    xs, ys = grid.col_centres_x(), grid.row_centres_y()
    field = true_field((grid.height, grid.width), CELL_M, float(xs[0]), float(ys[0]), seed=seed)
    truth_ln = field.block_centres(TRUTH_STEP).values
    truth_tif = _write_like(dem, folder / "true_rci_kpa.tif", np.exp(truth_ln), "true RCI")
    cx, cy = 0.5 * (xs[0] + xs[-1]), 0.5 * (ys[0] + ys[-1])
    path = Polyline(np.array([cx + p[0] for p in PATH_M]), np.array([cy + p[1] for p in PATH_M]))
    log, driven, rows = _drive(field, path, folder)
    robot = load_scenario("sandy").robot
    estimates = folder / "estimates.parquet"
    config = EstimatorConfig()
    estimated = estimate_log(log, estimates, robot, config)
    learned_dir = folder / "learned"
    summary = soil_map(
        SoilMapRequest(
            estimates=(estimates,),
            dem=dem,
            out_dir=learned_dir,
            prior=PRIOR,
            lag_rows=estimate_lag_rows(config),
            workers=workers,
        )
    )
    exact_file = exact_estimates(estimates, field, folder / "exact_estimates.parquet")
    exact_dir, oracle_dir = folder / "exact", folder / "oracle"
    for out, range_m in ((exact_dir, None), (oracle_dir, RANGE_M)):  # fitted; the truth's
        soil_map(
            SoilMapRequest(
                estimates=(exact_file,),
                dem=dem,
                out_dir=out,
                prior=PRIOR,
                range_m=range_m,
                model_discrepancy=0.0,
                workers=workers,
            )
        )
    _, oracle_sd = log_normal_parameters(
        _read(oracle_dir / "rci_kpa.tif"), _read(oracle_dir / "rci_sd_kpa.tif")
    )
    soils = {
        "prior": Soil("constant", rci_kpa=PRIOR.rci_kpa, rci_sd_kpa=PRIOR.rci_sd_kpa),
        "learned": Soil(
            "raster", path=learned_dir / "rci_kpa.tif", sd_path=learned_dir / "rci_sd_kpa.tif"
        ),
        "exact": Soil(
            "raster", path=exact_dir / "rci_kpa.tif", sd_path=exact_dir / "rci_sd_kpa.tif"
        ),
        "truth": Soil("raster", path=truth_tif),
    }
    go: dict[str, NDArray[np.bool_]] = {}
    p_go: dict[str, F64] = {}
    for name, soil in soils.items():
        maps = folder / f"map_{name}"
        mobility_map(
            MapRequest(
                dem=dem,
                out_dir=maps,
                soil=soil,
                robot=robot,
                speed_mps=MAP_SPEED_MPS,
                workers=workers,
                chunk=256,
                previews=False,
                progress=False,
            )
        )
        go[name] = _read(maps / "go.tif") == 1
        if soil.has_spread:
            p_go[name] = _read(maps / "p_go.tif").astype(float)
    mu, sd = log_normal_parameters(
        _read(learned_dir / "rci_kpa.tif"), _read(learned_dir / "rci_sd_kpa.tif")
    )
    exact_mu, _ = log_normal_parameters(
        _read(exact_dir / "rci_kpa.tif"), _read(exact_dir / "rci_sd_kpa.tif")
    )
    gx, gy = np.meshgrid(xs, ys)
    distance = driven.distance_m(gx, gy)
    error = np.abs(mu - truth_ln)
    prior_error = np.abs(PRIOR.ln_mean - truth_ln)
    near = distance <= NEAR_M
    covered = distance <= COVERAGE_M
    far = distance > NEIGHBOURHOOD_RANGES * max(summary.ranges_m) + CELL_M
    scored = distance <= BRIER_M
    brier = {
        k: brier_score(p_go[k][scored], go["truth"][scored]) for k in ("prior", "learned", "exact")
    }
    prior_expected = float(np.sum(expected_brier(p_go["prior"][scored], PRIOR.ln_sd, PRIOR.ln_sd)))
    expected = {
        k: 1.0
        - float(np.sum(expected_brier(p_go["prior"][scored], v[scored], PRIOR.ln_sd)))
        / prior_expected
        for k, v in (("learned", sd), ("bound", oracle_sd))
    }
    corrected, made_wrong = corrected_shares(
        go["prior"][scored], go["learned"][scored], go["truth"][scored]
    )
    far_diff = np.maximum(np.abs(mu - PRIOR.ln_mean), np.abs(sd - PRIOR.ln_sd))[far]
    near_learned = float(np.mean(error[near]))
    near_prior = float(np.mean(prior_error[near]))
    near_exact = float(np.mean(np.abs(exact_mu - truth_ln)[near]))
    scores = LearnedSoilScores(
        path_m=driven.length_m,
        rows=rows,
        valid_rows=estimated.valid_samples,
        mismatch_rows=estimated.mismatch_samples,
        range_m=summary.range_m,
        range_source=summary.range_source,
        on_path_cells=int(np.sum(distance <= ON_PATH_M)),
        on_path_median_error=float(np.median(error[distance <= ON_PATH_M])),
        near_cells=int(near.sum()),
        near_error_learned=near_learned,
        near_error_prior=near_prior,
        near_reduction=1.0 - near_learned / near_prior,
        coverage_cells=int(covered.sum()),
        coverage=float(np.mean(error[covered] <= Z95 * sd[covered])),
        far_cells=int(far.sum()),
        far_max_difference=float(far_diff.max()) if far_diff.size else math.nan,
        brier_cells=int(scored.sum()),
        brier_prior=brier["prior"],
        brier_learned=brier["learned"],
        brier_reduction=1.0 - brier["learned"] / brier["prior"],
        corrected_share=corrected,
        made_wrong_share=made_wrong,
        exact_near_reduction=1.0 - near_exact / near_prior,
        exact_brier_reduction=1.0 - brier["exact"] / brier["prior"],
        expected_brier_reduction=expected["learned"],
        bound_brier_reduction=expected["bound"],
        seconds=time.perf_counter() - started,
    )
    reliability = {
        k: reliability_bins(p_go[k][scored], go["truth"][scored], RELIABILITY_BINS)
        for k in ("prior", "learned")
    }
    scores_path = Path(out_dir) / SCORES_FILE
    write_table(scores_path, scores.rows_for_csv())
    bins_path = Path(out_dir) / RELIABILITY_FILE
    edges = np.arange(RELIABILITY_BINS) / RELIABILITY_BINS
    write_table(
        bins_path,
        {
            "bin_lo": [float(e) for e in edges],
            "bin_hi": [float(e + 1.0 / RELIABILITY_BINS) for e in edges],
            **{
                f"{k}_{what}": [float(v) for v in values]
                for k, rel in reliability.items()
                for what, values in zip(("mean_p_go", "go_share", "cells"), rel, strict=True)
            },
        },
    )
    left, bottom, right, top = grid.bounds()
    return LearnedSoil(
        scores=scores,
        path=driven,
        extent=(left, right, bottom, top),
        grid=grid.describe(),
        rci_kpa={
            "prior": np.full_like(truth_ln, math.exp(PRIOR.ln_mean)),
            "learned": np.exp(mu),
            "truth": np.exp(truth_ln),
        },
        go=go,
        reliability=reliability,
        files=(scores_path, bins_path),
    )
