"""An active slip probe: traction control that now and then drives one axle past its peak.

Traction control (:class:`~terratrac.simulation.traction_control.TractionController`)
holds every axle on the rising side of the traction curve, just below the
estimated S_p, so its data never show the peak or the falling side: the soil is
*assumed* there from the model. :class:`ProbeController` measures it: every
:attr:`ProbeConfig.period_s` it ramps ONE axle's slip past the expected peak to
:attr:`ProbeConfig.depth` (0.6 by default, past S_p of every soil the robot
drives on: S_p is 0.32 on the softest and about 0.45 on sand, eq. 5), holds it
there, and after :attr:`ProbeConfig.duration_s` returns to traction control,
while the other axle holds the body speed, braking if it must. The axles take
turns (``axle = "alternate"``, front first).

Outside a probe the controller *is* the traction controller: it returns the
torques :class:`TractionController` computes, bit for bit; before the first
probe a run is that of the traction controller.

During a probe (per sample, period dt)
--------------------------------------
The traction controller still runs every sample: its speed loop gives the
demanded torque T_d per wheel, and both axles' estimators are fed the
measurements and the torques actually applied (the probe's); the slip
limiters are frozen at their state from the start of the probe, so that
traction control resumes where it left off.

* **Probed axle** p: the slip reference rises linearly from the slip at the
  start S_0 to the depth over :attr:`ProbeConfig.ramp_s` and holds. The wheel
  is a static, monotone map from torque to slip (the gross traction GT grows
  with slip past the peak too, eq. 3), so the torque is the steady torque of
  the reference slip at the estimated Bn, ``r GT(S_ref, Bn) W``, plus the
  torque that spins the wheel up with its reference speed, ``J d/dt[V / (r
  (1 - S_ref))]``, plus an integral of the slip error with the gain
  ``bandwidth_per_s * r W dGT/dS`` (started bumplessly from the torque applied
  before the probe), clipped to the drive's envelope.
* **Other axle** o: ``T_o = 2 T_d - T_p + r W_p (MR(S_ref) - MR(S_0))``: the
  speed loop's total torque less the probed axle's, plus the net traction the
  probed axle loses to its larger motion resistance (eq. 4 at the estimated
  Bn); negative when it must brake; capped by its slip ceiling when driving
  (it never goes past its own peak). The speed loop's feedback corrects the
  rest (on flat sand the speed stays within about 0.05 m/s of its reference).

A probe starts only while the robot cruises forwards (speed above
:attr:`ProbeConfig.min_speed_mps`, a positive demand, a steady speed
reference: its acceleration within :attr:`ProbeConfig.cruise_accel_mps2`) with
both axles' estimates valid, and ends early when that stops: a probe is a
cruise manoeuvre (a speed change under one would be the other axle's alone to
follow, and overshot by 0.24 m/s on the ``sandy`` preset's speed-up).

The recommended manoeuvre and what it costs are in ``docs/simulator.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from terratrac.errors import InputError
from terratrac.models.axle import AXLES, FRONT, REAR
from terratrac.models.brixius import traction_terms_scalar
from terratrac.simulation.control import Reference, VehicleState, drive_limit_nm
from terratrac.simulation.dynamics import AxlePair
from terratrac.simulation.scenario import Scenario
from terratrac.simulation.traction_control import TractionControlConfig, TractionController

__all__ = [
    "ProbeAxle",
    "ProbeConfig",
    "ProbeController",
    "ProbeSample",
    "ProbeWindow",
    "ramp_for_duration",
]

ProbeAxle = Literal["alternate", "front", "rear"]
"""Which axle a probe drives past its peak: the axles in turn (front first), or always one."""


@dataclass(frozen=True, slots=True)
class ProbeConfig:
    """When and how deep the slip probe goes.

    Attributes
    ----------
    period_s
        Time from the start of one probe to the start of the next [s].
    first_s
        Earliest start of the first probe [s] (the estimates need a few seconds).
    depth
        Slip the probed axle is driven to [-], past the expected peak.
    duration_s
        Length of a probe, ramp included [s].
    ramp_s
        Time over which the slip reference rises from its value at the start
        to ``depth`` [s].
    axle
        ``"alternate"`` (front, rear, front, ...), ``"front"`` or ``"rear"``.
    min_speed_mps
        Slowest body speed at which a probe starts or goes on [m/s].
    cruise_accel_mps2
        Largest reference acceleration (either sign) under which a probe
        starts or goes on [m/s^2].
    bandwidth_per_s
        Integral gain of the probed axle's slip loop relative to the plant
        gain ``r W dGT/dS`` [1/s] (``bandwidth_per_s * dt < 1``).
    """

    period_s: float = 10.0
    first_s: float = 5.0
    depth: float = 0.6
    duration_s: float = 2.5
    ramp_s: float = 2.0
    axle: ProbeAxle = "alternate"
    min_speed_mps: float = 0.3
    cruise_accel_mps2: float = 0.05
    bandwidth_per_s: float = 20.0

    def __post_init__(self) -> None:
        if not 0.0 < self.depth < 1.0:
            raise InputError(f"probe depth must be in (0, 1), got {self.depth}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise InputError(f"probe duration_s must be positive, got {self.duration_s}")
        if not 0.0 < self.ramp_s <= self.duration_s:
            msg = f"probe ramp_s must be in (0, duration_s], got {self.ramp_s}"
            raise InputError(msg)
        if not (math.isfinite(self.period_s) and self.period_s > self.duration_s):
            msg = f"probe period_s must exceed duration_s ({self.duration_s}), got {self.period_s}"
            raise InputError(msg)
        if not (math.isfinite(self.first_s) and self.first_s >= 0):
            raise InputError(f"probe first_s must be >= 0, got {self.first_s}")
        if self.axle not in ("alternate", "front", "rear"):
            raise InputError(f"probe axle must be alternate, front or rear, got {self.axle!r}")
        if not (math.isfinite(self.min_speed_mps) and self.min_speed_mps > 0):
            raise InputError(f"probe min_speed_mps must be positive, got {self.min_speed_mps}")
        if not (math.isfinite(self.cruise_accel_mps2) and self.cruise_accel_mps2 >= 0):
            msg = f"probe cruise_accel_mps2 must be >= 0, got {self.cruise_accel_mps2}"
            raise InputError(msg)
        if not (math.isfinite(self.bandwidth_per_s) and self.bandwidth_per_s > 0):
            raise InputError(f"probe bandwidth_per_s must be positive, got {self.bandwidth_per_s}")


def ramp_for_duration(duration_s: float) -> float:
    """Return the ramp of a probe of a given length when only its length is set [s].

    The default ramp (:attr:`ProbeConfig.ramp_s`), shortened so that the default
    hold at the depth (the default duration less the default ramp, 0.5 s) still
    fits, but never below half the probe: a faster ramp leaves no steady slips
    between the cruise and the depth for the net route's bins.

    Parameters
    ----------
    duration_s
        Length of the probe [s].

    Returns
    -------
    float
        Its ramp [s] (``duration_s`` or less where ``duration_s`` is positive).
    """
    default = ProbeConfig()
    hold = default.duration_s - default.ramp_s
    return min(default.ramp_s, max(duration_s - hold, 0.5 * duration_s))


@dataclass(frozen=True, slots=True)
class ProbeWindow:
    """One probe: when it ran and on which axle.

    Attributes
    ----------
    start_s
        First sample under the probe [s].
    end_s
        First sample back under traction control [s] (inf while it runs).
    axle
        The probed axle (:data:`~terratrac.models.axle.FRONT` or ``REAR``).
    """

    start_s: float
    end_s: float
    axle: int


@dataclass(frozen=True, slots=True)
class ProbeSample:
    """What the probe controller did at one instant (``record=True``).

    Attributes
    ----------
    time_s
        Time [s].
    traction_nm
        The torques traction control computed [N m], ``(front, rear)``.
    torque_nm
        The torques returned [N m] (equal to ``traction_nm`` outside a probe).
    probed_axle
        The probed axle, or None outside a probe.
    slip_reference
        The probed axle's slip reference [-] (NaN outside a probe).
    """

    time_s: float
    traction_nm: AxlePair
    torque_nm: AxlePair
    probed_axle: int | None
    slip_reference: float


@dataclass(slots=True)
class _Probe:
    """State of the probe under way."""

    axle: int
    start_s: float
    start_slip: float
    start_resistance: float  # MR/W of the probed axle at the start slip [-]
    integral_nm: float = 0.0
    frozen: tuple[tuple[float, bool], tuple[float, bool]] = ((0.0, False), (0.0, False))


@dataclass(slots=True)
class ProbeController(TractionController):
    """Traction control with a periodic slip probe of one axle (module docstring).

    Implements the :class:`~terratrac.simulation.control.Controller` protocol;
    the parameters are those of :class:`TractionController` and ``probe``.

    Examples
    --------
    >>> from terratrac.simulation import load_scenario, simulate
    >>> scenario = load_scenario("sandy", duration_s=8.0)
    >>> controller = ProbeController.for_probe(scenario, ProbeConfig(first_s=4.0))
    >>> result = simulate(scenario, controller=controller)
    >>> [(w.start_s, w.axle) for w in controller.windows]
    [(4.0, 0)]
    """

    probe: ProbeConfig = field(default_factory=ProbeConfig)
    windows: list[ProbeWindow] = field(default_factory=list, init=False)
    probe_history: list[ProbeSample] = field(default_factory=list, init=False)
    _active: _Probe | None = field(default=None, init=False)
    _next_s: float = field(default=0.0, init=False)
    _count: int = field(default=0, init=False)

    @classmethod
    def for_probe(
        cls,
        scenario: Scenario,
        probe: ProbeConfig | None = None,
        config: TractionControlConfig | None = None,
        *,
        record: bool = False,
    ) -> ProbeController:
        """Probe controller with the scenario's PI gains, sensor model and traction form.

        Parameters
        ----------
        scenario
            The scenario to be simulated.
        probe
            When and how deep to probe (default :class:`ProbeConfig`).
        config
            Slip-limiter settings of traction control.
        record
            Keep the per-sample histories (:attr:`history`, :attr:`probe_history`).

        Returns
        -------
        ProbeController
            Ready for ``simulate(scenario, controller=...)``.
        """
        controller = cls.for_scenario(scenario, config, record=record)
        controller.probe = probe or ProbeConfig()
        controller.reset()  # the schedule of this probe
        return controller

    def reset(self) -> None:
        """Restart traction control and the probe schedule."""
        TractionController.reset(self)
        self.windows = []
        self.probe_history = []
        self._active = None
        self._next_s = self.probe.first_s
        self._count = 0

    @property
    def probing(self) -> bool:
        """True while a probe is under way."""
        return self._active is not None

    # -- the schedule ------------------------------------------------------------
    def _may_probe(self, state: VehicleState, reference: Reference) -> bool:
        """Tell whether a probe may run: cruising forwards, driving, both estimates valid."""
        return (
            state.body_speed_mps >= self.probe.min_speed_mps
            and abs(reference.acceleration_mps2) <= self.probe.cruise_accel_mps2
            and self._demand_nm > 0.0
            and all(math.isfinite(self._axles[i].mobility_number) for i in AXLES)
        )

    def _next_axle(self) -> int:
        choice = self.probe.axle
        if choice == "front":
            return FRONT
        if choice == "rear":
            return REAR
        return FRONT if self._count % 2 == 0 else REAR

    def _resistance(self, slip: float, axle: int) -> float:
        """Return MR/W of an axle at a slip and its estimated Bn [-] (eq. 4)."""
        gt, nt, _, _, _, _ = traction_terms_scalar(
            slip, self._axles[axle].mobility_number, 1.0, self._coefficients
        )
        return gt - nt

    def _start(self, t_s: float, slip: float, applied_nm: float) -> None:
        axle = self._next_axle()
        s0 = min(max(slip, 0.0), self.probe.depth) if math.isfinite(slip) else 0.0
        frozen = tuple((self._axles[i].integral_nm, self._axles[i].engaged) for i in AXLES)
        self._active = _Probe(axle, t_s, s0, self._resistance(s0, axle))
        self._active.frozen = (frozen[FRONT], frozen[REAR])
        load = self._reading.load_kn[axle] if self._reading is not None else 0.0
        steady, _ = self.rim_torque_nm(max(s0, 1e-6), self._axles[axle].mobility_number, load)
        self._active.integral_nm = applied_nm - steady
        self.windows.append(ProbeWindow(t_s, math.inf, axle))
        self._next_s = t_s + self.probe.period_s
        self._count += 1

    def _stop(self, t_s: float) -> None:
        last = self.windows[-1]
        self.windows[-1] = ProbeWindow(last.start_s, t_s, last.axle)
        self._active = None

    # -- the probe's torques -------------------------------------------------------
    def _slip_reference(self, t_s: float, probe: _Probe) -> tuple[float, float]:
        """Return the probed axle's slip reference and its rate [1/s] at ``t_s``."""
        cfg = self.probe
        rate = (cfg.depth - probe.start_slip) / cfg.ramp_s
        elapsed = t_s - probe.start_s
        if elapsed >= cfg.ramp_s:
            return cfg.depth, 0.0
        return probe.start_slip + rate * elapsed, rate

    def _probe_torques(self, t_s: float, probe: _Probe, dt: float) -> AxlePair:
        """Return the torques of the probed and the other axle during a probe (module docstring)."""
        meas = self._reading
        assert meas is not None  # set by the traction controller's call
        robot = self.robot
        p = probe.axle
        o = REAR if p == FRONT else FRONT
        s_ref, rate = self._slip_reference(t_s, probe)
        bn = self._axles[p].mobility_number
        load = meas.load_kn[p]
        steady, plant = self.rim_torque_nm(s_ref, bn, load)
        r, v = robot.radius_m, max(meas.body_speed_mps, 0.0)
        spin = (
            robot.wheel_inertia_kgm2
            * (max(self._accel_mps2, 0.0) * (1.0 - s_ref) + v * rate)
            / (r * (1.0 - s_ref) ** 2)
        )
        slip = meas.slip[p]
        if math.isfinite(slip):
            probe.integral_nm += self.probe.bandwidth_per_s * plant * (s_ref - slip) * dt
        cap = [self.drive_cap_nm(meas.wheel_speed_radps[i]) for i in AXLES]
        probe.integral_nm = min(max(probe.integral_nm, -steady - spin), cap[p] - steady - spin)
        t_p = min(max(steady + spin + probe.integral_nm, 0.0), cap[p])
        lost = r * load * 1000.0 * (self._resistance(s_ref, p) - probe.start_resistance)
        t_o = min(2.0 * self._demand_nm - t_p + lost, self._axles[o].ceiling_nm, cap[o])
        torques = [0.0, 0.0]
        torques[p], torques[o] = t_p, t_o
        omega = meas.wheel_speed_radps
        return (
            drive_limit_nm(robot, torques[FRONT], omega[FRONT]),
            drive_limit_nm(robot, torques[REAR], omega[REAR]),
        )

    # -- the Controller protocol ---------------------------------------------------
    def torque_nm(self, t_s: float, state: VehicleState, reference: Reference) -> AxlePair:
        """Traction control's torques, or the probe's while one is under way [N m]."""
        dt = 0.0 if self._last_t_s is None else t_s - self._last_t_s
        traction = TractionController.torque_nm(self, t_s, state, reference)
        probe = self._active
        if probe is not None and (
            t_s - probe.start_s >= self.probe.duration_s - 1e-9
            or not self._may_probe(state, reference)
        ):
            self._stop(t_s)  # this sample is traction control's, its limiters updated
            probe = None
        if probe is None and t_s >= self._next_s - 1e-9 and self._may_probe(state, reference):
            meas = self._reading
            axle = self._next_axle()
            self._start(t_s, math.nan if meas is None else meas.slip[axle], traction[axle])
            probe = self._active
        if probe is None:
            torques = traction
            self._record(t_s, traction, torques, None, math.nan)
            return torques
        torques = self._probe_torques(t_s, probe, dt)
        self._restore(probe, torques)
        self._record(t_s, traction, torques, probe.axle, self._slip_reference(t_s, probe)[0])
        return torques

    def _restore(self, probe: _Probe, applied_nm: AxlePair) -> None:
        """Freeze the slip limiters at the probe's start; the estimators see ``applied_nm``."""
        for i in AXLES:
            axle = self._axles[i]
            axle.integral_nm, axle.engaged = probe.frozen[i]
            axle.last_torque_nm = applied_nm[i]

    def _record(
        self,
        t_s: float,
        traction: AxlePair,
        torques: AxlePair,
        axle: int | None,
        slip_reference: float,
    ) -> None:
        if self.record:
            self.probe_history.append(ProbeSample(t_s, traction, torques, axle, slip_reference))
