"""Layer 3: go/no-go, margin and limits of a robot on a terrain (paper eq. 2-5, 10-13, 17).

The question "can this robot, with this payload, climb this slope of this soil
at this speed?" is answered from the traction and drive models alone (no
simulation).

One wheel (physical form, the default)
--------------------------------------
Brixius' gross traction is the wheel torque over the rolling radius, GT = T / r
(eq. 3), and the body receives the net traction NT = GT - MR (eq. 3-5 with the
motion resistance opposing the hub's travel,
:func:`~terratrac.models.brixius.traction_terms_scalar` with tau = 1). At a
steady hub speed V the wheel turns at ``omega = V / (r (1 - S))`` when driving
and ``omega = V (1 + S) / r`` when braking (eq. 1 solved for omega), and the
drive gives at most ``T_max(omega)`` (:mod:`terratrac.models.motor`: peak
torque, power limit, top speed). So:

* **driving capacity** of a wheel at load W: the largest ``NT(S) W`` over slips
  whose torque ``r GT(S) W`` is within ``T_max(omega(S))``. NT rises with S up
  to the driving peak ``S_p`` of eq. 5 (which the physical form leaves
  unchanged), GT rises with S and ``T_max(omega(S))`` does not, so the torque
  margin ``T_max(omega(S)) - r GT(S) W`` falls monotonically: if it is >= 0 at
  S_p the capacity is ``mu_p W`` (soil-limited), else it is ``NT(S*) W`` at the
  single root S* of ``GT(S) = T_max(omega(S)) / (r W)`` in [-1, S_p] (brentq;
  drive-limited; S* < 0 and NT < 0 for a drive too weak to roll the wheel);
* **braking capacity**: the largest retarding force ``-NT(S) W`` over
  -1 <= S <= 0 whose torque is within the drive's braking limit. ``-NT``
  grows with |S| (:func:`~terratrac.models.brixius.braking_limit`: the locked
  wheel, where the motion resistance adds to the braking force), and the
  torque the wheel needs is ``|T| = r |GT| W`` with ``GT = NT + MR``: the drive
  holds back ``T_max(omega) / r + MR W`` at most. If the locked wheel's
  torque is within the peak torque (omega = 0 there) it is the limit; otherwise
  the largest feasible |S| is found on a grid of :data:`BRAKING_SLIP_STEPS`
  steps and refined with brentq.

In the paper form (``form="paper"``) the wheel equation is eq. 16 with the net
traction (``T = r mu W``) and eq. 5 is odd in S: a wheel pushes and brakes with
at most ``mu_p W`` (the symmetric envelope of eq. 17), each reduced by the same
search where the torque ``r mu(S) W`` reaches ``T_max(omega(S))``; at
``speed_mps = 0`` that is ``min(mu_p W, T_peak / r)``, the model of terratrac
before the physical form.

The robot
---------
* the loads are those of eq. 12-13 in steady motion: with the total traction
  force F_x, per wheel ``W_f = (L_r m g cos(beta) - L_h F_x) / (n L)`` and
  ``W_r = (L_f m g cos(beta) + L_h F_x) / (n L)`` (n wheels per axle,
  L = L_f + L_r; :func:`~terratrac.models.load_transfer.wheel_loads_scalar`,
  clamped at 0: a lifted wheel carries nothing), so climbing or accelerating
  moves load to the rear axle and lowers its Bn;
* a steady climb at speed V needs ``F_req = m g sin(beta) + F_drag(V)``
  (eq. 10-11 with dV/dt = 0) and has ``F_drive = n (F_max(W_f) + F_max(W_r))``
  evaluated at ``F_x = F_req``;
* on a downhill (``F_req < 0``) the robot must hold back with
  ``F_brake >= -F_req`` (and still push ``F_drive >= F_req``).

The robot is *go* when both hold. It is **immobile** when it cannot keep the
speed on flat ground (``F_drive < F_drag`` at beta = 0: soil too soft, the
drive too weak or the speed beyond the top speed); then it is no-go on flat
ground and on every climb and has no steepest slope (``max_slope_deg`` None);
a downhill steep enough for gravity to beat the motion resistance may still be
go (a controlled descent).

A payload is a point mass at the centre of gravity: it adds to m and leaves
L_f, L_r and L_h unchanged (the simulator is run with the same robot, mass
``m + payload``). The payloads that :func:`traverse` proposes are capped so
that no wheel's static load exceeds the tire's rated load
(``robot.tire.rated_load_kn``).

Terrain is given as a rating cone index [kPa] or a preset name: ``sandy``
(200 kPa), ``firm`` (600 kPa), ``grass`` (2000 kPa) (:mod:`terratrac.terrain`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from statistics import NormalDist
from typing import Literal

from terratrac.errors import InputError
from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import (
    TRACTION_FORMS,
    TractionForm,
    braking_limit,
    friction_coefficient_scalar,
    mobility_number_coefficient,
    traction_peak_scalar,
    traction_terms_scalar,
)
from terratrac.models.drag import drag_factor_kg_per_m
from terratrac.models.envelope import best_load
from terratrac.models.load_transfer import wheel_loads_scalar
from terratrac.models.motor import limited_torque_scalar
from terratrac.results import JsonValue, Result, json_value
from terratrac.robot import GRAVITY_MPS2, Robot
from terratrac.terrain import MAX_SLOPE_DEG, terrain_preset

SLOPE_GRID_DEG = 0.5
"""Grid step [deg] on which the first sign change of the climbing excess is bracketed
(from flat ground up, or down for an immobile robot) before
:func:`scipy.optimize.brentq` refines it (to ``BRENTQ_XTOL_DEG``)."""

BRENTQ_XTOL_DEG = 1e-9
"""Absolute tolerance of the slope root [deg]."""

SLIP_XTOL = 1e-12
"""Absolute tolerance of the slip where the drive's torque limit binds [-]."""

BRAKING_SLIP_STEPS = 100
"""Steps of the grid over -1 <= S <= 0 on which a drive-limited braking slip is bracketed."""

PAYLOAD_XTOL_KG = 0.01
"""Absolute tolerance of the climb-optimal payload [kg] (bounded Brent search)."""

