"""Option groups that several commands share, and the one table from each flag to its field.

* robot and tire: ``--robot`` (a preset or a TOML file) and overrides
  (:data:`ROBOT_FLAGS`), for ``predict``, ``estimate`` and ``traverse``;
* estimator settings (:data:`ESTIMATOR_FLAGS`, defaults read from
  :class:`~terratrac.estimation.settings.EstimatorConfig`: the top level in
  ``--help``, the sections' calibrations in ``--help-all``) and the sensors'
  mounting (:data:`MOUNTING_FLAGS`), for ``estimate`` and ``node``;
* scenario and its overrides (:func:`scenario_flags`), for ``simulate``;
* the ROS 2 topic map (``--map``, ``--topics``) and the odometry's place on
  the map (``--odom-origin``), for ``estimate`` and ``node``;
* output paths (figure suffixes, output directories);
* where a job runs: ``--scheduler`` (a Dask cluster) and ``--workers``, for ``sweep``.

A :class:`FlagTable` maps a configuration key path (``tire.deflection_m``,
the key of a :class:`~terratrac.errors.ConfigError`), or a bare field name (the
``column`` of an :class:`~terratrac.errors.InputError`, or the field a
``ValueError`` message starts with), to the flag that sets it, so that an error
from the library names what the user typed (``--deflection-m: ...``).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

from terratrac.cli._common import (
    count,
    field_default,
    field_number,
    parameter_default,
    preset_or_file,
    seed,
)
from terratrac.errors import ConfigError, InputError
from terratrac.plotting import check_figure_suffix

if TYPE_CHECKING:  # pragma: no cover - typing only
    from terratrac.estimation.layout import Mounting
    from terratrac.estimation.settings import EstimatorConfig
    from terratrac.io.bag_positions import OdomOrigin
    from terratrac.robot import Robot
    from terratrac.simulation import Scenario

T = TypeVar("T")

_FIELD = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*")


@dataclass(frozen=True, slots=True)
class Flag:
    """One command-line flag and the configuration field it sets.

    Attributes
    ----------
    flag
        The flag, with its unit in the name (``--width-m``).
    key
        Dotted key path of the field (``tire.width_m``); its last part is the
        field name.
    parse
        The argparse type of the value.
    help
        Help text (the default is appended by the help formatter).
    choices
        The values it takes, if it takes one of a few names.
    aliases
        Other spellings of the flag (``--torque.amplitude-discrepancy`` for
        ``--torque-amplitude-discrepancy``).
    """

    flag: str
    key: str
    parse: Callable[[str], object]
    help: str
    choices: tuple[str, ...] | None = None
    aliases: tuple[str, ...] = ()

    @property
    def dest(self) -> str:
        """Attribute of the parsed arguments (``--width-m`` -> ``width_m``)."""
        return self.flag.removeprefix("--").replace("-", "_")

    @property
    def field(self) -> str:
        """Field name: the last part of the key path."""
        return self.key.rsplit(".", 1)[-1]


@dataclass(frozen=True, slots=True)
class FlagTable:
    """Flags and the fields they set, both ways (one table per option group)."""

    flags: tuple[Flag, ...]

    def flag_for(self, key: str) -> Flag | None:
        """Return the flag of a key path (``tire.deflection_m``) or a field (``deflection_m``).

        A key path names its flag exactly; a bare field name, the first flag of
        a field of that name.
        """
        leaf = key.rsplit(".", 1)[-1]
        exact = next((flag for flag in self.flags if key == flag.key), None)
        return exact or next((flag for flag in self.flags if leaf == flag.field), None)

    def given(self, args: argparse.Namespace) -> list[Flag]:
        """Return the flags of this table that were given on the command line."""
        return [f for f in self.flags if getattr(args, f.dest, None) is not None]

    def error(self, exc: ValueError, args: argparse.Namespace) -> InputError:
        """Return the library's error ``exc`` about a field, naming the flag that set it.

        The field is the ``key`` of a :class:`~terratrac.errors.ConfigError`,
        the ``column`` of an :class:`~terratrac.errors.InputError`, or else the
        field name a ``ValueError`` message starts with. If the flag of that
        field was not given (the bad value came from the robot or scenario and
        another flag made it invalid, e.g. ``--section-height-m`` below the
        preset's deflection), the flags of this table that were given are named,
        and the message names the field.

        Parameters
        ----------
        exc
            The error raised while applying the flags.
        args
            The parsed arguments.

        Returns
        -------
        InputError
            A :class:`~terratrac.errors.ConfigError` keyed by the flag(s), with
            the library's message; ``exc`` itself (as an ``InputError``) if it
            is about no field of this table.
        """
        message = exc.message if isinstance(exc, InputError) else str(exc)
        key = getattr(exc, "key", "") or getattr(exc, "column", None)
        if not key:
            match = _FIELD.match(message)
            key = match.group(0) if match else ""
        flag = self.flag_for(key) if key else None
        if flag is None:
            return exc if isinstance(exc, InputError) else InputError(message)
        given = self.given(args)
        if flag in given:
            error = ConfigError(message, key=flag.key)
            named = [flag]
        else:  # the bad value is the file's: say which field it is
            error = ConfigError(f"{flag.key} {message}", key=flag.key)
            named = given
        return error.for_flag(", ".join(f.flag for f in named))

    def apply(self, args: argparse.Namespace, build: Callable[..., T], **overrides: object) -> T:
        """Return ``build(**overrides)``; a ``ValueError`` names the flag that set the field.

        ``build`` applies the flags of this table (``robot.with_overrides``); its
        error is translated by :meth:`error`.
        """
        try:
            return build(**overrides)
        except ValueError as exc:  # InputError, ConfigError, RobotError
            raise self.error(exc, args) from None


# -- robot and tire ------------------------------------------------------------
# The flags' ranges are the ones declared on the library's fields (field_number).
CONFIG = "terratrac.estimation.settings:EstimatorConfig"
SCENARIO = "terratrac.simulation.scenario:Scenario"

ROBOT_FLAGS = FlagTable(
    (
        Flag(
            "--load-kn",
            "load_kn",
            field_number("terratrac.robot:Robot", "load_kn"),
            "static wheel load W [kN]",
        ),
        Flag(
            "--width-m",
            "tire.width_m",
            field_number("terratrac.robot:Robot", "tire.width_m"),
            "tire section width b [m]",
        ),
        Flag(
            "--diameter-m",
            "tire.diameter_m",
            field_number("terratrac.robot:Robot", "tire.diameter_m"),
            "tire diameter d [m]",
        ),
        Flag(
            "--section-height-m",
            "tire.section_height_m",
            field_number("terratrac.robot:Robot", "tire.section_height_m"),
            "tire section height h [m]",
        ),
        Flag(
            "--deflection-m",
            "tire.deflection_m",
            field_number("terratrac.robot:Robot", "tire.deflection_m"),
            "tire deflection delta [m]",
        ),
        Flag(
            "--wheel-radius-m",
            "wheel_radius_m",
            field_number("terratrac.robot:Robot", "wheel_radius_m"),
            "rolling radius r [m]",
        ),
    )
)
"""Robot and tire overrides: flag, key path in a robot TOML file, type, help."""

TIRE_FLAG = Flag("--tire", "tire.coefficients", str, "Brixius coefficient set (eq. 3-5)")
"""The tire's coefficient set, by name (:data:`~terratrac.models.coefficients.COEFFICIENT_SETS`)."""


def add_tire_choice(parser: argparse.ArgumentParser, function: Callable[..., object]) -> None:
    """Add ``--tire`` (a published coefficient set), default ``function``'s ``coefficients``."""
    from terratrac.models.coefficients import COEFFICIENT_SETS, BrixiusCoefficients

    default = parameter_default(function, "coefficients", BrixiusCoefficients)
    parser.add_argument(
        TIRE_FLAG.flag, choices=list(COEFFICIENT_SETS), default=default.name, help=TIRE_FLAG.help
    )


TRACTION_FORM_HELP = (
    "form of Brixius' equations: physical (motion resistance opposes travel; braking "
    "limit at the locked wheel) or paper (eq. 5 and 17 as printed, braking the mirror "
    "of driving)"
)


def add_traction_form_choice(
    parser: argparse.ArgumentParser, function: Callable[..., object]
) -> None:
    """Add ``--traction-form`` (one of :data:`~terratrac.models.brixius.TRACTION_FORMS`).

    The default is ``function``'s ``form`` parameter, never typed again here.
    """
    from terratrac.models.brixius import TRACTION_FORMS

    default = parameter_default(function, "form", str)
    parser.add_argument(
        "--traction-form", choices=list(TRACTION_FORMS), default=default, help=TRACTION_FORM_HELP
    )


def add_progress_option(
    parser: argparse.ArgumentParser, over: str = "", *, default: bool = True
) -> None:
    """Add ``--progress/--no-progress``: a progress bar on stderr, shown only on a terminal.

    ``over`` names what the bar counts (``"the blocks"``; none: the bar alone),
    ``default`` is the job's own.
    """
    bar = f"progress bar over {over}" if over else "progress bar"
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=default,
        help=f"{bar} on stderr (shown only when stderr is a terminal)",
    )


