"""Driving scenarios: robot, terrain, speed profile and sensors, from TOML; and :func:`simulate`.

A scenario file (presets in ``terratrac/data/scenarios``, see
:func:`scenario_names`) looks like::

    name = "sandy"
    description = "..."
    robot = "default"            # a robot preset or .toml path, or a [robot] table
    duration_s = 25.0
    seed = 1
    sample_hz = 100.0

    [speed_profile]              # piecewise-linear reference (time_s, speed_mps)
    time_s = [0.0, 3.0, 25.0]
    speed_mps = [0.0, 1.5, 1.5]

    [noise]                      # see terratrac.simulation.sensors
    mode = "paper"
    slip_sigma = 0.005

    [controller]                 # PI speed controller gains
    kp_n_per_mps = 4000.0
    ki_n_per_m = 4000.0
    feedforward = true

    [terrain]                    # a preset name, or a table of segments
    name = "sandy"
    segments = [{ start_m = 0.0, rci_kpa = 200.0, slope_deg = 0.0, name = "sand" }]

Optional top-level keys: ``substeps`` (integrator steps per sample, default 1),
``braking`` (``"resistive"`` or ``"paper"``, see
:mod:`terratrac.simulation.dynamics`) and ``standstill_mps``.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from terratrac.errors import InputError
from terratrac.models._array import FloatArray, as_float
from terratrac.models.axle import FRONT
from terratrac.models.brixius import traction_peak
from terratrac.models.coefficients import COEFFICIENT_SETS
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.presets import preset_names_in, read_preset_or_file
from terratrac.robot import Robot, load_robot, preset_names, robot_from_dict
from terratrac.simulation.dynamics import (
    STANDSTILL_MPS,
    BrakingBranch,
    Controller,
    IntegratorName,
    LongitudinalModel,
    PISpeedController,
    SpeedProfile,
    Trajectory,
    integrate,
)
from terratrac.simulation.sensors import NOISE_MODES, NoiseMode, NoiseModel, measure
from terratrac.terrain import TerrainProfile, terrain_from_dict


@dataclass(frozen=True, slots=True)
class ControllerGains:
    """Gains of the PI speed controller (:class:`~terratrac.simulation.dynamics.PISpeedController`).

    Attributes
    ----------
    kp_n_per_mps
        Proportional gain [N per m/s] on the total traction force.
    ki_n_per_m
        Integral gain [N per m].
    feedforward
        Add mass times reference acceleration to the command.
    """

    kp_n_per_mps: float = 4000.0
    ki_n_per_m: float = 4000.0
    feedforward: bool = True

    def __post_init__(self) -> None:
        for name in ("kp_n_per_mps", "ki_n_per_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} must be >= 0, got {value}")


@dataclass(frozen=True, slots=True)
class Scenario:
    """Everything a simulation run needs.

    Attributes
    ----------
    name
        Identifier.
    robot
        The robot.
    terrain
        Terrain along the path.
    speed_profile
        Reference speed of the velocity controller.
    noise
        Sensor noise.
    duration_s
        Run length [s].
    seed
        Seed of the sensor noise.
    sample_hz
        Sample (and control) rate [Hz].
    controller
        PI controller gains.
    substeps
        Integrator steps per sample period.
    braking
        Form of eq. 5 for S < 0 (``"resistive"`` or ``"paper"``).
    standstill_mps
        Regularization speed near rest [m/s].
    description
        Free text.
    """

    name: str
    robot: Robot
    terrain: TerrainProfile
    speed_profile: SpeedProfile
    noise: NoiseModel = field(default_factory=NoiseModel)
    duration_s: float = 25.0
    seed: int = 0
    sample_hz: float = 100.0
    controller: ControllerGains = field(default_factory=ControllerGains)
    substeps: int = 1
    braking: BrakingBranch = "resistive"
    standstill_mps: float = STANDSTILL_MPS
    description: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InputError(f"duration_s must be positive, got {self.duration_s}")
        if not (math.isfinite(self.sample_hz) and self.sample_hz > 0):
            raise InputError(f"sample_hz must be positive, got {self.sample_hz}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"seed must be an integer >= 0, got {self.seed!r}")
        if (
            isinstance(self.substeps, bool)
            or not isinstance(self.substeps, int)
            or self.substeps < 1
        ):
            raise InputError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        if self.braking not in ("resistive", "paper"):
            raise InputError(f"braking must be 'resistive' or 'paper', got {self.braking!r}")
        if not (math.isfinite(self.standstill_mps) and self.standstill_mps > 0):
            raise InputError(f"standstill_mps must be positive, got {self.standstill_mps}")

    def with_overrides(
        self,
        *,
        duration_s: float | None = None,
        seed: int | None = None,
        noise_mode: NoiseMode | None = None,
    ) -> Scenario:
        """Return a copy with the run length, seed or noise mode replaced (None: keep).

        Parameters
        ----------
        duration_s
            New run length [s].
        seed
            New noise seed.
        noise_mode
            New noise mode (the standard deviations are kept).

        Returns
        -------
        Scenario
            The new, validated scenario.
        """
        noise = self.noise if noise_mode is None else replace(self.noise, mode=noise_mode)
        return replace(
            self,
            duration_s=self.duration_s if duration_s is None else float(duration_s),
            seed=self.seed if seed is None else seed,
            noise=noise,
        )


@dataclass(frozen=True, slots=True)
class SimulationResult:
    """A simulated run: the sensor log of the front-left wheel, its ground truth, and all state.

    The sensor columns describe the **front-left wheel** (left and right are
    identical in this longitudinal model, so it stands for either front wheel).
    The full state of both axles is in :attr:`trajectory`.

    Attributes
    ----------
    scenario
        The scenario that was run.
    time_s
        Sample times [s].
    body_speed_mps
        Measured body speed [m/s] (clean in paper mode).
    wheel_speed_radps
        Measured front-left wheel speed [rad/s] (clean in paper mode).
    slip
        Measured (noisy) slip of the front-left wheel [-] in paper mode, ``None``
        in sensor mode.
    sinkage_m
        Measured sinkage of the front-left wheel [m].
    wheel_load_kn
        Dynamic load of the front-left wheel (eq. 12-13) [kN], clean.
    true_rci_kpa
        True RCI under the front-left wheel [kPa].
    true_mobility_number
        True Bn of the front-left wheel at its dynamic load (eq. 2) [-].
    true_mu_peak, true_slip_peak
        Exact peak of eq. 5 at that Bn (:func:`~terratrac.models.brixius.traction_peak`) [-].
    true_slip
        True slip of the front-left wheel (eq. 1; regularized below
        ``scenario.standstill_mps``) [-].
    true_body_speed_mps
        True body speed [m/s].
    true_sinkage_m
        True Willoughby sinkage of the front-left wheel (eq. 8 at |S|) [m].
    trajectory
        Every recorded internal quantity of both axles (positions, speeds,
        torques, forces, loads, slips, Bn, RCI, slope, drag, acceleration).
    """

    scenario: Scenario
    time_s: FloatArray
    body_speed_mps: FloatArray
    wheel_speed_radps: FloatArray
    slip: FloatArray | None
    sinkage_m: FloatArray
    wheel_load_kn: FloatArray
    true_rci_kpa: FloatArray
    true_mobility_number: FloatArray
    true_mu_peak: FloatArray
    true_slip_peak: FloatArray
    true_slip: FloatArray
    true_body_speed_mps: FloatArray
    true_sinkage_m: FloatArray
    trajectory: Trajectory

    def log_columns(self) -> dict[str, FloatArray]:
        """Return the run as log columns, in the order the log format and the estimator expect.

        Returns
        -------
        dict of str to numpy.ndarray
            ``time_s, body_speed_mps, wheel_speed_radps, [slip], sinkage_m,
            wheel_load_kn, true_rci_kpa, true_mobility_number, true_mu_peak,
            true_slip_peak, true_slip, true_body_speed_mps``; ``slip`` (the noisy
            slip) only in paper mode.
        """
        cols: dict[str, FloatArray] = {
            "time_s": self.time_s,
            "body_speed_mps": self.body_speed_mps,
            "wheel_speed_radps": self.wheel_speed_radps,
        }
        if self.slip is not None:
            cols["slip"] = self.slip
        cols["sinkage_m"] = self.sinkage_m
        cols["wheel_load_kn"] = self.wheel_load_kn
        cols["true_rci_kpa"] = self.true_rci_kpa
        cols["true_mobility_number"] = self.true_mobility_number
        cols["true_mu_peak"] = self.true_mu_peak
        cols["true_slip_peak"] = self.true_slip_peak
        cols["true_slip"] = self.true_slip
        cols["true_body_speed_mps"] = self.true_body_speed_mps
        return cols

    def to_pandas(self) -> Any:
        """Return the log columns as a :class:`pandas.DataFrame` (pandas imported lazily)."""
        # importlib keeps mypy --strict clean without pandas stubs (not in the mypy overrides)
        pd = importlib.import_module("pandas")
        return pd.DataFrame(self.log_columns())


def simulate(
    scenario: Scenario,
    *,
    controller: Controller | None = None,
    method: IntegratorName = "ros2",
    rtol: float = 1e-9,
    atol: float = 1e-10,
) -> SimulationResult:
    """Drive the scenario's robot over its terrain and record its sensors and truth.

    Parameters
    ----------
    scenario
        What to run.
    controller
        Torque controller; default a :class:`PISpeedController` with the
        scenario's gains. It sees the true (noise-free) state, so the dynamics
        does not depend on the noise mode or seed.
    method
        ``"ros2"`` (fast) or ``"radau"`` / ``"bdf"`` (solve_ivp reference).
    rtol, atol
        Tolerances of the solve_ivp reference.

    Returns
    -------
    SimulationResult
        Sensor log, truth and internal state at ``scenario.sample_hz``.
    """
    robot = scenario.robot
    tire = robot.tire
    model = LongitudinalModel(
        robot,
        scenario.terrain,
        standstill_mps=scenario.standstill_mps,
        braking=scenario.braking,
    )
    if controller is None:
        gains = scenario.controller
        controller = PISpeedController(
            robot,
            kp_n_per_mps=gains.kp_n_per_mps,
            ki_n_per_m=gains.ki_n_per_m,
            feedforward=gains.feedforward,
        )
    traj = integrate(
        model,
        controller,
        scenario.speed_profile,
        duration_s=scenario.duration_s,
        sample_hz=scenario.sample_hz,
        substeps=scenario.substeps,
        method=method,
        rtol=rtol,
        atol=atol,
    )
    rci = traj.rci_kpa[:, FRONT]
    bn = traj.mobility[:, FRONT]
    load = traj.load_kn[:, FRONT]
    slip = traj.slip[:, FRONT]
    peak = traction_peak(bn, tire.coefficients)
    sinkage = as_float(
        willoughby_sinkage(
            rci,
            np.abs(slip),
            load,
            tire.width_m,
            tire.diameter_m,
            tire.section_height_m,
            tire.deflection_m,
        )
    )
    meas = measure(
        scenario.noise,
        body_speed_mps=traj.body_speed_mps,
        wheel_speed_radps=traj.wheel_speed_radps[:, FRONT],
        slip=slip,
        sinkage_m=sinkage,
        seed=scenario.seed,
    )
    return SimulationResult(
        scenario=scenario,
        time_s=traj.time_s,
        body_speed_mps=meas.body_speed_mps,
        wheel_speed_radps=meas.wheel_speed_radps,
        slip=meas.slip,
        sinkage_m=meas.sinkage_m,
        wheel_load_kn=load.copy(),
        true_rci_kpa=rci.copy(),
        true_mobility_number=bn.copy(),
        true_mu_peak=as_float(peak.mu_peak).copy(),
        true_slip_peak=as_float(peak.slip_peak).copy(),
        true_slip=slip.copy(),
        true_body_speed_mps=traj.body_speed_mps.copy(),
        true_sinkage_m=sinkage,
        trajectory=traj,
    )


# ---------------------------------------------------------------- TOML reading

_TOP_KEYS = {
    "name",
    "description",
    "robot",
    "terrain",
    "speed_profile",
    "noise",
    "controller",
    "duration_s",
    "seed",
    "sample_hz",
    "substeps",
    "braking",
    "standstill_mps",
}


def _num(
    data: dict[str, Any], key: str, source: str, default: float | None = None, prefix: str = ""
) -> float:
    if key not in data:
        if default is None:
            raise InputError(f"missing key '{prefix}{key}'", source=source)
        return default
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        msg = f"key '{prefix}{key}': expected a number, got {value!r}"
        raise InputError(msg, source=source)
    return float(value)


def _table(data: dict[str, Any], key: str, source: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise InputError(f"key '{key}': expected a table, got {value!r}", source=source)
    return value


def _check_keys(table: dict[str, Any], allowed: set[str], prefix: str, source: str) -> None:
    for k in table:
        if k not in allowed:
            raise InputError(f"unknown key '{prefix}{k}'", source=source)


def _robot(value: Any, source: str) -> Robot:
    try:
        if isinstance(value, str):
            return load_robot(value)
        if isinstance(value, dict):
            return robot_from_dict(value, source=source)
    except InputError as exc:
        raise InputError(f"key 'robot': {exc.message}", source=source) from None
    msg = f"key 'robot': expected a preset name, a path or a table, got {value!r}"
    raise InputError(msg, source=source)


def _speed_profile(data: dict[str, Any], source: str) -> SpeedProfile:
    if "speed_profile" not in data:
        raise InputError("missing key 'speed_profile'", source=source)
    table = _table(data, "speed_profile", source)
    _check_keys(table, {"time_s", "speed_mps"}, "speed_profile.", source)
    columns: list[list[float]] = []
    for key in ("time_s", "speed_mps"):
        values = table.get(key)
        if not isinstance(values, list) or not values:
            msg = f"key 'speed_profile.{key}': expected a non-empty list of numbers"
            raise InputError(msg, source=source)
        for i, v in enumerate(values):
            if isinstance(v, bool) or not isinstance(v, int | float):
                msg = f"key 'speed_profile.{key}[{i}]': expected a number, got {v!r}"
                raise InputError(msg, source=source)
        columns.append([float(v) for v in values])
    try:
        return SpeedProfile(tuple(columns[0]), tuple(columns[1]))
    except InputError as exc:
        raise InputError(f"key 'speed_profile': {exc.message}", source=source) from None


def _noise(data: dict[str, Any], source: str) -> NoiseModel:
    table = _table(data, "noise", source)
    names = {f.name for f in fields(NoiseModel)}
    _check_keys(table, names, "noise.", source)
    mode = table.get("mode", "paper")
    if mode not in NOISE_MODES:
        msg = f"key 'noise.mode': expected one of {', '.join(NOISE_MODES)}, got {mode!r}"
        raise InputError(msg, source=source)
    sigmas = {}
    for k in sorted(names - {"mode"}):
        if k in table:
            value = table[k]
            if isinstance(value, bool) or not isinstance(value, int | float):
                msg = f"key 'noise.{k}': expected a number, got {value!r}"
                raise InputError(msg, source=source)
            sigmas[k] = float(value)
    try:
        return NoiseModel(mode=mode, **sigmas)
    except InputError as exc:
        key = exc.message.split(" ", 1)[0]
        raise InputError(f"key 'noise.{key}': {exc.message}", source=source) from None


def _controller(data: dict[str, Any], source: str) -> ControllerGains:
    table = _table(data, "controller", source)
    _check_keys(table, {"kp_n_per_mps", "ki_n_per_m", "feedforward"}, "controller.", source)
    ff = table.get("feedforward", True)
    if not isinstance(ff, bool):
        msg = f"key 'controller.feedforward': expected true or false, got {ff!r}"
        raise InputError(msg, source=source)
    try:
        return ControllerGains(
            kp_n_per_mps=_num(table, "kp_n_per_mps", source, 4000.0, "controller."),
            ki_n_per_m=_num(table, "ki_n_per_m", source, 4000.0, "controller."),
            feedforward=ff,
        )
    except InputError as exc:
        key = exc.message.split(" ", 1)[0]
        raise InputError(f"key 'controller.{key}': {exc.message}", source=source) from None


def scenario_from_dict(data: dict[str, Any], *, source: str = "<dict>") -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML mapping.

    Parameters
    ----------
    data
        The mapping (format in the module docstring).
    source
        Where it came from, for error messages.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    InputError
        Naming the file and the key, on an unknown or missing key, a wrong type
        or an unphysical value.
    """
    _check_keys(data, _TOP_KEYS, "", source)
    name = data.get("name", Path(source).stem)
    description = data.get("description", "")
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str):
            raise InputError(f"key '{key}': expected a string, got {value!r}", source=source)
    if "terrain" not in data:
        raise InputError("missing key 'terrain'", source=source)
    terrain = terrain_from_dict(data["terrain"], source=source, key="terrain")
    robot = _robot(data.get("robot", "default"), source)
    ints: dict[str, int] = {}
    for key, default in (("seed", 0), ("substeps", 1)):
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"key '{key}': expected an integer, got {value!r}", source=source)
        ints[key] = value
    braking = data.get("braking", "resistive")
    if braking not in ("resistive", "paper"):
        msg = f"key 'braking': expected 'resistive' or 'paper', got {braking!r}"
        raise InputError(msg, source=source)
    values = {
        "duration_s": _num(data, "duration_s", source),
        "sample_hz": _num(data, "sample_hz", source, 100.0),
        "standstill_mps": _num(data, "standstill_mps", source, STANDSTILL_MPS),
    }
    speed_profile = _speed_profile(data, source)
    noise = _noise(data, source)
    controller = _controller(data, source)
    for key in ("duration_s", "sample_hz", "standstill_mps"):
        if not (math.isfinite(values[key]) and values[key] > 0):
            msg = f"key '{key}': must be positive, got {values[key]}"
            raise InputError(msg, source=source)
    if ints["seed"] < 0 or ints["substeps"] < 1:
        raise InputError("key 'seed' must be >= 0 and 'substeps' >= 1", source=source)
    return Scenario(
        name=name,
        robot=robot,
        terrain=terrain,
        speed_profile=speed_profile,
        noise=noise,
        controller=controller,
        braking=braking,
        description=description,
        seed=ints["seed"],
        substeps=ints["substeps"],
        **values,
    )