DEFAULT_SPEED_MPS = 1.0
"""Default steady speed [m/s] of :func:`traverse`, the ``traverse`` command and the
go/no-go chart (the climb speed of the traversability validation): the drive's
envelope depends on the wheel speed, so a speed must be given; 0 is allowed (no
drag, the drive at standstill, the limit of a slow crawl)."""

CACHE_SIZE = 4096
"""Entries of the memos of :func:`traverse`'s slope-free limits and payload searches
(pure functions of a frozen, hashable :class:`~terratrac.robot.Robot` and floats: a
sweep or a chart that varies the slope at a fixed robot, soil and payload computes
its steepest climb once)."""

UNIFORM_TERRAINS: tuple[str, ...] = ("sandy", "firm", "grass")
"""Terrain presets accepted by name (uniform soil)."""

TraverseLimit = Literal["traction", "motor", "immobile"]
"""What bounds the steepest steady climb: the soil (every wheel at its driving
peak), the drive (a wheel's torque at ``T_max(omega)``) or nothing to climb with
(the robot cannot keep the speed on flat ground)."""

PayloadLimit = Literal["climb", "drawbar", "rated_load"]
"""What set a proposed payload: the steepest climb's optimum (``climb``), the
drawbar-pull optimum of Fig. 13 (``drawbar``), or the tire's rated load
(``rated_load``: the optimum lies beyond it, or the empty robot already
exceeds it and the proposal is 0)."""


@dataclass(frozen=True, slots=True)
class ClimbLimit(Result):
    """Steepest steady climb of a robot on one soil (:func:`steepest_climb`).

    Attributes
    ----------
    max_slope_deg
        Steepest slope [deg] climbable at the steady speed, with load transfer
        (eq. 12-13), at most :data:`~terratrac.terrain.MAX_SLOPE_DEG`; None
        when the robot is immobile (cannot keep the speed on flat ground).
    limit
        ``"traction"``, ``"motor"`` or ``"immobile"`` (:data:`TraverseLimit`).
    """

    max_slope_deg: float | None
    limit: TraverseLimit


@dataclass(frozen=True, slots=True)
class TraverseResult(Result):
    """Answer of :func:`traverse` for one robot, terrain, slope, payload and speed.

    Attributes
    ----------
    go
        True when the capacity covers the need: ``F_drive >= F_req`` and, on a
        downhill, ``F_brake >= -F_req``; always False on flat ground and
        climbs for an immobile robot.
    margin
        ``excess / |F_req|`` [-] with ``excess = F_drive - F_req`` (and the
        smaller of that and ``F_brake + F_req`` on a downhill): 0 at the limit,
        > 0 with traction to spare, < 0 short of it; for a climb it is
        ``available / required - 1``. ``+-inf`` when nothing is required.
    max_slope_deg
        Steepest slope [deg] climbable at steady ``speed_mps`` on this soil with
        this payload (:class:`ClimbLimit`); None for an immobile robot.
    limit
        What bounds that climb: ``"traction"``, ``"motor"`` or ``"immobile"``.
    capacity_limit
        What bounds the traction available *on this slope* (the limit that
        decides go here, a mobility map's ``limit`` layer): ``"immobile"`` when
        the robot is immobile on this soil at this speed, else ``"motor"`` when
        a wheel's torque is at the drive's envelope in the capacity that sets
        the margin (driving on a climb; on a downhill the smaller of driving
        and braking), else ``"traction"`` (the soil).
    max_accel_mps2
        Largest acceleration on flat ground at ``speed_mps`` [m/s^2]: the fixed
        point of ``m a + F_drag = F_drive`` with the loads of ``F_x = m a +
        F_drag`` (eq. 12-13). Negative when even full traction cannot overcome
        the motion resistance.
    max_decel_mps2
        Largest braking deceleration on flat ground [m/s^2]: the fixed point of
        ``m a = F_brake + F_drag`` with the loads moved forward. Physical form:
        at least the locked wheels' retarding force, so it exceeds the
        acceleration on soft soil (the motion resistance helps); paper form:
        the braking end of eq. 17, equal in magnitude to the acceleration
        without drag, NaN where that region is empty (mu_p <= 0).
    best_payload_kg
        Payload [kg] giving the steepest steady climb at ``speed_mps``, in
        ``[0, rated_payload_kg]`` (bounded Brent search,
        :func:`scipy.optimize.minimize_scalar`). On Brixius soil mu_p falls
        with the load, so this is usually 0: the empty robot climbs steepest.
        None when :func:`traverse` was asked to skip the payload searches
        (``payloads=False``), as are the five fields below.
    best_payload_limit
        ``"climb"`` or ``"rated_load"`` (:data:`PayloadLimit`).
    best_payload_slope_deg
        Steepest climb with ``best_payload_kg`` [deg] (None: immobile).
    best_payload_drawbar_kg
        Payload [kg] that brings the static wheel load to the best load of
        paper Fig. 13 (largest maximum traction ``mu_p W``,
        :func:`~terratrac.models.envelope.best_load`, at equal wheel loads),
        in ``[0, rated_payload_kg]``.
    best_payload_drawbar_limit
        ``"drawbar"`` or ``"rated_load"``.
    best_payload_drawbar_slope_deg
        Steepest climb with ``best_payload_drawbar_kg`` [deg] (None: immobile).
    rated_payload_kg
        Payload [kg] at which the more loaded axle's static wheel load reaches
        the tire's rated load; negative when the empty robot is beyond it.
    probability_go
        Probability of go over an RCI interval (:func:`probability_go`), or
        None when no interval was given.
    required_traction_n
        ``F_req`` [N] (negative: holding back on a downhill).
    available_traction_n
        ``F_drive`` [N] (``F_brake`` on a downhill).
    load_kn
        Load of one wheel of each axle at ``F_x = F_req`` [kN], ``(front,
        rear)`` (indexed by :data:`~terratrac.models.axle.FRONT`, ``REAR``).
    mobility_number
        Bn of a wheel of each axle at those loads [-], ``(front, rear)``.
    rci_kpa, slope_deg, payload_kg, speed_mps, traction_form
        The inputs.
    """

    go: bool
    margin: float
    max_slope_deg: float | None
    limit: TraverseLimit
    capacity_limit: TraverseLimit
    max_accel_mps2: float
    max_decel_mps2: float
    best_payload_kg: float | None
    best_payload_limit: PayloadLimit | None
    best_payload_slope_deg: float | None
    best_payload_drawbar_kg: float | None
    best_payload_drawbar_limit: PayloadLimit | None
    best_payload_drawbar_slope_deg: float | None
    rated_payload_kg: float
    probability_go: float | None
    required_traction_n: float
    available_traction_n: float
    load_kn: tuple[float, float]
    mobility_number: tuple[float, float]
    rci_kpa: float
    slope_deg: float
    payload_kg: float
    speed_mps: float
    traction_form: TractionForm

    def summary(self) -> dict[str, JsonValue]:
        """Return the answer alone, JSON-ready (what ``terratrac traverse`` prints).

        :meth:`~terratrac.results.Result.to_dict` gives every field.

        Returns
        -------
        dict
            :data:`SUMMARY_KEYS` and ``probability_go`` when an interval was given.
        """
        keys = list(SUMMARY_KEYS)
        if self.probability_go is not None:
            keys.append("probability_go")
        return {k: json_value(getattr(self, k)) for k in keys}