def default_robot_name() -> str:
    """Return the robot preset used without ``--robot``: the name of the default :class:`Robot`."""
    from terratrac.robot import Robot, preset_names

    name = field_default(Robot, "name", str)
    if name not in preset_names():  # pragma: no cover - packaging error
        msg = f"no robot preset '{name}' in terratrac/data/robots"
        raise RuntimeError(msg)
    return name


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--robot``, ``--tire`` and the overrides of :data:`ROBOT_FLAGS` to ``parser``."""
    from terratrac.models.coefficients import COEFFICIENT_SETS
    from terratrac.robot import preset_names

    names = preset_names()
    group = parser.add_argument_group("robot and tire (a preset or TOML file, then overrides)")
    group.add_argument(
        "--robot",
        type=preset_or_file("robot", names),
        default=default_robot_name(),
        metavar="|".join([*names, "FILE.toml"]),
        help=f"robot preset (one of: {', '.join(names)}) or a robot .toml file",
    )
    group.add_argument(
        TIRE_FLAG.flag,
        choices=list(COEFFICIENT_SETS),
        help=f"{TIRE_FLAG.help} (default: the --robot tire's)",
    )
    for flag in ROBOT_FLAGS.flags:
        group.add_argument(
            flag.flag, type=flag.parse, help=f"{flag.help} (default: the --robot value)"
        )


def robot_from_args(args: argparse.Namespace) -> Robot:
    """Return the robot of ``--robot`` with the overrides given on the command line.

    Raises
    ------
    ConfigError
        If an override makes the robot invalid; the message names the flag.
    RobotError
        If the preset or file is unknown, unreadable or invalid (names the file).
    """
    from terratrac.models.coefficients import COEFFICIENT_SETS
    from terratrac.robot import load_robot

    robot = load_robot(args.robot)
    overrides: dict[str, object] = {f.field: getattr(args, f.dest) for f in ROBOT_FLAGS.flags}
    if args.tire is not None:
        overrides[TIRE_FLAG.field] = COEFFICIENT_SETS[args.tire]
    return FlagTable((*ROBOT_FLAGS.flags, TIRE_FLAG)).apply(args, robot.with_overrides, **overrides)


# -- scenario ------------------------------------------------------------------
def scenario_flags() -> FlagTable:
    """Return the scenario overrides: flag, key path in a scenario TOML file, type, help."""
    from terratrac.simulation.scenario import LogWheels
    from terratrac.simulation.sensors import NoiseMode

    return FlagTable(
        (
            Flag(
                "--duration-s", "duration_s", field_number(SCENARIO, "duration_s"), "run length [s]"
            ),
            Flag("--seed", "seed", seed, "noise seed, >= 0"),
            Flag(
                "--noise",
                "noise.mode",
                str,
                "noise on slip and sinkage (paper) or on speeds and sinkage (sensor)",
                choices=typing.get_args(NoiseMode),
            ),
            Flag(
                "--log-torque",
                "log_torque",
                bool,
                "log each wheel's measured torque and, when the robot has a motor torque "
                "constant, its motor current",
            ),
            Flag(
                "--log-wheels",
                "log_wheels",
                str,
                "log the measured wheel (one, unsuffixed columns) or the four wheels "
                "(all: <quantity>_fl, _fr, _rl, _rr)",
                choices=typing.get_args(LogWheels),
            ),
            Flag(
                "--log-imu",
                "log_imu",
                bool,
                "log the body's IMU: the forward accelerometer's specific force "
                "imu_accel_x_mps2 = dV/dt + g sin(pitch) and pitch_deg (nose up)",
            ),
            *(
                Flag(
                    f"--{name.replace('_', '-')}",
                    f"noise.{name}",
                    field_number(SCENARIO, f"noise.{name}"),
                    text,
                )
                for name, text in (
                    ("imu_accel_bias_mps2", "the IMU accelerometer's bias [m/s^2]"),
                    ("imu_accel_noise_mps2", "the IMU accelerometer's noise sigma [m/s^2]"),
                    ("imu_pitch_bias_deg", "the IMU pitch's bias [deg]"),
                    ("imu_pitch_noise_deg", "the IMU pitch's noise sigma [deg]"),
                )
            ),
        )
    )


def add_scenario_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--terrain`` (a scenario preset or TOML file) and the :func:`scenario_flags`."""
    from terratrac.simulation import scenario_names

    names = scenario_names()
    group = parser.add_argument_group("scenario (a preset or TOML file, then overrides)")
    group.add_argument(
        "--terrain",
        type=preset_or_file("scenario", names),
        required=True,
        metavar="NAME|FILE.toml",
        help=f"scenario preset ({', '.join(names)}) or a scenario .toml file",
    )
    for flag in scenario_flags().flags:
        helptext = f"{flag.help} (default: the scenario's)"
        if flag.parse is bool:  # a switch: given sets the field to true, absent keeps it
            group.add_argument(flag.flag, action="store_const", const=True, help=helptext)
            continue
        group.add_argument(flag.flag, type=flag.parse, choices=flag.choices, help=helptext)


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """Return the scenario of ``--terrain`` with the overrides given on the command line.

    Raises
    ------
    ConfigError
        If an override makes the scenario invalid; the message names the flag.
    InputError
        If the preset or file is unknown, unreadable or invalid (names the file).
    """
    from terratrac.simulation import load_scenario

    scenario = load_scenario(args.terrain)
    return scenario_flags().apply(
        args,
        scenario.with_overrides,
        duration_s=args.duration_s,
        seed=args.seed,
        noise_mode=args.noise,
        log_torque=args.log_torque,
        log_wheels=args.log_wheels,
        log_imu=args.log_imu,
        imu_accel_bias_mps2=args.imu_accel_bias_mps2,
        imu_accel_noise_mps2=args.imu_accel_noise_mps2,
        imu_pitch_bias_deg=args.imu_pitch_bias_deg,
        imu_pitch_noise_deg=args.imu_pitch_noise_deg,
    )


