"""``terratrac node``: the live estimator on ROS 2 (``~/estimate``, ``~/wheel_torque_limit``).

With ``--dem`` and the soil's prior it also publishes ``~/costmap`` and ``~/soil_map``
(:mod:`terratrac.ros.costmap`), learning the soil as ``terratrac soil-map`` does.

Every flag is also a ROS parameter of the node, named as the flag's
attribute (``--slip-noise`` -> ``slip_noise``, ``--robot`` -> ``robot``,
``--torque.block-s`` -> ``torque.block_s``) and ``map.<input>`` for
``--map <input>=...``, so that ``--ros-args -p
slip_noise:=0.01`` and ``--ros-args --params-file node.yaml`` work and ``ros2
param get /terratrac slip_noise`` reads the value in use. A ROS parameter
overrides the flag of the same name.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from terratrac.cli._common import (
    EXIT_OK,
    Parser,
    Subparsers,
    add_command,
    integer,
    number,
    positive,
    preset_or_file,
    print_result,
)
from terratrac.cli._options import (
    ESTIMATOR_FLAGS,
    MOUNTING_FLAGS,
    ROBOT_FLAGS,
    add_estimator_options,
    add_odom_origin_option,
    add_robot_options,
    add_topic_options,
    estimator_config_from_args,
    mounting_from_args,
    odom_origin,
    robot_from_args,
    topic_map_from_args,
)
from terratrac.cli.soil_map import add_soil_options
from terratrac.errors import ConfigError, InputError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from terratrac.estimation.settings import EstimatorConfig
    from terratrac.ros.costmap import CostmapSettings
    from terratrac.ros.node import NodeSettings

NAME = "node"
SUMMARY = (
    "live estimator on ROS 2: publishes ~/estimate and ~/wheel_torque_limit per sample "
    "(with --dem also ~/costmap and ~/soil_map)"
)
EXAMPLE = (
    "terratrac node --map sinkage=/sinkage_laser --map load=/wheel_load "
    "--map body_speed=/ground_speed --map wheel_speed=/joint_states:front_left_wheel "
    "--sinkage-offset-m 0.35\n"
    "  terratrac node --map body_speed=/odom --map wheels=/joint_states:fl,fr,rl,rr "
    "--robot default --ros-args --params-file node.yaml\n"
    "  terratrac node --map body_speed=/odom --map wheels=/joint_states:fl,fr,rl,rr "
    "--map gps=/fix --odom-origin 500000,4100000,90   # positions in the soil's status\n"
    "  terratrac node --map body_speed=/odom --map wheels=/joint_states:fl,fr,rl,rr "
    "--dem dem.tif --prior-rci-kpa 300 --prior-rci-sd-kpa 150 --pose-topic /amcl_pose"
)

INPUT_QOS = ("auto", "sensor", "replay")
"""The inputs' QoS: per topic, or :func:`~terratrac.ros.graph.sensor_qos`, ``replay_qos``."""

_SWITCHES = ("fixed_noise", "paper_mode", "use_receive_time")
"""Flags without a value (``store_true``): boolean ROS parameters."""


def _node_flags() -> dict[str, Callable[[str], object]]:
    """Parameter name -> the flag's parser, for every flag with a value."""
    from terratrac.robot import preset_names

    flags: dict[str, Callable[[str], object]] = {
        f.dest: f.parse for f in (*ESTIMATOR_FLAGS.flags, *MOUNTING_FLAGS.flags, *ROBOT_FLAGS.flags)
    }
    flags["robot"] = preset_or_file("robot", preset_names())
    flags["tire"] = str
    flags["topics"] = Path
    flags["max_gap_s"] = _GAP_S
    flags["sinkage_offset_m"] = _OFFSET_M
    flags["input_qos"] = _input_qos
    flags["odom_origin"] = odom_origin
    flags.update(dem=Path, pose_topic=str, costmap_frame=str, costmap_cells=integer(1))
    flags["soil_lattice"] = integer(1)
    flags.update(dict.fromkeys(_COSTMAP_NUMBERS, positive))
    flags["probe_after_m"] = _GAP_S
    return flags