SUMMARY_KEYS: tuple[str, ...] = (
    "go",
    "margin",
    "max_slope_deg",
    "limit",
    "capacity_limit",
    "max_accel_mps2",
    "max_decel_mps2",
    "best_payload_kg",
    "best_payload_limit",
    "best_payload_slope_deg",
    "best_payload_drawbar_kg",
    "best_payload_drawbar_limit",
    "best_payload_drawbar_slope_deg",
    "rated_payload_kg",
    "traction_form",
)
"""Keys of :meth:`TraverseResult.summary` (``probability_go`` follows with an interval)."""


def terrain_rci_kpa(terrain: float | str) -> float:
    """Rating cone index [kPa] of a uniform terrain preset, or a number checked as RCI.

    Parameters
    ----------
    terrain
        ``"sandy"``, ``"firm"``, ``"grass"`` or an RCI [kPa] > 0.

    Returns
    -------
    float
        RCI [kPa].

    Raises
    ------
    InputError
        On an unknown or non-uniform preset, or a non-positive RCI.
    """
    if isinstance(terrain, str):
        if terrain not in UNIFORM_TERRAINS:
            known = ", ".join(UNIFORM_TERRAINS)
            raise InputError(f"unknown uniform terrain '{terrain}' (presets: {known})")
        return float(terrain_preset(terrain).segments[0].rci_kpa)
    if isinstance(terrain, bool) or not isinstance(terrain, int | float):
        raise InputError(f"rci_kpa must be a number or a preset name, got {terrain!r}")
    value = float(terrain)
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"rci_kpa must be a positive number, got {terrain!r}")
    return value


