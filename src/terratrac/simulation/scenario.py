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
    slip_noise = 0.005

    [controller]                 # PI speed controller gains
    kp_n_per_mps = 4000.0
    ki_n_per_m = 4000.0
    feedforward = true

    [terrain]                    # a preset name, or a table of segments
    name = "sandy"
    segments = [{ start_m = 0.0, rci_kpa = 200.0, slope_deg = 0.0, name = "sand" }]

Open loop, for checking the physics: instead of ``[speed_profile]`` a scenario
may give a wheel-torque profile, applied to every wheel (clipped by the drive's
torque-speed envelope), and an initial speed (the wheels then roll without slip)::

    initial_speed_mps = 2.0
    [torque_profile]             # piecewise-linear (time_s, torque_nm); 0 = coast-down
    time_s = [0.0]
    torque_nm = [0.0]

Exactly one of ``[speed_profile]`` and ``[torque_profile]`` is required.

Optional top-level keys: ``initial_speed_mps`` (default 0: at rest),
``substeps`` (integrator steps per sample, default 1), ``traction_form``
(``"physical"``, the default, or ``"paper"``: the paper's eq. 16 with the net
traction and the mirrored braking of eq. 5, see
:mod:`terratrac.simulation.dynamics`), ``standstill_mps``,
``relaxation_length_m`` and ``contact_damping_s`` (the contact's slip relaxation)
and ``stall_time_s`` (end an immobilised run after this long; 0 never ends it).

Truths beyond the estimator's model (the mismatch suite's): a ``[ground]`` table sets how the
ground really sinks (``static_sinkage_m``, ``sinkage_exponent``;
:mod:`terratrac.simulation.ground`) and, with a ``[ground.traction]`` table, how it
pulls: the Bekker-Wong driven wheel tabulated against slip and load in place of
eq. 3-5 and eq. 8 (:class:`~terratrac.simulation.ground.BekkerGround`; the truth
columns are then the table's), and ``[noise]`` takes a laser offset and
scale error (``sinkage_offset_m``, ``sinkage_scale``) beside its noise; ``measured_axle =
"rear"`` logs a rear wheel, which runs in the front wheels' ruts
(``[ground] rear_passes``).

What the log holds (the torque route's inputs too): ``log_torque = true`` adds each logged wheel's
measured torque ``wheel_torque_nm`` and, when the robot has a torque constant
(``Robot.motor_torque_constant_nm_per_a``), its motor current ``motor_current_a``
(noise, bias and quantisation of :mod:`terratrac.simulation.sensors`), with the
truth ``true_torque_nm``; ``log_wheels = "all"`` logs the four wheels ``fl, fr,
rl, rr`` with the column names of :mod:`terratrac.models.axle`
(:meth:`SimulationResult.four_wheel_columns`); ``log_imu = true`` adds the body's
inertial measurement unit: ``imu_accel_x_mps2``, the forward accelerometer's
specific force ``dV/dt + g sin(beta)``, and ``pitch_deg``, the pitch nose up, each
with the bias and noise of ``[noise]``'s ``imu_*`` keys
(:func:`~terratrac.simulation.sensors.measure_imu`), with the truths
``true_imu_accel_x_mps2`` and ``true_pitch_deg``. The defaults (``false``,
``"one"``, ``false``) give the one-wheel log of the paper, bit for bit as before.

The file is read, checked and written by the schema engine of
:mod:`terratrac.config` from the declarations on :class:`Scenario`,
:class:`ControllerGains`, :class:`~terratrac.simulation.sensors.NoiseModel`,
:class:`~terratrac.robot.Robot` and :class:`~terratrac.terrain.TerrainProfile`;
every error is a :class:`~terratrac.errors.ConfigError` naming the file and the
key path (``sandy.toml: terrain.segments[0].rci_kpa: must be > 0, got 0.0``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np

from terratrac.config import (
    ByName,
    Interval,
    KeyRequired,
    NonNegative,
    Positive,
    Unit,
    parse,
    replace_keys,
    to_toml,
    validate,
)
from terratrac.errors import ConfigError
from terratrac.models.arrays import FloatArray, as_float
from terratrac.models.axle import FRONT, REAR, WHEEL_AXLE, WHEEL_POSITIONS, wheel_column
from terratrac.models.brixius import TractionForm, TractionPeak, mobility_number, traction_peak
from terratrac.models.traction_table import TractionTable
from terratrac.presets import preset_names_in, read_preset_or_file
from terratrac.results import DataFrame, import_pandas
from terratrac.robot import Robot, load_robot, robot_preset_name
from terratrac.simulation.control import (
    Controller,
    OpenLoopTorque,
    PISpeedController,
    SpeedProfile,
    TorqueProfile,
)
from terratrac.simulation.dynamics import (
    CONTACT_DAMPING_S,
    RELAXATION_LENGTH_M,
    STALL_TIME_S,
    STANDSTILL_MPS,
    IntegratorName,
    LongitudinalModel,
    Trajectory,
    integrate,
    rest_state,
)
from terratrac.simulation.ground import GroundModel
from terratrac.simulation.sensors import (
    Measurements,
    NoiseMode,
    NoiseModel,
    measure,
    measure_imu,
    specific_force_mps2,
)
from terratrac.terrain import TerrainProfile, terrain_preset

IMU_STREAM = len(WHEEL_POSITIONS)
"""The IMU's noise stream: child 4 of ``numpy.random.SeedSequence(seed)`` (the wheels: 0-3)."""

LogWheels = Literal["one", "all"]
"""Which wheels a simulated log holds: the measured one, or all four (``fl, fr, rl, rr``)."""


@dataclass(frozen=True, slots=True)
class ControllerGains:
    """Gains of the PI speed controller (:class:`~terratrac.simulation.control.PISpeedController`).

    Attributes
    ----------
    kp_n_per_mps
        Proportional gain [N per m/s] on the total traction force.
    ki_n_per_m
        Integral gain [N per m].
    feedforward
        Add mass times reference acceleration to the command.
    """

    kp_n_per_mps: Annotated[float, NonNegative, Unit("N/(m/s)")] = 4000.0
    ki_n_per_m: Annotated[float, NonNegative, Unit("N/m")] = 4000.0
    feedforward: bool = True

    def __post_init__(self) -> None:
        validate(self)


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
        Reference speed of the velocity controller (or None with a torque profile).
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
    traction_form
        ``"physical"`` (default) or ``"paper"`` (eq. 16 with mu W, eq. 5 mirrored).
    standstill_mps
        Speed below which the motion resistance fades through rest [m/s].
    torque_profile
        Open-loop wheel torque, instead of a speed profile (or None).
    initial_speed_mps
        Body speed at the start [m/s]; the wheels roll without slip.
    relaxation_length_m
        Relaxation length of the contact slip [m].
    contact_damping_s
        Damping time of the contact [s].
    stall_time_s
        End the run once it has been immobilised this long [s]; 0: never.
    ground
        How the ground really sinks (:class:`~terratrac.simulation.ground.GroundModel`;
        default eq. 8 exactly).
    measured_axle
        The axle whose left wheel the log describes: ``"front"`` (default, the
        paper's) or ``"rear"`` (running in the front wheels' ruts).
    log_torque
        Log the measured wheel torque (and the motor current, when the robot
        has a torque constant) of each logged wheel.
    log_wheels
        ``"one"`` (default): the measured wheel, unsuffixed columns; ``"all"``:
        the four wheels, ``<quantity>_<position>`` columns.
    log_imu
        Log the body's IMU: the forward specific force and the pitch
        (:func:`~terratrac.simulation.sensors.measure_imu`).
    description
        Free text.
    """

    name: str
    robot: Annotated[Robot, ByName(load_robot, robot_preset_name)]
    terrain: Annotated[TerrainProfile, ByName(terrain_preset)]
    speed_profile: SpeedProfile | None = None
    noise: NoiseModel = field(default_factory=NoiseModel)
    duration_s: Annotated[float, Positive, Unit("s"), KeyRequired()] = 25.0
    seed: Annotated[int, Interval(0, None, closed="left")] = 0
    sample_hz: Annotated[float, Positive, Unit("Hz")] = 100.0
    controller: ControllerGains = field(default_factory=ControllerGains)
    substeps: Annotated[int, Interval(1, None, closed="left")] = 1
    traction_form: TractionForm = "physical"
    standstill_mps: Annotated[float, Positive, Unit("m/s")] = STANDSTILL_MPS
    description: str = ""
    torque_profile: TorqueProfile | None = None
    initial_speed_mps: Annotated[float, Interval(-50.0, 50.0), Unit("m/s")] = 0.0
    relaxation_length_m: Annotated[float, Positive, Unit("m")] = RELAXATION_LENGTH_M
    contact_damping_s: Annotated[float, NonNegative, Unit("s")] = CONTACT_DAMPING_S
    stall_time_s: Annotated[float, NonNegative, Unit("s")] = STALL_TIME_S
    ground: GroundModel = field(default_factory=GroundModel)
    measured_axle: Literal["front", "rear"] = "front"
    log_torque: bool = False
    log_wheels: LogWheels = "one"
    log_imu: bool = False

    def __post_init__(self) -> None:
        validate(self)
        if (self.speed_profile is None) == (self.torque_profile is None):
            given = "both" if self.speed_profile is not None else "neither"
            msg = f"give exactly one of [speed_profile] and [torque_profile], got {given}"
            raise ConfigError(msg, key="speed_profile")

    def with_overrides(
        self,
        *,
        duration_s: float | None = None,
        seed: int | None = None,
        noise_mode: NoiseMode | None = None,
        log_torque: bool | None = None,
        log_wheels: LogWheels | None = None,
        log_imu: bool | None = None,
        imu_accel_bias_mps2: float | None = None,
        imu_accel_noise_mps2: float | None = None,
        imu_pitch_bias_deg: float | None = None,
        imu_pitch_noise_deg: float | None = None,
    ) -> Scenario:
        """Return a copy with the run length, seed, noise or log layout replaced (None: keep).

        Parameters
        ----------
        duration_s
            New run length [s].
        seed
            New noise seed.
        noise_mode
            New noise mode (the standard deviations are kept).
        log_torque
            Log the wheel torque and motor current.
        log_wheels
            ``"one"`` or ``"all"`` wheels in the log.
        log_imu
            Log the IMU's forward specific force and pitch.
        imu_accel_bias_mps2, imu_accel_noise_mps2
            The accelerometer's bias and noise [m/s^2].
        imu_pitch_bias_deg, imu_pitch_noise_deg
            The IMU pitch's bias and noise [deg].

        Returns
        -------
        Scenario
            The new, validated scenario.

        Raises
        ------
        ConfigError
            On an invalid value, naming its key path (:data:`SCENARIO_OVERRIDES`).
        """
        overrides = {
            "duration_s": duration_s,
            "seed": seed,
            "noise_mode": noise_mode,
            "log_torque": log_torque,
            "log_wheels": log_wheels,
            "log_imu": log_imu,
            "imu_accel_bias_mps2": imu_accel_bias_mps2,
            "imu_accel_noise_mps2": imu_accel_noise_mps2,
            "imu_pitch_bias_deg": imu_pitch_bias_deg,
            "imu_pitch_noise_deg": imu_pitch_noise_deg,
        }
        changes = {SCENARIO_OVERRIDES[k]: v for k, v in overrides.items() if v is not None}
        return replace_keys(self, changes)


SCENARIO_OVERRIDES: dict[str, str] = {
    "duration_s": "duration_s",
    "seed": "seed",
    "noise_mode": "noise.mode",
    "log_torque": "log_torque",
    "log_wheels": "log_wheels",
    "log_imu": "log_imu",
    "imu_accel_bias_mps2": "noise.imu_accel_bias_mps2",
    "imu_accel_noise_mps2": "noise.imu_accel_noise_mps2",
    "imu_pitch_bias_deg": "noise.imu_pitch_bias_deg",
    "imu_pitch_noise_deg": "noise.imu_pitch_noise_deg",
}
"""Key path of each argument of :meth:`Scenario.with_overrides` (``noise_mode`` -> ``noise.mode``).

A :class:`~terratrac.errors.ConfigError` from ``with_overrides`` names the key
path; the command line inverts this mapping to name the flag.
"""


@dataclass(frozen=True, slots=True)
class SimulationResult:
    """A simulated run: the sensor log of the front-left wheel, its ground truth, and all state.

    The sensor columns describe the **front-left wheel** (or the rear-left one with
    ``measured_axle = "rear"``; left and right are
    identical in this longitudinal model, so it stands for either front wheel).
    The full state of both axles is in :attr:`trajectory`. With ``log_wheels =
    "all"`` :attr:`wheels` holds the readings of all four wheels and
    :meth:`log_columns` is the four-wheel log (:meth:`four_wheel_columns`).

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
        Exact peak of eq. 5 at that Bn (:func:`~terratrac.models.brixius.traction_peak`),
        or with a ``[ground.traction]`` law its table's DP/W peak at the wheel's load
        (:meth:`~terratrac.models.traction_table.TractionTable.peak`) [-].
    true_slip
        True contact slip of the front-left wheel (eq. 1 in steady state, relaxed
        through transients and rest, :mod:`terratrac.simulation.dynamics`) [-].
    true_body_speed_mps
        True body speed [m/s].
    true_sinkage_m
        True sinkage of the front-left wheel [m]: eq. 8 at |S|, or the scenario's
        ``[ground]`` law.
    trajectory
        Every recorded internal quantity of both axles (positions, speeds,
        torques, forces, loads, slips, Bn, RCI, slope, drag, acceleration).
    wheel_torque_nm
        Measured (noisy) torque of the logged wheel [N m]; ``None`` unless the
        scenario's ``log_torque``.
    motor_current_a
        Measured motor current of the logged wheel [A] (noise, bias, quantum);
        ``None`` unless ``log_torque`` and the robot has a torque constant.
    wheels
        With ``log_wheels = "all"``: the readings of each wheel position
        (``fl, fr, rl, rr``), else ``None``; see :meth:`four_wheel_columns`.
    imu_accel_x_mps2
        Measured forward specific force ``dV/dt + g sin(beta)`` with its bias
        and noise [m/s^2]; ``None`` unless the scenario's ``log_imu``.
    imu_pitch_deg
        Measured pitch, nose up, with its bias and noise [deg]; ``None``
        unless ``log_imu``.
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
    wheel_torque_nm: FloatArray | None = None
    motor_current_a: FloatArray | None = None
    wheels: Mapping[str, Measurements] | None = None
    imu_accel_x_mps2: FloatArray | None = None
    imu_pitch_deg: FloatArray | None = None

    @property
    def axle(self) -> int:
        """Axle index of the logged wheel of the one-wheel log (``FRONT`` or ``REAR``)."""
        return REAR if self.scenario.measured_axle == "rear" else FRONT

    @property
    def true_torque_nm(self) -> FloatArray:
        """True torque the drive delivers to the logged wheel [N m] (the trajectory's)."""
        return self.trajectory.torque_nm[:, self.axle]

    def imu_columns(self) -> dict[str, FloatArray]:
        """Return the IMU's measured columns, ``imu_accel_x_mps2`` and ``pitch_deg`` (or none)."""
        if self.imu_accel_x_mps2 is None or self.imu_pitch_deg is None:
            return {}
        return {"imu_accel_x_mps2": self.imu_accel_x_mps2, "pitch_deg": self.imu_pitch_deg}

    def imu_truth_columns(self) -> dict[str, FloatArray]:
        """Return the IMU's truths, ``true_imu_accel_x_mps2`` and ``true_pitch_deg`` (or none)."""
        if self.imu_accel_x_mps2 is None:
            return {}
        traj = self.trajectory
        return {
            "true_imu_accel_x_mps2": specific_force_mps2(traj.acceleration_mps2, traj.slope_deg),
            "true_pitch_deg": traj.slope_deg.copy(),
        }

    def log_columns(self) -> dict[str, FloatArray]:
        """Return the run as log columns, in the order the log format and the estimator expect.

        Returns
        -------
        dict of str to numpy.ndarray
            With ``log_wheels = "one"``: ``time_s, body_speed_mps,
            wheel_speed_radps, [slip], sinkage_m, wheel_load_kn,
            [wheel_torque_nm, [motor_current_a]], true_rci_kpa,
            true_mobility_number, true_mu_peak, true_slip_peak, true_slip,
            true_body_speed_mps, [true_torque_nm]``: ``slip`` (the noisy slip)
            only in paper mode, the torque columns only with ``log_torque``, the
            current only when the robot has a torque constant; with ``log_imu``
            ``imu_accel_x_mps2, pitch_deg`` after the wheel's columns and
            ``true_imu_accel_x_mps2, true_pitch_deg`` at the end
            (:meth:`imu_columns`, :meth:`imu_truth_columns`). With
            ``log_wheels = "all"``: :meth:`four_wheel_columns`.
        """
        if self.wheels is not None:
            return self.four_wheel_columns()
        cols: dict[str, FloatArray] = {
            "time_s": self.time_s,
            "body_speed_mps": self.body_speed_mps,
            "wheel_speed_radps": self.wheel_speed_radps,
        }
        if self.slip is not None:
            cols["slip"] = self.slip
        cols["sinkage_m"] = self.sinkage_m
        cols["wheel_load_kn"] = self.wheel_load_kn
        if self.wheel_torque_nm is not None:
            cols["wheel_torque_nm"] = self.wheel_torque_nm
        if self.motor_current_a is not None:
            cols["motor_current_a"] = self.motor_current_a
        cols.update(self.imu_columns())
        cols["true_rci_kpa"] = self.true_rci_kpa
        cols["true_mobility_number"] = self.true_mobility_number
        cols["true_mu_peak"] = self.true_mu_peak
        cols["true_slip_peak"] = self.true_slip_peak
        cols["true_slip"] = self.true_slip
        cols["true_body_speed_mps"] = self.true_body_speed_mps
        if self.scenario.log_torque:
            cols["true_torque_nm"] = self.true_torque_nm.copy()
        cols.update(self.imu_truth_columns())
        return cols

    def four_wheel_columns(self) -> dict[str, FloatArray]:
        """Return the run as a four-wheel log: body columns, then per-wheel columns, then truth.

        Left and right wheels of an axle have the same true signals (the
        longitudinal model has no yaw or roll) and independent noise (see
        :func:`simulate`).

        Returns
        -------
        dict of str to numpy.ndarray
            * body: ``time_s``, ``body_speed_mps`` (measured), ``body_accel_mps2``
              (the true dV/dt of eq. 10, clean) and ``pitch_deg`` (the body's
              true pitch from the heights under its axles, clean; with
              ``log_imu`` the IMU's measured pitch, followed by its
              ``imu_accel_x_mps2``);
            * for each quantity, the wheels ``fl, fr, rl, rr`` in turn:
              ``wheel_speed_radps_<pos>``, ``slip_<pos>`` (paper mode),
              ``sinkage_m_<pos>`` (the rear wheels in the front wheels' ruts, the
              scenario's ``[ground]`` law), ``wheel_load_kn_<pos>`` (eq. 12-13,
              clean) and with ``log_torque`` ``wheel_torque_nm_<pos>`` and, when
              the robot has a torque constant, ``motor_current_a_<pos>``;
            * truth: ``true_rci_kpa`` (under the front axle),
              ``true_mobility_number_<pos>``, ``true_mu_peak_<pos>``,
              ``true_slip_peak_<pos>`` (eq. 2 and the exact peak of eq. 5 at
              each wheel's dynamic load, or the ``[ground.traction]`` table's
              DP/W peak at it), ``true_slip_<pos>``,
              ``true_torque_nm_<pos>``, then ``true_mu_peak`` and
              ``true_slip_peak`` at the robot's static wheel load (the soil's
              peak, for scoring one fused soil estimate) and
              ``true_body_speed_mps``, then with ``log_imu``
              ``true_imu_accel_x_mps2`` and ``true_pitch_deg``.

        Raises
        ------
        ValueError
            If the run was not simulated with ``log_wheels = "all"``.
        """
        if self.wheels is None:
            msg = "log_wheels must be 'all' for a four-wheel log"
            raise ValueError(msg)
        traj = self.trajectory
        wheels = self.wheels
        cols: dict[str, FloatArray] = {
            "time_s": self.time_s,
            "body_speed_mps": self.body_speed_mps,
            "body_accel_mps2": traj.acceleration_mps2.copy(),
            "pitch_deg": traj.slope_deg.copy(),
        }
        imu = self.imu_columns()
        if imu:
            cols["pitch_deg"] = imu.pop("pitch_deg")
            cols.update(imu)

        def measured(name: str, reading: Callable[[Measurements], FloatArray | None]) -> None:
            for pos in WHEEL_POSITIONS:
                value = reading(wheels[pos])
                if value is not None:
                    cols[wheel_column(name, pos)] = value

        def per_axle(name: str, by_axle: FloatArray) -> None:
            for pos in WHEEL_POSITIONS:
                cols[wheel_column(name, pos)] = by_axle[:, WHEEL_AXLE[pos]].copy()

        measured("wheel_speed_radps", lambda m: m.wheel_speed_radps)
        measured("slip", lambda m: m.slip)
        measured("sinkage_m", lambda m: m.sinkage_m)
        per_axle("wheel_load_kn", traj.load_kn)
        measured("wheel_torque_nm", lambda m: m.wheel_torque_nm)
        measured("motor_current_a", lambda m: m.motor_current_a)
        cols["true_rci_kpa"] = traj.rci_kpa[:, FRONT].copy()
        robot = self.scenario.robot
        table = self.scenario.ground.table_for(robot)
        mu, sp = _true_peak(robot, table, traj.mobility_number, traj.load_kn)
        per_axle("true_mobility_number", traj.mobility_number)
        per_axle("true_mu_peak", mu)
        per_axle("true_slip_peak", sp)
        per_axle("true_slip", traj.slip)
        per_axle("true_torque_nm", traj.torque_nm)
        static_load = np.full(len(self.time_s), robot.wheel_load_kn)
        static_bn = _static_load_bn(robot, traj.rci_kpa[:, FRONT])
        mu0, sp0 = _true_peak(robot, table, static_bn, static_load)
        cols["true_mu_peak"] = mu0.copy()
        cols["true_slip_peak"] = sp0.copy()
        cols["true_body_speed_mps"] = self.true_body_speed_mps
        cols.update(self.imu_truth_columns())
        return cols

    def to_pandas(self) -> DataFrame:
        """Return the log columns as a :class:`pandas.DataFrame` (pandas imported lazily)."""
        return import_pandas().DataFrame(self.log_columns())


def _static_load_bn(robot: Robot, rci_kpa: FloatArray) -> FloatArray:
    """Return the Bn (eq. 2) of the static wheel load on ``rci_kpa``."""
    tire = robot.tire
    bn = mobility_number(
        rci_kpa,
        tire.width_m,
        tire.diameter_m,
        robot.wheel_load_kn,
        tire.section_height_m,
        tire.deflection_m,
    )
    return as_float(bn)


def _true_peak(
    robot: Robot, table: TractionTable | None, bn: FloatArray, load_kn: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Return the ground's true ``(mu_p, S_p)``: eq. 5's peak at Bn, or the table's at the load.

    The table's is the numerical maximum of its DP/W over the slip
    (:meth:`~terratrac.models.traction_table.TractionTable.peak`).
    """
    if table is not None:
        return table.peak(1000.0 * load_kn)
    peak: TractionPeak = traction_peak(bn, robot.tire.coefficients)
    return as_float(peak.mu_peak).copy(), as_float(peak.slip_peak).copy()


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
        scenario's gains (or the open-loop torque profile). It sees the true
        (noise-free) state, so the dynamics does not depend on the noise mode
        or seed.
    method
        ``"ros2"`` (fast) or ``"radau"`` / ``"bdf"`` (solve_ivp reference).
    rtol, atol
        Tolerances of the solve_ivp reference.

    Returns
    -------
    SimulationResult
        Sensor log, truth and internal state at ``scenario.sample_hz``.

    Notes
    -----
    The noise of the logged wheel of the one-wheel log (front-left, or
    rear-left with ``measured_axle = "rear"``) and of the body speed is drawn
    from ``default_rng(seed)`` (:func:`~terratrac.simulation.sensors.measure`),
    the torque and current after the speeds and sinkage. With ``log_wheels =
    "all"`` that wheel keeps exactly these readings, and the wheel at position
    i of :data:`~terratrac.models.axle.WHEEL_POSITIONS` of the other three
    draws from child i of ``numpy.random.SeedSequence(seed).spawn(4)``: an
    independent stream per wheel, so left and right wheels, which share their
    true signals, have independent noise. The IMU of ``log_imu`` draws from
    child 4 (:data:`IMU_STREAM`), so no other reading depends on it.
    """
    robot = scenario.robot
    table = scenario.ground.table_for(robot)
    model = LongitudinalModel(
        robot,
        scenario.terrain,
        traction_form=scenario.traction_form,
        standstill_mps=scenario.standstill_mps,
        relaxation_length_m=scenario.relaxation_length_m,
        contact_damping_s=scenario.contact_damping_s,
        traction_table=table,
    )
    if controller is None and scenario.torque_profile is not None:
        controller = OpenLoopTorque(scenario.torque_profile)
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
        initial_state=rest_state(scenario.initial_speed_mps, robot.radius_m),
        stall_time_s=scenario.stall_time_s or None,
        method=method,
        rtol=rtol,
        atol=atol,
    )
    axle = REAR if scenario.measured_axle == "rear" else FRONT
    rci = traj.rci_kpa[:, axle]
    bn = traj.mobility_number[:, axle]
    load = traj.load_kn[:, axle]
    slip = traj.slip[:, axle]
    mu_peak, slip_peak = _true_peak(robot, table, bn, load)
    sinkage = _true_sinkage(scenario, traj, axle, table)
    meas = _measure_axle(scenario, traj, axle, scenario.seed, sinkage)
    wheels: dict[str, Measurements] | None = None
    if scenario.log_wheels == "all":
        logged = "rl" if axle == REAR else "fl"
        streams = np.random.SeedSequence(scenario.seed).spawn(len(WHEEL_POSITIONS))
        wheels = {
            pos: meas
            if pos == logged
            else _measure_axle(
                scenario,
                traj,
                WHEEL_AXLE[pos],
                streams[i],
                _true_sinkage(scenario, traj, WHEEL_AXLE[pos], table),
            )
            for i, pos in enumerate(WHEEL_POSITIONS)
        }
    imu: tuple[FloatArray, FloatArray] | tuple[None, None] = (None, None)
    if scenario.log_imu:
        imu = measure_imu(
            scenario.noise,
            acceleration_mps2=traj.acceleration_mps2,
            pitch_deg=traj.slope_deg,
            seed=np.random.SeedSequence(scenario.seed, spawn_key=(IMU_STREAM,)),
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
        true_mu_peak=mu_peak,
        true_slip_peak=slip_peak,
        true_slip=slip.copy(),
        true_body_speed_mps=traj.body_speed_mps.copy(),
        true_sinkage_m=sinkage,
        trajectory=traj,
        wheel_torque_nm=meas.wheel_torque_nm,
        motor_current_a=meas.motor_current_a,
        wheels=wheels,
        imu_accel_x_mps2=imu[0],
        imu_pitch_deg=imu[1],
    )


def _true_sinkage(
    scenario: Scenario, traj: Trajectory, axle: int, table: TractionTable | None
) -> FloatArray:
    """Return the true sinkage of one wheel of an axle [m]: the ground's law, or the table's."""
    slip = traj.slip[:, axle]
    load = traj.load_kn[:, axle]
    if table is not None:
        return table.sinkage_at(slip, 1000.0 * load)
    rci = traj.rci_kpa[:, axle]
    return scenario.ground.sinkage_m(rci, slip, load, scenario.robot.tire, rear=axle == REAR)


def _measure_axle(
    scenario: Scenario,
    traj: Trajectory,
    axle: int,
    seed: int | np.random.SeedSequence,
    sinkage_m: FloatArray,
) -> Measurements:
    """Return the readings of one wheel of an axle, whose true sinkage is ``sinkage_m``."""
    robot = scenario.robot
    slip = traj.slip[:, axle]
    return measure(
        scenario.noise,
        body_speed_mps=traj.body_speed_mps,
        wheel_speed_radps=traj.wheel_speed_radps[:, axle],
        slip=slip,
        sinkage_m=sinkage_m,
        seed=seed,
        torque_nm=traj.torque_nm[:, axle] if scenario.log_torque else None,
        torque_constant_nm_per_a=robot.motor_torque_constant_nm_per_a,
        gear_ratio=robot.gear_ratio,
    )


# ---------------------------------------------------------------- TOML reading and writing


def scenario_from_dict(data: Mapping[str, object], *, source: str = "<dict>") -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML mapping.

    Parameters
    ----------
    data
        The mapping (format in the module docstring). ``name`` defaults to the
        stem of ``source``, ``robot`` to the ``default`` preset.
    source
        Where it came from, for error messages.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ConfigError
        Naming the file and the key path, on an unknown or missing key, a wrong
        type or an unphysical value.
    """
    document = {"name": Path(source).stem, "robot": "default", **data}
    return parse(Scenario, document, source=source)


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
    ConfigError
        If the preset or file is unknown or unreadable, not TOML, or invalid
        (the message names the file and the key path; for an override, the
        source is ``"override of <file>"``).
    """
    data, source = read_preset_or_file(name_or_path, "scenarios", "scenario")
    scenario = scenario_from_dict(data, source=source)
    try:
        return scenario.with_overrides(duration_s=duration_s, seed=seed, noise_mode=noise_mode)
    except ConfigError as exc:
        raise ConfigError(exc.message, key=exc.key, source=f"override of {source}") from None


def scenario_to_toml(scenario: Scenario) -> str:
    """Write a scenario as TOML text that :func:`load_scenario` reads back equal.

    The robot is written as its preset name when it equals that preset, else
    as a ``[robot]`` table; the terrain always as a table.

    Parameters
    ----------
    scenario
        The scenario.

    Returns
    -------
    str
        TOML text (written by ``tomli-w``, :func:`terratrac.config.to_toml`).
    """
    return to_toml(scenario)
