"""Where a bag's samples were taken: an odometry's pose on the map, a ``NavSatFix``'s fix.

Two inputs of the topic map (:mod:`terratrac.io.bag_topics`) give the position
columns of the log contract (:data:`~terratrac.estimation.layout.POSITION_COLUMNS`),
which ``terratrac estimate`` carries to its output and ``terratrac soil-map``
places the estimates with:

``position`` (``nav_msgs/msg/Odometry``)
    ``pose.pose.position.x`` and ``.y`` of the odometry frame, placed on the
    map by an :class:`OdomOrigin` (``--odom-origin E,N,HEADING_DEG``):
    ``x_m``, ``y_m`` [m], the easting and northing in the map's projected CRS
    (:meth:`OdomOrigin.place`). Without an origin, ``x_m`` and ``y_m`` are the
    odometry frame's own coordinates (the identity: a frame that is already
    the CRS's, such as a UTM-aligned ``map`` frame). With an origin and no
    ``position`` key, the ``body_speed`` topic gives the pose when it is a
    ``nav_msgs/msg/Odometry`` (:func:`place_odometry`); without either, no
    position column comes from odometry. The robot's yaw does not enter: the
    pose's position is the body frame's origin whatever way it faces.
``gps`` (``sensor_msgs/msg/NavSatFix``)
    ``latitude`` and ``longitude`` [deg, WGS 84]: ``lat_deg``, ``lon_deg``.
    A message without a fix (``status.status < 0``, the message's
    ``STATUS_NO_FIX``) gives NaN in both, a flagged sample, counted in
    :attr:`FixCoordinate.no_fix` (the bag reader warns how many).

The heading convention
----------------------
``HEADING_DEG`` is the direction of the odometry frame's x axis as a *math
angle*: degrees counter-clockwise from east (the yaw of REP-103's ENU frames):
0 is east, 90 north, 180 west, -90 (or 270) south. A frame whose x axis points
north (a robot that started facing north, its odometry zeroed there) has
heading 90; its y axis then points west.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from terratrac.config import Interval, Unit, validate
from terratrac.errors import ConfigError, InputError
from terratrac.io.bag_topics import NAV_SAT_FIX_COLUMNS, ODOMETRY, TopicSpec

__all__ = [
    "FixCoordinate",
    "OdomOrigin",
    "OdometryPosition",
    "place_odometry",
]

_FORM = "E,N,HEADING_DEG (easting [m], northing [m], x axis in deg counter-clockwise from east)"


@dataclass(frozen=True, slots=True)
class OdomOrigin:
    """Where the odometry frame sits on the map (``--odom-origin E,N,HEADING_DEG``).

    Attributes
    ----------
    easting_m, northing_m
        The odometry frame's origin in the map's projected CRS [m].
    heading_deg
        Its x axis, counter-clockwise from east [deg] (module docstring): 0
        east, 90 north.
    """

    easting_m: Annotated[float, Interval(None, None), Unit("m")] = 0.0
    northing_m: Annotated[float, Interval(None, None), Unit("m")] = 0.0
    heading_deg: Annotated[float, Interval(None, None), Unit("deg")] = 0.0

    def __post_init__(self) -> None:
        validate(self)

    @classmethod
    def parse(cls, text: str) -> OdomOrigin:
        """Parse ``"E,N,HEADING_DEG"`` (three finite numbers).

        Raises
        ------
        ConfigError
            Keyed ``odom_origin``: not three numbers, or one not finite.

        Examples
        --------
        >>> OdomOrigin.parse("500000, 4100000, 90")
        OdomOrigin(easting_m=500000.0, northing_m=4100000.0, heading_deg=90.0)
        """
        parts = text.split(",")
        try:
            values = [float(part) for part in parts]
        except ValueError:
            values = []
        if len(values) != 3 or not all(math.isfinite(v) for v in values):
            raise ConfigError(f"expects {_FORM}, got '{text}'", key="odom_origin")
        return cls(*values)

    def __str__(self) -> str:
        """``"E,N,HEADING_DEG"``, as :meth:`parse` reads it back exactly."""
        return f"{self.easting_m!r},{self.northing_m!r},{self.heading_deg!r}"

    def place(self, x_m: float, y_m: float) -> tuple[float, float]:
        """Return the easting and northing [m] of a point ``(x, y)`` of the odometry frame.

        ``E = E0 + x cos(h) - y sin(h)``, ``N = N0 + x sin(h) + y cos(h)``
        with ``h`` the heading (counter-clockwise from east).

        Examples
        --------
        The frame's x axis north (heading 90): 3 m ahead and 4 m to the left
        (west) of its origin:

        >>> e, n = OdomOrigin(500000.0, 4100000.0, 90.0).place(3.0, 4.0)
        >>> round(e, 9), round(n, 9)
        (499996.0, 4100003.0)
        """
        h = math.radians(self.heading_deg)
        c, s = math.cos(h), math.sin(h)
        return self.easting_m + (c * x_m - s * y_m), self.northing_m + (s * x_m + c * y_m)


class OdometryPosition:
    """``x_m`` or ``y_m`` of a ``nav_msgs/Odometry``: its pose's position placed on the map.

    Parameters
    ----------
    column
        ``"x_m"`` (the easting) or ``"y_m"`` (the northing).
    origin
        Where the odometry frame sits (None: the frame's own coordinates).
    """

    def __init__(self, column: str, origin: OdomOrigin | None) -> None:
        self.index = 0 if column == "x_m" else 1
        self.origin = OdomOrigin() if origin is None else origin

    def __call__(self, msg: Any) -> float:
        """Return the column's coordinate [m] of the message's pose."""
        position = msg.pose.pose.position
        return self.origin.place(float(position.x), float(position.y))[self.index]


class FixCoordinate:
    """``lat_deg`` or ``lon_deg`` of a ``sensor_msgs/NavSatFix``; NaN without a fix.

    Parameters
    ----------
    column
        ``"lat_deg"`` (its ``latitude``) or ``"lon_deg"`` (its ``longitude``).

    Attributes
    ----------
    messages
        Messages read.
    no_fix
        Of those, the messages without a fix (``status.status < 0``), read as NaN.
    """

    def __init__(self, column: str) -> None:
        self.field = "latitude" if column == NAV_SAT_FIX_COLUMNS[0] else "longitude"
        self.messages = 0
        self.no_fix = 0

    def __call__(self, msg: Any) -> float:
        """Return the coordinate [deg], NaN for a message without a fix."""
        self.messages += 1
        if int(msg.status.status) < 0:
            self.no_fix += 1
            return math.nan
        return float(getattr(msg, self.field))


def place_odometry(
    specs: Mapping[str, TopicSpec],
    msgtypes: Mapping[str, str] | None,
    origin: OdomOrigin | None,
    source: str,
) -> dict[str, TopicSpec]:
    """Return the topic map with the odometry that an origin places on the map.

    Parameters
    ----------
    specs
        A parsed topic map (:func:`~terratrac.io.bag_topics.parse_topic_map`).
    msgtypes
        Topic -> message type; None when the types are not known yet (a live
        node before it has found its topics): only the map is checked.
    origin
        The odometry frame's place on the map (``--odom-origin``), or None.
    source
        The bag or node, for messages.

    Returns
    -------
    dict[str, TopicSpec]
        ``specs`` as given when there is no origin or a ``position`` key; else
        with ``position`` from the ``body_speed`` topic (a ``nav_msgs/Odometry``).

    Raises
    ------
    InputError
        An origin without an odometry to place: no ``position`` key and no
        ``body_speed``, or a ``body_speed`` that is not a ``nav_msgs/Odometry``.
    """
    out = dict(specs)
    if origin is None or "position" in specs:
        return out
    body = specs.get("body_speed")
    msgtype = None if body is None or msgtypes is None else msgtypes.get(body.topic)
    if body is not None and msgtype in (ODOMETRY, None):
        if msgtypes is not None:
            out["position"] = TopicSpec(body.topic)
        return out
    what = (
        "the topic map has no body_speed"
        if body is None
        else f"body_speed '{body.topic}' is {msgtype}"
    )
    raise InputError(
        f"an odometry origin (--odom-origin) places a {ODOMETRY}'s pose on the map, and {what}; "
        "map position=TOPIC (a nav_msgs/Odometry) or leave the origin out",
        source=source,
    )