class _Vehicle:
    """The robot (plus payload) reduced to the numbers of eq. 1-5, 11-13 and 17, and its drive."""

    __slots__ = (
        "coefficients",
        "drive",
        "form",
        "k_bn",
        "k_drag",
        "lf",
        "lh",
        "lr",
        "mass_kg",
        "n",
        "radius_m",
    )

    def __init__(self, robot: Robot, payload_kg: float, form: TractionForm) -> None:
        tire = robot.tire
        # Bn = k_bn RCI [kPa] / W [kN] (eq. 2)
        self.k_bn = float(
            mobility_number_coefficient(
                tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m
            )
        )
        self.coefficients = tire.coefficients
        self.mass_kg = robot.mass_kg + payload_kg
        self.n = robot.wheels // 2
        self.lf, self.lr, self.lh = robot.front_axle_m, robot.rear_axle_m, robot.cg_height_m
        self.radius_m = robot.radius_m
        self.drive = (
            robot.max_wheel_torque_nm,
            robot.max_wheel_power_w,
            robot.max_wheel_speed_radps,
        )
        self.k_drag = drag_factor_kg_per_m(  # eq. 11
            robot.drag_coefficient, robot.frontal_area_m2, robot.air_density_kgpm3
        )
        self.form = form

    # -- one wheel ---------------------------------------------------------------
    def drag_n(self, speed_mps: float) -> float:
        """Aerodynamic resistance |F_d| at a forward speed (eq. 11) [N]."""
        return self.k_drag * speed_mps * abs(speed_mps)

    def loads_n(self, slope_rad: float, fx_n: float) -> tuple[float, float]:
        """Load of one front and one rear wheel (eq. 12-13 with eq. 10) [N], >= 0."""
        weight = self.mass_kg * GRAVITY_MPS2 * math.cos(slope_rad)
        return wheel_loads_scalar(weight, fx_n, self.lf, self.lr, self.lh, self.n, min_load_n=0.0)

    def mobility(self, rci_kpa: float, load_n: float) -> float:
        """Bn of a wheel at load W [N] (eq. 2); inf for an unloaded wheel."""
        return self.k_bn * rci_kpa * 1000.0 / load_n if load_n > 0 else math.inf

    def wheel_speed_radps(self, slip: float, speed_mps: float) -> float:
        """Wheel speed omega [rad/s] at slip S and hub speed V >= 0 (eq. 1 solved for omega)."""
        if speed_mps == 0.0:
            return 0.0
        if slip < 0.0:
            return speed_mps * (1.0 + slip) / self.radius_m
        return speed_mps / (self.radius_m * (1.0 - slip)) if slip < 1.0 else math.inf

    def torque_cap_nm(self, wheel_speed_radps: float, *, motoring: bool) -> float:
        """|T_max| of the drive at a wheel speed (:mod:`terratrac.models.motor`) [N m]."""
        command = math.inf if motoring else -math.inf
        torque, _ = limited_torque_scalar(command, wheel_speed_radps, *self.drive)
        return abs(torque)

    def ratios(self, slip: float, bn: float) -> tuple[float, float]:
        """``(T / (r W), NT / W)`` at slip S, travelling forwards [-].

        Physical form: the drive supplies the gross traction, ``T = r GT W``, and
        the body gets ``NT = GT - MR`` (eq. 3-5, tau = 1,
        :func:`~terratrac.models.brixius.traction_terms_scalar`). Paper form:
        eq. 16 with the net traction, ``T = r mu W``, ``NT = mu W`` (eq. 5 as
        printed, odd in S).
        """
        if self.form == "paper":
            mu = friction_coefficient_scalar(slip, bn, self.coefficients, form="paper")
            return mu, mu
        gt, nt, *_ = traction_terms_scalar(slip, bn, 1.0, self.coefficients)
        return gt, nt

    def drive_margin_nm(self, slip: float, bn: float, load_n: float, speed_mps: float) -> float:
        """``T_max(omega(S)) - T(S)`` [N m] (motoring limit): >= 0 where the drive pushes at S.

        Falls monotonically with S over the slips searched: the torque rises,
        omega rises and the envelope does not.
        """
        torque = self.ratios(slip, bn)[0] * self.radius_m * load_n
        return self.torque_cap_nm(self.wheel_speed_radps(slip, speed_mps), motoring=True) - torque

    def hold_margin_nm(self, slip: float, bn: float, load_n: float, speed_mps: float) -> float:
        """``T_max(omega(S)) - |T(S)|`` [N m], the braking limit where T < 0: the drive holds S."""
        torque = self.ratios(slip, bn)[0] * self.radius_m * load_n
        cap = self.torque_cap_nm(self.wheel_speed_radps(slip, speed_mps), motoring=torque >= 0.0)
        return cap - abs(torque)

    def wheel_drive_n(self, rci_kpa: float, load_n: float, speed_mps: float) -> tuple[float, bool]:
        """Driving capacity of one wheel [N] and whether the drive (not the soil) binds.

        The largest NT(S) W over the slips up to the driving peak S_p whose
        torque the drive gives: ``mu_p W`` if it gives S_p, else NT at the root
        of :meth:`drive_margin_nm` in [-1, S_p] (paper form: [0, S_p], where eq.
        5 is continuous; ``mu(0) < 0`` needs no driving torque).
        """
        if load_n <= 0.0:
            return 0.0, False
        from scipy.optimize import brentq

        bn = self.mobility(rci_kpa, load_n)
        mu_p, s_p = traction_peak_scalar(bn, self.coefficients)
        args = (bn, load_n, speed_mps)
        if self.drive_margin_nm(s_p, *args) >= 0.0:
            return mu_p * load_n, False
        lo = 0.0 if self.form == "paper" else -1.0
        if self.drive_margin_nm(lo, *args) < 0.0:  # pragma: no cover - GT(-1) > 0: Bn < 0.5
            return self.ratios(lo, bn)[1] * load_n, True
        slip = float(brentq(self.drive_margin_nm, lo, s_p, args=args, xtol=SLIP_XTOL))
        return self.ratios(slip, bn)[1] * load_n, True

    def wheel_brake_n(self, rci_kpa: float, load_n: float, speed_mps: float) -> tuple[float, bool]:
        """Braking capacity of one wheel (a retarding force, > 0 unless mu_p < 0) [N], drive-bound.

        The largest ``-NT(S) W`` over the braking slips whose torque the drive
        holds. ``-NT`` grows with |S| up to the braking limit
        (:func:`~terratrac.models.brixius.braking_limit`: the locked wheel S = -1
        in the physical form, the mirrored peak -S_p in the paper form); if the
        drive holds it, that is the capacity, else the largest |S| it holds,
        bracketed on :data:`BRAKING_SLIP_STEPS` steps from the limit towards 0
        and refined with brentq (the torque needed and the torque available
        both grow with |S|, so the held set need not be an interval).
        """
        if load_n <= 0.0:
            return 0.0, False
        from scipy.optimize import brentq

        bn = self.mobility(rci_kpa, load_n)
        limit = braking_limit(bn, self.coefficients, form=self.form)
        end = float(limit.slip_brake)
        args = (bn, load_n, speed_mps)
        if self.hold_margin_nm(end, *args) >= 0.0:
            return -float(limit.mu_brake) * load_n, False
        lo = end
        for i in range(1, BRAKING_SLIP_STEPS + 1):
            hi = end * (1.0 - i / BRAKING_SLIP_STEPS)
            if self.hold_margin_nm(hi, *args) >= 0.0:
                slip = float(brentq(self.hold_margin_nm, lo, hi, args=args, xtol=SLIP_XTOL))
                return -self.ratios(slip, bn)[1] * load_n, True
            lo = hi
        return -self.ratios(0.0, bn)[1] * load_n, True  # pragma: no cover - no slip is held

    # -- the robot ---------------------------------------------------------------
    def drive_n(
        self, rci_kpa: float, slope_rad: float, fx_n: float, speed_mps: float
    ) -> tuple[float, bool]:
        """Driving capacity n (F_max(W_f) + F_max(W_r)) at the loads of F_x [N], and drive-bound."""
        wf, wr = self.loads_n(slope_rad, fx_n)
        front, front_bound = self.wheel_drive_n(rci_kpa, wf, speed_mps)
        rear, rear_bound = self.wheel_drive_n(rci_kpa, wr, speed_mps)
        return self.n * (front + rear), front_bound or rear_bound

    def brake_n(
        self, rci_kpa: float, slope_rad: float, fx_n: float, speed_mps: float
    ) -> tuple[float, bool]:
        """Total braking capacity (a retarding force) at the loads of F_x [N], and drive-bound."""
        wf, wr = self.loads_n(slope_rad, fx_n)
        front, front_bound = self.wheel_brake_n(rci_kpa, wf, speed_mps)
        rear, rear_bound = self.wheel_brake_n(rci_kpa, wr, speed_mps)
        return self.n * (front + rear), front_bound or rear_bound

    def required_n(self, slope_rad: float, speed_mps: float) -> float:
        """Steady-state traction force of a climb, m g sin(beta) + |F_d| (eq. 10-11) [N]."""
        return self.mass_kg * GRAVITY_MPS2 * math.sin(slope_rad) + self.drag_n(speed_mps)

    def climb_excess_n(self, rci_kpa: float, slope_rad: float, speed_mps: float) -> float:
        """``F_drive - F_req`` at the loads of ``F_x = F_req`` [N]."""
        need = self.required_n(slope_rad, speed_mps)
        return self.drive_n(rci_kpa, slope_rad, need, speed_mps)[0] - need

    def balance_n(
        self, rci_kpa: float, slope_rad: float, speed_mps: float
    ) -> tuple[float, float, float, bool]:
        """``(F_req, available, excess, drive-bound)`` [N]; excess >= 0 is go.

        See :class:`TraverseResult`; drive-bound tells whether the capacity that
        sets the excess (the driving one on a climb, the smaller of the two on a
        downhill) is at the drive's torque-speed envelope rather than the soil's.
        """
        need = self.required_n(slope_rad, speed_mps)
        drive, drive_bound = self.drive_n(rci_kpa, slope_rad, need, speed_mps)
        if need >= 0.0:
            return need, drive, drive - need, drive_bound
        brake, brake_bound = self.brake_n(rci_kpa, slope_rad, need, speed_mps)
        if brake + need <= drive - need:
            return need, brake, brake + need, brake_bound
        return need, brake, drive - need, drive_bound