# -- estimator -----------------------------------------------------------------
_slow_forgetting_range = field_number(CONFIG, "slow_forgetting")


def _slow_forgetting(text: str) -> float:
    """0 (the paper's single filter), or a forgetting factor in the field's range."""
    try:
        if float(text) == 0.0:
            return 0.0
    except ValueError:
        pass  # the field's type says what is wrong
    try:
        return _slow_forgetting_range(text)
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(str(exc).replace("must be ", "must be 0 or ", 1)) from None


def _setting(key: str, help_text: str, *, flag: str | None = None, count: bool = False) -> Flag:
    """Return the flag of an :class:`EstimatorConfig` key: ``--torque.block-s`` for a section's.

    Its range is the field's (:func:`field_number`); a ``count`` (an integer
    field) must be a whole number. ``flag`` names a flag older than the key
    path, which the dotted spelling then aliases.
    """
    number = field_number(CONFIG, key)
    parse: Callable[[str], object] = number
    if count:

        def whole(text: str) -> int:
            value = number(text)
            if value != int(value):
                raise argparse.ArgumentTypeError(f"must be a whole number, got {text}")
            return int(value)

        parse = whole
    dotted = "--" + key.replace("_", "-")
    if flag is None:
        return Flag(dotted, key, parse, help_text)
    return Flag(flag, key, parse, help_text, aliases=(dotted,) if "." in key else ())


