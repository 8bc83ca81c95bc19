"""Layer 4: the ``terratrac`` command line. Thin: parse, validate at the edge, call, exit.

Exit codes: 0 ok; 1 ran but the result is invalid (e.g. no informative sample);
2 bad input (one line on stderr, no traceback, no partial output file).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from terratrac import __version__
from terratrac.errors import InputError, NoInformativeSamplesError, TerratracError

EXIT_OK = 0
EXIT_INVALID = 1
EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def _number(kind: str, test: Callable[[float], bool]) -> Callable[[str], float]:
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: '{text}'") from None
        if not (math.isfinite(value) and test(value)):
            raise argparse.ArgumentTypeError(f"must be {kind}, got {text}")
        return value

    return parse


positive = _number("a positive number", lambda v: v > 0)
non_negative = _number("a number >= 0", lambda v: v >= 0)
fraction = _number("in (0, 1]", lambda v: 0 < v <= 1)
any_finite = _number("finite", lambda _v: True)


def _add_robot_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("robot and tire (a preset or TOML file, then overrides)")
    g.add_argument(
        "--robot", default="default", help="preset name or robot .toml (default: default)"
    )
    g.add_argument("--tire", choices=["bias-ply", "radial-ply"], help="Brixius coefficient set")
    g.add_argument("--load-kn", type=positive, help="static wheel load W [kN]")
    g.add_argument("--width-m", type=positive, help="tire section width b [m]")
    g.add_argument("--diameter-m", type=positive, help="tire diameter d [m]")
    g.add_argument("--section-height-m", type=positive, help="tire section height h [m]")
    g.add_argument("--deflection-m", type=non_negative, help="tire deflection delta [m]")
    g.add_argument("--wheel-radius-m", type=positive, help="rolling radius r [m]")


def _robot(args: argparse.Namespace) -> Any:
    from terratrac.models.coefficients import COEFFICIENT_SETS
    from terratrac.robot import load_robot

    robot = load_robot(args.robot)
    coeff = COEFFICIENT_SETS[args.tire] if args.tire else None
    return robot.with_overrides(
        load_kn=args.load_kn,
        width_m=args.width_m,
        diameter_m=args.diameter_m,
        section_height_m=args.section_height_m,
        deflection_m=args.deflection_m,
        wheel_radius_m=args.wheel_radius_m,
        coefficients=coeff,
    )


def _print(result: dict[str, Any], as_json: bool) -> None:
    from terratrac.jobs import finite_or_none

    if as_json:
        print(json.dumps(finite_or_none(result), sort_keys=False))
        return
    for key, value in result.items():
        if isinstance(value, dict):
            print(f"{key}:")
            for k, v in value.items():
                print(f"  {k:<22} {_fmt(v)}")
        else:
            print(f"{key:<24} {_fmt(value)}")


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


# -- commands ------------------------------------------------------------------
def cmd_peak(args: argparse.Namespace) -> int:
    """Exact traction peak of eq. 5 and the paper's regressions eq. 6-7."""
    from terratrac.models.brixius import paper_peak_friction, paper_peak_slip, traction_peak
    from terratrac.models.coefficients import COEFFICIENT_SETS

    coeff = COEFFICIENT_SETS[args.tire]
    peak = traction_peak(args.bn, coeff)
    _print(
        {
            "mobility_number": args.bn,
            "tire": coeff.name,
            "mu_peak": peak.mu_peak,
            "slip_peak": peak.slip_peak,
            "mu_peak_braking": peak.mu_peak_braking,
            "slip_peak_braking": peak.slip_peak_braking,
            "interior_peak": bool(peak.interior),
            "mu_peak_paper": paper_peak_friction(args.bn),
            "slip_peak_paper": paper_peak_slip(args.bn),
        },
        args.json,
    )
    return EXIT_OK


def cmd_predict(args: argparse.Namespace) -> int:
    """RCI, Bn and traction from one slip and sinkage measurement."""
    from terratrac.models.brixius import mobility_number, traction_peak
    from terratrac.models.envelope import traction_envelope
    from terratrac.models.willoughby import rci_from_sinkage

    robot = _robot(args)
    t = robot.tire
    load = robot.wheel_load_kn
    rci = rci_from_sinkage(
        args.sinkage_m, args.slip, load, t.width_m, t.diameter_m, t.section_height_m, t.deflection_m
    )
    bn = mobility_number(rci, t.width_m, t.diameter_m, load, t.section_height_m, t.deflection_m)
    peak = traction_peak(bn, t.coefficients)
    env = traction_envelope(peak.mu_peak, load)
    _print(
        {
            "slip": args.slip,
            "sinkage_m": args.sinkage_m,
            "load_kn": load,
            "rci_kpa": rci,
            "mobility_number": bn,
            "mu_peak": peak.mu_peak,
            "slip_peak": peak.slip_peak,
            "max_traction_kn": env.max_traction_kn,
            "min_traction_kn": env.min_traction_kn,
        },
        args.json,
    )
    return EXIT_OK