def _check(slope_deg: float, payload_kg: float, speed_mps: float, form: str) -> None:
    if not (math.isfinite(slope_deg) and abs(slope_deg) <= MAX_SLOPE_DEG):
        msg = f"slope_deg must be in [-{MAX_SLOPE_DEG}, {MAX_SLOPE_DEG}], got {slope_deg!r}"
        raise InputError(msg)
    if not (math.isfinite(payload_kg) and payload_kg >= 0):
        raise InputError(f"payload_kg must be >= 0, got {payload_kg!r}")
    if not (math.isfinite(speed_mps) and speed_mps >= 0):
        raise InputError(f"speed_mps must be >= 0, got {speed_mps!r}")
    if form not in TRACTION_FORMS:
        raise InputError(f"form must be one of {', '.join(TRACTION_FORMS)}, got {form!r}")


def _climb_root_deg(vehicle: _Vehicle, rci_kpa: float, speed_mps: float) -> tuple[float, bool]:
    """Slope [deg] where the climbing excess first changes sign, from flat ground, and immobility.

    From beta = 0 up (mobile robot: the steepest climb) or down (immobile: the
    gentlest downhill on which it keeps the speed), bracketed on the
    :data:`SLOPE_GRID_DEG` grid and refined with brentq; clipped to
    ``+-MAX_SLOPE_DEG``. The signed root is continuous across immobility, which
    the payload search uses.
    """
    from scipy.optimize import brentq

    def excess(slope_deg: float) -> float:
        return vehicle.climb_excess_n(rci_kpa, math.radians(slope_deg), speed_mps)

    immobile = excess(0.0) < 0.0
    step = -SLOPE_GRID_DEG if immobile else SLOPE_GRID_DEG
    lo = 0.0
    for i in range(1, round(MAX_SLOPE_DEG / SLOPE_GRID_DEG) + 1):
        hi = i * step
        if (excess(hi) >= 0.0) == immobile:
            return float(brentq(excess, lo, hi, xtol=BRENTQ_XTOL_DEG)), immobile
        lo = hi
    return math.copysign(MAX_SLOPE_DEG, step), immobile


def _climb_limit(vehicle: _Vehicle, rci_kpa: float, speed_mps: float) -> ClimbLimit:
    root, immobile = _climb_root_deg(vehicle, rci_kpa, speed_mps)
    if immobile:
        return ClimbLimit(None, "immobile")
    rad = math.radians(root)
    _, bound = vehicle.drive_n(rci_kpa, rad, vehicle.required_n(rad, speed_mps), speed_mps)
    return ClimbLimit(root, "motor" if bound else "traction")


def steepest_climb(
    robot: Robot,
    rci_kpa: float | str,
    payload_kg: float = 0.0,
    *,
    speed_mps: float = DEFAULT_SPEED_MPS,
    form: TractionForm = "physical",
) -> ClimbLimit:
    """Steepest steady climb of a robot on one soil and what bounds it (eq. 2-5, 10-13).

    The first slope, going up from flat ground on a :data:`SLOPE_GRID_DEG` grid,
    where ``F_drive < F_req`` (module docstring), refined with brentq to
    :data:`BRENTQ_XTOL_DEG`. The limit is ``"motor"`` when a wheel's torque is at
    the drive's envelope there, ``"traction"`` when every wheel is at its
    driving peak, ``"immobile"`` (no slope) when the robot cannot keep the speed
    on flat ground.

    Parameters
    ----------
    robot
        The robot (mass, geometry, tire, drive).
    rci_kpa
        Rating cone index [kPa] or a preset name.
    payload_kg
        Payload at the centre of gravity [kg], >= 0.
    speed_mps
        Steady speed [m/s], >= 0.
    form
        ``"physical"`` or ``"paper"`` (module docstring).

    Returns
    -------
    ClimbLimit
        The slope [deg] (None: immobile) and the limit.

    Raises
    ------
    InputError
        On a bad terrain, payload, speed or form.
    """
    rci = terrain_rci_kpa(rci_kpa)
    _check(0.0, payload_kg, speed_mps, form)
    return _climb_limit(_Vehicle(robot, payload_kg, form), rci, speed_mps)


def _fixed_point_force_n(func: Callable[[float], float], scale_n: float) -> float:
    """Root of ``func(F) = capacity(F) - F`` (monotone decreasing), bracketed by doubling."""
    from scipy.optimize import brentq

    g0 = func(0.0)
    if g0 == 0.0:
        return 0.0
    step = scale_n if g0 > 0 else -scale_n
    for _ in range(60):
        if (func(step) < 0) == (g0 > 0):
            lo, hi = (0.0, step) if step > 0 else (step, 0.0)
            return float(brentq(func, lo, hi, xtol=1e-9))
        step *= 2.0
    return math.nan  # pragma: no cover - no capacity grows faster than the force


def _max_accel_mps2(vehicle: _Vehicle, rci_kpa: float, speed_mps: float) -> float:
    """Largest flat-ground acceleration (driving capacity, loads of eq. 12-13) [m/s^2]."""
    drag = vehicle.drag_n(speed_mps)
    force = _fixed_point_force_n(
        lambda fx: vehicle.drive_n(rci_kpa, 0.0, fx, speed_mps)[0] - fx,
        vehicle.mass_kg * GRAVITY_MPS2,
    )
    return (force - drag) / vehicle.mass_kg