ESTIMATOR_FLAGS = FlagTable(
    (
        _setting("forgetting", "fast RLS forgetting factor lambda"),
        Flag(
            "--slow-forgetting",
            "slow_forgetting",
            _slow_forgetting,
            "forgetting of the slow RLS filter that gives the estimate; "
            "0 = the paper's single filter (--forgetting)",
        ),
        _setting("slip_noise", "std of a measured slip [-]"),
        _setting("body_speed_noise_mps", "std of the body speed [m/s] (slip from the speeds)"),
        _setting("wheel_speed_noise_radps", "std of a wheel speed [rad/s] (slip from the speeds)"),
        _setting("sinkage_noise_rel", "relative sinkage std [-]"),
        _setting("sinkage_noise_m", "absolute sinkage std [m]"),
        _setting(
            "torque_noise_nm", "std of a wheel-torque reading [N m] (the torque route's prior)"
        ),
        _setting(
            "zero_slip_sinkage_sd_m",
            "std of an unknown sinkage at zero slip (laser offset, static sinkage) [m]; "
            "0 for a calibrated laser on soil without static sinkage",
        ),
        _setting(
            "model_discrepancy",
            "std of ln RCI added to every interval: what the data cannot tell [-]",
        ),
        _setting("confidence", "level of the reported intervals [-]"),
        Flag(
            "--traction-form",
            "traction_form",
            str,
            f"{TRACTION_FORM_HELP}, for min_traction_kn and the braking columns",
        ),
        # -- the calibrations (``terratrac estimate --help-all``) --------------------
        _setting("filter.gap_reset_s", "time gap that resets the filter [s]", flag="--gap-reset-s"),
        _setting(
            "filter.gate_sigma",
            "a slip (sinkage) this many noise stds below zero is braking (a fault) [-]",
        ),
        _setting("filter.outlier_sigma", "rejection threshold on the normalised innovation [-]"),
        _setting("filter.scale_forgetting", "forgetting of the running innovation scale [-]"),
        _setting(
            "filter.stuck_samples",
            "bit-for-bit repeats that make a stuck sensor (0: no test)",
            count=True,
        ),
        _setting(
            "filter.warmup_samples", "accepted samples after a (re)start before valid", count=True
        ),
        _setting(
            "filter.min_snr", "signal-to-noise ratio below which the last estimate is held [-]"
        ),
        _setting(
            "filter.change_samples",
            "consecutive rejected samples that mean the terrain changed (a restart)",
            count=True,
        ),
        _setting("filter.standstill_mps", "speed below which eq. 1 is undefined [m/s]"),
        _setting("filter.noise_forgetting", "forgetting of the learned noise [-]"),
        _setting(
            "filter.noise_prior_samples",
            "pseudo-samples of the configured noise the learned noise starts from",
        ),
        _setting(
            "sinkage.braking_decel_mps2",
            "a body decelerating faster than this is braking (its samples unused) [m/s^2]",
        ),
        _setting(
            "sinkage.decel_window_samples",
            "samples over which the deceleration (and the fusion's acceleration) is measured",
            count=True,
        ),
        _setting(
            "sinkage.rest_max_accel_mps2",
            "a speed changing faster than this into or out of a rest is a fault [m/s^2]",
        ),
        _setting(
            "sinkage.mismatch_widening",
            "kappa: the slip-band gap beyond its noise, times this, widens the interval [-]",
        ),
        _setting(
            "sinkage.mismatch_sigma",
            "a slip-band gap beyond this many stds sets model_mismatch [-]",
        ),
        _setting(
            "sinkage.mismatch_min",
            "the smallest gap of ln RCI that counts as a mismatch (bands and routes) [-]",
        ),
        _setting(
            "sinkage.band_smoothing", "smoothing of the slip that picks a sample's slip band [-]"
        ),
        _setting(
            "sinkage.band_min_samples", "samples each slip band needs before the gap is tested"
        ),
        _setting("sinkage.band_forgetting", "forgetting of the two slip-band filters [-]"),
        _setting(
            "torque.amplitude_discrepancy",
            "relative std of eq. 3's traction amplitude that the torque route cannot tell [-]",
            flag="--torque-amplitude-discrepancy",
        ),
        _setting(
            "torque.walk_per_sqrt_s",
            "random walk of the traction amplitude A per square root of a second [1/sqrt(s)]",
        ),
        _setting(
            "torque.slip_snr", "k: a block is used where the slip noise in g(S) is <= g / k [-]"
        ),
        _setting("torque.block_s", "samples are averaged over blocks this long [s] (0: none)"),
        _setting(
            "torque.steady_slip",
            "a block whose slip moved by more than this fraction is left out [-] (0: no test)",
        ),
        _setting(
            "torque.min_speed_mps",
            "samples slower than this are left out (slip from the speeds) [m/s]",
        ),
        _setting("torque.max_mobility_number", "the torque route's Bn cap [-]"),
        _setting(
            "torque.mismatch_scale",
            "an innovation scale beyond this sets model_mismatch (torque route) [-]",
        ),
        _setting(
            "fusion.mismatch_sigma",
            "routes whose ln RCI differ by more than this many stds disagree [-]",
        ),
        _setting("net.block_s", "the net route averages the samples over blocks this long [s]"),
        _setting("net.memory_s", "memory of the net route's force balance and slip bins [s]"),
        _setting("net.min_speed_mps", "the net route leaves out blocks slower than this [m/s]"),
        _setting("net.slip_bin", "width of the net route's slip bins [-]"),
        _setting(
            "net.steady_slip",
            "a block whose slip moved by more than this is left out of the slip bins [-]",
        ),
        _setting(
            "net.load_band",
            "a block whose load is further than this fraction from static is left out "
            "of the slip bins [-]",
        ),
        _setting(
            "net.turnover_window",
            "slip range below the largest bin whose slope tells a turned-over curve [-]",
        ),
        _setting("net.refit_s", "the net route's peak is recomputed at most this often [s]"),
        _setting(
            "net.refit_growth",
            "... and once the bins took this fraction of their weight in new blocks [-]",
        ),
        _setting(
            "net.min_blocks",
            "blocks the force balance needs before the net route is valid",
            count=True,
        ),
        _setting("net.torque_scale_sd", "prior std of the torque scale [-]"),
        _setting("net.resistance_prior", "prior motion resistance ratio MR/W at zero slip [-]"),
        _setting("net.resistance_sd", "prior std of MR/W at zero slip [-]"),
        _setting("net.resistance_slope_prior", "prior slope d(MR/W)/dS [-]"),
        _setting("net.resistance_slope_sd", "prior std of d(MR/W)/dS [-]"),
        _setting("net.force_noise_n", "prior std of a block's force-balance residual [N]"),
        _setting(
            "net.accel_bias_sd_mps2",
            "std of an accelerometer offset the balance cannot tell (widens) [m/s^2]",
        ),
        _setting("net.point_sd", "smallest std of one block's DP/W [-]"),
    )
)
"""Estimator settings: flag, :class:`EstimatorConfig` key path, type, help (every setting
but ``learn_noise``, ``learn_zero_slip_sinkage`` and ``net.enabled``, which
``--fixed-noise``, ``--paper-mode`` and ``--no-net-route`` set)."""