def scenario_names() -> list[str]:
    """Names of the scenario presets shipped with terratrac."""
    return preset_names_in("scenarios")


def load_scenario(
    name_or_path: str | Path,
    *,
    duration_s: float | None = None,
    seed: int | None = None,
    noise_mode: NoiseMode | None = None,
) -> Scenario:
    """Load a scenario preset by name, or a scenario TOML file by path.

    Parameters
    ----------
    name_or_path
        A preset name (:func:`scenario_names`) or a path to a ``.toml`` file.
    duration_s, seed, noise_mode
        Optional overrides (see :meth:`Scenario.with_overrides`).

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    InputError
        If the preset or file is unknown or unreadable, not TOML, or invalid
        (the message names the file and the key).
    """
    data, source = read_preset_or_file(name_or_path, "scenarios", "scenario")
    scenario = scenario_from_dict(data, source=source)
    try:
        return scenario.with_overrides(duration_s=duration_s, seed=seed, noise_mode=noise_mode)
    except InputError as exc:
        raise InputError(f"override: {exc.message}", source=source) from None


# ---------------------------------------------------------------- TOML writing


def _toml_value(value: Any) -> str:  # noqa: PLR0911 - one return per TOML type
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")


def _robot_table(robot: Robot) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in fields(Robot):
        value = getattr(robot, f.name)
        if f.name == "tire" or value is None:
            continue
        out[f.name] = value
    tire = robot.tire
    tire_table: dict[str, Any] = {
        "width_m": tire.width_m,
        "diameter_m": tire.diameter_m,
        "section_height_m": tire.section_height_m,
        "deflection_m": tire.deflection_m,
    }
    co = tire.coefficients
    if COEFFICIENT_SETS.get(co.name) == co:
        tire_table["type"] = co.name
    else:
        tire_table["coefficients"] = {
            "c1": co.c1,
            "c2": co.c2,
            "c3": co.c3,
            "c4": co.c4,
            "c5": co.c5,
            "c6": co.c6,
            "name": co.name,
            "source": co.source,
        }
    out["tire"] = tire_table
    return out