def _max_decel_mps2(vehicle: _Vehicle, rci_kpa: float, speed_mps: float) -> float:
    """Largest flat-ground braking deceleration (braking capacity, front loaded) [m/s^2]."""
    if vehicle.form == "paper":
        w_static = vehicle.mass_kg * GRAVITY_MPS2 / (2 * vehicle.n)
        bn = vehicle.mobility(rci_kpa, w_static)
        if not traction_peak_scalar(bn, vehicle.coefficients)[0] > 0:
            return math.nan  # the braking end of eq. 17 is empty
    drag = vehicle.drag_n(speed_mps)
    # braking force F_b > 0 acts as F_x = -F_b: the front axle is loaded
    force = _fixed_point_force_n(
        lambda fb: vehicle.brake_n(rci_kpa, 0.0, -fb, speed_mps)[0] - fb,
        vehicle.mass_kg * GRAVITY_MPS2,
    )
    return (force + drag) / vehicle.mass_kg


def rated_payload_kg(robot: Robot) -> float:
    """Payload [kg] at which a wheel's static load reaches the tire's rated load.

    At rest on flat ground (eq. 12-13 with F_x = 0) the wheels of the axle
    nearer the centre of gravity carry the most, ``W = max(L_f, L_r) m g / (n L)``;
    this is the payload (at the centre of gravity) that brings that load to
    ``robot.tire.rated_load_kn``.

    Parameters
    ----------
    robot
        The robot.

    Returns
    -------
    float
        Payload [kg]; negative when the empty robot already exceeds the rating.
    """
    n = robot.wheels // 2
    share = max(robot.front_axle_m, robot.rear_axle_m) / (n * robot.wheelbase_m)
    mass = robot.tire.rated_load_kn * 1000.0 / (share * GRAVITY_MPS2)
    return mass - robot.mass_kg


def _drawbar_payload_kg(robot: Robot, rci_kpa: float) -> float:
    """Payload that brings the static wheel load to the best load of Fig. 13 [kg], >= 0."""
    tire = robot.tire
    w_best_kn = float(
        best_load(
            rci_kpa,
            tire.width_m,
            tire.diameter_m,
            tire.section_height_m,
            tire.deflection_m,
            tire.coefficients,
        )
    )
    mass_best = w_best_kn * 1000.0 * robot.wheels / GRAVITY_MPS2
    return max(mass_best - robot.mass_kg, 0.0)


@dataclass(frozen=True, slots=True)
class _Payloads:
    climb_kg: float
    climb_limit: PayloadLimit
    climb_slope: ClimbLimit
    drawbar_kg: float
    drawbar_limit: PayloadLimit
    drawbar_slope: ClimbLimit
    rated_kg: float


@functools.lru_cache(maxsize=CACHE_SIZE)
def _best_payloads(robot: Robot, rci_kpa: float, speed_mps: float, form: TractionForm) -> _Payloads:
    """Return the climb-optimal and the drawbar-optimal payload, both capped by the rated load.

    Memoized (:data:`CACHE_SIZE`): it does not depend on the slope or the payload.
    """
    from scipy.optimize import minimize_scalar

    rated = rated_payload_kg(robot)
    cap = max(rated, 0.0)

    def root_deg(payload: float) -> float:
        return _climb_root_deg(_Vehicle(robot, payload, form), rci_kpa, speed_mps)[0]

    # the signed root is continuous in the payload, also across immobility;
    # the empty robot and the cap are candidates too (bounded Brent never evaluates them)
    candidates = [0.0, cap]
    if cap > 0.0:
        found = minimize_scalar(
            lambda p: -root_deg(p),
            bounds=(0.0, cap),
            method="bounded",
            options={"xatol": PAYLOAD_XTOL_KG},
        )
        candidates.insert(1, float(found.x))
    values = [root_deg(p) for p in candidates]
    best = max(values)
    climb_kg = next(p for p, v in zip(candidates, values, strict=True) if v == best)
    at_cap = rated <= 0.0 or (cap > 0.0 and climb_kg >= cap - PAYLOAD_XTOL_KG)
    climb_limit: PayloadLimit = "rated_load" if at_cap else "climb"
    drawbar = _drawbar_payload_kg(robot, rci_kpa)
    drawbar_limit: PayloadLimit = "rated_load" if drawbar > cap or rated <= 0.0 else "drawbar"
    drawbar = min(drawbar, cap)

    def limit_at(payload: float) -> ClimbLimit:
        return _climb_limit(_Vehicle(robot, payload, form), rci_kpa, speed_mps)

    return _Payloads(
        climb_kg,
        climb_limit,
        limit_at(climb_kg),
        drawbar,
        drawbar_limit,
        limit_at(drawbar),
        rated,
    )


@dataclass(frozen=True, slots=True)
class _Limits:
    climb: ClimbLimit
    accel_mps2: float
    decel_mps2: float


@functools.lru_cache(maxsize=CACHE_SIZE)
def _limits(
    robot: Robot, payload_kg: float, rci_kpa: float, speed_mps: float, form: TractionForm
) -> _Limits:
    """Return the slope-free part of :func:`traverse`: climb, acceleration, braking (memoized)."""
    vehicle = _Vehicle(robot, payload_kg, form)
    return _Limits(
        _climb_limit(vehicle, rci_kpa, speed_mps),
        _max_accel_mps2(vehicle, rci_kpa, speed_mps),
        _max_decel_mps2(vehicle, rci_kpa, speed_mps),
    )


