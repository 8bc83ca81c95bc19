"""``terratrac inspect``: the topics of a ROS 2 bag, and a suggested topic map for ``estimate``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from terratrac.cli._common import EXIT_OK, Parser, Subparsers, add_command, print_result

NAME = "inspect"
SUMMARY = "list the topics of a ROS 2 bag and suggest a mapping"
EXAMPLE = "terratrac inspect run_bag/"


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``inspect`` command."""
    parser = add_command(subparsers, NAME, SUMMARY, EXAMPLE, run)
    parser.add_argument("bag", type=Path, help="ROS 2 bag directory or .db3/.mcap file")


def run(args: argparse.Namespace) -> int:
    """Print the topics (name, type, count, rate), the wheels and the suggested ``--map`` flags.

    A ``sensor_msgs/NavSatFix`` adds ``--map gps=TOPIC`` to the suggested command; a
    ``nav_msgs/Odometry`` a note on ``--map position=TOPIC --odom-origin``, whose origin
    the bag cannot tell.
    """
    from terratrac.io import inspect_bag

    summary = inspect_bag(args.bag)
    if args.json:
        print_result(summary.to_dict(), True)
        return EXIT_OK
    print(f"bag: {args.bag}")
    for topic in summary.topics:
        rate = f"{topic.rate_hz:.1f} Hz" if math.isfinite(topic.rate_hz) else "-"
        print(f"  {topic.name:<30} {topic.msgtype:<32} {topic.count:>8} msgs  {rate}")
    for topic in summary.topics:
        if topic.wheels is None:
            continue
        n = len(topic.wheels.partition(":")[2].split(","))
        if topic.efforts:
            says = "with efforts: speed and torque of each wheel"
        else:
            says = "no efforts: wheel speeds only, each wheel then needs a sinkage topic"
        print(f"wheels: {topic.name} carries {n} wheels ({says}): --map wheels={topic.wheels}")
    if summary.suggested_mapping:
        flags = " ".join(f"--map {k}={v}" for k, v in summary.suggested_mapping.items())
        ranges = summary.range_sinkage_topics
        offset = summary.suggested_sinkage_offset_m
        if ranges:
            flags += f" --sinkage-offset-m {'M' if offset is None else f'{offset:g}'}"
        if gps := summary.suggested_positions.get("gps"):
            flags += f" --map gps={gps}"
        print(f"suggested: terratrac estimate {args.bag} {flags} --out est.csv")
        if ranges:
            print(_range_note(ranges, offset))
        if odometry := summary.suggested_positions.get("position"):
            print(_odometry_note(odometry))
    return EXIT_OK


def _odometry_note(topic: str) -> str:
    """Say how an odometry's pose places the log on a map (its origin is not in the bag)."""
    return (
        f"note: {topic} is a nav_msgs/Odometry: its pose places the log on a map (for "
        f"terratrac soil-map) with --map position={topic} --odom-origin E,N,HEADING_DEG, the "
        "odometry frame's origin at easting E, northing N [m] of the map's CRS and its x axis "
        "HEADING_DEG counter-clockwise from east, which the bag cannot tell"
    )


def _range_note(ranges: tuple[str, ...], offset_m: float | None) -> str:
    """Say why the suggested command has ``--sinkage-offset-m`` and where its value comes from."""
    what = (
        f"{ranges[0]} is a sensor_msgs/Range, a distance to the ground"
        if len(ranges) == 1
        else f"{', '.join(ranges)} are sensor_msgs/Range, distances to the ground"
    )
    if offset_m is None:
        where = (
            "replace M by the range over undisturbed ground [m] (the bag does not start "
            "with the robot at rest)"
        )
    else:
        where = (
            f"{offset_m:g} m is the first range, with the robot at rest; check it against "
            "the sensor's height over undisturbed ground"
        )
    return (
        f"note: {what}: {where}, or give --sinkage-offset-m learn (see terratrac estimate --help)"
    )