COMMON_SETTINGS = frozenset(f.key for f in ESTIMATOR_FLAGS.flags if "." not in f.key)
"""The settings ``--help`` shows (the top level); the sections' show with ``--help-all``."""

MOUNTING = "terratrac.estimation.layout:Mounting"

MOUNTING_FLAGS = FlagTable(
    (
        Flag(
            "--passes",
            "passes",
            field_number(MOUNTING, "passes"),
            "passes N of eq. 8 under the logged wheel (2: a rear wheel in the front's rut)",
        ),
        Flag(
            "--rear-passes",
            "rear_passes",
            field_number(MOUNTING, "rear_passes"),
            "passes N of eq. 8 under the rear wheels of a four-wheel log "
            "(2: their laser reads from the undisturbed surface in the front wheels' ruts)",
        ),
    )
)
"""How the sinkage sensors ride: flag, :class:`~terratrac.estimation.layout.Mounting` field."""


class _HelpAll(argparse.Action):
    """``--help-all``: the help with every option, the calibrations among them, then exit."""

    def __init__(self, option_strings: list[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)  # type: ignore[arg-type]

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,  # noqa: ARG002 - argparse's signature
        values: object,  # noqa: ARG002
        option_string: str | None = None,  # noqa: ARG002
    ) -> None:
        hidden = [a for a in parser._actions if getattr(a, "hidden_help", None) is not None]
        for action in hidden:
            action.help = action.hidden_help  # type: ignore[attr-defined]
        try:
            parser.print_help()
        finally:  # the parser's --help stays the short one
            for action in hidden:
                action.help = argparse.SUPPRESS
        parser.exit()


