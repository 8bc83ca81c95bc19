"""Opening a ROS 2 bag and reading its messages: the stamp of a message, the value of a field.

A bag is opened with rosbags' ``AnyReader`` (:func:`open_bag`, the one way
terratrac opens a bag: every failure is one :class:`~terratrac.errors.InputError`).
Each message is stamped with its ``header.stamp`` when it has a header (and the
stamp is not zero), otherwise with the time the bag received it
(:func:`message_stamp_ns`). :func:`value_extractor` returns, for one log column
of the topic map (:class:`~terratrac.io.bag_topics.Channel`), the function
that reads its value from a message of a supported type (the table of
:mod:`terratrac.io.bag_topics`): the same functions read a bag offline
(:class:`~terratrac.io.bag.BagLogReader`) and live messages
(:class:`~terratrac.ros.align.OnlineAligner`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

from terratrac.errors import InputError
from terratrac.io.bag_positions import FixCoordinate, OdometryPosition, OdomOrigin
from terratrac.io.bag_topics import (
    FLOAT64,
    IMU,
    ODOMETRY,
    RANGE,
    SUPPORTED_TYPES,
    TWIST_STAMPED,
    Channel,
    TopicSpec,
)

__all__ = [
    "JointValue",
    "imu_pitch_deg",
    "message_stamp_ns",
    "open_bag",
    "pitch_up_deg",
    "value_extractor",
]


def open_bag(path: Path) -> Any:
    """Open a bag with rosbags' AnyReader; every failure becomes an InputError.

    Parameters
    ----------
    path
        Bag directory (with ``metadata.yaml``), ``.db3`` or ``.mcap`` file.

    Returns
    -------
    rosbags.highlevel.AnyReader
        The open reader (the caller closes it), with the latest ROS 2 message
        types as its default type store.

    Raises
    ------
    InputError
        No such path, a directory without ``metadata.yaml``, an empty file, or
        whatever keeps rosbags from opening it (its first line).
    """
    src = str(path)
    if not path.exists():
        raise InputError("bag not found (no such file or directory)", source=src)
    if path.is_dir() and not (path / "metadata.yaml").exists():
        raise InputError("is a directory but not a ROS 2 bag (no metadata.yaml)", source=src)
    if path.is_file() and path.stat().st_size == 0:
        raise InputError("file is empty", source=src)
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    reader = AnyReader([path], default_typestore=get_typestore(Stores.LATEST))
    try:
        reader.open()
    except Exception as err:  # rosbags, sqlite3 and yaml raise many types
        text = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise InputError(f"cannot read ROS 2 bag: {text}", source=src) from None
    return reader


def message_stamp_ns(msg: Any, receive_ns: int) -> int:
    """Return a message's stamp [ns]: its ``header.stamp``, else the time it was received.

    Parameters
    ----------
    msg
        A deserialised message.
    receive_ns
        The time [ns] the bag (or the node) received it.

    Returns
    -------
    int
        ``header.stamp`` in ns; ``receive_ns`` for a message without a header
        or with a zero stamp.
    """
    header = getattr(msg, "header", None)
    if header is None:
        return int(receive_ns)
    stamp_ns = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    return stamp_ns if stamp_ns != 0 else int(receive_ns)


class JointValue:
    """``velocity[joint]`` or ``effort[joint]`` of a JointState; NaN where the array is shorter.

    The joint is looked up by name in each message's ``name`` array (again
    only when the names change).

    Parameters
    ----------
    spec
        Topic and joint (no joint: the JointState must carry a single one).
    effort
        Read ``effort`` [N m] instead of ``velocity`` [rad/s].
    source
        The bag or node, for messages.

    Attributes
    ----------
    seen
        Some message carried this joint's value (False: the array was always shorter).
    """

    def __init__(self, spec: TopicSpec, effort: bool, source: str) -> None:
        self.spec = spec
        self.field = "effort" if effort else "velocity"
        self.source = source
        self.seen = False
        self._names: list[str] | None = None
        self._index = 0

    def _find(self, names: list[str]) -> int:
        joint, topic = self.spec.joint, self.spec.topic
        if joint is None:
            if len(names) != 1:
                raise InputError(
                    f"JointState topic '{topic}' has joints {names}; name one as '{topic}:<joint>'",
                    source=self.source,
                )
            return 0
        try:
            return names.index(joint)
        except ValueError:
            raise InputError(
                f"JointState topic '{topic}' has no joint '{joint}'; "
                f"its joints are {', '.join(names) or '(none)'}",
                source=self.source,
            ) from None

    def __call__(self, msg: Any) -> float:
        """Return the joint's value in ``msg`` (NaN where its array is shorter).

        Raises
        ------
        InputError
            The message has no such joint, or several joints and none was named.
        """
        names = list(msg.name)
        if names != self._names:
            self._index = self._find(names)
            self._names = names
        values = getattr(msg, self.field)
        if len(values) > self._index:
            self.seen = True
            return float(values[self._index])
        return float("nan")


def pitch_up_deg(x: float, y: float, z: float, w: float) -> float:
    """Return the pitch, nose up positive, of an orientation quaternion in REP-103's frames [deg].

    With the body frame x forward, y left, z up (REP-103) and the quaternion
    rotating body axes into the world frame (z up), the forward axis points
    ``asin(2 (x z - w y))`` above the horizontal. That is the pitch the
    specific force along the forward axis sees, ``f_x = dV/dt + g sin(pitch)``,
    whatever the yaw and roll; it is minus the ROS (roll-pitch-yaw) pitch,
    since a positive rotation about y tilts the nose down.

    Parameters
    ----------
    x, y, z, w
        The quaternion (any norm > 0; normalised here).

    Returns
    -------
    float
        The pitch [deg], nose up positive; NaN for a zero or non-finite quaternion.

    Examples
    --------
    A rotation of -10 deg about y (the nose up 10 deg):

    >>> half = math.radians(-10.0) / 2
    >>> round(pitch_up_deg(0.0, math.sin(half), 0.0, math.cos(half)), 9)
    10.0
    """
    norm2 = x * x + y * y + z * z + w * w
    if not (math.isfinite(norm2) and norm2 > 0.0):
        return math.nan
    sine = 2.0 * (x * z - w * y) / norm2
    return math.degrees(math.asin(min(max(sine, -1.0), 1.0)))


def imu_pitch_deg(msg: Any) -> float:
    """Return a ``sensor_msgs/Imu``'s pitch, nose up [deg] (NaN where it has no orientation)."""
    if float(msg.orientation_covariance[0]) == -1.0:  # the message's "no orientation estimate"
        return math.nan
    q = msg.orientation
    return pitch_up_deg(float(q.x), float(q.y), float(q.z), float(q.w))