def cmd_fit(args: argparse.Namespace) -> int:
    """Refit a*Bn/(b+Bn) to the exact peaks (compare with eq. 6-7)."""
    from terratrac.models.brixius import fit_peak_models
    from terratrac.models.coefficients import COEFFICIENT_SETS

    if args.bn_min >= args.bn_max:
        raise InputError(f"--bn-min ({args.bn_min:g}) must be below --bn-max ({args.bn_max:g})")
    fit = fit_peak_models(args.bn_min, args.bn_max, coefficients=COEFFICIENT_SETS[args.tire])
    _print(fit.to_dict(), args.json)
    return EXIT_OK


def cmd_curves(args: argparse.Namespace) -> int:
    """Friction-slip curves (Fig. 3) as PNG and/or CSV."""
    from terratrac.io import open_writer
    from terratrac.models.coefficients import COEFFICIENT_SETS
    from terratrac.plotting.friction import friction_curves, plot_friction_curves

    if args.out is None and args.csv is None:
        raise InputError("give --out FIG.png and/or --csv POINTS.csv")
    coeff = COEFFICIENT_SETS[args.tire]
    cols = friction_curves(args.bn, coeff)  # checks the Bn list before anything is written
    if args.out is not None:
        if args.out.suffix.lower() not in (".png", ".svg", ".pdf"):
            raise InputError("figure must be .png, .svg or .pdf", source=str(args.out))
        if not args.out.parent.is_dir():
            raise InputError(
                f"output directory '{args.out.parent}' does not exist", source=str(args.out)
            )
    written = []
    if args.out is not None:
        plot_friction_curves(args.bn, args.out, coeff)
        written.append(str(args.out))
    if args.csv is not None:
        try:
            with open_writer(args.csv, list(cols)) as out:
                out.write(cols)
        except BaseException:
            if args.out is not None:
                args.out.unlink(missing_ok=True)
            raise
        written.append(str(args.csv))
    _print(
        {"mobility_numbers": ", ".join(f"{b:g}" for b in args.bn), "written": written}, args.json
    )
    return EXIT_OK


def _estimator_config(args: argparse.Namespace) -> Any:
    from terratrac.estimation.estimator import EstimatorConfig

    try:
        return EstimatorConfig(
            forgetting=args.forgetting,
            slow_forgetting=None if args.slow_forgetting == 0 else args.slow_forgetting,
            slip_noise=args.slip_noise,
            sinkage_noise_rel=args.sinkage_noise_rel,
            sinkage_noise_m=args.sinkage_noise_m,
            gap_reset_s=args.gap_reset_s,
        )
    except ValueError as exc:
        raise InputError(str(exc)) from None


def _topic_map(args: argparse.Namespace) -> Any:
    if args.topics is not None and args.map:
        raise InputError("give either --topics FILE.toml or --map flags, not both")
    if args.topics is not None:
        return args.topics
    if not args.map:
        return None
    mapping: dict[str, str] = {}
    for item in args.map:
        name, sep, topic = item.partition("=")
        if not sep or not name or not topic:
            raise InputError(f"--map expects INPUT=TOPIC[:JOINT], got '{item}'")
        mapping[name.strip()] = topic.strip()
    return mapping


def cmd_estimate(args: argparse.Namespace) -> int:
    """Per-sample traction estimates along a drive log."""
    from terratrac.jobs import estimate_log

    robot = _robot(args)
    config = _estimator_config(args)
    if args.out is not None and args.out.resolve() == args.log.resolve():
        raise InputError("--out would overwrite the input log", source=str(args.out))
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    result = estimate_log(
        args.log, args.out, robot, config, topics=_topic_map(args), progress=progress
    )
    summary = result.to_dict()
    if not args.json:
        final = result.final
        summary.pop("final")
        _print(summary, False)
        if final is not None:
            keep = (
                "time_s",
                "rci_kpa",
                "mobility_number",
                "mu_peak",
                "slip_peak",
                "max_traction_kn",
            )
            _print({"final": {k: final[k] for k in keep}}, False)
    else:
        _print(summary, True)
    if result.valid_samples == 0:
        raise NoInformativeSamplesError(
            f"{args.log}: no valid estimate: no sample had slip and sinkage above their noise floor"
        )
    return EXIT_OK


