"""Traction control: hold each axle's slip at the live estimate of S_p (paper eq. 1, 3-5, 16, 17).

The velocity (PI) controller asks for a total traction force and splits it
equally over the wheels. On soft ground it may ask for more than the ground can
take. In the simulator's physical form (:mod:`terratrac.simulation.dynamics`)
the wheel's torque balance is ``J d(omega)/dt = T - r GT W`` and the body gets
the net traction ``NT = GT - MR``: the gross traction GT grows monotonically
with slip, but past the peak S_p of NT (eq. 5) the motion resistance grows
faster, so torque beyond ``r GT(S_p) W`` only buys slip. The wheel settles at a
higher slip where GT balances the torque, the body receives *less* net
traction, and the extra power goes into shearing and digging the soil; beyond
``r GT(1) W`` the wheel spins freely up to the drive's power and speed limits.
:class:`TractionController` wraps the velocity controller's law and caps each
axle's torque with a slip-feedback loop that holds the axle's slip just below
the *estimated* optimal slip S_p, the estimate coming from one
:class:`~terratrac.estimation.fusion.DriveEstimator` per axle fed with that
axle's measured slip, sinkage, load and the drive torque it applies as the robot
drives (both routes to the soil, fused; the reference is taken from the lower end
of the fused interval of S_p).

What the controller sees
------------------------
The simulator hands a controller the clean state (:class:`VehicleState`). The
traction controller uses that clean state only where the baseline velocity
controller does (the body speed of its speed loop, so that the two are compared
on equal terms) and otherwise reads *measurements*: :class:`SimulatedAxleSensors`
turns the state into what the robot's sensors would report under the scenario's
noise model (:mod:`terratrac.simulation.sensors`): noisy slip (paper mode: the
simulator's contact slip, which is eq. 1 in every steady state) or noisy body
and wheel speeds (sensor mode: eq. 1 on the measured speeds), noisy sinkage
(eq. 8 at the true RCI, which is what a laser measures), and the axle load
(written clean, as the simulator's own log does). The slip it holds is that
measured eq. 1 slip. The front axle's readings reproduce, sample by sample,
the front-left sensor log that :func:`~terratrac.simulation.simulate` writes
(same seed, same draw order); the rear axle has its own noise stream. A real
robot plugs its own sensors in through the :class:`AxleSensors` protocol.

Controller design (per sample, sample period dt)
------------------------------------------------
1. **Speed loop**: the law of :class:`PISpeedController` (same gains, same
   feedforward, same saturation at the drive's torque-speed envelope and
   conditional integration), giving the demanded torque T_d of every wheel.
   With the slip limiter inactive the output equals the PI controller's bit
   for bit.
2. **Slip reference** of axle i: ``S_ref = (1 - margin) S_p_est``. The margin
   (5 % by default) costs almost nothing: near the peak
   ``mu(S) ~ mu_p - |mu''| (S - S_p)^2 / 2`` and at Bn = 10 a 5 % margin loses
   0.1 % of mu_p, while it keeps the axle on the rising side of the peak when
   the estimate is a little high. Before the axle's estimator is valid the
   reference is :func:`fallback_slip_peak`: the smallest S_p of any soil on which
   a wheel can produce net traction at all (mu_p > 0), so it never lies past the
   true peak of a soil the robot can drive on.
3. **Slip limiter** of axle i: a torque ceiling
   ``C = T_ff + I + K_p (S_ref - S)``, clipped to [0, T_max(omega)], the
   drive's envelope at the measured wheel speed
   (:func:`~terratrac.simulation.control.drive_limit_nm`).

   * Feedforward, once the axle's estimate is valid: the torque that holds the
     wheel at the reference slip. In steady slip the wheel's torque balance is
     ``T = r GT W`` (Brixius: the gross traction is the torque over the rolling
     radius, eq. 3), so the feedforward is the *gross* traction at the
     reference slip and the estimated Bn (``tau = +1``, driving forwards;
     :func:`~terratrac.models.brixius.traction_terms_scalar`) plus the torque
     that spins the wheel up with the body (eq. 16's inertia term with
     ``omega = V / (r (1 - S_ref))``):
     ``T_ff = r GT(S_ref, Bn_est) W + J a / (r (1 - S_ref))``, with ``a`` the
     low-passed measured body acceleration. (Under the paper's form, where the
     wheel balances the net traction, eq. 16 as printed, the rim force is
     ``mu W`` instead; :attr:`TractionController.traction_form`.)
   * Feedback on the slip error, for what the model misses. The wheel and its
     contact form a fast, well-damped mode: with the contact slip relaxing over
     the length sigma (:mod:`terratrac.simulation.dynamics`),
     ``omega_n^2 = r^2 W dGT/dS / (J sigma)``, 144 rad/s on sand, with a
     damping ratio of 0.8-1. So within about two samples a torque change
     settles to the slip where ``r GT(S) W`` balances it, and because GT grows
     monotonically with slip (``dGT/dS = A C3 e^(-C3 S) > 0``) that slip is
     unique: at the 100 Hz control rate the wheel is a *static* map from torque
     to slip with gain ``1 / (r W dGT/dS)`` (not an integrator: the former
     argument with the time constant ``J V / (r^2 W dmu/dS)``, which vanished
     at the peak, held for eq. 16 with the net traction and an instantaneous
     slip). The loop is therefore an integral loop on a static plant, with
     the gains scheduled on the plant gain at the reference slip and the
     estimated Bn: ``K_i = lambda r W dGT/dS``, ``K_p = a r W dGT/dS``. With
     ``x = S - S_ref``, ``G = 1 / (r W dGT/dS)`` and one sample from a ceiling
     to its slip, ``x_{k+1} = G (dI_k - K_p x_k)`` and ``dI_{k+1} = dI_k - K_i
     dt x_k``, so with ``g = lambda dt`` the characteristic polynomial is
     ``z^2 + (a - 1) z + g - a``. The pure integral loop (a = 0, the default)
     has both poles inside the unit circle for 0 < g < 1 and a double pole at
     z = 0.5 for g = 1/4; the default ``lambda = 20/s`` (g = 0.2) puts them at
     0.72 and 0.28 per sample, leaving room for the contact's own lag of one
     to two samples. A proportional part moves the dominant pole outwards
     (0.77 at a = 0.1), so it is off by default.
   * **Anti-windup**: the integrator I is clamped so that the ceiling stays in
     [0, T_max(omega)], and only integrates while the ceiling binds or the slip
     is too high (conditional integration).
   * **Fallback** before the estimate is valid (no Bn, no feedforward): the
     limiter engages when the slip exceeds ``engage_fraction * S_ref``, starting
     I bumplessly at the torque the ground took over the last sample (the
     wheel's torque balance inverted, ``r GT W = T - J d(omega)/dt``), and
     releases when the slip is back below ``release_fraction * S_ref`` with the
     ceiling not binding. Its gains are those at the fallback's soil (the Bn
     where mu_p = 0). From rest the slip is undefined (eq. 1 is 0/0), so the
     very first samples of a full-throttle launch may spin the wheels until the
     fallback engages; the estimate is valid a few samples later.
4. **Allocation**: each axle gets ``min(T_d, C_i)``; what a slip-capped axle
   cannot take goes to the other axle up to its own ceiling and drive limit (so
   both axles work at their own peak, with their own transferred load and Bn,
   eq. 12-13). Every torque is then clipped by the drive's envelope at the
   axle's measured wheel speed (peak torque, power limit, top speed), the
   limit the simulator applies too.
5. **Speed-loop anti-windup**: the speed integrator is frozen while the
   delivered total is below the demand and the speed error would push it
   further, exactly as the PI controller does at its drive limit.

Braking torques (T_d < 0) pass through unlimited by slip: in the physical form
the motion resistance adds to the braking force and |NT| grows monotonically
with |S| up to the locked wheel (:func:`~terratrac.models.brixius.braking_limit`),
so limiting braking slip would only lose braking force in this longitudinal
model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from typing import Protocol, Self

import numpy as np

from terratrac.errors import InputError
from terratrac.estimation import EstimatorConfig
from terratrac.estimation.fusion import DriveEstimator
from terratrac.estimation.layout import Route
from terratrac.models.arrays import FloatArray
from terratrac.models.axle import AXLES, FRONT, REAR
from terratrac.models.brixius import (
    TRACTION_FORMS,
    TractionForm,
    traction_peak_scalar,
    traction_terms_scalar,
)
from terratrac.models.coefficients import BIAS_PLY, BrixiusCoefficients
from terratrac.models.slip import slip_ratio_scalar
from terratrac.models.traction_table import TractionTable
from terratrac.models.willoughby import sinkage_from_mobility_scalar, sinkage_mobility_constant
from terratrac.robot import Robot
from terratrac.simulation.control import PISpeedController, Reference, VehicleState, drive_limit_nm
from terratrac.simulation.dynamics import STANDSTILL_MPS, AxlePair
from terratrac.simulation.ground import GroundModel
from terratrac.simulation.scenario import Scenario
from terratrac.simulation.sensors import NoiseModel, laser_reading

MAX_SLIP_REFERENCE = 0.95
"""Largest slip the limiter is ever asked to hold [-] (S_p -> 1 only as Bn -> inf)."""

ACCEL_FILTER_S = 0.05
"""Time constant [s] of the low-pass on the measured body acceleration (wheel-spin
feedforward). With the sensor-mode speed noise (0.01 m/s at 100 Hz) the filtered
acceleration has a noise of about 0.4 m/s^2, 3 N m of torque on the default robot."""

MIN_SLIP_REFERENCE = 0.05
"""Smallest slip reference [-]: below it the slip is within a few noise sigmas of 0."""


@cache
def fallback_peak(coefficients: BrixiusCoefficients = BIAS_PLY) -> tuple[float, float]:
    """Return the soil of :func:`fallback_slip_peak`: its Bn_0 (mu_p = 0) and S_p(Bn_0).

    Parameters
    ----------
    coefficients
        Brixius coefficient set.

    Returns
    -------
    tuple of float
        ``(Bn_0 [-], S_p(Bn_0) [-])``; about (4.7, 0.32) for the bias-ply set.
    """
    from scipy.optimize import brentq

    def mu_p(bn: float) -> float:
        return traction_peak_scalar(bn, coefficients)[0]

    bn0 = float(brentq(mu_p, 0.1, 1e4, xtol=1e-12))
    return bn0, traction_peak_scalar(bn0, coefficients)[1]


def fallback_slip_peak(coefficients: BrixiusCoefficients = BIAS_PLY) -> float:
    """Smallest optimal slip of any soil on which a wheel can produce net traction.

    mu_p(Bn) and S_p(Bn) of eq. 5 both increase with Bn; mu_p crosses zero at
    some Bn_0 (about 4.7 for the bias-ply set: below it motion resistance beats
    gross traction at every slip). S_p(Bn_0) is therefore a slip that lies at or
    below the true S_p of every soil the robot can move on: a safe slip limit
    before the estimator has seen enough of the terrain.

    Parameters
    ----------
    coefficients
        Brixius coefficient set.

    Returns
    -------
    float
        S_p(Bn_0) [-] (0.32 for the bias-ply set).
    """
    return fallback_peak(coefficients)[1]


@dataclass(frozen=True, slots=True)
class AxleMeasurements:
    """What the robot's sensors report at one control instant, per axle (one wheel each).

    Per-axle values are pairs ``(front, rear)`` indexed by
    :data:`~terratrac.models.axle.FRONT` and :data:`~terratrac.models.axle.REAR`.

    Attributes
    ----------
    time_s
        Sample time [s].
    body_speed_mps
        Measured body speed [m/s].
    wheel_speed_radps
        Measured wheel speeds [rad/s].
    slip
        Measured slip [-] (paper mode), or eq. 1 on the measured speeds (sensor
        mode; NaN at standstill).
    sinkage_m
        Measured sinkage [m].
    load_kn
        Wheel load [kN].
    slip_measured
        True when the slip is a direct measurement (paper mode), False when it is
        computed from the speeds.
    """

    time_s: float
    body_speed_mps: float
    wheel_speed_radps: AxlePair
    slip: AxlePair
    sinkage_m: AxlePair
    load_kn: AxlePair
    slip_measured: bool


class AxleSensors(Protocol):
    """Source of per-axle measurements for :class:`TractionController`."""

    def reset(self) -> None:
        """Restart the measurement streams (a new run)."""

    def read(self, state: VehicleState) -> AxleMeasurements:
        """Return the measurements at the instant of ``state``."""
        ...


@dataclass(slots=True)
class SimulatedAxleSensors:
    """The scenario's sensor model applied to both axles, sample by sample.

    The front axle's noise is drawn from ``numpy.random.default_rng(seed)`` in
    the order of :func:`~terratrac.simulation.sensors.measure` (all slip draws,
    then all sinkage draws in paper mode; body speed, wheel speed, sinkage in
    sensor mode), so it equals the front-left log of
    :func:`~terratrac.simulation.simulate` for the same scenario. The rear axle
    draws from ``default_rng([seed, 1])`` and shares the body-speed sensor.

    Parameters
    ----------
    robot
        The robot (tire geometry for the sinkage, radius for eq. 1).
    noise
        Noise mode and standard deviations.
    seed
        Seed of the scenario.
    samples
        Samples to pre-draw (``round(duration_s * sample_hz) + 1``); later
        samples draw from a spill-over stream.
    sample_hz
        Sample rate [Hz] (maps a time to its sample index).
    standstill_mps
        Speed below which eq. 1 on measured speeds is undefined [m/s].
    ground
        How the ground really sinks (:class:`~terratrac.simulation.ground.GroundModel`;
        the rear axle runs in the front axle's ruts); the laser's calibration error
        is the noise model's (:func:`~terratrac.simulation.sensors.laser_reading`).
    """

    robot: Robot
    noise: NoiseModel = field(default_factory=NoiseModel)
    seed: int = 0
    samples: int = 2501
    sample_hz: float = 100.0
    standstill_mps: float = STANDSTILL_MPS
    ground: GroundModel = field(default_factory=GroundModel)
    _draws_by_axle: tuple[FloatArray, FloatArray] = field(init=False)
    _spill: np.random.Generator = field(init=False)
    _c_sinkage: float = field(init=False)
    _table: TractionTable | None = field(init=False)

    def __post_init__(self) -> None:
        if self.samples < 1 or not (math.isfinite(self.sample_hz) and self.sample_hz > 0):
            raise InputError("samples must be >= 1 and sample_hz > 0")
        tire = self.robot.tire
        # eq. 8 in terms of Bn: z = c Bn^(-5/3) |S|^(1/3)
        self._c_sinkage = sinkage_mobility_constant(
            tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m
        )
        self._table = self.ground.table_for(self.robot)
        self.reset()

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> SimulatedAxleSensors:
        """Sensors that reproduce ``simulate(scenario)``'s front-left log on the front axle."""
        return cls(
            robot=scenario.robot,
            noise=scenario.noise,
            seed=scenario.seed,
            samples=round(scenario.duration_s * scenario.sample_hz) + 1,
            sample_hz=scenario.sample_hz,
            standstill_mps=scenario.standstill_mps,
            ground=scenario.ground,
        )

    def reset(self) -> None:
        """Redraw the noise streams from the seed."""
        n = self.samples
        rows = 2 if self.noise.mode == "paper" else 3
        front = np.random.default_rng(self.seed)
        draws_front = np.stack([front.standard_normal(n) for _ in range(rows)])
        rear = np.random.default_rng([self.seed, 1])
        draws_rear = np.stack([rear.standard_normal(n) for _ in range(rows)])
        self._draws_by_axle = (draws_front, draws_rear)
        self._spill = np.random.default_rng([self.seed, 2])

    def _draws(self, k: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Standard-normal draws of sample ``k``, one tuple per axle (front, rear)."""
        if 0 <= k < self.samples:
            front, rear = self._draws_by_axle
            return tuple(front[:, k].tolist()), tuple(rear[:, k].tolist())
        rows = self._draws_by_axle[FRONT].shape[0]
        extra = self._spill.standard_normal(2 * rows).tolist()
        return tuple(extra[:rows]), tuple(extra[rows:])

    def read(self, state: VehicleState) -> AxleMeasurements:
        """Return the noisy measurements of both axles at the instant of ``state``."""
        k = round(state.time_s * self.sample_hz)
        draws = self._draws(k)
        nz = self.noise
        # the true sinkage under each axle: eq. 8 (N = 1), then the ground's own law
        # (or the ground's traction table, at the axle's slip and load)
        table = self._table
        if table is not None:
            z = [table.sinkage_of(state.slip[i], 1000.0 * state.load_kn[i]) for i in AXLES]
        else:
            z = [
                float(
                    self.ground.from_willoughby(
                        sinkage_from_mobility_scalar(
                            state.slip[i], state.mobility_number[i], self._c_sinkage
                        ),
                        state.slip[i],
                        rear=i == REAR,
                    )
                )
                for i in AXLES
            ]
        if nz.mode == "paper":
            slip = [state.slip[i] + nz.slip_noise * draws[i][0] for i in AXLES]
            sinkage = [
                laser_reading(nz, z[i] * (1.0 + nz.sinkage_noise_rel * draws[i][1])) for i in AXLES
            ]
            return AxleMeasurements(
                time_s=state.time_s,
                body_speed_mps=state.body_speed_mps,
                wheel_speed_radps=state.wheel_speed_radps,
                slip=(slip[FRONT], slip[REAR]),
                sinkage_m=(sinkage[FRONT], sinkage[REAR]),
                load_kn=state.load_kn,
                slip_measured=True,
            )
        # one body-speed sensor, drawn from the front stream
        v = state.body_speed_mps + nz.body_speed_noise_mps * draws[FRONT][0]
        omega = [
            state.wheel_speed_radps[i] + nz.wheel_speed_noise_radps * draws[i][1] for i in AXLES
        ]
        r = self.robot.radius_m
        slip = [slip_ratio_scalar(v, omega[i], r, self.standstill_mps) for i in AXLES]
        sinkage = [laser_reading(nz, z[i]) + nz.sinkage_noise_m * draws[i][2] for i in AXLES]
        return AxleMeasurements(
            time_s=state.time_s,
            body_speed_mps=v,
            wheel_speed_radps=(omega[FRONT], omega[REAR]),
            slip=(slip[FRONT], slip[REAR]),
            sinkage_m=(sinkage[FRONT], sinkage[REAR]),
            load_kn=state.load_kn,
            slip_measured=False,
        )


def estimator_config_for(noise: NoiseModel) -> EstimatorConfig:
    """Estimator settings matching a sensor noise model (sigmas floored at 1e-6).

    Parameters
    ----------
    noise
        The scenario's noise model.

    Returns
    -------
    EstimatorConfig
        Default settings with the noise standard deviations of ``noise``.
    """
    tiny = 1e-6
    if noise.mode == "paper":
        return EstimatorConfig(
            slip_noise=max(noise.slip_noise, tiny),
            sinkage_noise_rel=max(noise.sinkage_noise_rel, tiny),
            sinkage_noise_m=0.0,
        )
    return EstimatorConfig(
        body_speed_noise_mps=max(noise.body_speed_noise_mps, tiny),
        wheel_speed_noise_radps=noise.wheel_speed_noise_radps,
        sinkage_noise_rel=0.0,
        sinkage_noise_m=max(noise.sinkage_noise_m, tiny),
    )


@dataclass(frozen=True, slots=True)
class TractionControlConfig:
    """Settings of the slip limiter of :class:`TractionController`.

    Attributes
    ----------
    margin
        Slip reference ``(1 - margin) S_p_est`` [-], in [0, 0.5).
    bandwidth_per_s
        lambda, integral gain of the slip loop relative to the plant gain [1/s]:
        ``K_i = lambda r W dGT/dS`` (``lambda dt`` < 1 for a stable sampled loop).
    kp_fraction
        Proportional gain relative to the plant gain [-]: ``K_p = kp_fraction r
        W dGT/dS``, in [0, 1).
    engage_fraction
        The limiter engages when the slip exceeds this fraction of the reference.
    release_fraction
        It releases below this fraction with its ceiling not binding (< engage).
    fallback_slip
        Slip peak used before the estimator is valid [-]; None:
        :func:`fallback_slip_peak` of the robot's tire.
    """

    margin: float = 0.05
    bandwidth_per_s: float = 20.0
    kp_fraction: float = 0.0
    engage_fraction: float = 0.8
    release_fraction: float = 0.5
    fallback_slip: float | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.margin < 0.5:
            raise InputError(f"margin must be in [0, 0.5), got {self.margin}")
        if not (math.isfinite(self.bandwidth_per_s) and self.bandwidth_per_s > 0):
            raise InputError(f"bandwidth_per_s must be positive, got {self.bandwidth_per_s}")
        if not 0.0 <= self.kp_fraction < 1.0:
            raise InputError(f"kp_fraction must be in [0, 1), got {self.kp_fraction}")
        if not 0.0 < self.release_fraction < self.engage_fraction <= 1.0:
            msg = "need 0 < release_fraction < engage_fraction <= 1, got "
            raise InputError(msg + f"{self.release_fraction} and {self.engage_fraction}")
        if self.fallback_slip is not None and not 0.0 < self.fallback_slip < 1.0:
            raise InputError(f"fallback_slip must be in (0, 1), got {self.fallback_slip}")


_AXLE_ROUTES: dict[str | None, tuple[Route, ...]] = {None: ("sinkage", "torque")}
"""Each axle's estimator: one wheel, both routes (its sinkage and its drive torque)."""


@dataclass(slots=True)
class _Axle:
    """State of one axle's estimator and slip limiter."""

    estimator: DriveEstimator
    slip_peak: float = math.nan  # last valid estimate of S_p (its interval's lower end)
    mobility_number: float = math.nan  # last valid estimate of Bn at the axle's load
    model_mode: bool = False  # True once a valid estimate gives the feedforward
    feedforward_nm: float = 0.0
    engaged: bool = False
    integral_nm: float = 0.0
    last_torque_nm: float = 0.0
    last_omega_radps: float = math.nan
    ceiling_nm: float = math.inf
    cap_nm: float = math.inf  # the drive's limit at the last measured wheel speed
    gain_i: float = 0.0
    error: float = 0.0


@dataclass(frozen=True, slots=True)
class TractionSample:
    """What the traction controller did at one instant (for plots and tests).

    Attributes
    ----------
    time_s
        Time [s].
    demand_nm
        Torque per wheel asked by the speed loop [N m].
    torque_nm
        Applied torques [N m], ``(front, rear)``.
    ceiling_nm
        Slip-limiter ceilings [N m] (inf when released), per axle.
    slip_reference
        Slip references [-], per axle.
    slip_peak
        S_p estimates [-] (NaN before the estimator is valid), per axle.
    """

    time_s: float
    demand_nm: float
    torque_nm: AxlePair
    ceiling_nm: AxlePair
    slip_reference: AxlePair
    slip_peak: AxlePair


@dataclass(slots=True)
class TractionController:
    """Velocity control with a per-axle slip limiter at the estimated S_p (module docstring).

    Implements the :class:`~terratrac.simulation.control.Controller` protocol.

    Parameters
    ----------
    speed_controller
        The velocity controller whose law (robot, gains, feedforward, drive
        saturation) is wrapped; it is not called, its integrator stays untouched.
    sensors
        Per-axle measurements (default: :class:`SimulatedAxleSensors` with the
        default noise model and seed 0).
    config
        Slip-limiter settings.
    estimator_config
        Settings of the two estimators (default: :func:`estimator_config_for`
        the sensors' noise model when they are simulated, else the defaults).
    record
        Keep a :class:`TractionSample` per call in :attr:`history`.
    traction_form
        The wheel's torque balance the feedforward assumes: ``"physical"``
        (default, ``T = r GT W``) or ``"paper"`` (eq. 16 as printed,
        ``T = r mu W``); :meth:`for_scenario` takes the scenario's.

    Examples
    --------
    >>> from terratrac.simulation import load_scenario, simulate
    >>> scenario = load_scenario("sandy_launch")
    >>> result = simulate(scenario, controller=TractionController.for_scenario(scenario))
    """

    speed_controller: PISpeedController
    sensors: AxleSensors | None = None
    config: TractionControlConfig = field(default_factory=TractionControlConfig)
    estimator_config: EstimatorConfig | None = None
    record: bool = False
    traction_form: TractionForm = "physical"
    history: list[TractionSample] = field(default_factory=list, init=False)
    _axles: tuple[_Axle, _Axle] = field(init=False)
    _integral_mps_s: float = field(default=0.0, init=False)
    _last_t_s: float | None = field(default=None, init=False)
    _fallback: float = field(init=False)
    _fallback_bn: float = field(init=False)
    _coefficients: BrixiusCoefficients = field(init=False)
    _accel_mps2: float = field(default=0.0, init=False)
    _last_speed_mps: float = field(default=math.nan, init=False)
    _demand_nm: float = field(default=0.0, init=False)  # the speed loop's, last call
    _reading: AxleMeasurements | None = field(default=None, init=False)  # last call's

    def __post_init__(self) -> None:
        robot = self.speed_controller.robot
        if self.traction_form not in TRACTION_FORMS:
            msg = f"traction_form must be 'physical' or 'paper', got {self.traction_form!r}"
            raise InputError(msg)
        if self.sensors is None:
            self.sensors = SimulatedAxleSensors(robot)
        if self.estimator_config is None and isinstance(self.sensors, SimulatedAxleSensors):
            self.estimator_config = estimator_config_for(self.sensors.noise)
        self._coefficients = robot.tire.coefficients
        self._fallback_bn, fallback = fallback_peak(robot.tire.coefficients)
        fb = self.config.fallback_slip
        self._fallback = fallback if fb is None else fb
        self.reset()

    @classmethod
    def for_scenario(
        cls,
        scenario: Scenario,
        config: TractionControlConfig | None = None,
        *,
        record: bool = False,
    ) -> Self:
        """Traction controller with the scenario's PI gains, sensor model and traction form.

        Parameters
        ----------
        scenario
            The scenario to be simulated.
        config
            Slip-limiter settings (default :class:`TractionControlConfig`).
        record
            Keep the per-sample history.

        Returns
        -------
        TractionController
            Ready for ``simulate(scenario, controller=...)``.
        """
        gains = scenario.controller
        speed = PISpeedController(
            scenario.robot,
            kp_n_per_mps=gains.kp_n_per_mps,
            ki_n_per_m=gains.ki_n_per_m,
            feedforward=gains.feedforward,
        )
        return cls(
            speed,
            SimulatedAxleSensors.for_scenario(scenario),
            config or TractionControlConfig(),
            record=record,
            traction_form=scenario.traction_form,
        )

    @property
    def robot(self) -> Robot:
        """The robot of the wrapped speed controller."""
        return self.speed_controller.robot

    def reset(self) -> None:
        """Restart the speed integrator, both estimators, the limiters and the sensors."""
        robot = self.robot
        self._axles = (
            _Axle(DriveEstimator(robot, self.estimator_config, wheels=_AXLE_ROUTES)),
            _Axle(DriveEstimator(robot, self.estimator_config, wheels=_AXLE_ROUTES)),
        )
        self._integral_mps_s = 0.0
        self._last_t_s = None
        self._accel_mps2 = 0.0
        self._last_speed_mps = math.nan
        self.history = []
        if self.sensors is not None:
            self.sensors.reset()

    def drive_cap_nm(self, wheel_speed_radps: float) -> float:
        """Largest driving torque of the robot's drive at a wheel speed [N m] (>= 0)."""
        robot = self.robot
        if not math.isfinite(wheel_speed_radps):
            return robot.max_wheel_torque_nm
        return max(drive_limit_nm(robot, robot.max_wheel_torque_nm, wheel_speed_radps), 0.0)

    def rim_torque_nm(self, slip: float, bn: float, load_kn: float) -> tuple[float, float]:
        """Torque that holds a wheel at a steady slip, and its slope in the slip [N m].

        Physical form: ``r GT(S, Bn) W`` (eq. 3 with ``tau = +1``, driving
        forwards); paper form: ``r mu(S, Bn) W`` (eq. 5, eq. 16 as printed).
        The slope is always that of the gross traction, ``r W dGT/dS`` (> 0):
        the gain of the static plant of the slip loop (module docstring).

        Parameters
        ----------
        slip
            Slip S [-], in (0, 1).
        bn
            Mobility number Bn [-], > 0.
        load_kn
            Wheel load W [kN].

        Returns
        -------
        tuple of float
            ``(T [N m], dT/dS [N m])``.
        """
        gt, nt, dgt, _, _, _ = traction_terms_scalar(slip, bn, 1.0, self._coefficients)
        rw = self.robot.radius_m * max(load_kn, 0.0) * 1000.0
        rim = gt if self.traction_form == "physical" else nt
        return rw * rim, rw * dgt

    # -- estimation ----------------------------------------------------------
    def _estimate(
        self,
        axle: _Axle,
        t_s: float,
        meas: AxleMeasurements,
        slip: float,
        omega: float,
        sinkage_m: float,
        load_kn: float,
    ) -> float:
        """Feed the axle's estimator; return the slip reference (1 - margin) S_p.

        Both routes run (:class:`~terratrac.estimation.fusion.DriveEstimator`): the
        sinkage and the torque the controller applied over the last sample (the
        drive's torque, which the controller knows), fused. The slip peak held is
        the lower end of the fused interval of S_p, so that the reference stays on
        the rising side of the peak where the estimate is uncertain.
        """
        readings = {"sinkage_m": sinkage_m, "wheel_load_kn": load_kn}
        readings["wheel_torque_nm"] = axle.last_torque_nm
        if meas.slip_measured:
            readings["slip"] = slip
        if math.isfinite(omega):
            readings["wheel_speed_radps"] = omega
        est = axle.estimator.update(t_s, {None: readings}, body_speed_mps=meas.body_speed_mps)
        s_lo = float(est["slip_peak_lo"])
        bn = float(est["mobility_number"])
        if est["valid"] and math.isfinite(s_lo) and math.isfinite(bn):
            axle.slip_peak = min(s_lo, float(est["slip_peak"]))
            axle.mobility_number = bn
        s_p = axle.slip_peak if math.isfinite(axle.slip_peak) else self._fallback
        s_p = min(max(s_p, MIN_SLIP_REFERENCE), MAX_SLIP_REFERENCE)
        return (1.0 - self.config.margin) * s_p

    # -- slip limiter --------------------------------------------------------
    def _ceiling(
        self,
        axle: _Axle,
        slip_ref: float,
        slip: float,
        omega: float,
        load_kn: float,
        cap_nm: float,
        dt: float,
    ) -> float:
        """Slip ceiling of one axle [N m] in [0, cap_nm] (inf while the fallback is released)."""
        cfg = self.config
        robot = self.robot
        s = 0.0 if math.isnan(slip) else slip
        axle.cap_nm = cap_nm
        model = math.isfinite(axle.mobility_number)
        bn = axle.mobility_number if model else self._fallback_bn
        # the static plant: steady torque r GT(S) W at the reference, and its gain r W dGT/dS
        rim_nm, plant_nm = self.rim_torque_nm(slip_ref, bn, load_kn)
        gain_p = cfg.kp_fraction * plant_nm
        axle.gain_i = cfg.bandwidth_per_s * plant_nm
        axle.error = slip_ref - s
        if model:
            # eq. 16's inertia term at the reference slip: omega = V / (r (1 - S_ref))
            spin_nm = (
                robot.wheel_inertia_kgm2
                * max(self._accel_mps2, 0.0)
                / (robot.radius_m * (1.0 - slip_ref))
            )
            axle.feedforward_nm = min(max(rim_nm + spin_nm, 0.0), cap_nm)
            if not axle.model_mode:
                axle.model_mode = True
                axle.engaged = True
                axle.integral_nm = 0.0
        else:
            axle.feedforward_nm = 0.0
            if not axle.engaged and s > cfg.engage_fraction * slip_ref:
                axle.engaged = True
                ground = axle.last_torque_nm
                if dt > 0 and math.isfinite(axle.last_omega_radps):
                    # the wheel's torque balance inverted: r GT W = T - J d(omega)/dt
                    ground -= robot.wheel_inertia_kgm2 * (omega - axle.last_omega_radps) / dt
                axle.integral_nm = min(max(ground, 0.0), max(axle.last_torque_nm, 0.0))
            if not axle.engaged:
                axle.ceiling_nm = math.inf
                return math.inf
        ceiling = axle.feedforward_nm + axle.integral_nm + gain_p * axle.error
        axle.ceiling_nm = min(max(ceiling, 0.0), cap_nm)
        return axle.ceiling_nm

    def _after(
        self, axle: _Axle, applied_nm: float, slip_ref: float, slip: float, dt: float
    ) -> None:
        """Anti-windup integration of the ceiling, and the release test of the fallback."""
        s = 0.0 if math.isnan(slip) else slip
        if axle.engaged:
            binding = applied_nm >= axle.ceiling_nm - 1e-9
            if binding or axle.error < 0.0:
                # conditional integration, the ceiling kept inside [0, T_max(omega)]
                lo = -axle.feedforward_nm
                hi = axle.cap_nm - axle.feedforward_nm
                axle.integral_nm = min(
                    max(axle.integral_nm + axle.gain_i * axle.error * dt, lo), hi
                )
            release = s < self.config.release_fraction * slip_ref
            if not axle.model_mode and not binding and release:
                axle.engaged = False
                axle.ceiling_nm = math.inf
        axle.last_torque_nm = applied_nm

    def _coast(self, axle: _Axle, applied_nm: float) -> None:
        """Braking or coasting: the limiter holds its state (released in fallback mode)."""
        if not axle.model_mode:
            axle.engaged = False
            axle.ceiling_nm = math.inf
        axle.last_torque_nm = applied_nm

    # -- the Controller protocol -----------------------------------------------
    def torque_nm(self, t_s: float, state: VehicleState, reference: Reference) -> AxlePair:
        """Torque of a wheel of each axle ``(front, rear)`` [N m], slip-limited and saturated."""
        robot = self.robot
        pi = self.speed_controller
        sensors = self.sensors
        assert sensors is not None  # set in __post_init__
        meas = sensors.read(state)
        self._reading = meas
        omega = meas.wheel_speed_radps
        # 1. speed loop: PISpeedController's law, verbatim, saturated by the drive
        #    at the measured wheel speeds
        error = reference.speed_mps - state.body_speed_mps
        dt = 0.0 if self._last_t_s is None else t_s - self._last_t_s
        self._last_t_s = t_s
        ff = robot.mass_kg * reference.acceleration_mps2 if pi.feedforward else 0.0
        scale = robot.radius_m / robot.wheels
        trial = self._integral_mps_s + error * dt
        demand = (ff + pi.kp_n_per_mps * error + pi.ki_n_per_m * trial) * scale
        delivered = [drive_limit_nm(robot, demand, omega[i]) for i in AXLES]
        saturated = max(abs(demand - delivered[FRONT]), abs(demand - delivered[REAR])) > 0.0
        integrate = not saturated or (demand > delivered[FRONT]) != (error > 0)
        if not integrate:
            demand = (ff + pi.kp_n_per_mps * error + pi.ki_n_per_m * self._integral_mps_s) * scale
        self._demand_nm = demand
        # body acceleration from the measured speed, first-order low-pass (ACCEL_FILTER_S)
        if dt > 0 and math.isfinite(self._last_speed_mps):
            raw = (meas.body_speed_mps - self._last_speed_mps) / dt
            self._accel_mps2 += dt / (ACCEL_FILTER_S + dt) * (raw - self._accel_mps2)
        self._last_speed_mps = meas.body_speed_mps
        # 2. slip references from the live estimates
        axles = self._axles
        refs = [
            self._estimate(
                axles[i],
                t_s,
                meas,
                meas.slip[i],
                omega[i],
                meas.sinkage_m[i],
                meas.load_kn[i],
            )
            for i in AXLES
        ]
        if demand <= 0.0:
            # braking or coasting: no slip limiting (see the module docstring)
            command = [demand, demand]
            for i in AXLES:
                self._coast(axles[i], drive_limit_nm(robot, demand, omega[i]))
        else:
            # 3. ceilings, 4. allocation with spill-over to the other axle (front first)
            caps = [self.drive_cap_nm(omega[i]) for i in AXLES]
            ceiling = [
                self._ceiling(
                    axles[i], refs[i], meas.slip[i], omega[i], meas.load_kn[i], caps[i], dt
                )
                for i in AXLES
            ]
            command = [min(demand, ceiling[i]) for i in AXLES]
            spare = 2.0 * demand - command[FRONT] - command[REAR]
            if spare > 0.0:
                for i in AXLES:
                    extra = min(spare, max(min(ceiling[i], caps[i]) - command[i], 0.0))
                    command[i] += extra
                    spare -= extra
            # 5. speed-loop anti-windup: freeze while the slip ceilings hold the demand back
            if spare > 1e-9 and error > 0:
                integrate = False
            for i in AXLES:
                applied = drive_limit_nm(robot, command[i], omega[i])
                self._after(axles[i], applied, refs[i], meas.slip[i], dt)
        if integrate:
            self._integral_mps_s = trial
        for i in AXLES:
            axles[i].last_omega_radps = omega[i]
        tf = drive_limit_nm(robot, command[FRONT], omega[FRONT])
        tr = drive_limit_nm(robot, command[REAR], omega[REAR])
        if self.record:
            self.history.append(
                TractionSample(
                    t_s,
                    demand,
                    (tf, tr),
                    (axles[FRONT].ceiling_nm, axles[REAR].ceiling_nm),
                    (refs[FRONT], refs[REAR]),
                    (axles[FRONT].slip_peak, axles[REAR].slip_peak),
                )
            )
        return tf, tr
