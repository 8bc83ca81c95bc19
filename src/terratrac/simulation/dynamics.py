"""Longitudinal dynamics of a four-wheel-drive robot, paper eq. 10-16, at every speed.

State and conventions
---------------------
The state vector is ``y = (x, V, omega_f, omega_r, s_f, s_r)``: path position of
the centre of gravity x [m] (distance along the surface), body speed V [m/s],
the angular speeds of the front and rear wheels [rad/s] and the slip states of
their contacts [-]. The model is longitudinal, so the left and right wheels of
an axle are identical: each axle has ``robot.wheels // 2`` wheels with one
speed, one torque, one load and one force, and every per-axle quantity in this
module is *per wheel* of that axle, stored as a pair ``(front, rear)`` (or, in a
:class:`Trajectory`, as the last axis of length 2) indexed by
:data:`~terratrac.models.axle.FRONT` and :data:`~terratrac.models.axle.REAR`.

Each equation is implemented once, in :mod:`terratrac.models`, and called from
the evaluator: the transient slip :func:`~terratrac.models.slip.relaxed_slip_scalar`
(eq. 1 as its steady state), eq. 2 :func:`~terratrac.models.brixius.mobility_number_coefficient`,
eq. 3-5 :func:`~terratrac.models.brixius.traction_terms_scalar` with the direction of
travel :func:`~terratrac.models.brixius.travel_direction_scalar`, eq. 11
:mod:`terratrac.models.drag`, eq. 12-13 :mod:`terratrac.models.load_transfer`,
the drive's torque-speed envelope :func:`~terratrac.models.motor.limited_torque_scalar`,
and the terrain's continuous height :class:`~terratrac.terrain.ElevationProfile`.

Equations (physical form, the default)
--------------------------------------
* wheels (Brixius: the gross traction is GT = T / r):
  ``J d(omega_i)/dt = T_i(omega_i) - r GT_i W_i``, with ``T_i`` the commanded
  torque clipped to the drive's envelope at ``omega_i`` (peak torque, power
  limit, top speed);
* body, eq. 10-11 with the net traction: ``m dV/dt = n sum_i NT_i W_i + F_d -
  m g sin(beta)``, ``NT = GT - MR``, ``F_d = -1/2 C_d rho A V |V|``;
* eq. 3-5 (:func:`~terratrac.models.brixius.traction_terms_scalar`):
  ``GT/W = A g(kappa) + C4 tau``, ``MR/W = tau (C4 + C5/Bn + C6|kappa|/sqrt(Bn))``
  with ``tau(V)`` the direction of the hub's travel, smoothed through V = 0
  below ``standstill_mps`` (a regularized Coulomb law), so the motion
  resistance always opposes travel: a free wheel needs torque to roll, a towed
  wheel skids (kappa < 0), a braked wheel always brakes, and braking capacity
  exceeds driving capacity;
* contact slip (:func:`~terratrac.models.slip.relaxed_slip_scalar`):
  ``sigma ds_i/dt = (r omega_i - V) - u_i s_i``, ``u = max(|V|, |r omega|,
  |r omega - V|)``, with the force law at ``kappa = clip(s + tau_c ds/dt, -1, 1)``:
  eq. 1 in every steady state, defined through V = 0 (a parked robot holds with
  its contact deflected, s is a spring), reverse driving is the mirror image;
* pitch: ``sin(beta) = (z(x + L_f) - z(x - L_r)) / L`` from the continuous
  height profile z under the two axles, so driving onto a slope tilts the body
  over one wheelbase; the potential energy ``m g (Z(x + L_f) - Z(x - L_r)) / L``
  (Z the integral of z) is exact for this force;
* load transfer, eq. 12-13 with eq. 10 substituted: per wheel
  ``W_f = (L_r m g cos(beta) - L_h F_x) / (n L)``, ``W_r = (L_f m g cos(beta) +
  L_h F_x) / (n L)``, ``F_x = n (NT_f W_f + NT_r W_r)``; an algebraic loop (the
  forces depend on the loads through Bn), solved exactly (to 1e-9 N) by Newton's
  method on F_x, warm started.

A tabulated ground law (``traction_table``, :mod:`terratrac.models.traction_table`:
the Bekker-Wong driven wheel of :mod:`terratrac.models.bekker` tabulated against
slip and load) replaces eq. 3-5 in the same places: its ``GT/W`` at the rim, its
``NT/W = DP/W`` on the body, at the dynamic load of the same load-transfer solve.

The paper's form (``traction_form="paper"``) keeps the same states and
integrator but uses eq. 16 as printed, ``J domega/dt = T - r mu W`` with the net
traction, and eq. 5's odd mirror for S < 0 (the motion-resistance weight is
``sgn(kappa)``, faded in from rest), so that Table II can be reproduced as
printed.

Energy
------
Along a run the integrator accumulates the motor work ``n sum T omega``, the
slip loss ``n sum F_w (r omega - V)`` (``F_w = GT W``, the force at the rim), the
motion-resistance loss ``n sum (F_w - F_b) V`` (``F_b = NT W``, the force on the
body) and the drag loss ``-F_d V``. With the kinetic energy of body and wheels
and the potential energy above they balance exactly in the continuous model
(:meth:`Trajectory.energy_balance`): the residual measures the integration.

Stall
-----
A run in which every wheel slips at ``|s| >= STALL_SLIP`` while the body
advances less than :data:`STALL_ADVANCE_M` for :data:`STALL_TIME_S` is
*immobilised*: it ends there (:attr:`Trajectory.immobilised_s`) instead of
integrating a spinning, digging robot for the rest of the run.

Integrator
----------
:func:`integrate` uses the two-stage Rosenbrock-W method ROS2 (Verwer, Spee,
Blom & Hundsdorfer 1999, SIAM J. Sci. Comput. 20(4)) with gamma = 1 + 1/sqrt(2):
second order for *any* Jacobian approximation and L-stable with the exact one.
The Jacobian has the exact partials of the wheel forces, slip states and motor
envelope in (V, omega, s) and neglects the weak load-transfer, terrain and
travel-direction coupling, so each stage needs only an arrow-shaped solve (one
2x2 block per axle and a scalar Schur complement for V), done in closed form.
The energies are quadratures carried by the same stages (trapezoidal, second
order). Steps are error-controlled: the local error ``h/2 (k1 + k2)`` (ROS2
against its embedded first-order solution) is held within :data:`TOL_SLIP`,
:data:`TOL_SPEED_MPS`, :data:`TOL_WHEEL_RADPS` and :data:`TOL_RELATIVE`, steps
are at most ``1 / (sample_hz substeps)``, restart small at the start and after
every RCI boundary (onto which a step lands exactly), and the runs are
deterministic (no randomness, no wall-clock). The step and the right-hand side
are compiled with numba (:mod:`terratrac.simulation._integrator`); the
controller, the recording and the stall test stay in Python. The controller
is sampled (zero-order hold at the sample rate), as on a real robot; the reference solution with
:func:`scipy.integrate.solve_ivp` integrates the same right-hand side
(:meth:`LongitudinalModel.derivatives`) sample period by sample period.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from terratrac.errors import InputError
from terratrac.models.arrays import FloatArray
from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import TRACTION_FORMS, TractionForm, mobility_number_coefficient
from terratrac.models.drag import drag_factor_kg_per_m
from terratrac.models.load_transfer import load_transfer_rate
from terratrac.models.motor import limited_torque_scalar
from terratrac.models.traction_table import TractionTable
from terratrac.results import Result
from terratrac.robot import GRAVITY_MPS2, Robot
from terratrac.simulation import _integrator as ig
from terratrac.simulation.control import AxlePair, Controller, Reference, SpeedProfile, VehicleState
from terratrac.terrain import TerrainProfile

STANDSTILL_MPS = 0.05
"""Default speed v0 [m/s] below which the motion resistance fades to 0 through rest."""

RELAXATION_LENGTH_M = 0.05
"""Default relaxation length sigma of the contact slip [m].

