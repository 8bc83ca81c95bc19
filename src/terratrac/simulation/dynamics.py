"""Longitudinal dynamics of a four-wheel-drive robot, paper eq. 10-16.

State and conventions
---------------------
The state vector is ``y = (x, V, omega_f, omega_r)``: path position of the
centre of gravity x [m], body speed V [m/s] and the angular speeds of the front
and rear wheels [rad/s]. The model is longitudinal, so the left and right wheels
of an axle are identical: each axle has ``robot.wheels // 2`` wheels with one
speed, one torque, one load and one force, and every per-axle quantity in this
module is *per wheel* of that axle, stored as a pair ``(front, rear)`` (or, in a
:class:`Trajectory`, as the last axis of length 2) indexed by
:data:`~terratrac.models.axle.FRONT` and :data:`~terratrac.models.axle.REAR`.

Each equation is implemented once, in :mod:`terratrac.models`, and called from
the evaluator: eq. 1 (regularized) :func:`~terratrac.models.slip.regularized_slip_scalar`,
eq. 2 :func:`~terratrac.models.brixius.mobility_number_coefficient`, eq. 5 and its
braking branches :func:`~terratrac.models.brixius.friction_coefficient_regularized_scalar`
with :func:`~terratrac.models.brixius.resistance_factor_scalar`, eq. 12-13
:mod:`terratrac.models.load_transfer` (affine form, loads clamped at
``MIN_LOAD_FRACTION`` of the static load).

Equations (paper section IV-A):

* body, eq. 10-11: ``m dV/dt = F_x + F_d - m g sin(beta)``,
  ``F_d = -0.5 C_d rho A V |V|``, with ``F_x = n (F_xf + F_xr)`` (eq. 14), ``n``
  wheels per axle;
* wheels, eq. 15-16: ``J d(omega_i)/dt = T_i - F_xi r``, ``F_xi = mu(S_i, Bn_i) W_i``,
  with mu from eq. 5, the slip S_i from eq. 1 and each axle's mobility number
  Bn_i = eq. 2 at the RCI under that axle (positions ``x + L_f`` and ``x - L_r``)
  and that axle's dynamic load W_i;
* load transfer, eq. 12-13: substituting eq. 10 for ``m dV/dt`` gives
  ``F_d - m g sin(beta) - m dV/dt = -F_x``, so per wheel
  ``W_f = (L_r m g cos(beta) - L_h F_x) / (n L)`` and
  ``W_r = (L_f m g cos(beta) + L_h F_x) / (n L)``, which sum to ``m g cos(beta)``
  (eq. 14) by construction. Because ``F_x`` depends on the loads (through
  ``mu(S, Bn(W)) W``) this is an algebraic loop; it is solved *exactly* (to
  1e-9 N) at every evaluation by Newton's method on the scalar ``F_x``, warm
  started from the previous solution (one or two iterations).

The slope beta is the one under the centre of gravity.

Regularization at standstill (eq. 1 is 0/0 at V = r omega = 0)
--------------------------------------------------------------
With ``u = max(|V|, |r omega|)`` and ``v0 = standstill_mps``:

* the slip denominator is ``u`` for ``u >= v0`` and ``(u^2 + v0^2) / (2 v0)``
  below (C1-continuous, never zero), so S is eq. 1 exactly above ``v0``;
* the motion-resistance part of eq. 5 (``C5/Bn + C6 |S|/sqrt(Bn)``) is faded
  in by ``phi(u) = (u/v0)(2 - u/v0)`` below ``v0`` (1 above), so a robot at rest
  with no torque stays at rest instead of being pushed backwards by eq. 5's
  ``mu(0) = -C5/Bn``.

Braking branch
--------------
Eq. 5 as printed is odd in S: for S < 0 it flips the sign of the motion
resistance too, which then pushes the robot *forwards* while braking and puts a
jump of ``2 C5/Bn`` into mu at S = 0 (a discontinuous right-hand side). The
default ``braking="resistive"`` keeps eq. 5 exactly for S >= 0 and, for S < 0,
uses ``mu = -C1(1-e^{-C2 Bn})(1-e^{-C3|S|}) - (C5/Bn + C6|S|/sqrt(Bn))``:
gross traction changes sign, motion resistance keeps opposing travel; mu is then
continuous. ``braking="paper"`` uses eq. 5's odd mirror as printed.

Integrator
----------
:func:`integrate` uses the two-stage Rosenbrock-W method ROS2 (Verwer, Spee,
Blom & Hundsdorfer 1999, SIAM J. Sci. Comput. 20(4)) with gamma = 1 + 1/sqrt(2):
second order for *any* Jacobian approximation and L-stable with the exact one.
The Jacobian uses the exact partials of the wheel forces in V and omega (the
stiff slip coupling, time constant ``J V / (r^2 W dmu/dS)``, 0.6 ms at 1 m/s and
vanishing at rest) and neglects the weak load-transfer and terrain coupling, so
each stage needs only a 3x3 arrow-shaped linear solve, done in closed form.
Steps are fixed (``substeps`` per sample period), so runs are deterministic.
The controller is sampled (zero-order hold at the sample rate), as on a real
robot, so the reference solution with :func:`scipy.integrate.solve_ivp`
integrates the same right-hand side (:meth:`LongitudinalModel.derivatives`)
sample period by sample period.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

from terratrac.errors import InputError
from terratrac.models._array import FloatArray
from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import (
    BRAKING_BRANCHES,
    BrakingBranch,
    friction_coefficient_regularized_scalar,
    mobility_number_coefficient,
    resistance_factor_scalar,
)
from terratrac.models.drag import drag_factor_kg_per_m
from terratrac.models.load_transfer import (
    load_transfer_rate,
    static_wheel_loads,
    transferred_wheel_loads_scalar,
)
from terratrac.models.slip import regularized_slip_scalar
from terratrac.robot import GRAVITY_MPS2, Robot
from terratrac.terrain import TerrainProfile

STANDSTILL_MPS = 0.05
"""Default regularization speed v0 [m/s] of slip and motion resistance near rest."""

ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
"""gamma of the L-stable ROS2 Rosenbrock-W method."""

NEWTON_ACCEPT_N = 1e-2
"""Newton step on F_x [N] below which the load-transfer solve stops.