def traverse(
    robot: Robot,
    rci_kpa: float | str,
    slope_deg: float,
    payload_kg: float = 0.0,
    *,
    speed_mps: float = DEFAULT_SPEED_MPS,
    form: TractionForm = "physical",
    rci_interval_kpa: tuple[float, float] | None = None,
    confidence: float = 0.95,
    payloads: bool = True,
) -> TraverseResult:
    """Go/no-go, margin and limits of a steady climb (paper eq. 1-5, 10-13, 17).

    Parameters
    ----------
    robot
        The robot (mass, geometry, tire and its rated load, drive envelope).
    rci_kpa
        Rating cone index [kPa] or a preset name (``sandy``, ``firm``, ``grass``).
    slope_deg
        Slope [deg], positive uphill, in [-60, 60].
    payload_kg
        Payload at the centre of gravity [kg], >= 0.
    speed_mps
        Steady speed [m/s], for the drag of eq. 11 and the wheel speeds of the
        drive's envelope (0: no drag, the drive at standstill).
    form
        ``"physical"`` (default: net traction GT - MR, the drive supplies the
        gross traction, braking to the locked wheel) or ``"paper"`` (``mu_p W``
        both ways, eq. 17); see the module docstring.
    rci_interval_kpa
        Optional ``(lo, hi)`` RCI interval [kPa] at level ``confidence``; gives
        :attr:`TraverseResult.probability_go` (:func:`probability_go`).
    confidence
        Level of that interval.
    payloads
        Search the proposed payloads (``best_payload_*``, about 95 % of the
        cost of a call); False leaves those fields None and every other field
        the same floats (``terratrac sweep`` skips them by default).

    Returns
    -------
    TraverseResult
        go, margin, limits and the proposed payloads.

    Raises
    ------
    InputError
        On a bad terrain, slope, payload, speed, form or interval.

    Examples
    --------
    The default robot on sand (RCI 200 kPa) climbs 15 deg, and at most 20.7 deg,
    where the soil (not the drive) is the limit; climbing moves load to the
    rear wheels:

    >>> from terratrac.robot import load_robot
    >>> r = traverse(load_robot("default"), "sandy", 15.0)
    >>> r.go, round(r.max_slope_deg, 1), r.limit
    (True, 20.7, 'traction')
    >>> r.load_kn[1] > r.load_kn[0]
    True
    """
    rci = terrain_rci_kpa(rci_kpa)
    _check(slope_deg, payload_kg, speed_mps, form)
    vehicle = _Vehicle(robot, payload_kg, form)
    rad = math.radians(slope_deg)
    need, avail, excess, bound = vehicle.balance_n(rci, rad, speed_mps)
    loads = vehicle.loads_n(rad, need)
    if need != 0.0:
        margin = excess / abs(need)
    else:
        margin = math.inf if excess > 0 else (-math.inf if excess < 0 else 0.0)
    limits = _limits(robot, float(payload_kg), rci, speed_mps, form)
    climb = limits.climb
    immobile = climb.limit == "immobile"
    found = _best_payloads(robot, rci, speed_mps, form) if payloads else None
    prob = None
    if rci_interval_kpa is not None:
        lo, hi = rci_interval_kpa
        prob = probability_go(
            robot,
            lo,
            hi,
            slope_deg,
            payload_kg,
            speed_mps=speed_mps,
            form=form,
            confidence=confidence,
        )
    return TraverseResult(
        go=bool(excess >= 0.0 and not (immobile and slope_deg >= 0.0)),
        margin=float(margin),
        max_slope_deg=climb.max_slope_deg,
        limit=climb.limit,
        capacity_limit="immobile" if immobile else ("motor" if bound else "traction"),
        max_accel_mps2=limits.accel_mps2,
        max_decel_mps2=limits.decel_mps2,
        best_payload_kg=None if found is None else found.climb_kg,
        best_payload_limit=None if found is None else found.climb_limit,
        best_payload_slope_deg=None if found is None else found.climb_slope.max_slope_deg,
        best_payload_drawbar_kg=None if found is None else found.drawbar_kg,
        best_payload_drawbar_limit=None if found is None else found.drawbar_limit,
        best_payload_drawbar_slope_deg=(
            None if found is None else found.drawbar_slope.max_slope_deg
        ),
        rated_payload_kg=rated_payload_kg(robot),
        probability_go=prob,
        required_traction_n=float(need),
        available_traction_n=float(avail),
        load_kn=(loads[FRONT] / 1000.0, loads[REAR] / 1000.0),
        mobility_number=(vehicle.mobility(rci, loads[FRONT]), vehicle.mobility(rci, loads[REAR])),
        rci_kpa=rci,
        slope_deg=float(slope_deg),
        payload_kg=float(payload_kg),
        speed_mps=float(speed_mps),
        traction_form=form,
    )


MAX_SPEED_MPS = 100.0
"""Upper end [m/s] of the speed search of :func:`speed_made_good_mps` for a drive without a
top speed (``max_wheel_speed_radps`` infinite); otherwise the end is the top wheel speed
times the rolling radius (no hub speed beyond it at a driving slip)."""

SPEED_XTOL_MPS = 1e-9
"""Absolute tolerance [m/s] of the speed made good (bisection)."""


def _go_at_speed(vehicle: _Vehicle, rci_kpa: float, slope_rad: float, speed_mps: float) -> bool:
    """:attr:`TraverseResult.go` at one steady speed, as :func:`traverse` decides it."""
    if vehicle.balance_n(rci_kpa, slope_rad, speed_mps)[2] < 0.0:
        return False
    return not (slope_rad >= 0.0 and vehicle.climb_excess_n(rci_kpa, 0.0, speed_mps) < 0.0)