Of the order of the Janosi-Hanamoto shear deformation modulus K of sandy and
loamy soils (1-5 cm, Wong, *Theory of Ground Vehicles*, 4th ed., ch. 2): the
travel over which the soil's shear builds up to its steady state."""

CONTACT_DAMPING_S = 0.011
"""Default damping time tau_c of the contact [s] (Kelvin-Voigt damper beside the slip spring).

The wheel-soil mode (wheel inertia against the contact spring) has
``omega_n^2 = r^2 W dGT/ds / (J sigma)``: 144 rad/s on sand and 182 rad/s on
grass for the default robot. With ``2 zeta omega_n = (r^2 W dGT/ds tau_c / J + u)
/ sigma`` this damping time gives zeta = 0.8 (sand) to 1.0 (grass) at rest, more
when moving."""

STALL_SLIP = 0.9
"""Slip magnitude above which a wheel counts as spinning for stall detection [-]."""

STALL_TIME_S = 2.0
"""Time [s] all wheels must spin without the body advancing for a run to be immobilised."""

STALL_ADVANCE_M = 0.2
"""Advance [m] below which the body counts as not advancing over :data:`STALL_TIME_S`.

0.2 m in 2 s is a mean of 0.1 m/s: a robot whose wheels all spin at |S| >= 0.9 and
that creeps slower than that (the motion resistance is regularized below 0.05 m/s,
so a robot past its limit can creep at a few cm/s) is digging in, not driving."""


RESTART_FRACTION = 1.0 / 128.0
"""First step at the start and after an RCI boundary, as a fraction of the nominal step."""

TOL_SPEED_MPS = 3e-5
"""Absolute local error tolerated per step on the body speed [m/s]."""