The residual |R''/R'| of F_x - n (F_xf(W_f(F_x)) + F_xr(W_r(F_x))) is below 1e-5 per N
for the Brixius force law, so the error left after such a step is below 1e-9 N."""

RESTART_FRACTION = 1.0 / 128.0
"""First step after a jump (start, terrain boundary), as a fraction of the step.

A jump in RCI, slope or load starts a wheel-slip transient with the stiff time
constant ``J V / (r^2 W dmu/dS)`` (about 1 ms); the integrator resolves it with
steps that start at this fraction of the nominal step and double back to it."""

TORQUE_JUMP_NM = 2.0
"""A torque change between samples larger than this [N m] restarts with small steps."""

RESTART_GROWTH = 1.25
"""Growth factor of the step after a restart: each step is about a quarter of the
time since the jump, so the transient has decayed (to e^-4) before steps reach
its time constant."""

EDGE_M = 1e-9
"""A step that ends on a terrain boundary ends this far past it [m]."""

MIN_LOAD_FRACTION = 1e-3
"""Loads are kept above this fraction of the static wheel load (a lifted axle)."""

AxlePair = tuple[float, float]
"""A per-axle quantity of one wheel of each axle, ``(front, rear)``, indexed by
:data:`~terratrac.models.axle.FRONT` and :data:`~terratrac.models.axle.REAR`."""

__all__ = [
    "FRONT",
    "REAR",
    "AxlePair",
    "BrakingBranch",
    "Controller",
    "Evaluation",
    "LongitudinalModel",
    "PISpeedController",
    "Reference",
    "SpeedProfile",
    "Trajectory",
    "VehicleState",
    "integrate",
]


@dataclass(frozen=True, slots=True)
class SpeedProfile:
    """Piecewise-linear reference speed through (time, speed) breakpoints.

    Before the first breakpoint the first speed holds, after the last the last.

    Attributes
    ----------
    time_s
        Breakpoint times [s], strictly increasing.
    speed_mps
        Reference body speeds at the breakpoints [m/s].
    """

    time_s: tuple[float, ...]
    speed_mps: tuple[float, ...]

    def __post_init__(self) -> None:
        t = tuple(float(v) for v in self.time_s)
        v = tuple(float(s) for s in self.speed_mps)
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speed_mps", v)
        if not t or len(t) != len(v):
            msg = f"need as many times as speeds (>= 1), got {len(t)} and {len(v)}"
            raise InputError(msg)
        if not all(math.isfinite(a) for a in t + v):
            raise InputError("speed profile values must be finite")
        if any(b <= a for a, b in itertools.pairwise(t)):
            raise InputError(f"speed profile times must increase strictly, got {list(t)}")

    def speed(self, t_s: float) -> float:
        """Return the reference speed at time ``t_s`` [m/s]."""
        t, v = self.time_s, self.speed_mps
        i = bisect.bisect_right(t, t_s)
        if i == 0:
            return v[0]
        if i == len(t):
            return v[-1]
        return v[i - 1] + (v[i] - v[i - 1]) * (t_s - t[i - 1]) / (t[i] - t[i - 1])

    def acceleration(self, t_s: float) -> float:
        """Return the reference acceleration at ``t_s`` [m/s^2] (slope of the segment ahead)."""
        t, v = self.time_s, self.speed_mps
        i = bisect.bisect_right(t, t_s)
        if i == 0 or i == len(t):
            return 0.0
        return (v[i] - v[i - 1]) / (t[i] - t[i - 1])


@dataclass(frozen=True, slots=True)
class Reference:
    """What a controller is asked to follow at one instant.

    Attributes
    ----------
    speed_mps
        Reference body speed [m/s].
    acceleration_mps2
        Reference acceleration [m/s^2] (for feedforward).
    """

    speed_mps: float
    acceleration_mps2: float


@dataclass(frozen=True, slots=True)
class VehicleState:
    """State of the robot as a controller sees it at a control instant.

    Attributes
    ----------
    time_s
        Time [s].
    position_m
        Path position of the centre of gravity [m].
    body_speed_mps
        Body speed V [m/s].
    wheel_speed_radps
        Angular speed of a wheel of each axle [rad/s], ``(front, rear)``
        (indexed by :data:`~terratrac.models.axle.FRONT`, ``REAR``).
    slip
        Slip of a wheel of each axle (eq. 1, regularized at rest) [-].
    load_kn
        Dynamic load of one wheel of each axle (eq. 12-13) [kN].
    mobility_number
        Mobility number under a wheel of each axle (eq. 2) [-].
    """

    time_s: float
    position_m: float
    body_speed_mps: float
    wheel_speed_radps: AxlePair
    slip: AxlePair
    load_kn: AxlePair
    mobility_number: AxlePair


class Controller(Protocol):
    """A wheel-torque controller, sampled at the simulation's sample rate.

    A slip-limiting (traction) controller implements the same two methods and
    plugs into :func:`integrate` without touching the dynamics.
    """

    def reset(self) -> None:
        """Forget any internal state (integrators) before a new run."""

    def torque_nm(self, t_s: float, state: VehicleState, reference: Reference) -> AxlePair:
        """Torque of a wheel of each axle ``(front, rear)`` [N m], held until the next call."""
        ...


@dataclass(slots=True)
class PISpeedController:
    """PI body-speed controller with acceleration feedforward and anti-windup.

    The total traction force command is
    ``F = m_ff a_ref + kp e + ki integral(e)`` with ``e = V_ref - V``; it is split
    equally over all wheels as torque ``T = F r / wheels`` and saturated at
    ``+-robot.max_wheel_torque_nm``. Anti-windup by conditional integration: the
    integrator is frozen while the output is saturated and the error would
    drive it further into saturation.

    Attributes
    ----------
    robot
        The robot (radius, wheel count, torque limit, mass).
    kp_n_per_mps
        Proportional gain [N per m/s].
    ki_n_per_m
        Integral gain [N per m] (per m/s of error per s).
    feedforward
        Add ``m a_ref`` (robot mass times reference acceleration) to the command.
    """

    robot: Robot
    kp_n_per_mps: float = 4000.0
    ki_n_per_m: float = 4000.0
    feedforward: bool = True
    _integral_mps_s: float = field(default=0.0, init=False)
    _last_t_s: float | None = field(default=None, init=False)

    def reset(self) -> None:
        """Zero the integrator."""
        self._integral_mps_s = 0.0
        self._last_t_s = None

    def torque_nm(self, t_s: float, state: VehicleState, reference: Reference) -> AxlePair:
        """Equal torque for every wheel [N m] (front, rear), saturated."""
        error = reference.speed_mps - state.body_speed_mps
        dt = 0.0 if self._last_t_s is None else t_s - self._last_t_s
        self._last_t_s = t_s
        ff = self.robot.mass_kg * reference.acceleration_mps2 if self.feedforward else 0.0
        scale = self.robot.radius_m / self.robot.wheels
        limit = self.robot.max_wheel_torque_nm
        trial = self._integral_mps_s + error * dt
        torque = (ff + self.kp_n_per_mps * error + self.ki_n_per_m * trial) * scale
        if abs(torque) <= limit or (torque > limit) != (error > 0):
            self._integral_mps_s = trial
        else:
            torque = (
                ff + self.kp_n_per_mps * error + self.ki_n_per_m * self._integral_mps_s
            ) * scale
        torque = min(limit, max(-limit, torque))
        return torque, torque


@dataclass(frozen=True, slots=True)
class Evaluation:
    """Right-hand side of the dynamics and the algebraic quantities behind it.

    Every per-axle value is a pair ``(front, rear)`` for one wheel of that axle
    (indexed by :data:`~terratrac.models.axle.FRONT`, ``REAR``).

    Attributes
    ----------
    derivative
        ``dy/dt`` for ``y = (x, V, omega_f, omega_r)``.
    force_n
        Longitudinal force F_xi of one wheel of each axle (eq. 15) [N].
    load_n
        Dynamic load of one wheel of each axle (eq. 12-13) [N].
    slip
        Slip (eq. 1, regularized near rest) [-].
    mobility_number
        Mobility number at the dynamic load (eq. 2) [-].
    rci_kpa
        RCI under each axle [kPa].
    slope_rad
        Slope under the centre of gravity [rad].
    drag_n
        Aerodynamic force F_d (eq. 11) [N].
    """

    derivative: tuple[float, float, float, float]
    force_n: AxlePair
    load_n: AxlePair
    slip: AxlePair
    mobility_number: AxlePair
    rci_kpa: AxlePair
    slope_rad: float
    drag_n: float


# Layout of the flat tuple returned by the fast evaluator: the four derivatives,
# the Jacobian entries (dF/domega, dF/dV) of each axle, then (front, rear) pairs of
# force [N], load [N], slip, Bn and RCI [kPa], the slope [rad], the drag [N] and
# d|F_d|/dV. The integrator reads it by these indices.
_O_JAC = 4  # af, bf, ar, br
_O_FORCE, _O_LOAD, _O_SLIP, _O_BN, _O_RCI = 8, 10, 12, 14, 16
_O_SLOPE, _O_DRAG, _O_DDRAG = 18, 19, 20

_Evaluator = Callable[[float, float, float, float, float, float, float], tuple[float, ...]]


def _evaluation(out: tuple[float, ...]) -> Evaluation:
    """Unpack the evaluator's flat tuple into an :class:`Evaluation`."""
    return Evaluation(
        (out[0], out[1], out[2], out[3]),
        force_n=(out[_O_FORCE], out[_O_FORCE + 1]),
        load_n=(out[_O_LOAD], out[_O_LOAD + 1]),
        slip=(out[_O_SLIP], out[_O_SLIP + 1]),
        mobility_number=(out[_O_BN], out[_O_BN + 1]),
        rci_kpa=(out[_O_RCI], out[_O_RCI + 1]),
        slope_rad=out[_O_SLOPE],
        drag_n=out[_O_DRAG],
    )