def _config_default(config: object, key: str) -> object:
    """Return the value at a dotted key path of a configuration object."""
    value = config
    for part in key.split("."):
        value = getattr(value, part)
    return value


def _leaves(config: object, prefix: str = "") -> dict[str, object]:
    """Return every leaf of a configuration object by dotted key path."""
    out: dict[str, object] = {}
    for item in dataclasses.fields(config):  # type: ignore[arg-type]
        value = getattr(config, item.name)
        key = f"{prefix}{item.name}"
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out.update(_leaves(value, f"{key}."))
        else:
            out[key] = value
    return out


def add_estimator_options(parser: argparse.ArgumentParser) -> None:
    """Add the :data:`ESTIMATOR_FLAGS` and :data:`MOUNTING_FLAGS`, defaults from the library.

    The top-level settings show in ``--help``; the sections' calibrations are
    hidden there and listed by ``--help-all``.
    """
    from terratrac.config import field_specs
    from terratrac.estimation.layout import Mounting
    from terratrac.estimation.rls import PAPER_FORGETTING
    from terratrac.estimation.settings import EstimatorConfig

    defaults = EstimatorConfig()
    group = parser.add_argument_group("estimator (paper section III-B)")
    hidden = parser.add_argument_group(
        "estimator calibrations (the sections of the settings: --help-all)"
    )
    for flag in ESTIMATOR_FLAGS.flags:
        default = _config_default(defaults, flag.key)
        choices: list[str] | None = None
        if flag.field == "slow_forgetting":
            # None (the paper's single filter) is spelled 0 on the command line
            default = 0.0 if default is None else default
        elif flag.parse is str:  # one of a few names: the values of the field's Literal
            spec = next(s for s in field_specs(EstimatorConfig) if s.name == flag.field)
            choices = [str(v) for v in typing.get_args(spec.hint)]
        helptext = flag.help
        if flag.field == "forgetting":
            helptext += f" (paper: {PAPER_FORGETTING})"
        common = flag.key in COMMON_SETTINGS
        action = (group if common else hidden).add_argument(
            flag.flag,
            *flag.aliases,
            dest=flag.dest,
            type=flag.parse,
            default=default,
            choices=choices,
            help=helptext if common else argparse.SUPPRESS,
        )
        if not common:
            action.hidden_help = helptext  # type: ignore[attr-defined]
    for flag in MOUNTING_FLAGS.flags:
        group.add_argument(
            flag.flag,
            type=flag.parse,
            default=_config_default(Mounting(), flag.key),
            help=flag.help,
        )
    group.add_argument(
        "--fixed-noise",
        action="store_true",
        help="use the noise flags as given instead of learning the noise from the readings",
    )
    group.add_argument(
        "--no-net-route",
        action="store_true",
        help="do not run the net-traction route (the force balance of a log with "
        "imu_accel_x_mps2 and every wheel's torque): the sinkage and torque routes alone",
    )
    group.add_argument(
        "--paper-mode",
        action="store_true",
        help="the estimator's own world, as the reproduction's Table II: --slow-forgetting "
        "0.995, --fixed-noise, no zero-slip sinkage learned at rest, no model discrepancy, "
        "no unknown zero-slip sinkage, no widening by the slip bands, no net-traction "
        "route (overrides those flags; model_mismatch is still computed)",
    )
    group.add_argument(
        "--help-all",
        action=_HelpAll,
        help="show this help with the estimator's calibrations too, and exit",
    )