def speed_made_good_mps(
    robot: Robot,
    rci_kpa: float | str,
    slope_deg: float,
    payload_kg: float = 0.0,
    *,
    form: TractionForm = "physical",
) -> float:
    """Speed made good: the largest steady speed [m/s] at which the climb (or descent) is go.

    The steady speed where the available traction and the drive's torque-speed
    envelope (peak torque, power, top speed) meet the grade, the motion
    resistance and the drag (eq. 1-5, 10-13): the largest V in ``[0, V_top]``
    at which :func:`traverse` at ``speed_mps = V`` says go, found by bisection
    to :data:`SPEED_XTOL_MPS`. ``V_top`` is the top wheel speed times the
    rolling radius (:data:`MAX_SPEED_MPS` without a top speed). The bisection
    assumes go holds on one interval ``[0, V*]``: the drive's envelope does not
    grow with the wheel speed and the drag grows with V, so a climb's excess
    falls as V rises (the load transfer of the drag moves at most a few newtons
    of load; ``tests/test_traversability.py`` scans it on a dense grid).

    Parameters
    ----------
    robot
        The robot.
    rci_kpa
        Rating cone index [kPa] or a preset name.
    slope_deg
        Slope [deg], positive uphill.
    payload_kg
        Payload [kg].
    form
        ``"physical"`` or ``"paper"`` (:func:`traverse`).

    Returns
    -------
    float
        V* [m/s]; 0 when the robot is no-go even at a crawl, ``V_top`` when it is
        go at the top speed.

    Examples
    --------
    >>> from terratrac.robot import load_robot
    >>> round(speed_made_good_mps(load_robot("default"), "sandy", 15.0), 2)
    4.87
    """
    rci = terrain_rci_kpa(rci_kpa)
    _check(slope_deg, payload_kg, 0.0, form)
    vehicle = _Vehicle(robot, payload_kg, form)
    rad = math.radians(slope_deg)
    top = robot.max_wheel_speed_radps * robot.radius_m
    top = top if math.isfinite(top) else MAX_SPEED_MPS
    if not _go_at_speed(vehicle, rci, rad, 0.0):
        return 0.0
    if _go_at_speed(vehicle, rci, rad, top):
        return float(top)
    lo, hi = 0.0, float(top)
    while hi - lo > SPEED_XTOL_MPS:
        mid = 0.5 * (lo + hi)
        if _go_at_speed(vehicle, rci, rad, mid):
            lo = mid
        else:
            hi = mid
    return lo


def critical_rci_kpa(
    robot: Robot,
    slope_deg: float,
    payload_kg: float = 0.0,
    *,
    speed_mps: float = DEFAULT_SPEED_MPS,
    form: TractionForm = "physical",
) -> float:
    """Smallest RCI [kPa] on which the climb is go (the excess is zero there).

    The driving capacity of every wheel grows with RCI at fixed load (mu_p
    increases with Bn, eq. 5; Bn is proportional to RCI, eq. 2; where the drive
    binds, GT(S) grows with Bn so the torque limit is reached at a lower slip,
    with less motion resistance) and the loads do not depend on RCI, so a
    climb's go is monotone in RCI and the critical RCI is the single root of the
    excess, found with brentq on ln RCI over [1e-3, 1e7] kPa. On a downhill
    in the physical form the braking capacity is not monotone in RCI (the
    locked wheel's motion resistance C5/Bn + C6/sqrt(Bn) falls as Bn grows);
    there the root is one crossing of the excess, the exact one whenever go
    changes only once over the bracket.

    Parameters
    ----------
    robot
        The robot.
    slope_deg
        Slope [deg].
    payload_kg
        Payload [kg].
    speed_mps
        Steady speed [m/s] (drag, drive envelope).
    form
        ``"physical"`` or ``"paper"`` (:func:`traverse`).

    Returns
    -------
    float
        RCI [kPa]; 0 when every soil is go, inf when none is (the slope or the
        motors are beyond reach at any RCI).
    """
    from scipy.optimize import brentq

    _check(slope_deg, payload_kg, speed_mps, form)
    vehicle = _Vehicle(robot, payload_kg, form)
    rad = math.radians(slope_deg)

    def excess(log_rci: float) -> float:
        return vehicle.balance_n(math.exp(log_rci), rad, speed_mps)[2]

    lo, hi = math.log(1e-3), math.log(1e7)
    if excess(lo) >= 0:
        return 0.0
    if excess(hi) < 0:
        return math.inf
    return math.exp(float(brentq(excess, lo, hi, xtol=1e-12)))


def probability_go(
    robot: Robot,
    rci_lo_kpa: float,
    rci_hi_kpa: float,
    slope_deg: float,
    payload_kg: float = 0.0,
    *,
    speed_mps: float = DEFAULT_SPEED_MPS,
    form: TractionForm = "physical",
    confidence: float = 0.95,
) -> float:
    r"""Probability of go when the RCI is only known to lie in an interval.

    The RCI is log-normal with ``ln RCI ~ N(mu, sigma)``, the interval being its
    central ``confidence`` interval: ``mu = (ln lo + ln hi) / 2``,
    ``sigma = (ln hi - ln lo) / (2 z)``, ``z = Phi^-1((1 + confidence) / 2)``
    (1.96 at 95 %). The probability is the integral of the go indicator over
    that distribution; go is monotone in RCI (:func:`critical_rci_kpa`), so the
    integral is exact in closed form:

    .. math:: P(go) = \int 1[RCI \ge RCI^*]\, f(RCI)\, dRCI
              = 1 - \Phi\left(\frac{\ln RCI^* - \mu}{\sigma}\right)

    Parameters
    ----------
    robot
        The robot.
    rci_lo_kpa, rci_hi_kpa
        Interval bounds [kPa], 0 < lo <= hi (lo == hi: a known RCI, P is 0 or 1).
    slope_deg
        Slope [deg].
    payload_kg
        Payload [kg].
    speed_mps
        Steady speed [m/s] (drag, drive envelope).
    form
        ``"physical"`` or ``"paper"`` (:func:`traverse`).
    confidence
        Level of the interval, in (0, 1).

    Returns
    -------
    float
        P(go) in [0, 1]; 0.5 when the interval is centred (geometrically) on the
        critical RCI.

    Raises
    ------
    InputError
        On a bad interval or confidence.
    """
    lo = terrain_rci_kpa(rci_lo_kpa)
    hi = terrain_rci_kpa(rci_hi_kpa)
    if hi < lo:
        raise InputError(f"need rci_lo_kpa <= rci_hi_kpa, got {lo} and {hi}")
    if not 0 < confidence < 1:
        raise InputError(f"confidence must be in (0, 1), got {confidence}")
    crit = critical_rci_kpa(robot, slope_deg, payload_kg, speed_mps=speed_mps, form=form)
    if crit == 0.0:
        return 1.0
    if math.isinf(crit):
        return 0.0
    mu = 0.5 * (math.log(lo) + math.log(hi))
    if hi == lo:
        return 1.0 if lo >= crit else 0.0
    z = NormalDist().inv_cdf(0.5 + confidence / 2.0)
    sigma = (math.log(hi) - math.log(lo)) / (2.0 * z)
    return 1.0 - NormalDist(mu, sigma).cdf(math.log(crit))
