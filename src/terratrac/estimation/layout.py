"""The log contract: which wheels a drive log has, what each of them reads, how its sensors ride.

A drive log is a table with one row per sample and float64 columns
(:mod:`terratrac.io` reads CSV, Parquet and ROS 2 bags into it). The contract
with the estimator (:func:`log_layout`):

- required ``time_s`` [s];
- the wheels: either one wheel with unsuffixed names (``sinkage_m``, the
  existing one-wheel contract) or any subset of the four wheels ``fl, fr, rl,
  rr`` with suffixed names (``sinkage_m_fl``, ``wheel_torque_nm_rr``; see
  :data:`terratrac.models.axle.WHEEL_COLUMNS` and
  :func:`~terratrac.models.axle.wheel_column`), never both kinds in one log.
  The per-wheel quantities are ``wheel_speed_radps`` [rad/s],
  ``wheel_torque_nm`` [N m], ``motor_current_a`` [A], ``sinkage_m`` [m],
  ``slip`` [-] and ``wheel_load_kn`` [kN];
- every wheel that appears needs a *route* to the soil: its sinkage
  (``sinkage_m[_pos]``, eq. 8-9) or its torque (``wheel_torque_nm[_pos]`` or
  ``motor_current_a[_pos]``, the torque balance J dw/dt = T - r GT W), and
  its slip: ``slip[_pos]``, or ``wheel_speed_radps[_pos]`` with
  ``body_speed_mps`` (eq. 1; the body speed is shared by every wheel;
  ``slip`` wins when both are present);
- optional body columns ``body_speed_mps`` [m/s], ``body_accel_mps2``
  [m/s^2] and ``pitch_deg`` [deg, nose up] (load transfer, eq. 12-13), and
  optional ``wheel_load_kn[_pos]`` [kN];
- optional ``imu_accel_x_mps2`` [m/s^2] (:data:`IMU_COLUMNS`): the
  accelerometer along the robot's forward axis, the specific force
  ``f_x = dV/dt + g sin(pitch)`` (``+g sin(pitch)`` standing nose up on a
  slope), checked as a number and carried through to the output;
- optional position columns (:data:`POSITION_COLUMNS`): ``x_m``, ``y_m`` [m]
  in a projected CRS, or ``lat_deg``, ``lon_deg`` [deg] (WGS 84); the
  estimator does not read them, the estimate carries them to its output, and
  ``terratrac soil-map`` places each estimate with them;
- every other column is carried through unchanged by the readers (numeric or
  text, such as a ``frame_id``). The columns above (:data:`KNOWN_COLUMNS`) are
  numeric: text in them is bad input.

A log that breaks the contract is refused with one line naming what is
missing for which wheel, with a spelling suggestion when a present column is
close to a missing one (``wheel_torqe_nm_fl``).

What the columns cannot say is how the sinkage sensors ride: the passes N of
eq. 8 under the wheels they read (:class:`Mounting`, given by the user: a rear
wheel in the front wheel's rut has N = 2). :class:`LogLayout` carries it, so
that the estimator of a log (:func:`terratrac.estimation.make_estimator`) is
built from the robot, the settings and the layout alone.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Annotated, Literal

from terratrac.config import Interval, Unit, validate
from terratrac.errors import InputError
from terratrac.models.axle import (
    REAR,
    WHEEL_AXLE,
    WHEEL_COLUMNS,
    WHEEL_POSITIONS,
    split_wheel_column,
    wheel_column,
)
from terratrac.results import Result

__all__ = [
    "BODY_COLUMNS",
    "IMU_COLUMNS",
    "KNOWN_COLUMNS",
    "OPTIONAL_COLUMNS",
    "POSITION_COLUMNS",
    "REQUIRED_COLUMNS",
    "SINKAGE_ROUTE",
    "SPEED_COLUMNS",
    "TORQUE_ROUTE",
    "LogLayout",
    "Mounting",
    "Route",
    "WheelLayout",
    "log_layout",
]

#: Columns every drive log must have.
REQUIRED_COLUMNS: tuple[str, ...] = ("time_s",)
#: Columns from which a wheel's slip is computed (eq. 1) when its ``slip`` is absent.
SPEED_COLUMNS: tuple[str, ...] = ("wheel_speed_radps", "body_speed_mps")
#: Columns of the body, shared by every wheel [m/s, m/s^2, deg].
BODY_COLUMNS: tuple[str, ...] = ("body_speed_mps", "body_accel_mps2", "pitch_deg")
#: Columns of an inertial measurement unit on the body [m/s^2]: the forward specific force.
IMU_COLUMNS: tuple[str, ...] = ("imu_accel_x_mps2",)
#: Optional columns the estimator understands (one-wheel names; a wheel's end in ``_<pos>``).
OPTIONAL_COLUMNS: tuple[str, ...] = (
    "slip",
    "wheel_load_kn",
    "wheel_torque_nm",
    "motor_current_a",
    "body_accel_mps2",
    "pitch_deg",
)
#: Per-wheel columns of the sinkage route (eq. 8-9).
SINKAGE_ROUTE: tuple[str, ...] = ("sinkage_m",)
#: Per-wheel columns of the torque route (J dw/dt = T - r GT W), torque or motor current.
TORQUE_ROUTE: tuple[str, ...] = ("wheel_torque_nm", "motor_current_a")
#: Where a sample was taken: easting, northing [m] in a projected CRS, or latitude,
#: longitude [deg] (WGS 84); carried to the estimate, read by ``terratrac soil-map``.
POSITION_COLUMNS: tuple[str, ...] = ("x_m", "y_m", "lat_deg", "lon_deg")
#: Every column name with a meaning to terratrac (numeric; used for spelling suggestions).
KNOWN_COLUMNS: tuple[str, ...] = (
    *REQUIRED_COLUMNS,
    *BODY_COLUMNS,
    *POSITION_COLUMNS,
    *IMU_COLUMNS,
    *WHEEL_COLUMNS,
    *(wheel_column(name, position) for position in WHEEL_POSITIONS for name in WHEEL_COLUMNS),
)

#: A route from a wheel's signals to the soil: its sinkage or its torque.
Route = Literal["sinkage", "torque"]


@dataclass(frozen=True, slots=True)
class Mounting(Result):
    """How the sinkage sensors ride: the passes N of eq. 8 under the wheels they read.

    Attributes
    ----------
    passes
        Passes N under the logged wheel of a one-wheel log, and under the front
        wheels of a multi-wheel log: 1 for a front wheel on fresh soil, 2 for a
        rear wheel running in the front wheel's rut.
    rear_passes
        Passes N under the rear wheels of a multi-wheel log: 1 (the paper's
        world) for a laser that reads the sinkage of a fresh pass, 2 where the
        rear wheels run in the front wheels' ruts and their laser reads from the
        undisturbed surface.
    """

    passes: Annotated[float, Interval(1, None), Unit("-")] = 1.0
    rear_passes: Annotated[float, Interval(1, None), Unit("-")] = 1.0

    def __post_init__(self) -> None:
        validate(self)  # the ranges declared on the fields (terratrac.config)

    def passes_of(self, position: str | None) -> float:
        """Return the passes N under the wheel at ``position`` (None: a one-wheel log's)."""
        if position is not None and WHEEL_AXLE[position] == REAR:
            return self.rear_passes
        return self.passes


@dataclass(frozen=True)
class WheelLayout(Result):
    """Which per-wheel quantities one wheel of a log has.

    Attributes
    ----------
    position
        ``"fl"``, ``"fr"``, ``"rl"`` or ``"rr"``, or None for the one
        unsuffixed wheel of a one-wheel log.
    quantities
        The quantities present, in the order of
        :data:`~terratrac.models.axle.WHEEL_COLUMNS` (``"sinkage_m"``,
        ``"wheel_torque_nm"``, ...).
    """

    position: str | None
    quantities: tuple[str, ...]

    def column(self, quantity: str) -> str | None:
        """Return the log column of ``quantity`` for this wheel, or None when absent."""
        return wheel_column(quantity, self.position) if quantity in self.quantities else None

    @property
    def routes(self) -> tuple[Route, ...]:
        """The routes to the soil this wheel's columns allow (``"sinkage"``, ``"torque"``)."""
        routes: list[Route] = []
        if any(q in self.quantities for q in SINKAGE_ROUTE):
            routes.append("sinkage")
        if any(q in self.quantities for q in TORQUE_ROUTE):
            routes.append("torque")
        return tuple(routes)

    @property
    def slip_from_speeds(self) -> bool:
        """True when the slip comes from the speeds (eq. 1): no ``slip`` column for this wheel."""
        return "slip" not in self.quantities


@dataclass(frozen=True)
class LogLayout(Result):
    """The wheels of a drive log and the columns each of them has (:func:`log_layout`).

    Attributes
    ----------
    wheels
        ``(None,)`` for a one-wheel log (unsuffixed names), else the wheel
        positions present, in the order of
        :data:`~terratrac.models.axle.WHEEL_POSITIONS`.
    per_wheel
        One :class:`WheelLayout` per entry of ``wheels``, same order.
    body
        The body columns present (:data:`BODY_COLUMNS` order).
    mounting
        How the sinkage sensors ride (the passes N of eq. 8).
    imu
        The IMU columns present (:data:`IMU_COLUMNS` order): with every wheel's
        torque they allow the net-traction route
        (:mod:`terratrac.estimation.net_route`).
    """

    wheels: tuple[str | None, ...]
    per_wheel: tuple[WheelLayout, ...]
    body: tuple[str, ...]
    mounting: Mounting = field(default_factory=Mounting)
    imu: tuple[str, ...] = ()

    @property
    def one_wheel(self) -> bool:
        """True for a one-wheel log (unsuffixed names)."""
        return self.wheels == (None,)

    def wheel(self, position: str | None) -> WheelLayout:
        """Return the layout of the wheel at ``position`` (None: the one-wheel log's).

        Raises
        ------
        KeyError
            If the log has no such wheel.
        """
        for layout in self.per_wheel:
            if layout.position == position:
                return layout
        raise KeyError(position)

    def column(self, quantity: str, position: str | None) -> str | None:
        """Return the column of ``quantity`` for the wheel at ``position``, or None."""
        if position not in self.wheels:
            return None
        return self.wheel(position).column(quantity)


def _nearest(name: str, candidates: Sequence[str]) -> str:
    """Return " (did you mean 'x'?)" for the closest candidate, or ''."""
    close = difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _missing(wanted: Sequence[str], unknown: Sequence[str]) -> str:
    """Name the first of ``wanted`` whose spelling is closest to an unknown present column.

    Returns ``"'x' (did you mean 'y'?)"``, or ``"'wanted[0]'"`` when no present
    name is close to any of ``wanted``.
    """
    best: tuple[float, str, str] | None = None
    for name in wanted:
        for close in difflib.get_close_matches(name, unknown, n=1, cutoff=0.6):
            ratio = difflib.SequenceMatcher(None, name, close).ratio()
            if best is None or ratio > best[0]:
                best = (ratio, name, close)
    if best is None:
        return f"'{wanted[0]}'"
    return f"'{best[1]}' (did you mean '{best[2]}'?)"


def log_layout(
    names: Iterable[str], source: str = "log", *, mounting: Mounting | None = None
) -> LogLayout:
    """Return the wheels of a log and the columns of each, checking the contract.

    Parameters
    ----------
    names
        Column names of the log (any order; extra columns are ignored).
    source
        File name used in error messages.
    mounting
        How the sinkage sensors ride (default: one pass under every wheel).

    Returns
    -------
    LogLayout
        The wheels (``(None,)`` for a one-wheel log) and, per wheel, the
        quantities present.

    Raises
    ------
    InputError
        One line naming what is missing for which wheel: no known column at
        all, no ``time_s``, one-wheel and per-wheel names mixed, a wheel with
        neither sinkage nor torque (or current), a wheel with neither slip
        nor wheel speed and body speed.

    Examples
    --------
    >>> layout = log_layout(["time_s", "body_speed_mps", "wheel_speed_radps_fl",
    ...                      "wheel_torque_nm_fl", "sinkage_m_rr", "slip_rr"])
    >>> layout.wheels, layout.wheel("fl").routes, layout.wheel("rr").slip_from_speeds
    (('fl', 'rr'), ('torque',), False)
    """
    present = list(names)
    known = set(KNOWN_COLUMNS)
    unknown = [n for n in present if n not in known]
    if not any(n in known for n in present) and not any(
        difflib.get_close_matches(n, KNOWN_COLUMNS, n=1, cutoff=0.6) for n in present
    ):
        shown = ", ".join(repr(n) for n in present[:4]) + (", ..." if len(present) > 4 else "")
        raise InputError(
            "does not look like a drive log: no known column in the header "
            f"(found {shown}; expected time_s, sinkage_m or wheel_torque_nm, "
            "and slip or wheel_speed_radps with body_speed_mps)",
            source=source,
        )
    for name in REQUIRED_COLUMNS:
        if name not in present:
            raise InputError(f"missing column '{name}'{_nearest(name, unknown)}", source=source)
    by_wheel: dict[str | None, set[str]] = {}
    first_of: dict[str | None, str] = {}
    for name in present:
        split = split_wheel_column(name)
        if split is not None:
            by_wheel.setdefault(split[1], set()).add(split[0])
            first_of.setdefault(split[1], name)
    if None in by_wheel and len(by_wheel) > 1:
        suffixed = next(first_of[p] for p in WHEEL_POSITIONS if p in first_of)
        raise InputError(
            f"mixes one-wheel columns ('{first_of[None]}') with per-wheel columns "
            f"('{suffixed}'): name the one wheel without a suffix, or every wheel's "
            "columns with _fl, _fr, _rl or _rr",
            source=source,
        )
    wheels: tuple[str | None, ...] = (
        (None,)
        if not by_wheel or None in by_wheel
        else tuple(p for p in WHEEL_POSITIONS if p in by_wheel)
    )
    layouts = []
    for position in wheels:
        quantities = tuple(q for q in WHEEL_COLUMNS if q in by_wheel.get(position, set()))
        layout = WheelLayout(position, quantities)
        _check_wheel(layout, "body_speed_mps" in present, unknown, source)
        layouts.append(layout)
    body = tuple(n for n in BODY_COLUMNS if n in present)
    imu = tuple(n for n in IMU_COLUMNS if n in present)
    return LogLayout(wheels, tuple(layouts), body, mounting or Mounting(), imu)


def _check_wheel(
    layout: WheelLayout, has_body_speed: bool, unknown: Sequence[str], source: str
) -> None:
    """Raise unless ``layout`` has a route to the soil and a slip (module docstring)."""
    position = layout.position

    def col(quantity: str) -> str:
        return wheel_column(quantity, position)

    prefix = "" if position is None else f"wheel {position}: "
    if not layout.routes:
        route = (*SINKAGE_ROUTE, *TORQUE_ROUTE)
        raise InputError(
            f"{prefix}missing column {_missing([col(q) for q in route], unknown)}: "
            f"a wheel needs its sinkage ({col('sinkage_m')}) or its torque "
            f"({col('wheel_torque_nm')} or {col('motor_current_a')})",
            source=source,
        )
    if not layout.slip_from_speeds:
        return
    needed = [
        name
        for name, there in (
            (col("wheel_speed_radps"), "wheel_speed_radps" in layout.quantities),
            ("body_speed_mps", has_body_speed),
        )
        if not there
    ]
    if needed:
        raise InputError(
            f"{prefix}missing column {_missing(needed, unknown)} "
            f"(give {col('wheel_speed_radps')} and body_speed_mps, or {col('slip')})",
            source=source,
        )