def estimator_config_from_args(args: argparse.Namespace) -> EstimatorConfig:
    """Return the :class:`EstimatorConfig` of the estimator flags.

    Raises
    ------
    ConfigError
        If the settings are invalid; the message names the flag.
    """
    from terratrac.estimation.settings import EstimatorConfig

    values: dict[str, object] = {f.key: getattr(args, f.dest) for f in ESTIMATOR_FLAGS.flags}
    if values["slow_forgetting"] == 0:
        values["slow_forgetting"] = None
    if getattr(args, "fixed_noise", False):
        values["learn_noise"] = False
    if getattr(args, "no_net_route", False):
        values["net.enabled"] = False
    if getattr(args, "paper_mode", False):
        # the settings in which paper mode differs from the defaults, whatever the flags say
        paper, default = _leaves(EstimatorConfig.paper_mode()), _leaves(EstimatorConfig())
        values.update({key: value for key, value in paper.items() if value != default[key]})
    try:
        return EstimatorConfig().with_keys(values)
    except ValueError as exc:
        raise ESTIMATOR_FLAGS.error(exc, args) from None


def mounting_from_args(args: argparse.Namespace) -> Mounting:
    """Return the :class:`~terratrac.estimation.layout.Mounting` of ``--passes`` and the rear's.

    Raises
    ------
    ConfigError
        If the passes are invalid; the message names the flag.
    """
    from terratrac.estimation.layout import Mounting

    try:
        return Mounting(**{f.field: getattr(args, f.dest) for f in MOUNTING_FLAGS.flags})
    except ValueError as exc:
        raise MOUNTING_FLAGS.error(exc, args) from None


# -- ROS 2 topic map -----------------------------------------------------------
def add_topic_options(parser: argparse.ArgumentParser, *, live: bool = False) -> None:
    """Add ``--map INPUT=TOPIC[:JOINT]`` (repeatable) and ``--topics FILE.toml``.

    Parameters
    ----------
    parser
        The command's parser.
    live
        The command subscribes to live topics and needs a map (``node``);
        otherwise it reads a bag, for which the map is suggested when none is given.
    """
    title = (
        "ROS 2 topic map (required: --map flags, --topics, or map.<input> ROS parameters)"
        if live
        else "ROS 2 bags (default: the suggested mapping)"
    )
    group = parser.add_argument_group(title)
    group.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="INPUT=TOPIC[:JOINT]",
        help="ROS 2 topic for an input (repeatable); every wheel from one JointState: "
        "wheels=TOPIC:J_fl,J_fr,J_rl,J_rr (or wheels=TOPIC:fl=J1,rr=J2)",
    )
    group.add_argument(
        "--topics",
        type=Path,
        help="ROS 2 topic map TOML file ([map] table; default: none, see --map)",
    )


def topic_map_from_args(args: argparse.Namespace) -> Mapping[str, str] | Path | None:
    """Return the topic map of ``--map`` flags or the ``--topics`` file (None: suggested).

    Raises
    ------
    InputError
        If both are given, or a ``--map`` is not ``INPUT=TOPIC[:JOINT]``.
    """
    if args.topics is not None and args.map:
        raise InputError("give either --topics FILE.toml or --map flags, not both")
    if args.topics is not None:
        topics: Path = args.topics
        return topics
    if not args.map:
        return None
    mapping: dict[str, str] = {}
    for item in args.map:
        name, sep, topic = item.partition("=")
        if not sep or not name or not topic:
            raise InputError(f"--map expects INPUT=TOPIC[:JOINT], got '{item}'")
        mapping[name.strip()] = topic.strip()
    return mapping


