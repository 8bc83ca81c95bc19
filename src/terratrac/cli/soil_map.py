"""``terratrac soil-map``: the soil's RCI over a DEM's grid, learned from a drive's estimates."""

from __future__ import annotations

import argparse
from pathlib import Path

from terratrac.cli._common import (
    EXIT_OK,
    Parser,
    Subparsers,
    add_command,
    field_number,
    integer,
    non_negative,
    positive,
    print_result,
)
from terratrac.cli._options import (
    add_progress_option,
    add_scheduler_option,
    add_workers_option,
    check_output_folder,
)

NAME = "soil-map"
SUMMARY = (
    "soil map learned from a drive: the RCI (mean and SD rasters on a DEM's grid) kriged in "
    "ln RCI from estimates with positions, about a log-normal prior"
)
EXAMPLE = (
    "terratrac soil-map est.csv --dem dem.tif --prior-rci-kpa 300 --prior-rci-sd-kpa 150 "
    "--out soil/\n"
    "  terratrac soil-map est.csv --dem dem.tif --prior-rci-kpa 300 --prior-rci-sd-kpa 150 "
    "--lag-rows 99 --out soil/\n"
    "  terratrac map dem.tif --rci-raster soil/rci_kpa.tif --rci-sd-raster soil/rci_sd_kpa.tif "
    "--out map/"
)
OUTPUTS = (
    "Outputs in --out: rci_kpa.tif and rci_sd_kpa.tif (the log-normal's mean and SD [kPa] on "
    "the DEM's grid, for terratrac map --rci-raster --rci-sd-raster) and soil_map.json."
)
"""The help's paragraph on what a soil map writes."""


def add_soil_options(parser: argparse.ArgumentParser, *, required: bool) -> None:
    """Add the soil's prior and kriging options (``soil-map``; ``node`` with ``--dem``).

    Parameters
    ----------
    parser
        The command's parser.
    required
        Whether the prior's two flags must be given (``node``: only with ``--dem``,
        which it checks).
    """
    from terratrac.mobility.soil_field import DEFAULT_RANGE_M, DEFAULT_STEP_M, MAX_FIT_POINTS

    needed = "" if required else " (needed with --dem; default: none)"
    parser.add_argument(
        "--prior-rci-kpa",
        type=positive,
        required=required,
        help="mean RCI expected where the drive did not go [kPa] (a log-normal prior)" + needed,
    )
    parser.add_argument(
        "--prior-rci-sd-kpa",
        type=positive,
        required=required,
        help="its standard deviation [kPa]: the spread of the soil far from the drive" + needed,
    )
    parser.add_argument(
        "--range-m",
        type=positive,
        help="correlation length of ln RCI [m] (Matern 3/2), used alone; default: fitted to "
        "the estimates by marginal likelihood, with its uncertainty (up to three lengths mixed), "
        f"or {DEFAULT_RANGE_M:g} m when they do not identify it",
    )
    parser.add_argument(
        "--step-m",
        type=positive,
        default=DEFAULT_STEP_M,
        help="thinning: consecutive estimates averaged over this length of path [m] (widened "
        f"to keep at most {MAX_FIT_POINTS} points)",
    )


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``soil-map`` command (defaults: :class:`~terratrac.soil_map.SoilMapRequest`'s)."""
    from terratrac.mobility.soil_field import MODEL_DISCREPANCY_LN
    from terratrac.soil_map import DEFAULT_SOIL_CHUNK

    parser = add_command(subparsers, NAME, SUMMARY, EXAMPLE, run, OUTPUTS)
    parser.add_argument(
        "estimates",
        type=Path,
        nargs="+",
        metavar="ESTIMATES",
        help="outputs of terratrac estimate (CSV or Parquet) with x_m, y_m or lat_deg, lon_deg",
    )
    parser.add_argument(
        "--dem",
        type=Path,
        required=True,
        metavar="DEM.tif",
        help="the grid of the map (with a CRS)",
    )
    parser.add_argument(
        "--out", type=Path, required=True, metavar="DIR", help="output folder (created)"
    )
    add_soil_options(parser, required=True)
    parser.add_argument(
        "--model-discrepancy",
        type=field_number("terratrac.estimation.settings:EstimatorConfig", "model_discrepancy"),
        default=MODEL_DISCREPANCY_LN,
        metavar="LN_SD",
        help="the model_discrepancy terratrac estimate ran with (its default here): the part "
        "of every interval's ln-SD that all the rows of an estimate file share, kriged as one "
        "error of that drive; 0: every row's error its own",
    )
    parser.add_argument(
        "--lag-rows",
        type=non_negative,
        default=0.0,
        metavar="ROWS",
        help="rows by which an estimate lags the soil under the wheel, for estimates of every "
        "sample of a log: the mean age lambda / (1 - lambda) of terratrac estimate's slow "
        "filter (99 at its default slow_forgetting 0.99); each estimate is placed where the "
        "wheel was that many rows earlier; 0: at its own row",
    )
    parser.add_argument(
        "--crs",
        metavar="CRS",
        help="CRS of the x_m, y_m columns (EPSG:32633, a WKT, a PROJ string; default: the DEM's)",
    )
    parser.add_argument(
        "--chunk",
        type=integer(16),
        default=DEFAULT_SOIL_CHUNK,
        help="block size of the kriging [cells], at least 16",
    )
    add_scheduler_option(parser, "threads")
    add_workers_option(parser, "threads")
    add_progress_option(parser, "the blocks")


def run(args: argparse.Namespace) -> int:
    """Check the inputs, learn the soil map into ``--out`` and print its summary."""
    from terratrac.mobility.soil_field import SoilPrior
    from terratrac.soil_map import SoilMapRequest, soil_map

    out: Path = args.out
    check_output_folder(out)
    request = SoilMapRequest(
        estimates=tuple(args.estimates),
        dem=args.dem,
        out_dir=out,
        prior=SoilPrior(args.prior_rci_kpa, args.prior_rci_sd_kpa),
        range_m=args.range_m,
        step_m=args.step_m,
        model_discrepancy=args.model_discrepancy,
        lag_rows=args.lag_rows,
        crs=args.crs,
        chunk=args.chunk,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=args.progress,
    )
    print_result(soil_map(request).summary(), args.json)
    return EXIT_OK
