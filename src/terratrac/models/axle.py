"""Axle indices: every per-axle quantity is a pair (or an array axis) indexed by axle.

The simulator, the traction controller and the go/no-go analysis are
longitudinal: the left and right wheels of an axle are identical, so a robot has
two wheel stations, front and rear, and every per-wheel quantity (speed,
torque, slip, load, force, mobility number) is stored as a pair
``(front, rear)`` or as an array whose last axis has length 2, indexed by
:data:`FRONT` and :data:`REAR`.
"""

from __future__ import annotations

FRONT = 0
"""Index of the front axle (distance L_f ahead of the centre of gravity)."""
REAR = 1
"""Index of the rear axle (distance L_r behind the centre of gravity)."""
AXLES: tuple[int, int] = (FRONT, REAR)
"""Both axle indices, front first."""
AXLE_NAMES: tuple[str, str] = ("front", "rear")
"""Names of the axles, in index order (for column names and labels)."""

# -- the four wheels of a log -----------------------------------------------------------

WHEEL_POSITIONS: tuple[str, str, str, str] = ("fl", "fr", "rl", "rr")
"""The wheels of a four-wheel log: front left, front right, rear left, rear right.

A log's per-wheel columns end in ``_<position>`` (``wheel_speed_radps_fl``,
``sinkage_m_rr``); a column without a suffix (``wheel_speed_radps``) is the
single logged wheel of a one-wheel log, the front-left one unless said otherwise.
"""

WHEEL_AXLE: dict[str, int] = {"fl": FRONT, "fr": FRONT, "rl": REAR, "rr": REAR}
"""The axle index of each wheel position."""

WHEEL_COLUMNS: tuple[str, ...] = (
    "wheel_speed_radps",
    "wheel_torque_nm",
    "motor_current_a",
    "sinkage_m",
    "slip",
    "wheel_load_kn",
)
"""The per-wheel quantities of a log [rad/s, N m, A, m, -, kN]: each is a column
``<name>`` (one-wheel log) or ``<name>_<position>`` (a wheel of a multi-wheel log)."""


def wheel_column(name: str, position: str | None) -> str:
    """Return the column of a per-wheel quantity for one wheel (``None``: no suffix).

    >>> wheel_column("sinkage_m", "rl"), wheel_column("sinkage_m", None)
    ('sinkage_m_rl', 'sinkage_m')
    """
    return name if position is None else f"{name}_{position}"


def split_wheel_column(column: str) -> tuple[str, str | None] | None:
    """Return ``(quantity, position)`` of a per-wheel column, or None for another column.

    >>> split_wheel_column("wheel_torque_nm_fr"), split_wheel_column("slip")
    (('wheel_torque_nm', 'fr'), ('slip', None))
    >>> split_wheel_column("time_s") is None
    True
    """
    if column in WHEEL_COLUMNS:
        return column, None
    base, sep, position = column.rpartition("_")
    if sep and base in WHEEL_COLUMNS and position in WHEEL_AXLE:
        return base, position
    return None