TOL_WHEEL_RADPS = 1e-4
"""Absolute local error tolerated per step on a wheel speed [rad/s] (TOL_SPEED_MPS / r)."""

TOL_SLIP = 5e-6
"""Absolute local error tolerated per step on a slip state [-]."""

TOL_RELATIVE = 3e-5
"""Relative local error tolerated per step on the speeds [-]."""

SAFETY = 0.9
"""Safety factor of the step-size controller (h_new = h * SAFETY / sqrt(err))."""

GROW_MAX = 4.0
"""Largest growth of the step from one step to the next."""

SHRINK_MIN = 0.2
"""Smallest factor a rejected or accepted step is shrunk by."""

H_MIN_S = 1e-7
"""Smallest step [s]: a step this short is accepted whatever its error estimate."""

EDGE_M = 1e-9
"""A step that ends on an RCI boundary ends this far past it [m]."""

MIN_LOAD_FRACTION = 1e-3
"""Loads are kept above this fraction of the static wheel load (a lifted axle)."""

STATE_SIZE = 6
"""Length of the state ``(x, V, omega_f, omega_r, s_f, s_r)``."""

StateLike = Sequence[float] | FloatArray
"""A state vector (or a longer one whose first six entries are the state)."""

__all__ = [
    "FRONT",
    "REAR",
    "STATE_SIZE",
    "AxlePair",
    "EnergyBalance",
    "Evaluation",
    "LongitudinalModel",
    "TractionForm",
    "Trajectory",
    "integrate",
    "rest_state",
]


@dataclass(frozen=True, slots=True)
class Evaluation:
    """Right-hand side of the dynamics and the algebraic quantities behind it.

    Every per-axle value is a pair ``(front, rear)`` for one wheel of that axle
    (indexed by :data:`~terratrac.models.axle.FRONT`, ``REAR``).

    Attributes
    ----------
    derivative
        ``dy/dt`` for ``y = (x, V, omega_f, omega_r, s_f, s_r)``.
    force_n
        Net longitudinal force on the body from one wheel of each axle, NT W [N].
    rim_force_n
        Force at the rim of one wheel, GT W (paper form: NT W) [N].
    torque_nm
        Torque the drive delivers to one wheel of each axle [N m].
    load_n
        Dynamic load of one wheel of each axle (eq. 12-13) [N].
    slip
        Contact slip kappa the force law sees [-].
    mobility_number
        Mobility number at the dynamic load (eq. 2) [-].
    rci_kpa
        RCI under each axle [kPa].
    slope_rad
        Pitch of the body from the heights under its axles [rad].
    drag_n
        Aerodynamic force F_d (eq. 11) [N].
    """

    derivative: tuple[float, float, float, float, float, float]
    force_n: AxlePair
    rim_force_n: AxlePair
    torque_nm: AxlePair
    load_n: AxlePair
    slip: AxlePair
    mobility_number: AxlePair
    rci_kpa: AxlePair
    slope_rad: float
    drag_n: float


_O_JF, _O_JR, _O_JVV = ig.O_JF, ig.O_JR, ig.O_JVV
_O_FB, _O_FW, _O_LOAD, _O_SLIP = ig.O_FB, ig.O_FW, ig.O_LOAD, ig.O_SLIP
_O_BN, _O_RCI, _O_PITCH, _O_DRAG = ig.O_BN, ig.O_RCI, ig.O_PITCH, ig.O_DRAG