#: The value of a message of each one-value type (the table of :mod:`terratrac.io.bag_topics`).
_FIELDS: dict[str, Callable[[Any], float]] = {
    ODOMETRY: lambda msg: float(msg.twist.twist.linear.x),
    TWIST_STAMPED: lambda msg: float(msg.twist.linear.x),
    RANGE: lambda msg: float(msg.range),
    FLOAT64: lambda msg: float(msg.data),
}
#: The value of a ``sensor_msgs/Imu`` for each of its columns.
_IMU_FIELDS: dict[str, Callable[[Any], float]] = {
    "imu_accel_x_mps2": lambda msg: float(msg.linear_acceleration.x),
    "pitch_deg": imu_pitch_deg,
}


def value_extractor(
    channel: Channel, msgtype: str, source: str, odom_origin: OdomOrigin | None = None
) -> Callable[[Any], float]:
    """Return a function message -> value for one output column.

    Parameters
    ----------
    channel
        The column, its map key and topic (and joint).
    msgtype
        The topic's message type (``sensor_msgs/msg/Range``).
    source
        The bag or node, for messages.
    odom_origin
        Where the odometry frame sits on the map, for the ``position`` key's
        ``x_m``, ``y_m`` (None: the frame's own coordinates).

    Returns
    -------
    callable
        Message -> float: the field of the type (the table of
        :mod:`terratrac.io.bag_topics`; an Imu's by the channel's column); a
        :class:`JointValue` for a JointState; for ``position`` an
        :class:`~terratrac.io.bag_positions.OdometryPosition`, for ``gps`` a
        :class:`~terratrac.io.bag_positions.FixCoordinate`.

    Raises
    ------
    InputError
        ``msgtype`` is not supported for the channel's key.
    """
    supported = SUPPORTED_TYPES[channel.key]
    if msgtype not in supported:
        raise InputError(
            f"topic '{channel.spec.topic}' has type {msgtype}, not supported for "
            f"{channel.key} (supported: {', '.join(supported)})",
            source=source,
        )
    if channel.key == "position":
        return OdometryPosition(channel.column, odom_origin)
    if channel.key == "gps":
        return FixCoordinate(channel.column)
    if msgtype == IMU:
        return _IMU_FIELDS[channel.column]
    field = _FIELDS.get(msgtype)
    return JointValue(channel.spec, channel.effort, source) if field is None else field
