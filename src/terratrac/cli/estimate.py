"""``terratrac estimate``: per-sample traction estimates along a drive log (paper section III)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Literal

from terratrac.cli._common import (
    EXIT_OK,
    Parser,
    Subparsers,
    add_command,
    number,
    print_result,
)
from terratrac.cli._options import (
    add_estimator_options,
    add_odom_origin_option,
    add_progress_option,
    add_robot_options,
    add_topic_options,
    check_table_path,
    estimator_config_from_args,
    mounting_from_args,
    robot_from_args,
    table_path,
    topic_map_from_args,
)
from terratrac.errors import InputError, NoInformativeSamplesError

NAME = "estimate"
SUMMARY = "per-sample traction estimates along a drive log (CSV, Parquet, ROS 2 bag)"
EXAMPLE = (
    "terratrac estimate run.csv --out est.csv --json\n"
    "  terratrac estimate run_bag/ --map body_speed=/odom "
    "--map wheel_speed=/joint_states:front_left_wheel --map sinkage=/laser "
    "--sinkage-offset-m 0.35 --out est.parquet\n"
    "  terratrac estimate rear_wheel.csv --passes 2 --zero-slip-sinkage-sd-m 0.0001 --json\n"
    "  terratrac estimate run.csv --paper-mode --json\n"
    "  terratrac estimate four_wheels.csv --out est.csv --json   # wheel_torque_nm_fl, ... \n"
    "  terratrac estimate run_bag/ --map body_speed=/odom "
    "--map wheels=/joint_states:fl_joint,fr_joint,rl_joint,rr_joint --out est.parquet\n"
    "  terratrac estimate run_bag/ --map body_speed=/odom --map imu=/imu "
    "--map wheels=/joint_states:fl,fr,rl,rr --map sinkage=/laser@fl --sinkage-offset-m 0.35 "
    "--out est.csv   # one laser on the front-left wheel, the IMU carried through\n"
    "  terratrac estimate cut_short.csv --drop-incomplete-last-row --out est.csv\n"
    "  terratrac estimate run_bag/ --map body_speed=/odom --map wheels=/joint_states:fl,fr,rl,rr "
    "--odom-origin 500000,4100000,90 --out est.csv   # x_m, y_m from /odom's pose, x axis north\n"
    "  terratrac estimate run_bag/ --map body_speed=/odom --map wheels=/joint_states:fl,fr,rl,rr "
    "--map gps=/fix --out est.csv   # lat_deg, lon_deg from a sensor_msgs/NavSatFix"
)

_OFFSET_M = number("a finite number", lambda _value: True)


def _sinkage_offset(text: str) -> float | Literal["learn"]:
    """``--sinkage-offset-m``: metres, or ``learn``."""
    if text.strip().lower() == "learn":
        return "learn"
    return _OFFSET_M(text)


def _window(text: str) -> tuple[float, float]:
    """``--sinkage-offset-window-s T0,T1``: a time window [s] with T0 <= T1."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expects T0,T1 (seconds), got '{text}'")
    t0, t1 = (_OFFSET_M(part) for part in parts)
    if t1 < t0:
        raise argparse.ArgumentTypeError(f"T1 must not be before T0, got '{text}'")
    return t0, t1


FINAL_TEXT_KEYS: tuple[str, ...] = (
    "time_s",
    "rci_kpa",
    "mobility_number",
    "mu_peak",
    "slip_peak",
    "max_traction_kn",
)
"""Columns of the final estimate that the text output shows (``--json`` shows all)."""


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``estimate`` command."""
    parser = add_command(subparsers, NAME, SUMMARY, EXAMPLE, run)
    parser.add_argument("log", type=Path, help="drive log: .csv, .parquet, or a ROS 2 bag")
    parser.add_argument(
        "--out", type=table_path, help="estimates file (.csv or .parquet; default: none written)"
    )
    parser.add_argument(
        "--drop-incomplete-last-row",
        action="store_true",
        help="a CSV log whose last line is cut short (fewer values than the header: the "
        "logger lost power while writing it): drop that line, with a warning on stderr, and "
        "estimate the complete rows; a cut line elsewhere is still refused",
    )
    add_progress_option(parser)
    add_estimator_options(parser)
    add_topic_options(parser)
    group = parser.add_argument_group(
        "sensor_msgs/Range sinkage (a distance to the ground: sinkage = offset - range)"
    )
    group.add_argument(
        "--sinkage-offset-m",
        type=_sinkage_offset,
        metavar="M|learn",
        help="range over undisturbed ground [m], or 'learn': the median range at standstill "
        "(|v| < 0.01 m/s, |omega| < 0.03 rad/s) or in --sinkage-offset-window-s "
        "(default: the range is read as the sinkage, with a warning)",
    )
    group.add_argument(
        "--sinkage-offset-window-s",
        type=_window,
        metavar="T0,T1",
        help="learn the offset from the samples with T0 <= time_s <= T1 (the robot stands "
        "or rolls on firm ground there) instead of those at standstill "
        "(default: none, the standstill samples)",
    )
    add_odom_origin_option(parser)
    add_robot_options(parser)


def run(args: argparse.Namespace) -> int:
    """Estimate along the log; exit 1 if no sample gave a valid estimate."""
    from terratrac.jobs import estimate_log, no_estimate_message

    robot = robot_from_args(args)
    config = estimator_config_from_args(args)
    if args.out is not None:
        check_table_path(args.out, "estimates file")
        if args.out.resolve() == args.log.resolve():
            raise InputError("would overwrite the input log", source=str(args.out))
    result = estimate_log(
        args.log,
        args.out,
        robot,
        config,
        topics=topic_map_from_args(args),
        mounting=mounting_from_args(args),
        sinkage_offset_m=args.sinkage_offset_m,
        sinkage_offset_window_s=args.sinkage_offset_window_s,
        progress=args.progress,
        drop_incomplete_last_row=args.drop_incomplete_last_row,
        odom_origin=args.odom_origin,
    )
    for warning in result.warnings:
        print(f"terratrac: warning: {warning}", file=sys.stderr)
    summary = result.to_dict()
    if args.json:
        print_result(summary, True)
    else:
        summary.pop("final")
        print_result(summary, False)
        if result.final is not None:
            print_result({"final": {k: result.final[k] for k in FINAL_TEXT_KEYS}}, False)
    if result.valid_samples == 0:
        raise NoInformativeSamplesError(no_estimate_message(result, str(args.log)))
    return EXIT_OK