class LongitudinalModel:
    """The robot on a terrain profile: the dynamics above as a fast scalar right-hand side.

    Parameters
    ----------
    robot
        The robot (mass, geometry, tire, inertia, drag, drive).
    terrain
        The terrain along the path.
    traction_form
        ``"physical"`` (default) or ``"paper"`` (see the module docstring).
    standstill_mps
        Speed v0 below which the motion resistance fades through rest [m/s].
    relaxation_length_m
        Relaxation length sigma of the contact slip [m].
    contact_damping_s
        Damping time tau_c of the contact [s].
    traction_table
        A tabulated ground law that replaces eq. 3-5 at every wheel
        (:mod:`terratrac.models.traction_table`; physical form only), or None.
    """

    def __init__(
        self,
        robot: Robot,
        terrain: TerrainProfile,
        *,
        traction_form: TractionForm = "physical",
        standstill_mps: float = STANDSTILL_MPS,
        relaxation_length_m: float = RELAXATION_LENGTH_M,
        contact_damping_s: float = CONTACT_DAMPING_S,
        traction_table: TractionTable | None = None,
    ) -> None:
        if not (math.isfinite(standstill_mps) and standstill_mps > 0):
            raise InputError(f"standstill_mps must be positive, got {standstill_mps}")
        if not (math.isfinite(relaxation_length_m) and relaxation_length_m > 0):
            raise InputError(f"relaxation_length_m must be positive, got {relaxation_length_m}")
        if not (math.isfinite(contact_damping_s) and contact_damping_s >= 0):
            raise InputError(f"contact_damping_s must be >= 0, got {contact_damping_s}")
        if traction_form not in TRACTION_FORMS:
            raise InputError(f"traction_form must be 'physical' or 'paper', got {traction_form!r}")
        if traction_table is not None and traction_form == "paper":
            raise InputError("a tabulated ground law needs traction_form 'physical'")
        self.robot = robot
        self.terrain = terrain
        self.elevation = terrain.elevation()
        self.traction_form: TractionForm = traction_form
        self.standstill_mps = standstill_mps
        self.relaxation_length_m = relaxation_length_m
        self.contact_damping_s = contact_damping_s
        self._last_fx_n = 0.0
        self.traction_table = traction_table
        self.table_array: FloatArray = (
            np.empty(0) if traction_table is None else traction_table.flat
        )
        self.parameters = self._parameters()
        start, height, sine = self.elevation.arrays()
        rci_k = [self.parameters[ig.P_K_BN] * seg.rci_kpa for seg in terrain.segments]
        self.terrain_arrays: tuple[FloatArray, ...] = (
            np.asarray(terrain.boundaries_m, dtype=np.float64),
            np.asarray(rci_k, dtype=np.float64),
            start,
            height,
            sine,
        )

    def reset(self) -> None:
        """Forget the warm start of the load-transfer solve."""
        self._last_fx_n = 0.0

    def potential_energy_j(self, position_m: FloatArray) -> FloatArray:
        """Return ``m g (Z(x + L_f) - Z(x - L_r)) / L`` [J], the potential of the pitch force."""
        rob = self.robot
        z = self.elevation.integrals
        x = np.asarray(position_m, dtype=np.float64)
        mean = (z(x + rob.front_axle_m) - z(x - rob.rear_axle_m)) / rob.wheelbase_m
        return np.asarray(rob.mass_kg * GRAVITY_MPS2 * mean, dtype=np.float64)

    def drive_torque_nm(self, command_nm: float, wheel_speed_radps: float) -> tuple[float, float]:
        """Return the drive's torque for a command at a wheel speed, and its slope."""
        rob = self.robot
        return limited_torque_scalar(
            command_nm,
            wheel_speed_radps,
            rob.max_wheel_torque_nm,
            rob.max_wheel_power_w,
            rob.max_wheel_speed_radps,
        )

    def _parameters(self) -> FloatArray:
        """Return the robot, tire and model constants in the layout of :mod:`._integrator`."""
        rob = self.robot
        tire = rob.tire
        co = tire.coefficients
        p = np.zeros(ig.P_SIZE)
        # Bn = k_bn * RCI[kPa] / W[N] (eq. 2, the tire factor for loads in N)
        p[ig.P_K_BN] = float(
            mobility_number_coefficient(
                tire.width_m,
                tire.diameter_m,
                tire.section_height_m,
                tire.deflection_m,
                load_unit="N",
            )
        )
        n = rob.wheels // 2
        p[ig.P_M], p[ig.P_G], p[ig.P_R] = rob.mass_kg, GRAVITY_MPS2, rob.radius_m
        p[ig.P_INV_J], p[ig.P_N] = 1.0 / rob.wheel_inertia_kgm2, n
        p[ig.P_LF], p[ig.P_LR] = rob.front_axle_m, rob.rear_axle_m
        p[ig.P_INV_L] = 1.0 / rob.wheelbase_m
        # dW_r/dF_x = -dW_f/dF_x per wheel (eq. 12-13)
        p[ig.P_A_LOAD] = load_transfer_rate(rob.front_axle_m, rob.rear_axle_m, rob.cg_height_m, n)
        p[ig.P_K_DRAG] = drag_factor_kg_per_m(  # eq. 11
            rob.drag_coefficient, rob.frontal_area_m2, rob.air_density_kgpm3
        )
        p[ig.P_W_MIN] = MIN_LOAD_FRACTION * rob.mass_kg * GRAVITY_MPS2 / rob.wheels
        p[ig.P_V0], p[ig.P_SIGMA] = self.standstill_mps, self.relaxation_length_m
        p[ig.P_TAU_C] = self.contact_damping_s
        p[ig.P_PAPER] = 1.0 if self.traction_form == "paper" else 0.0
        p[ig.P_C1 : ig.P_C6 + 1] = (co.c1, co.c2, co.c3, co.c4, co.c5, co.c6)
        p[ig.P_T_PEAK], p[ig.P_POWER] = rob.max_wheel_torque_nm, rob.max_wheel_power_w
        p[ig.P_W_TOP] = rob.max_wheel_speed_radps
        return p

    def _flat(self, y: StateLike, out: FloatArray | None = None) -> FloatArray:
        """Return the evaluation vector at state ``y`` (torque-free, :mod:`._integrator`)."""
        buf = np.empty(ig.O_SIZE) if out is None else out
        self._last_fx_n = ig.kernels().evaluate(
            float(y[1]),
            float(y[2]),
            float(y[3]),
            float(y[4]),
            float(y[5]),
            float(y[0]),
            self._last_fx_n,
            self.parameters,
            *self.terrain_arrays,
            self.table_array,
            buf,
        )
        return buf

    def evaluate(self, y: StateLike, torque_nm: AxlePair) -> Evaluation:
        """Evaluate the right-hand side and its algebraic quantities at one state.

        Parameters
        ----------
        y
            State ``(x [m], V [m/s], omega_f, omega_r [rad/s], s_f, s_r [-])``.
        torque_nm
            Commanded torque of a wheel of each axle ``(front, rear)`` [N m].

        Returns
        -------
        Evaluation
            Derivatives, forces, loads, slips and terrain under the axles.
        """
        out = self._flat(y)
        inv_j = 1.0 / self.robot.wheel_inertia_kgm2
        tf, _ = self.drive_torque_nm(torque_nm[FRONT], float(y[2]))
        tr, _ = self.drive_torque_nm(torque_nm[REAR], float(y[3]))
        return Evaluation(
            (out[0], out[1], out[2] + tf * inv_j, out[3] + tr * inv_j, out[4], out[5]),
            force_n=(out[_O_FB], out[_O_FB + 1]),
            rim_force_n=(out[_O_FW], out[_O_FW + 1]),
            torque_nm=(tf, tr),
            load_n=(out[_O_LOAD], out[_O_LOAD + 1]),
            slip=(out[_O_SLIP], out[_O_SLIP + 1]),
            mobility_number=(out[_O_BN], out[_O_BN + 1]),
            rci_kpa=(out[_O_RCI], out[_O_RCI + 1]),
            slope_rad=out[_O_PITCH],
            drag_n=out[_O_DRAG],
        )

    def powers_w(self, y: StateLike, torque_nm: AxlePair) -> tuple[float, float, float, float]:
        """Motor, slip, motion-resistance and drag power at one state [W].

        Parameters
        ----------
        y
            State.
        torque_nm
            Commanded torques (front, rear) [N m].

        Returns
        -------
        tuple of float
            ``(n sum T omega, n sum F_w (r omega - V), n sum (F_w - F_b) V, -F_d V)``.
        """
        out = self._flat(y)
        wf, wr = float(y[2]), float(y[3])
        tf, _ = self.drive_torque_nm(torque_nm[FRONT], wf)
        tr, _ = self.drive_torque_nm(torque_nm[REAR], wr)
        return ig.powers_of(self.parameters, out, float(y[1]), wf, wr, tf, tr)

    def derivatives(self, t_s: float, y: FloatArray, torque_nm: AxlePair) -> FloatArray:
        """Return ``dy/dt`` with the energy quadratures (the signature of ``solve_ivp``).

        Parameters
        ----------
        t_s
            Time [s] (the dynamics is autonomous for held torques; unused).
        y
            State ``(x, V, omega_f, omega_r, s_f, s_r)`` followed by the four
            energies (motor work, slip loss, resistance loss, drag loss) [J].
        torque_nm
            Held commanded wheel torques (front, rear) [N m].

        Returns
        -------
        numpy.ndarray
            The ten derivatives.
        """
        del t_s
        e = self.evaluate(y, torque_nm)
        return np.array((*e.derivative, *self.powers_w(y, torque_nm)), dtype=np.float64)

    def jacobian(self, t_s: float, y: FloatArray, torque_nm: AxlePair) -> FloatArray:
        """Return the approximate Jacobian the ROS2 integrator uses (also for solve_ivp).

        Parameters
        ----------
        t_s
            Time [s] (unused).
        y
            State with the energies (ten entries).
        torque_nm
            Held commanded wheel torques (front, rear) [N m].

        Returns
        -------
        numpy.ndarray
            10x10 matrix d(dy/dt)/dy without the load-transfer, terrain, travel
            direction and energy terms.
        """
        del t_s
        out = self._flat(y)
        rob = self.robot
        inv_j = 1.0 / rob.wheel_inertia_kgm2
        _, dtf = self.drive_torque_nm(torque_nm[FRONT], float(y[2]))
        _, dtr = self.drive_torque_nm(torque_nm[REAR], float(y[3]))
        jac = np.zeros((10, 10))
        jac[0, 1] = 1.0
        jac[1, 1] = out[_O_JVV]
        for base, w_row, s_row, dt in ((_O_JF, 2, 4, dtf), (_O_JR, 3, 5, dtr)):
            j_ww, j_ws, j_wv, j_sw, j_ss, j_sv, j_vw, j_vs = out[base : base + 8]
            jac[w_row, w_row] = j_ww + dt * inv_j
            jac[w_row, s_row] = j_ws
            jac[w_row, 1] = j_wv
            jac[s_row, w_row] = j_sw
            jac[s_row, s_row] = j_ss
            jac[s_row, 1] = j_sv
            jac[1, w_row] = j_vw
            jac[1, s_row] = j_vs
        return jac


