"""``terratrac simulate``: simulate a scenario (paper eq. 10-16) and write its drive log."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from terratrac.cli._common import (
    EXIT_OK,
    Parser,
    Subparsers,
    add_command,
    field_default,
    print_result,
)
from terratrac.cli._options import (
    add_scenario_options,
    check_figure_path,
    check_output_dir,
    check_table_path,
    scenario_from_args,
    table_path,
)
from terratrac.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from terratrac.simulation.controllers import ControllerKind
    from terratrac.simulation.probe import ProbeConfig

NAME = "simulate"
SUMMARY = "simulate a drive (paper eq. 10-16) and write its log in the format estimate reads"
EXAMPLE = (
    "terratrac simulate --terrain sandy --duration-s 20 --seed 1 --out run.csv --plot run.png\n"
    "  terratrac estimate run.csv --out est.csv\n"
    "  terratrac simulate --terrain coast.toml --out coast.csv --json"
    "   # open loop: initial_speed_mps + [torque_profile]\n"
    "  terratrac simulate --terrain sandy --noise sensor --log-torque --log-wheels all "
    "--out four.csv   # fl, fr, rl, rr with torque and current\n"
    "  terratrac simulate --terrain sandy --controller probe --probe-depth 0.5 --log-imu "
    "--out probed.csv   # slip probes past the peak; the accelerometer and pitch logged"
)

PROBE_FLAGS: tuple[tuple[str, str, str], ...] = (
    ("--probe-period-s", "period_s", "time from one probe's start to the next's [s]"),
    ("--probe-depth", "depth", "slip the probed axle is driven to, past its peak [-]"),
    ("--probe-duration-s", "duration_s", "length of a probe, its ramp included [s]"),
    (
        "--probe-ramp-s",
        "ramp_s",
        "time the slip takes to rise to the depth [s]; with only --probe-duration-s, "
        "the default hold at the depth is kept (the ramp at least half the probe)",
    ),
)
"""The probe's flags: flag, field of :class:`~terratrac.simulation.probe.ProbeConfig`, help."""

DEFAULT_CONTROLLER: ControllerKind = "velocity"
"""The scenario's own PI speed controller, as :func:`~terratrac.simulation.simulate` without one."""


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``simulate`` command (presets and choices listed from the library)."""
    from terratrac.simulation.controllers import SIMULATED_CONTROLLERS
    from terratrac.simulation.probe import ProbeConfig

    parser = add_command(subparsers, NAME, SUMMARY, EXAMPLE, run)
    add_scenario_options(parser)
    parser.add_argument(
        "--out", type=table_path, required=True, help="drive log (.csv or .parquet)"
    )
    parser.add_argument(
        "--plot",
        type=Path,
        help="figure of speed, slip and sinkage (.png, .svg or .pdf; default: no figure)",
    )
    parser.add_argument(
        "--controller",
        choices=SIMULATED_CONTROLLERS,
        default=DEFAULT_CONTROLLER,
        help="PI speed control; speed control with each axle's slip held at the "
        "live estimate of S_p (traction); or traction control that every --probe-period-s "
        "drives one axle's slip to --probe-depth for --probe-duration-s (probe)",
    )
    probe = parser.add_argument_group("slip probe (--controller probe)")
    for flag, name, text in PROBE_FLAGS:
        probe.add_argument(
            flag,
            type=float,
            help=f"{text} (default: {field_default(ProbeConfig, name, float)})",
        )


def run(args: argparse.Namespace) -> int:
    """Simulate and write the log (and the plot); both appear, or neither."""
    from terratrac.io.simulation_log import write_simulation
    from terratrac.simulation.controllers import run as simulate_with

    check_table_path(args.out, "log")
    check_output_dir(args.out)
    if args.plot is not None:
        check_figure_path(args.plot)
    scenario = scenario_from_args(args)
    if args.controller != "velocity" and scenario.speed_profile is None:
        msg = (
            f"--controller {args.controller} follows a speed profile; "
            "the scenario gives a torque profile"
        )
        raise InputError(msg, source=str(args.terrain))
    probe = _probe_config(args)
    result = simulate_with(scenario, args.controller, probe=probe)
    print_result(write_simulation(result, args.out, args.plot).to_dict(), args.json)
    return EXIT_OK


def _probe_config(args: argparse.Namespace) -> ProbeConfig | None:
    """Return the probe settings of the flags (None: none given); they need ``--controller probe``.

    Raises
    ------
    InputError
        A probe flag without ``--controller probe``, or a value the settings refuse
        (naming the flag).
    """
    from terratrac.simulation.probe import ProbeConfig, ramp_for_duration

    given = {name: getattr(args, flag[2:].replace("-", "_")) for flag, name, _ in PROBE_FLAGS}
    given = {name: value for name, value in given.items() if value is not None}
    if not given:
        return None
    flags = {name: flag for flag, name, _ in PROBE_FLAGS}
    if args.controller != "probe":
        named = ", ".join(flags[name] for name in given)
        raise InputError(f"{named}: only with --controller probe")
    if "duration_s" in given and "ramp_s" not in given:
        given["ramp_s"] = ramp_for_duration(given["duration_s"])
    try:
        return ProbeConfig(**given)
    except InputError as exc:  # "probe <field> must ..."
        field = exc.message.split()[1]
        raise InputError(f"{flags.get(field, flags['duration_s'])}: {exc.message}") from None