def cmd_inspect(args: argparse.Namespace) -> int:
    """Topics, types, counts and rates of a ROS 2 bag, with a suggested mapping."""
    from terratrac.io import inspect_bag

    summary = inspect_bag(args.bag)
    data = summary.to_dict()
    if args.json:
        _print(data, True)
        return EXIT_OK
    print(f"bag: {args.bag}")
    for topic in data["topics"]:
        rate = topic.get("rate_hz")
        rate_txt = "-" if rate is None else f"{rate:.1f} Hz"
        print(f"  {topic['name']:<30} {topic['type']:<32} {topic['count']:>8} msgs  {rate_txt}")
    suggestion = data.get("suggested_mapping") or {}
    if suggestion:
        flags = " ".join(f"--map {k}={v}" for k, v in suggestion.items())
        print(f"suggested: terratrac estimate {args.bag} {flags} --out est.csv")
    return EXIT_OK


def _integer(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: '{text}'") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text}")
        return value

    return parse


_seed = _integer(0)
_count = _integer(1)


def cmd_simulate(args: argparse.Namespace) -> int:
    """Simulate a scenario and write its drive log (the format ``estimate`` reads)."""
    from terratrac.plotting.simulation import write_simulation
    from terratrac.simulation import load_scenario, simulate

    if args.out.suffix.lower() not in (".csv", ".parquet"):
        raise InputError("log must be .csv or .parquet", source=str(args.out))
    for target in (args.out, args.plot):
        if target is not None and not target.parent.is_dir():
            raise InputError(
                f"output directory '{target.parent}' does not exist", source=str(target)
            )
    if args.plot is not None and args.plot.suffix.lower() not in (".png", ".svg", ".pdf"):
        raise InputError("figure must be .png, .svg or .pdf", source=str(args.plot))
    scenario = load_scenario(
        args.terrain, duration_s=args.duration_s, seed=args.seed, noise_mode=args.noise
    )
    controller = None
    if args.controller == "traction":
        from terratrac.simulation.traction_control import TractionController

        controller = TractionController.for_scenario(scenario)
    result = simulate(scenario, controller=controller)
    _print(write_simulation(result, args.out, args.plot).to_dict(), args.json)
    return EXIT_OK


def cmd_traverse(args: argparse.Namespace) -> int:
    """Go/no-go answer for a slope on a terrain (optionally from an estimate log)."""
    from terratrac.jobs import last_valid_terrain
    from terratrac.traversability import traverse

    robot = _robot(args)
    interval = None
    if args.from_log is not None:
        if args.terrain is not None:
            raise InputError("give either --terrain or --from-log, not both")
        rci, lo, hi = last_valid_terrain(args.from_log)
        terrain: float | str = rci
        interval = (lo, hi)
    elif args.terrain is None:
        raise InputError("give --terrain sandy|firm|grass|RCI_KPA or --from-log EST.csv")
    else:
        try:
            terrain = float(args.terrain)
        except ValueError:
            terrain = args.terrain
    result = traverse(
        robot,
        terrain,
        args.slope_deg,
        args.payload_kg,
        speed_mps=args.speed_mps,
        rci_interval_kpa=interval,
    )
    out = result.summary()
    out["rci_kpa"] = result.rci_kpa
    if interval is not None:
        out["rci_kpa_lo"], out["rci_kpa_hi"] = interval
    _print(out, args.json)
    return EXIT_OK


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Reproduce the paper's Table II and figures into a directory, with a report."""
    from terratrac.reproduce import reproduce

    result = reproduce(
        args.out,
        seeds=args.seeds,
        progress=args.progress,
        coverage_runs=args.coverage_runs,
        validation_cases=args.validation_cases,
    )
    if args.json:
        _print(result.to_dict(), True)
        return EXIT_OK
    table = {
        f"{r.terrain} {r.method}": (
            f"mu_p {r.mu_peak_error_pct:.2f} +/- {r.mu_peak_ci95_pct:.2f} %, "
            f"S_p {r.slip_peak_error_pct:.2f} +/- {r.slip_peak_ci95_pct:.2f} % "
            f"(paper {r.paper_mu_peak_error_pct:g} / {r.paper_slip_peak_error_pct:g} %)"
        )
        for r in result.table2
    }
    _print(
        {
            "out_dir": str(result.out_dir),
            "seeds": result.seeds,
            "table2": table,
            "transition_time_s": result.transition_time_s,
            "runtime_s": result.runtime_s,
            "report": str(result.out_dir / "report.md"),
            "files": len(result.files),
        },
        False,
    )
    return EXIT_OK