_COSTMAP_NUMBERS = (
    "prior_rci_kpa",
    "prior_rci_sd_kpa",
    "range_m",
    "step_m",
    "costmap_resolution",
    "costmap_rate_hz",
)
_COSTMAP_PARAMETERS = frozenset(
    {"dem", "pose_topic", "costmap_frame", "costmap_cells", "soil_lattice", *_COSTMAP_NUMBERS}
)
"""The costmap's parameters: declared on the node only with a DEM (``--dem`` or ``dem:=``)."""


def _input_qos(text: str) -> str:
    if text not in INPUT_QOS:
        raise argparse.ArgumentTypeError(f"must be one of {', '.join(INPUT_QOS)}, got '{text}'")
    return text


_GAP_S = number("a positive number", lambda value: value > 0)
_OFFSET_M = number("a finite number", lambda _value: True)


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``node`` command."""
    from terratrac.io.bag_align import DEFAULT_MAX_GAP_S
    from terratrac.ros.node import PROBE_AFTER_M

    parser = add_command(subparsers, NAME, SUMMARY, EXAMPLE, run)
    add_topic_options(parser, live=True)
    group = parser.add_argument_group("live alignment (as terratrac estimate aligns a bag)")
    group.add_argument(
        "--max-gap-s",
        type=_GAP_S,
        default=DEFAULT_MAX_GAP_S,
        help="longest gap [s] in a stream across which it is interpolated",
    )
    group.add_argument(
        "--sinkage-offset-m",
        type=_OFFSET_M,
        metavar="M",
        help="sensor_msgs/Range sinkage: range over undisturbed ground [m], sinkage = M - range "
        "(default: the range is read as the sinkage)",
    )
    group.add_argument(
        "--use-receive-time",
        action="store_true",
        help="stamp every message with its receive time, ignoring header stamps",
    )
    group.add_argument(
        "--input-qos",
        choices=INPUT_QOS,
        default="auto",
        help="inputs' QoS: sensor (best effort, depth 10: a live robot), replay (reliable, "
        "keep all: nothing lost from terratrac replay, even at --rate 0), or auto: replay on "
        "topics whose publishers are all reliable, sensor on the others",
    )
    group.add_argument(
        "--max-samples",
        type=integer(1),
        help="stop after this many samples (default: run until SIGINT or SIGTERM)",
    )
    group.add_argument(
        "--stats",
        type=Path,
        help="write the per-sample processing times (median, p99) there as JSON on exit "
        "(default: none written)",
    )
    group.add_argument(
        "--probe-after-m",
        type=_GAP_S,
        default=PROBE_AFTER_M,
        metavar="M",
        help="with an imu and the wheels' torques in the map: the soil's status says "
        "probe_due once the robot has driven this far [m] since the net-traction route last "
        "observed the peak (distance_since_peak_m, from the body speed)",
    )
    add_odom_origin_option(parser)
    _add_costmap_options(parser)
    add_estimator_options(parser)
    add_robot_options(parser)
    parser.add_argument(
        "--ros-args",
        nargs=argparse.REMAINDER,
        default=None,
        help="the rest goes to ROS (-p name:=value, --params-file FILE.yaml, -r remaps; "
        "default: none)",
    )


def _add_costmap_options(parser: Parser) -> None:
    """Add ``--dem``, the soil's options and the costmap's window (:mod:`terratrac.ros.costmap`)."""
    group = parser.add_argument_group(
        "costmap and soil map (with --dem: ~/costmap, ~/soil_map around the robot)"
    )
    group.add_argument(
        "--dem",
        type=Path,
        metavar="DEM.tif",
        help="DEM in a projected CRS, whose x east and y north are the map frame's "
        "(default: no costmap)",
    )
    group.add_argument(
        "--pose-topic",
        metavar="TOPIC",
        help="the robot's position in the map frame: nav_msgs/Odometry, geometry_msgs/"
        "PoseStamped or PoseWithCovarianceStamped (needed with --dem; default: none)",
    )
    group.add_argument(
        "--costmap-frame", default="map", help="frame_id of ~/costmap (nav2's global frame)"
    )
    group.add_argument(
        "--costmap-cells", type=integer(1), default=200, help="window size [cells] a side"
    )
    group.add_argument(
        "--costmap-resolution",
        type=positive,
        help="cell size [DEM CRS units] (default: the DEM's cell size)",
    )
    group.add_argument(
        "--costmap-rate-hz", type=positive, default=1.0, help="publication rate [Hz]"
    )
    group.add_argument(
        "--soil-lattice",
        type=integer(1),
        metavar="K",
        help="krige every K-th cell of the window and interpolate the others, in ln RCI "
        "(faster by about K^2; 1: every cell, as terratrac soil-map; default: nodes at "
        "most 0.4 correlation lengths apart)",
    )
    add_soil_options(parser, required=False)


def _costmap_settings(args: argparse.Namespace, config: EstimatorConfig) -> CostmapSettings | None:
    """Return the costmap's settings of the flags, or None without ``--dem``.

    The soil map's shared error and lag are the node's estimator's (its
    ``model_discrepancy`` and :func:`~terratrac.soil_map.estimate_lag_rows`: the node
    notes every estimate row, as ``soil-map`` reads a log's).

    Raises
    ------
    InputError
        ``--dem`` without the prior or the pose topic; a DEM the costmap cannot use.
    """
    from terratrac.mobility.soil_field import SoilPrior
    from terratrac.ros.costmap import CostmapSettings, check_dem
    from terratrac.soil_map import estimate_lag_rows

    if args.dem is None:
        return None
    missing = [
        flag
        for flag, value in (
            ("--prior-rci-kpa", args.prior_rci_kpa),
            ("--prior-rci-sd-kpa", args.prior_rci_sd_kpa),
            ("--pose-topic", args.pose_topic),
        )
        if value is None
    ]
    if missing:
        raise InputError(
            f"--dem needs {' and '.join(missing)} too (the costmap's soil prior "
            "and the robot's position)"
        )
    check_dem(args.dem)
    return CostmapSettings(
        dem=args.dem,
        prior=SoilPrior(args.prior_rci_kpa, args.prior_rci_sd_kpa),
        pose_topic=args.pose_topic,
        range_m=args.range_m,
        step_m=args.step_m,
        frame_id=args.costmap_frame,
        cells=args.costmap_cells,
        resolution=args.costmap_resolution,
        rate_hz=args.costmap_rate_hz,
        soil_lattice=args.soil_lattice,
        model_discrepancy=config.model_discrepancy,
        lag_rows=estimate_lag_rows(config),
    )


def apply_parameters(args: argparse.Namespace, parameters: Mapping[str, object]) -> None:
    """Set the flags' attributes of ``args`` from ROS parameters (a parameter wins).

    Parameters
    ----------
    args
        The parsed flags (changed in place).
    parameters
        ROS parameter name -> value (``{"slip_noise": 0.01, "map.sinkage": "/s"}``).

    Raises
    ------
    ConfigError
        Keyed by the parameter: an unknown name (with the nearest one) or a
        value its flag refuses.
    """
    from terratrac.config import did_you_mean

    flags = _node_flags()
    known = [*flags, *_SWITCHES, "map.<input>"]
    mapping: dict[str, str] = {}
    for item in args.map:
        key, _, topic = item.partition("=")
        mapping[key.strip()] = topic.strip()
    for name, value in parameters.items():
        if name.startswith("map."):
            mapping[name.removeprefix("map.")] = str(value)
        elif name in _SWITCHES:
            if not isinstance(value, bool):
                raise ConfigError(f"must be true or false, got {value!r}", key=name)
            setattr(args, name, value)
        elif name in flags:
            try:
                setattr(args, name, flags[name](str(value)))
            except (argparse.ArgumentTypeError, ValueError) as err:
                raise ConfigError(str(err), key=name) from None
        else:
            raise ConfigError(
                f"unknown parameter{did_you_mean(name, known)}; the parameters are the "
                "flags' names (terratrac node --help) and map.<input>",
                key=name,
            )
    args.map = [f"{key}={topic}" for key, topic in mapping.items()]


def parameters_of(args: argparse.Namespace, topic_map: Mapping[str, str]) -> dict[str, object]:
    """Return the effective settings as ROS parameters (declared on the node for ``ros2 param``)."""
    out: dict[str, object] = {}
    for name in (*_node_flags(), *_SWITCHES):
        if name in _COSTMAP_PARAMETERS and getattr(args, "dem", None) is None:
            continue
        value = getattr(args, name, None)
        if isinstance(value, Path) or (name == "odom_origin" and value is not None):
            value = str(value)
        if value is not None:
            out[name] = value
    out.update({f"map.{key}": topic for key, topic in topic_map.items()})
    return out


def node_settings(args: argparse.Namespace) -> NodeSettings:
    """Return the :class:`~terratrac.ros.node.NodeSettings` of the flags.

    Raises
    ------
    InputError
        No topic map; a bad map, robot or estimator setting (naming the flag); an
        odometry origin without an odometry in the map.
    """
    from terratrac.io.bag_positions import place_odometry
    from terratrac.io.bag_topics import load_topic_map, parse_topic_map
    from terratrac.ros.node import NodeSettings

    topics = topic_map_from_args(args)
    if topics is None:
        raise InputError(
            "a live node needs a topic map: --map INPUT=TOPIC[:JOINT] ... or --topics FILE.toml "
            "(terratrac inspect BAG suggests one from a recording)"
        )
    mapping = load_topic_map(topics) if isinstance(topics, Path) else dict(topics)
    place_odometry(parse_topic_map(mapping, "--map"), None, args.odom_origin, "--map")
    config = estimator_config_from_args(args)
    return NodeSettings(
        robot=robot_from_args(args),
        config=config,
        topic_map=mapping,
        mounting=mounting_from_args(args),
        max_gap_s=args.max_gap_s,
        sinkage_offset_m=args.sinkage_offset_m,
        use_receive_time=args.use_receive_time,
        odom_origin=args.odom_origin,
        input_qos=args.input_qos,
        probe_after_m=args.probe_after_m,
        parameters=parameters_of(args, mapping),  # type: ignore[arg-type]  # ROS values
        costmap=_costmap_settings(args, config),
    )


def run(args: argparse.Namespace) -> int:
    """Run the node until SIGINT or SIGTERM (exit 130, 143) or ``--max-samples`` (exit 0)."""
    from terratrac.ros.graph import Interrupted, ros_session
    from terratrac.ros.node import run_node

    if args.ros_args is None:
        node_settings(args)  # bad flags: exit 2 before ROS starts
    else:  # the map may come from ROS parameters: check the rest now
        robot_from_args(args)
        config = estimator_config_from_args(args)
        mounting_from_args(args)
        _costmap_settings(args, config)
    ros_args = None if args.ros_args is None else ["--ros-args", *args.ros_args]

    def settings_from(parameters: Mapping[str, object]) -> NodeSettings:
        apply_parameters(args, parameters)
        return node_settings(args)

    try:
        with ros_session(ros_args) as session:
            stats = run_node(
                session, settings_from, stats_path=args.stats, max_samples=args.max_samples
            )
    except Interrupted as stop:
        print(f"terratrac: {stop}", file=sys.stderr)
        return stop.exit_code
    print_result(stats.to_dict(), args.json)
    return EXIT_OK