def odom_origin(text: str) -> OdomOrigin:
    """``--odom-origin E,N,HEADING_DEG``: where the odometry frame sits on the map."""
    from terratrac.io.bag_positions import OdomOrigin

    try:
        return OdomOrigin.parse(text)
    except ConfigError as err:
        raise argparse.ArgumentTypeError(err.message) from None


def add_odom_origin_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--odom-origin E,N,HEADING_DEG`` (:mod:`terratrac.io.bag_positions`)."""
    group = parser.add_argument_group(
        "ROS 2 positions (--map position=ODOMETRY_TOPIC: x_m, y_m; --map gps=NAVSATFIX_TOPIC: "
        "lat_deg, lon_deg)"
    )
    group.add_argument(
        "--odom-origin",
        type=odom_origin,
        metavar="E,N,HEADING_DEG",
        help="where the odometry frame sits on the map: its origin at easting E, northing N "
        "[m] of the map's projected CRS, its x axis at HEADING_DEG counter-clockwise from "
        "east (0 east, 90 north); the pose of --map position=TOPIC, or else of the "
        "body_speed nav_msgs/Odometry, then gives x_m, y_m (a negative E: "
        "--odom-origin=-5,0,90) (default: none: no position from body_speed, and a "
        "position topic's x, y as they are)",
    )


# -- output paths --------------------------------------------------------------
def check_output_dir(path: Path) -> None:
    """Raise :class:`InputError` (naming ``path``) if its directory does not exist."""
    if not path.parent.is_dir():
        raise InputError(f"output directory '{path.parent}' does not exist", source=str(path))


def check_output_folder(path: Path) -> None:
    """Raise :class:`InputError` (naming ``path``) unless it can be an output folder.

    Its parent must exist and it must not be a file (``map``, ``sweep``: the job
    creates the folder, or writes into the existing one).
    """
    check_output_dir(path)
    if path.exists() and not path.is_dir():
        raise InputError("exists and is not a directory", source=str(path))


def _folder_given() -> str:
    from terratrac.io.writer import WRITER_SUFFIXES

    return f"is a folder: give a file name ending in {' or '.join(WRITER_SUFFIXES)}"


def table_path(text: str) -> Path:
    """Argparse type of a table to write: a path, not a folder (``adir/``)."""
    if text.endswith(("/", os.sep)):
        raise argparse.ArgumentTypeError(f"'{text}' {_folder_given()}")
    return Path(text)


def check_table_path(path: Path, what: str) -> None:
    """Raise :class:`InputError` (naming ``path``) unless it can be a ``.csv`` or ``.parquet`` file.

    Parameters
    ----------
    path
        The output table.
    what
        What it holds, for the message (``"log"``, ``"estimates file"``).
    """
    from terratrac.io.writer import WRITER_SUFFIXES

    if path.is_dir():
        raise InputError(f"{_folder_given()} (e.g. {path / 'out.csv'})", source=str(path))
    if path.suffix.lower() not in WRITER_SUFFIXES:
        raise InputError(f"{what} must be {' or '.join(WRITER_SUFFIXES)}", source=str(path))


def check_figure_path(path: Path) -> None:
    """Raise :class:`InputError` (naming ``path``) unless it is a writable figure path."""
    check_figure_suffix(path)
    check_output_dir(path)


# -- where a job runs ----------------------------------------------------------
def _scheduler_address(text: str) -> str:
    """Argparse type of ``--scheduler``: :func:`terratrac.scheduler.check_scheduler_address`."""
    from terratrac.scheduler import check_scheduler_address

    try:
        return check_scheduler_address(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(exc.message) from None


LocalPool = typing.Literal["threads", "processes"]
"""What a job runs on locally: threads (``map``: its kernel and GDAL release the GIL) or
worker processes (``sweep``)."""

_LOCAL_POOL_HELP: Mapping[str, str] = {
    "threads": "local worker threads in this process (the blocks' compiled kernel and GDAL "
    "release the GIL)",
    "processes": "local worker processes; 1 runs in this process",
}


def add_scheduler_option(parser: argparse.ArgumentParser, pool: LocalPool) -> None:
    """Add ``--scheduler tcp://HOST:PORT`` (default: none, the local ``pool``)."""
    parser.add_argument(
        "--scheduler",
        type=_scheduler_address,
        metavar="tcp://HOST:PORT",
        help=f"a dask.distributed scheduler (default: none, local {pool})",
    )


def add_workers_option(parser: argparse.ArgumentParser, pool: LocalPool) -> None:
    """Add ``--workers N``: local worker threads or processes (default: the machine's cores)."""
    parser.add_argument(
        "--workers",
        type=count,
        metavar="N",
        help=f"{_LOCAL_POOL_HELP[pool]} (default: the machine's cores; ignored with --scheduler)",
    )