def rest_state(
    speed_mps: float = 0.0, radius_m: float = 1.0, position_m: float = 0.0
) -> tuple[float, float, float, float, float, float]:
    """Return the initial state rolling at ``speed_mps`` without slip (at rest by default).

    Parameters
    ----------
    speed_mps
        Body speed V [m/s]; the wheels turn at ``V / r`` and the slip states are 0.
    radius_m
        Rolling radius r [m].
    position_m
        Path position x [m].

    Returns
    -------
    tuple of float
        ``(x, V, omega_f, omega_r, s_f, s_r)``.
    """
    w = speed_mps / radius_m
    return (position_m, speed_mps, w, w, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class EnergyBalance(Result):
    """Where the motor work of a run went [J], and what the integration left unbalanced.

    Attributes
    ----------
    motor_work_j
        ``int n sum T omega dt``.
    kinetic_j
        Change of the kinetic energy of the body and all wheels.
    potential_j
        Change of the potential energy ``m g (Z(x + L_f) - Z(x - L_r)) / L``.
    slip_loss_j
        ``int n sum F_w (r omega - V) dt`` (shear of the soil under the wheels).
    resistance_loss_j
        ``int n sum (F_w - F_b) V dt`` (motion resistance: rolling into the soil).
    drag_loss_j
        ``int -F_d V dt``.
    residual_j
        ``motor_work - (kinetic + potential + slip + resistance + drag)``.
    relative_residual
        ``|residual| / max(|motor work|, sum of |terms|)`` [-].
    """

    motor_work_j: float
    kinetic_j: float
    potential_j: float
    slip_loss_j: float
    resistance_loss_j: float
    drag_loss_j: float
    residual_j: float
    relative_residual: float


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Everything recorded at the sample instants of a run.

    Per-axle arrays have shape ``(samples, 2)``, one wheel of each axle, the
    last axis indexed by :data:`~terratrac.models.axle.FRONT` and ``REAR``
    (``trajectory.slip[:, FRONT]``). Forces, loads, slips and mobility numbers
    are the algebraic quantities at the recorded state; torques are those the
    drive delivers at that instant for the command held until the next sample.
    A run that is immobilised ends there (fewer samples than its duration asks).

    Attributes
    ----------
    time_s
        Sample times [s].
    position_m
        Path position of the centre of gravity x [m].
    body_speed_mps
        Body speed V [m/s].
    reference_speed_mps
        Controller reference speed [m/s] (NaN in open loop).
    wheel_speed_radps
        Wheel angular speeds [rad/s], per axle.
    torque_nm
        Delivered wheel torques [N m], per axle.
    force_n
        Net force on the body from each wheel, NT W [N], per axle.
    rim_force_n
        Force at each wheel's rim, GT W (paper form NT W) [N], per axle.
    load_kn
        Dynamic wheel loads (eq. 12-13) [kN], per axle.
    slip
        Contact slips (the relaxed eq. 1) [-], per axle.
    slip_state
        The slip states s of the contact relaxation [-], per axle.
    mobility_number
        Mobility numbers at the dynamic loads (eq. 2) [-], per axle.
    rci_kpa
        RCI under each axle [kPa].
    slope_deg
        Pitch of the body from the heights under its axles [deg].
    drag_n
        Aerodynamic force F_d (eq. 11) [N].
    acceleration_mps2
        dV/dt (eq. 10) [m/s^2].
    motor_work_j, slip_loss_j, resistance_loss_j, drag_loss_j
        Running energies since the start [J] (see :class:`EnergyBalance`).
    kinetic_energy_j, potential_energy_j
        Kinetic energy of body and wheels and potential energy [J].
    immobilised_s
        Time the run was found immobilised and ended [s], or None.
    """

    time_s: FloatArray
    position_m: FloatArray
    body_speed_mps: FloatArray
    reference_speed_mps: FloatArray
    wheel_speed_radps: FloatArray
    torque_nm: FloatArray
    force_n: FloatArray
    rim_force_n: FloatArray
    load_kn: FloatArray
    slip: FloatArray
    slip_state: FloatArray
    mobility_number: FloatArray
    rci_kpa: FloatArray
    slope_deg: FloatArray
    drag_n: FloatArray
    acceleration_mps2: FloatArray
    motor_work_j: FloatArray
    slip_loss_j: FloatArray
    resistance_loss_j: FloatArray
    drag_loss_j: FloatArray
    kinetic_energy_j: FloatArray
    potential_energy_j: FloatArray
    immobilised_s: float | None = None

    @property
    def immobilised(self) -> bool:
        """True when the run ended because the robot was immobilised."""
        return self.immobilised_s is not None

    def energy_balance(self) -> EnergyBalance:
        """Return the energy balance from the first to the last sample (:class:`EnergyBalance`)."""

        def change(a: FloatArray) -> float:
            return float(a[-1] - a[0])

        terms = (
            change(self.kinetic_energy_j),
            change(self.potential_energy_j),
            change(self.slip_loss_j),
            change(self.resistance_loss_j),
            change(self.drag_loss_j),
        )
        work = change(self.motor_work_j)
        residual = work - sum(terms)
        scale = max(abs(work), sum(abs(t) for t in terms))
        return EnergyBalance(
            motor_work_j=work,
            kinetic_j=terms[0],
            potential_j=terms[1],
            slip_loss_j=terms[2],
            resistance_loss_j=terms[3],
            drag_loss_j=terms[4],
            residual_j=residual,
            relative_residual=abs(residual) / scale if scale > 0 else 0.0,
        )


IntegratorName = Literal["ros2", "radau", "bdf"]


def integrate(
    model: LongitudinalModel,
    controller: Controller,
    profile: SpeedProfile | None,
    *,
    duration_s: float,
    sample_hz: float = 100.0,
    substeps: int = 1,
    initial_state: Sequence[float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    method: IntegratorName = "ros2",
    rtol: float = 1e-9,
    atol: float = 1e-10,
    stall_time_s: float | None = STALL_TIME_S,
) -> Trajectory:
    """Run the closed loop (controller + dynamics) and record it at ``sample_hz``.

    At each sample instant the controller is called with the current state and
    reference; its torque commands are held for one sample period, over which
    the dynamics (with the drive's envelope) is integrated.

    Parameters
    ----------
    model
        Robot on terrain.
    controller
        Torque controller (reset before the run).
    profile
        Reference speed, or None for an open-loop controller (the reference is
        then NaN).
    duration_s
        Run length [s], > 0; ``round(duration_s * sample_hz) + 1`` samples unless
        the run is immobilised first.
    sample_hz
        Sample and control rate [Hz].
    substeps
        ROS2 steps per sample period (``method="ros2"`` only).
    initial_state
        ``(x [m], V [m/s], omega_f, omega_r [rad/s], s_f, s_r [-])``; default at
        rest (:func:`rest_state`).
    method
        ``"ros2"`` (the fast fixed-step Rosenbrock-W integrator) or
        ``"radau"`` / ``"bdf"``: :func:`scipy.integrate.solve_ivp` over every
        sample period on the same right-hand side, as a reference.
    rtol, atol
        Tolerances of the solve_ivp reference.
    stall_time_s
        End the run once all wheels have spun (``|s| >= STALL_SLIP``) for this
        long without the body advancing :data:`STALL_ADVANCE_M`; None never ends it.

    Returns
    -------
    Trajectory
        The recorded samples.

    Raises
    ------
    InputError
        On a non-positive duration, rate or substep count, an unknown method or
        an initial state of the wrong length.
    """
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"duration_s must be positive, got {duration_s}")
    if not (math.isfinite(sample_hz) and sample_hz > 0):
        raise InputError(f"sample_hz must be positive, got {sample_hz}")
    if substeps < 1:
        raise InputError(f"substeps must be >= 1, got {substeps}")
    if method not in ("ros2", "radau", "bdf"):
        raise InputError(f"unknown integrator '{method}' (ros2, radau, bdf)")
    if len(initial_state) != STATE_SIZE:
        msg = f"initial_state needs {STATE_SIZE} values (x, V, omega_f, omega_r, s_f, s_r)"
        raise InputError(msg)
    count = round(duration_s * sample_hz) + 1
    dt = 1.0 / sample_hz
    rows: list[tuple[float, ...]] = []
    model.reset()
    controller.reset()
    rob = model.robot
    n = rob.wheels // 2
    m, j_wheel = rob.mass_kg, rob.wheel_inertia_kgm2
    y = np.array([float(c) for c in initial_state])
    energy = np.zeros(4)
    h = dt / substeps
    solve_ivp: Any = None
    if method != "ros2":
        from scipy.integrate import solve_ivp as _solve_ivp

        solve_ivp = _solve_ivp
    lf, lr = rob.front_axle_m, rob.rear_axle_m
    # RCI jumps under an axle; the pitch is continuous (with kinks at the same places)
    crossings = np.array(
        sorted(
            {b - lf for b in model.terrain.boundaries_m}
            | {b + lr for b in model.terrain.boundaries_m}
        ),
        dtype=np.float64,
    )
    advance = ig.kernels().advance
    control = _step_control()
    h_try = h * RESTART_FRACTION
    stall_since: tuple[float, float] | None = None
    immobilised: float | None = None
    out = np.empty(ig.O_SIZE)
    for k in range(count):
        t = k * dt
        x, v, wf, wr, sf, sr = y.tolist()
        model._flat(y, out)
        state = VehicleState(
            t,
            x,
            v,
            (wf, wr),
            (float(out[_O_SLIP]), float(out[_O_SLIP + 1])),
            (float(out[_O_LOAD]) / 1000.0, float(out[_O_LOAD + 1]) / 1000.0),
            (float(out[_O_BN]), float(out[_O_BN + 1])),
        )
        if profile is None:
            ref = Reference(math.nan, 0.0)
        else:
            ref = Reference(profile.speed(t), profile.acceleration(t))
        cf, cr = controller.torque_nm(t, state, ref)
        tf, _ = model.drive_torque_nm(cf, wf)
        tr, _ = model.drive_torque_nm(cr, wr)
        rows.append(
            (
                x,
                v,
                ref.speed_mps,
                float(out[1]),
                wf,
                wr,
                tf,
                tr,
                *out[_O_FB : _O_DRAG + 1].tolist(),
                sf,
                sr,
                *energy.tolist(),
            )
        )
        if stall_time_s is not None:
            sl = state.slip
            spinning = (sl[0] >= STALL_SLIP and sl[1] >= STALL_SLIP) or (
                sl[0] <= -STALL_SLIP and sl[1] <= -STALL_SLIP
            )
            if not spinning:
                stall_since = None
            elif stall_since is None:
                stall_since = (t, x)
            elif t - stall_since[0] >= stall_time_s - 1e-9:
                ahead = 1.0 if sl[0] > 0 else -1.0
                if ahead * (x - stall_since[1]) < STALL_ADVANCE_M:
                    immobilised = t
                    break
                stall_since = (t, x)
        if k == count - 1:
            break
        if solve_ivp is not None:
            sol = solve_ivp(
                model.derivatives,
                (t, t + dt),
                np.concatenate([y, energy]),
                method="Radau" if method == "radau" else "BDF",
                rtol=rtol,
                atol=atol,
                args=((cf, cr),),
                jac=model.jacobian,
            )
            y = np.array(sol.y[:6, -1])
            energy = np.array(sol.y[6:, -1])
            continue
        h_try, model._last_fx_n, _ = advance(
            y,
            energy,
            cf,
            cr,
            dt,
            h,
            h_try,
            model._last_fx_n,
            out,
            model.parameters,
            control,
            *model.terrain_arrays,
            model.table_array,
            crossings,
        )
        if not math.isfinite(sum(y.tolist())):
            rows += [(math.nan,) * len(rows[-1])] * (count - k - 1)
            break
    rec = np.array(rows, dtype=np.float64)
    samples = len(rows)
    return Trajectory(
        time_s=np.arange(samples, dtype=np.float64) * dt,
        position_m=rec[:, 0].copy(),
        body_speed_mps=rec[:, 1].copy(),
        reference_speed_mps=rec[:, 2].copy(),
        acceleration_mps2=rec[:, 3].copy(),
        wheel_speed_radps=rec[:, 4:6].copy(),
        torque_nm=rec[:, 6:8].copy(),
        force_n=rec[:, 8:10].copy(),
        rim_force_n=rec[:, 10:12].copy(),
        load_kn=rec[:, 12:14] / 1000.0,
        slip=rec[:, 14:16].copy(),
        mobility_number=rec[:, 16:18].copy(),
        rci_kpa=rec[:, 18:20].copy(),
        slope_deg=np.degrees(rec[:, 20]),
        drag_n=rec[:, 21].copy(),
        slip_state=rec[:, 22:24].copy(),
        motor_work_j=rec[:, 24].copy(),
        slip_loss_j=rec[:, 25].copy(),
        resistance_loss_j=rec[:, 26].copy(),
        drag_loss_j=rec[:, 27].copy(),
        kinetic_energy_j=0.5 * m * rec[:, 1] ** 2
        + 0.5 * n * j_wheel * (rec[:, 4] ** 2 + rec[:, 5] ** 2),
        potential_energy_j=model.potential_energy_j(rec[:, 0]),
        immobilised_s=immobilised,
    )


def _step_control() -> FloatArray:
    """Return the step-control constants in the layout of :mod:`._integrator`."""
    c = np.zeros(ig.C_SIZE)
    c[ig.C_TOL_SPEED], c[ig.C_TOL_WHEEL] = TOL_SPEED_MPS, TOL_WHEEL_RADPS
    c[ig.C_TOL_SLIP], c[ig.C_TOL_REL] = TOL_SLIP, TOL_RELATIVE
    c[ig.C_SAFETY], c[ig.C_GROW], c[ig.C_SHRINK] = SAFETY, GROW_MAX, SHRINK_MIN
    c[ig.C_H_MIN], c[ig.C_RESTART], c[ig.C_EDGE] = H_MIN_S, RESTART_FRACTION, EDGE_M
    return c
