"""``terratrac traverse``: go/no-go of a steady climb (paper eq. 2, 5, 10-13, 17)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from terratrac.cli._common import (
    EXIT_OK,
    Parser,
    Subparsers,
    add_command,
    any_finite,
    non_negative,
    parameter_default,
    positive,
    print_result,
)
from terratrac.cli._options import Flag, FlagTable, add_robot_options, robot_from_args
from terratrac.errors import InputError

NAME = "traverse"
SUMMARY = "go/no-go on a slope: margin, steepest slope, acceleration, braking, best payload"
EXAMPLE = (
    "terratrac traverse --terrain sandy --slope-deg 15 --payload-kg 100 --json\n"
    "  terratrac traverse --from-log est.csv --slope-deg 12 --json"
)

CLIMB_FLAGS = FlagTable(
    (
        Flag("--slope-deg", "slope_deg", any_finite, "slope [deg], + uphill"),
        Flag("--payload-kg", "payload_kg", non_negative, "payload at the centre of gravity [kg]"),
        Flag(
            "--speed-mps",
            "speed_mps",
            non_negative,
            "steady climb speed, for the drag of eq. 11 [m/s]",
        ),
    )
)
"""The climb: flag, :func:`~terratrac.traversability.traverse` parameter, type, help."""


def _terrain(names: tuple[str, ...]) -> Callable[[str], float | str]:
    """Return the argparse type of ``--terrain``: a uniform terrain preset, or an RCI [kPa]."""

    def parse(text: str) -> float | str:
        if text in names:
            return text
        try:
            return positive(text)
        except argparse.ArgumentTypeError:
            known = ", ".join(names)
            raise argparse.ArgumentTypeError(
                f"not a terrain preset ({known}) or an RCI [kPa] > 0: '{text}'"
            ) from None

    return parse


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``traverse`` command (defaults: :func:`~terratrac.traversability.traverse`'s)."""
    from terratrac.simulation.comparison import VALIDATION_TEST
    from terratrac.traversability import UNIFORM_TERRAINS, traverse

    parser = add_command(subparsers, NAME, SUMMARY, EXAMPLE, run)
    parser.add_argument(
        "--terrain",
        type=_terrain(UNIFORM_TERRAINS),
        metavar="|".join([*UNIFORM_TERRAINS, "RCI_KPA"]),
        help="terrain preset or a rating cone index [kPa] (default: from --from-log)",
    )
    parser.add_argument(
        "--from-log",
        type=Path,
        metavar="EST.csv",
        help="take the terrain (RCI and its interval) from the last valid row of an estimate "
        "(default: none; give --terrain)",
    )
    slope, payload, speed = CLIMB_FLAGS.flags
    parser.add_argument(slope.flag, type=slope.parse, required=True, help=slope.help)
    parser.add_argument(
        payload.flag,
        type=payload.parse,
        default=parameter_default(traverse, payload.field, float),
        help=payload.help,
    )
    parser.add_argument(
        speed.flag,
        type=speed.parse,
        default=parameter_default(traverse, speed.field, float),
        help=f"{speed.help}; 0: no drag (the go/no-go chart of reproduce climbs at "
        f"{VALIDATION_TEST.speed_mps:g} m/s)",
    )
    add_robot_options(parser)


def run(args: argparse.Namespace) -> int:
    """Print go/no-go, the margin and the limits; with ``--from-log`` also P(go)."""
    from terratrac.jobs import last_valid_terrain
    from terratrac.traversability import UNIFORM_TERRAINS, traverse

    robot = robot_from_args(args)
    interval: tuple[float, float] | None = None
    terrain: float | str
    if args.from_log is not None:
        if args.terrain is not None:
            raise InputError("give either --terrain or --from-log, not both")
        rci_kpa, lo_kpa, hi_kpa = last_valid_terrain(args.from_log)
        terrain, interval = rci_kpa, (lo_kpa, hi_kpa)
    elif args.terrain is None:
        choices = "|".join([*UNIFORM_TERRAINS, "RCI_KPA"])
        raise InputError(f"give --terrain {choices} or --from-log EST.csv")
    else:
        terrain = args.terrain
    try:
        result = traverse(
            robot,
            terrain,
            args.slope_deg,
            args.payload_kg,
            speed_mps=args.speed_mps,
            rci_interval_kpa=interval,
        )
    except InputError as exc:
        raise CLIMB_FLAGS.error(exc, args) from None
    out = result.summary()
    out["rci_kpa"] = result.rci_kpa
    if interval is not None:
        out["rci_kpa_lo"], out["rci_kpa_hi"] = interval
    print_result(out, args.json)
    return EXIT_OK
