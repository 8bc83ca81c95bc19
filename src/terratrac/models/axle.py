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