class LongitudinalModel:
    """The robot on a terrain profile: eq. 10-16 as a fast scalar right-hand side.

    Parameters
    ----------
    robot
        The robot (mass, geometry, tire, inertia, drag).
    terrain
        The terrain along the path.
    standstill_mps
        Regularization speed v0 near rest [m/s] (see the module docstring).
    braking
        ``"resistive"`` (default) or ``"paper"`` form of eq. 5 for S < 0.
    """

    def __init__(
        self,
        robot: Robot,
        terrain: TerrainProfile,
        *,
        standstill_mps: float = STANDSTILL_MPS,
        braking: BrakingBranch = "resistive",
    ) -> None:
        if not (math.isfinite(standstill_mps) and standstill_mps > 0):
            raise InputError(f"standstill_mps must be positive, got {standstill_mps}")
        if braking not in BRAKING_BRANCHES:
            raise InputError(f"braking must be 'resistive' or 'paper', got {braking!r}")
        self.robot = robot
        self.terrain = terrain
        self.standstill_mps = standstill_mps
        self.braking: BrakingBranch = braking
        self._last_fx_n = 0.0
        self._evaluate = self._build()

    def reset(self) -> None:
        """Forget the warm start of the load-transfer solve."""
        self._last_fx_n = 0.0

    def _build(self) -> _Evaluator:
        """Return the hot-loop evaluator with all constants bound as closure locals.

        Every formula is written once: the regularized slip of eq. 1 through
        :func:`~terratrac.models.slip.regularized_slip_scalar`,
        eq. 2 through :func:`~terratrac.models.brixius.mobility_number_coefficient`,
        eq. 5 and its braking branch through
        :func:`~terratrac.models.brixius.friction_coefficient_regularized_scalar`
        and :func:`~terratrac.models.brixius.resistance_factor_scalar`, eq. 12-13
        through :mod:`terratrac.models.load_transfer`. The loop keeps one plain
        local per axle (``_f``, ``_r``) because it runs in pure Python at every
        stage of every step.
        """
        rob = self.robot
        tire = rob.tire
        co = tire.coefficients
        # Bn = k_bn * RCI[kPa] / W[N] (eq. 2, the tire factor for loads in N)
        k_bn_n = float(
            mobility_number_coefficient(
                tire.width_m,
                tire.diameter_m,
                tire.section_height_m,
                tire.deflection_m,
                load_unit="N",
            )
        )
        m = rob.mass_kg
        g = GRAVITY_MPS2
        r = rob.radius_m
        inv_j = 1.0 / rob.wheel_inertia_kgm2
        n = rob.wheels // 2
        lf, lr, lh = rob.front_axle_m, rob.rear_axle_m, rob.cg_height_m
        a_load = load_transfer_rate(lf, lr, lh, n)  # dW_r/dF_x = -dW_f/dF_x per wheel [-]
        k_drag = drag_factor_kg_per_m(  # eq. 11
            rob.drag_coefficient, rob.frontal_area_m2, rob.air_density_kgpm3
        )
        w_min = MIN_LOAD_FRACTION * m * g / rob.wheels
        v0 = self.standstill_mps
        braking = self.braking
        bounds = list(self.terrain.boundaries_m)
        rci_k = [k_bn_n * s.rci_kpa for s in self.terrain.segments]
        sin_b = [math.sin(math.radians(s.slope_deg)) for s in self.terrain.segments]
        cos_b = [math.cos(math.radians(s.slope_deg)) for s in self.terrain.segments]
        rad_b = [math.radians(s.slope_deg) for s in self.terrain.segments]
        bisect_right = bisect.bisect_right
        friction = friction_coefficient_regularized_scalar
        slip = regularized_slip_scalar
        resistance = resistance_factor_scalar
        loads = transferred_wheel_loads_scalar
        model = self

        def evaluate(
            _x: float, v: float, wf: float, wr: float, tf: float, tr: float, xt: float
        ) -> tuple[float, ...]:
            # xt: position used for the terrain lookup (x, or x held on one side
            # of a boundary while a step ends exactly on it)
            i_cg = bisect_right(bounds, xt)
            sb, cb = sin_b[i_cg], cos_b[i_cg]
            kf = rci_k[bisect_right(bounds, xt + lf)]
            kr = rci_k[bisect_right(bounds, xt - lr)]
            # slip (eq. 1, regularized below v0), its partials and the standstill fade;
            # the motion resistance opposes travel (v + r omega), or sgn(S) (eq. 5 as printed)
            sf, dsf_dw, dsf_dv, phif = slip(v, wf, r, v0)
            sr, dsr_dw, dsr_dv, phir = slip(v, wr, r, v0)
            mrf = resistance(sf, v + r * wf, phif, braking)
            mrr = resistance(sr, v + r * wr, phir, braking)
            w0f, w0r = static_wheel_loads(m * g * cb, lf, lr, n)
            # Eq. 12-13 make the loads depend on F_x = n (F_xf + F_xr), the forces on
            # the loads: Newton on F_x, warm started from the last solution.
            fx = model._last_fx_n
            for _ in range(50):
                w_f, w_r = loads(w0f, w0r, a_load, fx, w_min)
                bnf = kf / w_f
                bnr = kr / w_r
                muf, dmf, musf = friction(sf, bnf, mrf, co)
                mur, dmr, musr = friction(sr, bnr, mrr, co)
                ff = w_f * muf
                fr = w_r * mur
                # d(W mu)/dW = mu - Bn dmu/dBn
                gpf = muf - bnf * dmf
                gpr = mur - bnr * dmr
                resid = fx - n * (ff + fr)
                step = resid / (1.0 + n * a_load * (gpf - gpr))
                fx -= step
                if -NEWTON_ACCEPT_N < step < NEWTON_ACCEPT_N:
                    # Newton converges quadratically: after this step the residual is
                    # ~ |R''/R'| step^2 / 2 < 1e-5 step^2 < 1e-9 N. Move the loads and
                    # forces to the new F_x to first order (error of the same size).
                    dw = a_load * step
                    w_f += dw
                    w_r -= dw
                    ff += gpf * dw
                    fr -= gpr * dw
                    bnf = kf / w_f
                    bnr = kr / w_r
                    break
            model._last_fx_n = fx
            drag = -k_drag * v * (v if v >= 0.0 else -v)
            dv = (n * (ff + fr) + drag - m * g * sb) / m
            return (
                v,
                dv,
                (tf - r * ff) * inv_j,
                (tr - r * fr) * inv_j,
                # Jacobian entries for the W-method (partials of the wheel forces)
                w_f * musf * dsf_dw,
                w_f * musf * dsf_dv,
                w_r * musr * dsr_dw,
                w_r * musr * dsr_dv,
                ff,
                fr,
                w_f,
                w_r,
                sf,
                sr,
                bnf,
                bnr,
                kf / k_bn_n,
                kr / k_bn_n,
                rad_b[i_cg],
                drag,
                k_drag * 2.0 * (v if v >= 0.0 else -v),
            )

        return evaluate

    def evaluate(self, y: Sequence[float], torque_nm: AxlePair) -> Evaluation:
        """Evaluate the right-hand side and its algebraic quantities at one state.

        Parameters
        ----------
        y
            State ``(x [m], V [m/s], omega_f [rad/s], omega_r [rad/s])``.
        torque_nm
            Torque of a wheel of each axle ``(front, rear)`` [N m].

        Returns
        -------
        Evaluation
            Derivatives, forces, loads, slips and terrain under the axles.
        """
        x = float(y[0])
        return _evaluation(self._evaluate(x, float(y[1]), float(y[2]), float(y[3]), *torque_nm, x))

    def derivatives(self, t_s: float, y: FloatArray, torque_nm: AxlePair) -> FloatArray:
        """``dy/dt`` as an array, in the signature of :func:`scipy.integrate.solve_ivp`.

        Parameters
        ----------
        t_s
            Time [s] (the dynamics is autonomous for held torques; unused).
        y
            State ``(x, V, omega_f, omega_r)``.
        torque_nm
            Held wheel torques (front, rear) [N m].

        Returns
        -------
        numpy.ndarray
            The four derivatives.
        """
        del t_s
        x = float(y[0])
        out = self._evaluate(x, float(y[1]), float(y[2]), float(y[3]), *torque_nm, x)
        return np.array(out[:4])

    def jacobian(self, t_s: float, y: FloatArray, torque_nm: AxlePair) -> FloatArray:
        """Return the approximate Jacobian the ROS2 integrator uses (also for solve_ivp).

        Parameters
        ----------
        t_s
            Time [s] (unused).
        y
            State ``(x, V, omega_f, omega_r)``.
        torque_nm
            Held wheel torques (front, rear) [N m].

        Returns
        -------
        numpy.ndarray
            4x4 matrix d(dy/dt)/dy without the load-transfer and terrain terms.
        """
        del t_s
        x = float(y[0])
        out = self._evaluate(x, float(y[1]), float(y[2]), float(y[3]), *torque_nm, x)
        af, bf, ar, br = out[_O_JAC : _O_JAC + 4]
        ddrag = out[_O_DDRAG]
        rob = self.robot
        n = rob.wheels // 2
        m, r, j = rob.mass_kg, rob.radius_m, rob.wheel_inertia_kgm2
        jac = np.zeros((4, 4))
        jac[0, 1] = 1.0
        jac[1, 1] = (n * (bf + br) - ddrag) / m
        jac[1, 2] = n * af / m
        jac[1, 3] = n * ar / m
        jac[2, 1] = -r * bf / j
        jac[2, 2] = -r * af / j
        jac[3, 1] = -r * br / j
        jac[3, 3] = -r * ar / j
        return jac


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Everything recorded at the sample instants of a run.

    Per-axle arrays have shape ``(samples, 2)``, one wheel of each axle, the
    last axis indexed by :data:`~terratrac.models.axle.FRONT` and ``REAR``
    (``trajectory.slip[:, FRONT]``). Forces, loads, slips and mobility numbers
    are the algebraic quantities at the recorded state; torques are those
    applied from that instant until the next sample.

    Attributes
    ----------
    time_s
        Sample times [s].
    position_m
        Path position of the centre of gravity x [m].
    body_speed_mps
        Body speed V [m/s].
    reference_speed_mps
        Controller reference speed [m/s].
    wheel_speed_radps
        Wheel angular speeds [rad/s], per axle.
    torque_nm
        Wheel torques [N m], per axle.
    force_n
        Wheel longitudinal forces F_xi (eq. 15) [N], per axle.
    load_kn
        Dynamic wheel loads (eq. 12-13) [kN], per axle.
    slip
        Wheel slips (eq. 1, regularized below ``standstill_mps``) [-], per axle.
    mobility_number
        Mobility numbers at the dynamic loads (eq. 2) [-], per axle.
    rci_kpa
        RCI under each axle [kPa].
    slope_deg
        Slope under the centre of gravity [deg].
    drag_n
        Aerodynamic force F_d (eq. 11) [N].
    acceleration_mps2
        dV/dt (eq. 10) [m/s^2].
    """

    time_s: FloatArray
    position_m: FloatArray
    body_speed_mps: FloatArray
    reference_speed_mps: FloatArray
    wheel_speed_radps: FloatArray
    torque_nm: FloatArray
    force_n: FloatArray
    load_kn: FloatArray
    slip: FloatArray
    mobility_number: FloatArray
    rci_kpa: FloatArray
    slope_deg: FloatArray
    drag_n: FloatArray
    acceleration_mps2: FloatArray


IntegratorName = Literal["ros2", "radau", "bdf"]


def integrate(
    model: LongitudinalModel,
    controller: Controller,
    profile: SpeedProfile,
    *,
    duration_s: float,
    sample_hz: float = 100.0,
    substeps: int = 1,
    initial_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    method: IntegratorName = "ros2",
    rtol: float = 1e-9,
    atol: float = 1e-10,
) -> Trajectory:
    """Run the closed loop (controller + eq. 10-16) and record it at ``sample_hz``.

    At each sample instant the controller is called with the current state and
    reference; its torques are held for one sample period, over which the
    dynamics is integrated.

    Parameters
    ----------
    model
        Robot on terrain.
    controller
        Torque controller (reset before the run).
    profile
        Reference speed.
    duration_s
        Run length [s], > 0; ``round(duration_s * sample_hz) + 1`` samples.
    sample_hz
        Sample and control rate [Hz].
    substeps
        ROS2 steps per sample period (``method="ros2"`` only).
    initial_state
        ``(x [m], V [m/s], omega_f [rad/s], omega_r [rad/s])``; default at rest.
    method
        ``"ros2"`` (the fast fixed-step Rosenbrock-W integrator) or
        ``"radau"`` / ``"bdf"``: :func:`scipy.integrate.solve_ivp` over every
        sample period on the same right-hand side, as a reference.
    rtol, atol
        Tolerances of the solve_ivp reference.

    Returns
    -------
    Trajectory
        The recorded samples.

    Raises
    ------
    InputError
        On a non-positive duration, rate or substep count or an unknown method.
    """
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration_s must be positive, got {duration_s}")
    if not (math.isfinite(sample_hz) and sample_hz > 0):
        raise InputError(f"sample_hz must be positive, got {sample_hz}")
    if substeps < 1:
        raise InputError(f"substeps must be >= 1, got {substeps}")
    if method not in ("ros2", "radau", "bdf"):
        raise InputError(f"unknown integrator '{method}' (ros2, radau, bdf)")
    count = round(duration_s * sample_hz) + 1
    dt = 1.0 / sample_hz
    rows: list[tuple[float, ...]] = []
    model.reset()
    controller.reset()
    evaluate = model._evaluate
    rob = model.robot
    n = rob.wheels // 2
    m, r, inv_j = rob.mass_kg, rob.radius_m, 1.0 / rob.wheel_inertia_kgm2
    x, v, wf, wr = (float(c) for c in initial_state)
    h = dt / substeps
    solve_ivp: Any = None
    if method != "ros2":
        from scipy.integrate import solve_ivp as _solve_ivp

        solve_ivp = _solve_ivp
    lf, lr = rob.front_axle_m, rob.rear_axle_m
    crossings = sorted(
        set(model.terrain.boundaries_m)
        | {b - lf for b in model.terrain.boundaries_m}
        | {b + lr for b in model.terrain.boundaries_m}
    )
    bisect_right = bisect.bisect_right
    h_restart = h * RESTART_FRACTION
    last_tf = last_tr = 0.0

    def step(
        o: tuple[float, ...] | None,
        x: float,
        v: float,
        wf: float,
        wr: float,
        tf: float,
        tr: float,
        h: float,
        x_lo: float = -math.inf,
        x_hi: float = math.inf,
    ) -> tuple[float, float, float, float]:
        """One ROS2 step of length h; ``o`` is the evaluation at (x, v, wf, wr) if known.

        The terrain is looked up at positions clipped to [x_lo, x_hi], so a step
        that ends on a boundary sees only the terrain it started on.
        """
        c = ROS2_GAMMA * h
        # Stage 1: (I - gamma h J) k1 = f(y_n). The forces do not depend on the
        # torques, so the sample's evaluation is reused for the first step.
        if o is None:
            o = evaluate(x, v, wf, wr, tf, tr, x)
        # literal indices of the evaluator's layout (_O_JAC = 4, _O_FORCE = 8,
        # _O_DDRAG = 20): this is the innermost loop
        fx, fv = o[0], o[1]
        ffw = (tf - r * o[8]) * inv_j
        frw = (tr - r * o[9]) * inv_j
        af, bf, ar, br = o[4], o[5], o[6], o[7]
        # Arrow-shaped Jacobian: V couples to both wheels, each wheel only to V.
        j_vv = (n * (bf + br) - o[20]) / m
        j_vf = n * af / m
        j_vr = n * ar / m
        j_fv = -r * bf * inv_j
        j_ff = -r * af * inv_j
        j_rv = -r * br * inv_j
        j_rr = -r * ar * inv_j
        pf = 1.0 / (1.0 - c * j_ff)
        pr = 1.0 / (1.0 - c * j_rr)
        cvf = c * j_vf * pf
        cvr = c * j_vr * pr
        schur = 1.0 / (1.0 - c * j_vv - c * (cvf * j_fv + cvr * j_rv))
        k1v = (fv + cvf * ffw + cvr * frw) * schur
        k1f = (ffw + c * j_fv * k1v) * pf
        k1r = (frw + c * j_rv * k1v) * pr
        k1x = fx + c * k1v
        # Stage 2: (I - gamma h J) k2 = f(y_n + h k1) - 2 k1
        x2 = x + h * k1x
        xt = x_lo if x2 < x_lo else (x_hi if x2 > x_hi else x2)
        o2 = evaluate(x2, v + h * k1v, wf + h * k1f, wr + h * k1r, tf, tr, xt)
        gx, gv = o2[0] - 2.0 * k1x, o2[1] - 2.0 * k1v
        gf, gr = o2[2] - 2.0 * k1f, o2[3] - 2.0 * k1r
        k2v = (gv + cvf * gf + cvr * gr) * schur
        k2f = (gf + c * j_fv * k2v) * pf
        k2r = (gr + c * j_rv * k2v) * pr
        k2x = gx + c * k2v
        # y_{n+1} = y_n + 3/2 h k1 + 1/2 h k2
        return (
            x + h * (1.5 * k1x + 0.5 * k2x),
            v + h * (1.5 * k1v + 0.5 * k2v),
            wf + h * (1.5 * k1f + 0.5 * k2f),
            wr + h * (1.5 * k1r + 0.5 * k2r),
        )

    for k in range(count):
        t = k * dt
        out = evaluate(x, v, wf, wr, 0.0, 0.0, x)
        state = VehicleState(
            t,
            x,
            v,
            (wf, wr),
            (out[_O_SLIP], out[_O_SLIP + 1]),
            (out[_O_LOAD] / 1000.0, out[_O_LOAD + 1] / 1000.0),
            (out[_O_BN], out[_O_BN + 1]),
        )
        ref = Reference(profile.speed(t), profile.acceleration(t))
        tf, tr = controller.torque_nm(t, state, ref)
        rows.append((x, v, ref.speed_mps, out[1], wf, wr, tf, tr, *out[_O_FORCE : _O_DRAG + 1]))
        if k == count - 1:
            break
        if solve_ivp is not None:
            torques = (tf, tr)
            sol = solve_ivp(
                model.derivatives,
                (t, t + dt),
                np.array([x, v, wf, wr]),
                method="Radau" if method == "radau" else "BDF",
                rtol=rtol,
                atol=atol,
                args=(torques,),
                jac=model.jacobian,
            )
            x, v, wf, wr = (float(q) for q in sol.y[:, -1])
            continue
        if abs(tf - last_tf) > TORQUE_JUMP_NM or abs(tr - last_tr) > TORQUE_JUMP_NM:
            h_restart = h * RESTART_FRACTION
        last_tf, last_tr = tf, tr
        o: tuple[float, ...] | None = out
        remaining = dt
        split_at: float | None = None
        while remaining > 1e-12:
            hs = min(h, remaining, h_restart)
            if hs > remaining - 1e-12:
                hs = remaining
            xn, vn, wfn, wrn = step(o, x, v, wf, wr, tf, tr, hs)
            if crossings:
                i0 = bisect_right(crossings, x)
                i1 = bisect_right(crossings, xn)
                if i0 != i1:
                    p = crossings[i0] if i1 > i0 else crossings[i0 - 1]
                    frac = (p - x) / (xn - x)
                    if p != split_at and 1e-6 < frac < 1.0 - 1e-6:
                        # Step exactly onto the terrain boundary of an axle or the
                        # centre of gravity (two secant iterations on the step
                        # length), seeing only the old terrain, then continue on
                        # the new one: no step straddles a jump in RCI or slope.
                        fwd = xn > x
                        lo, hi = (-math.inf, p - EDGE_M) if fwd else (p + EDGE_M, math.inf)
                        for _ in range(2):
                            hs *= frac
                            xn, vn, wfn, wrn = step(o, x, v, wf, wr, tf, tr, hs, lo, hi)
                            frac = (p - x) / (xn - x)
                        xn = p + EDGE_M if fwd else p - EDGE_M
                        split_at = p
                        h_restart = h * RESTART_FRACTION / RESTART_GROWTH
            h_restart *= RESTART_GROWTH
            x, v, wf, wr = xn, vn, wfn, wrn
            remaining -= hs
            o = None
        if not (math.isfinite(v) and math.isfinite(wf) and math.isfinite(wr)):
            rows += [(math.nan,) * 20] * (count - k - 1)
            break
    rec = np.array(rows, dtype=np.float64)
    return Trajectory(
        time_s=np.arange(count, dtype=np.float64) * dt,
        position_m=rec[:, 0].copy(),
        body_speed_mps=rec[:, 1].copy(),
        reference_speed_mps=rec[:, 2].copy(),
        wheel_speed_radps=rec[:, 4:6].copy(),
        torque_nm=rec[:, 6:8].copy(),
        force_n=rec[:, 8:10].copy(),
        load_kn=rec[:, 10:12] / 1000.0,
        slip=rec[:, 12:14].copy(),
        mobility_number=rec[:, 14:16].copy(),
        rci_kpa=rec[:, 16:18].copy(),
        slope_deg=np.degrees(rec[:, 18]),
        drag_n=rec[:, 19].copy(),
        acceleration_mps2=rec[:, 3].copy(),
    )