def scenario_to_toml(scenario: Scenario) -> str:
    """Write a scenario as TOML text that :func:`load_scenario` reads back equal.

    Parameters
    ----------
    scenario
        The scenario.

    Returns
    -------
    str
        TOML text.
    """
    lines = [
        f"name = {_toml_value(scenario.name)}",
        f"description = {_toml_value(scenario.description)}",
    ]
    robot = scenario.robot
    robot_is_preset = robot.name in preset_names() and load_robot(robot.name) == robot
    if robot_is_preset:
        lines.append(f"robot = {_toml_value(robot.name)}")
    lines += [
        f"duration_s = {_toml_value(float(scenario.duration_s))}",
        f"seed = {scenario.seed}",
        f"sample_hz = {_toml_value(float(scenario.sample_hz))}",
        f"substeps = {scenario.substeps}",
        f"braking = {_toml_value(scenario.braking)}",
        f"standstill_mps = {_toml_value(float(scenario.standstill_mps))}",
        "",
        "[speed_profile]",
        f"time_s = {_toml_value(list(scenario.speed_profile.time_s))}",
        f"speed_mps = {_toml_value(list(scenario.speed_profile.speed_mps))}",
        "",
        "[noise]",
    ]
    for f in fields(NoiseModel):
        value = getattr(scenario.noise, f.name)
        lines.append(f"{f.name} = {_toml_value(value if f.name == 'mode' else float(value))}")
    gains = scenario.controller
    lines += [
        "",
        "[controller]",
        f"kp_n_per_mps = {_toml_value(float(gains.kp_n_per_mps))}",
        f"ki_n_per_m = {_toml_value(float(gains.ki_n_per_m))}",
        f"feedforward = {_toml_value(gains.feedforward)}",
        "",
        "[terrain]",
        f"name = {_toml_value(scenario.terrain.name)}",
        "segments = [",
    ]
    lines += [f"    {_toml_value(seg)}," for seg in scenario.terrain.to_dict()["segments"]]
    lines.append("]")
    if not robot_is_preset:
        table = _robot_table(robot)
        tire = table.pop("tire")
        lines += ["", "[robot]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
        coeffs = tire.pop("coefficients", None)
        lines += ["", "[robot.tire]"] + [f"{k} = {_toml_value(v)}" for k, v in tire.items()]
        if coeffs is not None:
            lines += ["", "[robot.tire.coefficients]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in coeffs.items()]
    return "\n".join(lines) + "\n"
