"""Layer 3: go/no-go, margin and limits of a robot on a terrain (paper eq. 2, 5, 12-13, 17).

The question "can this robot, with this payload, climb this slope of this soil?"
is answered from the traction models alone (no simulation):

* every wheel can push with at most its peak net traction ``mu_p(Bn) W`` (eq. 5
  at S = S_p, the driving end of eq. 17) and at most with its motor,
  ``T_max / r``: per wheel ``F_max(W) = min(mu_p(Bn(RCI, W)) W, T_max / r)``,
  with Bn from eq. 2 at that wheel's *own* load W;
* the loads are those of eq. 12-13 in steady motion: with the total traction
  force F_x, per wheel ``W_f = (L_r m g cos(beta) - L_h F_x) / (n L)`` and
  ``W_r = (L_f m g cos(beta) + L_h F_x) / (n L)`` (n wheels per axle,
  L = L_f + L_r; :func:`~terratrac.models.load_transfer.wheel_loads_scalar`,
  clamped at 0: a lifted wheel carries nothing), so climbing or accelerating
  moves load to the rear axle and lowers its Bn;
* a steady climb at speed V needs ``F_req = m g sin(beta) + F_drag(V)``
  (eq. 10-11 with dV/dt = 0) and has ``F_avail = n (F_max(W_f) + F_max(W_r))``
  evaluated at ``F_x = F_req``.

The robot is *go* when ``F_avail >= F_req``. On a downhill (``F_req < 0``) the
robot must hold back instead, and the comparison is with the braking end of
eq. 17, ``|F| <= mu_p W`` per wheel (eq. 5 is odd in S), at the loads of
``F_x = F_req``.

A payload is a point mass at the centre of gravity: it adds to m and leaves
L_f, L_r and L_h unchanged (the simulator is run with the same robot, mass
``m + payload``).

Terrain is given as a rating cone index [kPa] or a preset name: ``sandy``
(200 kPa), ``firm`` (600 kPa), ``grass`` (2000 kPa) (:mod:`terratrac.terrain`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from statistics import NormalDist

from terratrac.errors import InputError
from terratrac.models.axle import FRONT, REAR
from terratrac.models.brixius import mobility_number_coefficient, traction_peak_scalar
from terratrac.models.drag import drag_factor_kg_per_m
from terratrac.models.envelope import best_load
from terratrac.models.load_transfer import wheel_loads_scalar
from terratrac.results import JsonValue, Result, json_value
from terratrac.robot import GRAVITY_MPS2, Robot
from terratrac.terrain import MAX_SLOPE_DEG, terrain_preset

SLOPE_GRID_DEG = 0.5
"""Grid step [deg] on which the first sign change of the climbing excess is bracketed
before :func:`scipy.optimize.brentq` refines it (to ``BRENTQ_XTOL_DEG``)."""

BRENTQ_XTOL_DEG = 1e-9
"""Absolute tolerance of the slope root [deg]."""

UNIFORM_TERRAINS: tuple[str, ...] = ("sandy", "firm", "grass")
"""Terrain presets accepted by name (uniform soil)."""


@dataclass(frozen=True, slots=True)
class TraverseResult(Result):
    """Answer of :func:`traverse` for one robot, terrain, slope and payload.

    Attributes
    ----------
    go
        True when the available traction covers the required one
        (``available_traction_n >= required_traction_n``).
    margin
        ``available / required - 1`` [-]: 0 at the limit, > 0 with traction to
        spare, < 0 (down to -1 and below) short of it. ``inf`` when nothing is
        required (flat ground at rest) and something is available. On a
        downhill the ratio is braking capacity over the force needed to hold back.
    max_slope_deg
        Steepest slope [deg] climbable at steady ``speed_mps`` on this soil with
        this payload, with load transfer (eq. 12-13); clipped to
        ``[-MAX_SLOPE_DEG, MAX_SLOPE_DEG]`` (negative: the robot can only drive
        down slopes at least that steep).
    max_accel_mps2
        Largest acceleration on flat ground [m/s^2]: the fixed point of
        ``m a + F_drag = n (F_max(W_f) + F_max(W_r))`` with the loads of
        ``F_x = m a + F_drag`` (eq. 17 per axle, eq. 12-13). Negative when even
        full traction cannot overcome the motion resistance.
    max_decel_mps2
        Largest braking deceleration on flat ground [m/s^2], from the braking
        end of eq. 17 (``mu_p W`` per wheel) with the loads moved forward;
        NaN when that region is empty (mu_p <= 0).
    best_payload_kg
        Payload [kg] that maximises the maximum traction on this soil (paper
        Fig. 13, :func:`~terratrac.models.envelope.best_load` at the static,
        equal wheel loads), 0 when the robot is already heavier than that.
    probability_go
        Probability of go over an RCI interval (:func:`probability_go`), or
        None when no interval was given.
    required_traction_n
        ``F_req`` [N] (negative: holding back on a downhill).
    available_traction_n
        Driving capacity ``F_avail`` [N], or the braking capacity on a downhill.
    load_kn
        Load of one wheel of each axle at ``F_x = F_req`` [kN], ``(front,
        rear)`` (indexed by :data:`~terratrac.models.axle.FRONT`, ``REAR``).
    mobility_number
        Bn of a wheel of each axle at those loads [-], ``(front, rear)``.
    rci_kpa, slope_deg, payload_kg, speed_mps
        The inputs.
    """

    go: bool
    margin: float
    max_slope_deg: float
    max_accel_mps2: float
    max_decel_mps2: float
    best_payload_kg: float
    probability_go: float | None
    required_traction_n: float
    available_traction_n: float
    load_kn: tuple[float, float]
    mobility_number: tuple[float, float]
    rci_kpa: float
    slope_deg: float
    payload_kg: float
    speed_mps: float

    def summary(self) -> dict[str, JsonValue]:
        """Return the answer alone, JSON-ready (what ``terratrac traverse`` prints).

        :meth:`~terratrac.results.Result.to_dict` gives every field.

        Returns
        -------
        dict
            ``go, margin, max_slope_deg, max_accel_mps2, max_decel_mps2,
            best_payload_kg`` and ``probability_go`` when an interval was given.
        """
        keys = [
            "go",
            "margin",
            "max_slope_deg",
            "max_accel_mps2",
            "max_decel_mps2",
            "best_payload_kg",
        ]
        if self.probability_go is not None:
            keys.append("probability_go")
        return {k: json_value(getattr(self, k)) for k in keys}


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
    """The robot (plus payload) reduced to the numbers of eq. 2, 5, 11-13 and 17."""

    __slots__ = (
        "coefficients",
        "k_bn",
        "k_drag",
        "lf",
        "lh",
        "lr",
        "mass_kg",
        "motor_n",
        "n",
    )

    def __init__(self, robot: Robot, payload_kg: float) -> None:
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
        self.motor_n = robot.max_wheel_torque_nm / robot.radius_m
        self.k_drag = drag_factor_kg_per_m(  # eq. 11
            robot.drag_coefficient, robot.frontal_area_m2, robot.air_density_kgpm3
        )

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

    def wheel_max_n(self, rci_kpa: float, load_n: float) -> float:
        """``min(mu_p(Bn) W, T_max / r)`` of one wheel [N] (eq. 5 peak, eq. 17); 0 unloaded."""
        if load_n <= 0.0:
            return 0.0
        mu_p, _ = traction_peak_scalar(self.mobility(rci_kpa, load_n), self.coefficients)
        return min(mu_p * load_n, self.motor_n)

    def capacity_n(self, rci_kpa: float, slope_rad: float, fx_n: float) -> float:
        """Total driving capacity n (F_max(W_f) + F_max(W_r)) at the loads of F_x [N]."""
        wf, wr = self.loads_n(slope_rad, fx_n)
        return self.n * (self.wheel_max_n(rci_kpa, wf) + self.wheel_max_n(rci_kpa, wr))

    def required_n(self, slope_rad: float, speed_mps: float) -> float:
        """Steady-state traction force of a climb, m g sin(beta) + |F_d| (eq. 10-11) [N]."""
        return self.mass_kg * GRAVITY_MPS2 * math.sin(slope_rad) + self.drag_n(speed_mps)

    def excess_n(self, rci_kpa: float, slope_rad: float, speed_mps: float) -> float:
        """Capacity minus need [N]: >= 0 is go (braking capacity on a downhill)."""
        need = self.required_n(slope_rad, speed_mps)
        return self.capacity_n(rci_kpa, slope_rad, need) - abs(need)


def _check(slope_deg: float, payload_kg: float, speed_mps: float) -> None:
    if not (math.isfinite(slope_deg) and abs(slope_deg) <= MAX_SLOPE_DEG):
        msg = f"slope_deg must be in [-{MAX_SLOPE_DEG}, {MAX_SLOPE_DEG}], got {slope_deg!r}"
        raise InputError(msg)
    if not (math.isfinite(payload_kg) and payload_kg >= 0):
        raise InputError(f"payload_kg must be >= 0, got {payload_kg!r}")
    if not (math.isfinite(speed_mps) and speed_mps >= 0):
        raise InputError(f"speed_mps must be >= 0, got {speed_mps!r}")


def _max_slope_deg(vehicle: _Vehicle, rci_kpa: float, speed_mps: float) -> float:
    """Steepest steady climb [deg]: first zero of the driving excess, bracketed then brentq."""
    from scipy.optimize import brentq

    def excess(slope_deg: float) -> float:
        rad = math.radians(slope_deg)
        need = vehicle.required_n(rad, speed_mps)
        return vehicle.capacity_n(rci_kpa, rad, need) - need

    steps = round(2 * MAX_SLOPE_DEG / SLOPE_GRID_DEG)
    lo = -MAX_SLOPE_DEG
    g_lo = excess(lo)
    if g_lo < 0:
        return -MAX_SLOPE_DEG
    for i in range(1, steps + 1):
        hi = -MAX_SLOPE_DEG + i * SLOPE_GRID_DEG
        g_hi = excess(hi)
        if g_hi < 0:
            return float(brentq(excess, lo, hi, xtol=BRENTQ_XTOL_DEG))
        lo = hi
    return MAX_SLOPE_DEG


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
    return math.nan


def _max_accel_mps2(vehicle: _Vehicle, rci_kpa: float, speed_mps: float) -> float:
    """Largest flat-ground acceleration (eq. 17 per axle, loads of eq. 12-13) [m/s^2]."""
    drag = vehicle.drag_n(speed_mps)
    force = _fixed_point_force_n(
        lambda fx: vehicle.capacity_n(rci_kpa, 0.0, fx) - fx,
        vehicle.mass_kg * GRAVITY_MPS2,
    )
    return (force - drag) / vehicle.mass_kg


def _max_decel_mps2(vehicle: _Vehicle, rci_kpa: float, speed_mps: float) -> float:
    """Largest flat-ground braking deceleration (braking end of eq. 17) [m/s^2]."""
    w_static = vehicle.mass_kg * GRAVITY_MPS2 / (2 * vehicle.n)
    mu_static, _ = traction_peak_scalar(vehicle.mobility(rci_kpa, w_static), vehicle.coefficients)
    if not mu_static > 0:
        return math.nan
    drag = vehicle.drag_n(speed_mps)
    # braking force F_b > 0 acts as F_x = -F_b: the front axle is loaded
    force = _fixed_point_force_n(
        lambda fb: vehicle.capacity_n(rci_kpa, 0.0, -fb) - fb,
        vehicle.mass_kg * GRAVITY_MPS2,
    )
    return (force + drag) / vehicle.mass_kg


def _best_payload_kg(robot: Robot, rci_kpa: float) -> float:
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


def traverse(
    robot: Robot,
    rci_kpa: float | str,
    slope_deg: float,
    payload_kg: float = 0.0,
    *,
    speed_mps: float = 0.0,
    rci_interval_kpa: tuple[float, float] | None = None,
    confidence: float = 0.95,
) -> TraverseResult:
    """Go/no-go, margin and limits of a steady climb (paper eq. 2, 5, 10-13, 17).

    Parameters
    ----------
    robot
        The robot (mass, geometry, tire, motor torque limit).
    rci_kpa
        Rating cone index [kPa] or a preset name (``sandy``, ``firm``, ``grass``).
    slope_deg
        Slope [deg], positive uphill, in [-60, 60].
    payload_kg
        Payload at the centre of gravity [kg], >= 0.
    speed_mps
        Steady speed of the climb [m/s], for the drag of eq. 11 (0: none).
    rci_interval_kpa
        Optional ``(lo, hi)`` RCI interval [kPa] at level ``confidence``; gives
        :attr:`TraverseResult.probability_go` (:func:`probability_go`).
    confidence
        Level of that interval.

    Returns
    -------
    TraverseResult
        go, margin, limits and the best payload.

    Raises
    ------
    InputError
        On a bad terrain, slope, payload, speed or interval.

    Examples
    --------
    The default robot on sand (RCI 200 kPa) climbs 15 deg, and at most 20.7 deg;
    climbing moves load to the rear wheels:

    >>> from terratrac.robot import load_robot
    >>> r = traverse(load_robot("default"), "sandy", 15.0)
    >>> r.go, round(r.max_slope_deg, 1)
    (True, 20.7)
    >>> r.load_kn[1] > r.load_kn[0]
    True
    """
    rci = terrain_rci_kpa(rci_kpa)
    _check(slope_deg, payload_kg, speed_mps)
    vehicle = _Vehicle(robot, payload_kg)
    rad = math.radians(slope_deg)
    need = vehicle.required_n(rad, speed_mps)
    loads = vehicle.loads_n(rad, need)
    avail = vehicle.capacity_n(rci, rad, need)
    if need > 0:
        margin = avail / need - 1.0
    elif need < 0:
        margin = avail / -need - 1.0
    else:
        margin = math.inf if avail > 0 else (-math.inf if avail < 0 else 0.0)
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
            confidence=confidence,
        )
    return TraverseResult(
        go=bool(avail >= abs(need)),
        margin=float(margin),
        max_slope_deg=_max_slope_deg(vehicle, rci, speed_mps),
        max_accel_mps2=_max_accel_mps2(vehicle, rci, speed_mps),
        max_decel_mps2=_max_decel_mps2(vehicle, rci, speed_mps),
        best_payload_kg=_best_payload_kg(robot, rci),
        probability_go=prob,
        required_traction_n=float(need),
        available_traction_n=float(avail),
        load_kn=(loads[FRONT] / 1000.0, loads[REAR] / 1000.0),
        mobility_number=(vehicle.mobility(rci, loads[FRONT]), vehicle.mobility(rci, loads[REAR])),
        rci_kpa=rci,
        slope_deg=float(slope_deg),
        payload_kg=float(payload_kg),
        speed_mps=float(speed_mps),
    )


def critical_rci_kpa(
    robot: Robot,
    slope_deg: float,
    payload_kg: float = 0.0,
    *,
    speed_mps: float = 0.0,
) -> float:
    """Smallest RCI [kPa] on which the climb is go (the excess is zero there).

    The capacity ``mu_p(Bn) W`` of every wheel grows with RCI at fixed load
    (mu_p increases with Bn, eq. 5; Bn is proportional to RCI, eq. 2) and the
    loads do not depend on RCI, so go is monotone in RCI and the critical RCI is
    the single root of the excess, found with brentq on ln RCI over
    [1e-3, 1e7] kPa.

    Parameters
    ----------
    robot
        The robot.
    slope_deg
        Slope [deg].
    payload_kg
        Payload [kg].
    speed_mps
        Steady speed [m/s] (drag).

    Returns
    -------
    float
        RCI [kPa]; 0 when every soil is go, inf when none is (the slope or the
        motors are beyond reach at any RCI).
    """
    from scipy.optimize import brentq

    _check(slope_deg, payload_kg, speed_mps)
    vehicle = _Vehicle(robot, payload_kg)
    rad = math.radians(slope_deg)

    def excess(log_rci: float) -> float:
        return vehicle.excess_n(math.exp(log_rci), rad, speed_mps)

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
    speed_mps: float = 0.0,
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
        Steady speed [m/s] (drag).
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
    crit = critical_rci_kpa(robot, slope_deg, payload_kg, speed_mps=speed_mps)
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
