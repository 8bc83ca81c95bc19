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
    """Print the topics (name, type, count, rate), the wheels and the suggested ``--map`` flags."""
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
        print(f"suggested: terratrac estimate {args.bag} {flags} --out est.csv")
        types = {topic.name: topic.msgtype for topic in summary.topics}
        sinkage = summary.suggested_mapping.get("sinkage", "")
        if types.get(sinkage) == "sensor_msgs/msg/Range":
            print(
                f"note: {sinkage} is a sensor_msgs/Range, a distance to the ground: add "
                "--sinkage-offset-m M (its range over undisturbed ground) or "
                "--sinkage-offset-m learn (see terratrac estimate --help)"
            )
    return EXIT_OK