# -- parser --------------------------------------------------------------------
def _examples(text: str) -> str:
    return "example:\n  " + text


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the ``terratrac`` command."""
    parser = _Parser(
        prog="terratrac",
        description="Predict and track the maximum traction of a wheeled robot on soft ground.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=_examples("terratrac estimate run.csv --out est.csv --json"),
    )
    parser.add_argument("--version", action="version", version=f"terratrac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    def command(name: str, helptext: str, example: str) -> argparse.ArgumentParser:
        p = sub.add_parser(
            name,
            help=helptext,
            description=helptext,
            epilog=_examples(example),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        return p

    p = command(
        "peak",
        "exact traction peak of eq. 5 and the paper's eq. 6-7",
        "terratrac peak --bn 10 --json",
    )
    p.add_argument("--bn", type=positive, required=True, help="mobility number Bn [-]")
    p.add_argument("--tire", choices=["bias-ply", "radial-ply"], default="bias-ply")
    p.set_defaults(func=cmd_peak)

    p = command(
        "predict",
        "RCI, Bn and maximum traction from one slip and sinkage",
        "terratrac predict --slip 0.1 --sinkage-m 0.015 --json",
    )
    p.add_argument("--slip", type=fraction, required=True, help="slip ratio S, in (0, 1]")
    p.add_argument("--sinkage-m", type=positive, required=True, help="wheel sinkage z [m]")
    _add_robot_options(p)
    p.set_defaults(func=cmd_predict)

    p = command(
        "fit-peak-models",
        "refit a*Bn/(b+Bn) to the exact peaks (the paper's eq. 6-7)",
        "terratrac fit-peak-models --bn-min 10 --bn-max 100 --json",
    )
    p.add_argument("--bn-min", type=positive, default=10.0)
    p.add_argument("--bn-max", type=positive, default=100.0)
    p.add_argument("--tire", choices=["bias-ply", "radial-ply"], default="bias-ply")
    p.set_defaults(func=cmd_fit)

    p = command(
        "curves",
        "friction-slip curves of eq. 5 (the paper's Fig. 3)",
        "terratrac curves --bn 15 50 --out fig3.png --csv fig3.csv",
    )
    p.add_argument("--bn", type=positive, nargs="+", default=[15.0, 50.0], help="mobility numbers")
    p.add_argument("--out", type=Path, help="figure file (.png)")
    p.add_argument("--csv", type=Path, help="write the curve points as CSV")
    p.add_argument("--tire", choices=["bias-ply", "radial-ply"], default="bias-ply")
    p.set_defaults(func=cmd_curves)

    p = command(
        "estimate",
        "per-sample traction estimates along a drive log (CSV, Parquet, ROS 2 bag)",
        "terratrac estimate run.csv --out est.csv --json\n"
        "  terratrac estimate run_bag/ --map body_speed=/odom "
        "--map wheel_speed=/joint_states:front_left_wheel --map sinkage=/sinkage --out est.parquet",
    )
    p.add_argument("log", type=Path, help="drive log: .csv, .parquet, or a ROS 2 bag")
    p.add_argument("--out", type=Path, help="estimates file (.csv or .parquet)")
    p.add_argument(
        "--forgetting", type=fraction, default=0.93, help="fast RLS forgetting factor (paper: 0.93)"
    )
    p.add_argument(
        "--slow-forgetting",
        type=_number("0 or in (0, 1]", lambda v: 0 <= v <= 1),
        default=0.995,
        help="forgetting of the slow RLS filter that gives the estimate; "
        "0 = the paper's single filter (--forgetting)",
    )
    p.add_argument("--slip-noise", type=positive, default=0.005, help="std of a measured slip [-]")
    p.add_argument(
        "--sinkage-noise-rel", type=non_negative, default=0.05, help="relative sinkage std [-]"
    )
    p.add_argument(
        "--sinkage-noise-m", type=non_negative, default=0.0, help="absolute sinkage std [m]"
    )
    p.add_argument(
        "--gap-reset-s", type=positive, default=0.5, help="time gap that resets the filter [s]"
    )
    p.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="INPUT=TOPIC[:JOINT]",
        help="ROS 2 bag topic for an input (repeatable)",
    )
    p.add_argument("--topics", type=Path, help="ROS 2 topic map TOML file ([map] table)")
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar (default: when stderr is a terminal)",
    )
    _add_robot_options(p)
    p.set_defaults(func=cmd_estimate)

    p = command(
        "inspect",
        "list the topics of a ROS 2 bag and suggest a mapping",
        "terratrac inspect run_bag/",
    )
    p.add_argument("bag", type=Path, help="ROS 2 bag directory or .db3/.mcap file")
    p.set_defaults(func=cmd_inspect)

    p = command(
        "simulate",
        "simulate a drive (paper eq. 10-16) and write its log in the format estimate reads",
        "terratrac simulate --terrain sandy --duration-s 20 --seed 1 --out run.csv "
        "--plot run.png\n"
        "  terratrac estimate run.csv --out est.csv",
    )
    p.add_argument(
        "--terrain",
        required=True,
        metavar="NAME|FILE.toml",
        help="scenario preset (sandy, firm, grass, transition) or a scenario .toml file",
    )
    p.add_argument("--duration-s", type=positive, help="run length [s] (default: the scenario's)")
    p.add_argument("--seed", type=_seed, help="noise seed, >= 0 (default: the scenario's)")
    p.add_argument(
        "--noise",
        choices=["paper", "sensor"],
        help="noise on slip and sinkage (paper) or on speeds and sinkage (sensor)",
    )
    p.add_argument("--out", type=Path, required=True, help="drive log (.csv or .parquet)")
    p.add_argument("--plot", type=Path, help="figure of speed, slip and sinkage (.png)")
    p.add_argument(
        "--controller",
        choices=["velocity", "traction"],
        default="velocity",
        help="PI speed control, or speed control with each axle's slip held at the "
        "live estimate of S_p (default: velocity)",
    )
    p.set_defaults(func=cmd_simulate)

    p = command(
        "traverse",
        "go/no-go on a slope: margin, steepest slope, acceleration, braking, best payload",
        "terratrac traverse --terrain sandy --slope-deg 15 --payload-kg 100 --json\n"
        "  terratrac traverse --from-log est.csv --slope-deg 12 --json",
    )
    p.add_argument(
        "--terrain",
        metavar="sandy|firm|grass|RCI_KPA",
        help="terrain preset or a rating cone index [kPa]",
    )
    p.add_argument("--slope-deg", type=any_finite, required=True, help="slope [deg], + uphill")
    p.add_argument("--payload-kg", type=non_negative, default=0.0, help="payload [kg]")
    p.add_argument("--speed-mps", type=non_negative, default=0.0, help="climb speed for drag [m/s]")
    p.add_argument(
        "--from-log",
        type=Path,
        metavar="EST.csv",
        help="take the terrain (RCI and its interval) from the last valid row of an estimate",
    )
    _add_robot_options(p)
    p.set_defaults(func=cmd_traverse)

    p = command(
        "reproduce",
        "reproduce the paper's Table II and Fig. 3, 4, 9-13 with a Markdown report",
        "terratrac reproduce --out results/ --seeds 20",
    )
    p.add_argument(
        "--out", type=Path, required=True, help="output directory (created; parent must exist)"
    )
    p.add_argument("--seeds", type=_count, default=20, help="noise seeds per terrain (default: 20)")
    p.add_argument(
        "--coverage-runs",
        type=_count,
        default=200,
        help="runs per terrain for the coverage of the 95 %% intervals (default: 200)",
    )
    p.add_argument(
        "--validation-cases",
        type=_count,
        default=60,
        help="random cases of the traversability check against the simulator (default: 60)",
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="progress bar over the runs on stderr (default: on)",
    )
    p.set_defaults(func=cmd_reproduce)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``terratrac`` command line.

    Parameters
    ----------
    argv
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit code: 0 ok, 1 invalid result, 2 bad input.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        code: int = args.func(args)
    except NoInformativeSamplesError as exc:
        print(f"terratrac: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except TerratracError as exc:
        print(f"terratrac: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("terratrac: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
