"""Replay a ROS 2 bag's mapped topics into a live graph (``terratrac replay``).

The bag is read with rosbags (:mod:`terratrac.io.bag_messages` opens it,
:mod:`terratrac.io.bag_topics` parses the topic map) and each message of a
mapped topic is published with rclpy, with its original header, so that
``terratrac node`` (or any subscriber) can be tried without a robot and without
a ROS installation.

Pace
----
``rate > 0`` publishes each message when ``(receive_ns - first_receive_ns) /
rate`` nanoseconds have passed since the first (:func:`planned_send_s`; the
bag's receive times: the recorded pace; ``rate=2`` twice as fast). ``rate = 0``
publishes as fast as possible.

No sample lost
--------------
Every publisher uses :func:`~terratrac.ros.graph.replay_qos` (reliable,
keep all): a sample stays in the writer until every matched reader has
acknowledged it, and a reader with the same profile never drops an unread
sample for a newer one. The replay ends only once every message is
acknowledged by every matched reader (measured: the 4,804 messages of the
example bag in 0.4 s at ``--rate 0``, every one delivered; a writer
acknowledged in windows was ~70x slower, as Fast DDS's readers acknowledge on
its periodic heartbeat). A reader must exist before the replay starts to get every
message (the profile is volatile): ``wait_for_subscribers`` waits until every
mapped topic has that many matched readers, by default one at ``rate = 0``
(:func:`subscribers_to_wait_for`: a replay as fast as possible is over before a
reader started with it, such as ``terratrac node``, has matched). ``terratrac
node`` subscribes reliably to topics whose publishers are all reliable, so
it gets every message of a replay without flags.

Message types
-------------
The supported inputs of a topic map (:data:`terratrac.io.bag_topics.SUPPORTED_TYPES`):
``nav_msgs/Odometry``, ``geometry_msgs/TwistStamped``,
``sensor_msgs/JointState``, ``sensor_msgs/Range``, ``sensor_msgs/Imu`` and
``std_msgs/Float64``.
Each is converted field by field from the rosbags object to the rclpy class,
so a bag recorded with another release's definitions republishes into the
installed (Kilted) types: a Humble ``sensor_msgs/Range`` has no ``variance``,
which is then 0.0 ("unknown" in Kilted's definition).
"""

from __future__ import annotations

import time
from array import array
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from terratrac.errors import InputError
from terratrac.io.bag_inspect import inspect_bag
from terratrac.io.bag_topics import SUPPORTED_TYPES, load_topic_map, parse_topic_map
from terratrac.results import Result
from terratrac.ros.graph import (
    RosSession,
    message_class,
    replay_qos,
    ros_session,
    stamp_ns,
    time_msg,
)

if TYPE_CHECKING:  # pragma: no cover - typing only
    from rclpy.publisher import Publisher

__all__ = [
    "NODE_NAME",
    "REPLAYED_TYPES",
    "WAIT_NOTICE_S",
    "ReplayResult",
    "planned_send_s",
    "replay_bag",
    "subscribers_to_wait_for",
]

NODE_NAME = "terratrac_replay"
"""Name of the replay's node."""

WAIT_NOTICE_S = 3.0
"""Wait [s] for readers after which ``on_waiting`` is told (DDS discovery takes 0.2-3 s)."""

_ACK_POLL_S = 0.05  # one wait_for_all_acked call: the signals are checked this often

Converter = Callable[[Any], Any]


# -- conversion: rosbags message -> rclpy message, field by field ---------------
def _floats(values: Any) -> array[float]:
    """Return a float64 sequence field (rclpy takes ``array('d')`` without a per-element check)."""
    return array("d", np.asarray(values, dtype=np.float64).tobytes())


def _header(src: Any) -> Any:
    header = message_class("std_msgs/msg/Header")()
    header.stamp = time_msg(stamp_ns(src.stamp))
    header.frame_id = str(src.frame_id)
    return header


def _vector3(src: Any) -> Any:
    return message_class("geometry_msgs/msg/Vector3")(
        x=float(src.x), y=float(src.y), z=float(src.z)
    )


def _quaternion(src: Any) -> Any:
    return message_class("geometry_msgs/msg/Quaternion")(
        x=float(src.x), y=float(src.y), z=float(src.z), w=float(src.w)
    )


def _twist(src: Any) -> Any:
    return message_class("geometry_msgs/msg/Twist")(
        linear=_vector3(src.linear), angular=_vector3(src.angular)
    )


def _odometry(src: Any) -> Any:
    pose = message_class("geometry_msgs/msg/Pose")(
        position=message_class("geometry_msgs/msg/Point")(
            x=float(src.pose.pose.position.x),
            y=float(src.pose.pose.position.y),
            z=float(src.pose.pose.position.z),
        ),
        orientation=_quaternion(src.pose.pose.orientation),
    )
    covariance = np.asarray(src.pose.covariance, dtype=np.float64)
    twist_covariance = np.asarray(src.twist.covariance, dtype=np.float64)
    return message_class("nav_msgs/msg/Odometry")(
        header=_header(src.header),
        child_frame_id=str(src.child_frame_id),
        pose=message_class("geometry_msgs/msg/PoseWithCovariance")(
            pose=pose, covariance=covariance
        ),
        twist=message_class("geometry_msgs/msg/TwistWithCovariance")(
            twist=_twist(src.twist.twist), covariance=twist_covariance
        ),
    )


def _twist_stamped(src: Any) -> Any:
    return message_class("geometry_msgs/msg/TwistStamped")(
        header=_header(src.header), twist=_twist(src.twist)
    )


def _joint_state(src: Any) -> Any:
    return message_class("sensor_msgs/msg/JointState")(
        header=_header(src.header),
        name=[str(name) for name in src.name],
        position=_floats(src.position),
        velocity=_floats(src.velocity),
        effort=_floats(src.effort),
    )


def _range(src: Any) -> Any:
    return message_class("sensor_msgs/msg/Range")(
        header=_header(src.header),
        radiation_type=int(src.radiation_type),
        field_of_view=float(src.field_of_view),
        min_range=float(src.min_range),
        max_range=float(src.max_range),
        range=float(src.range),
        # Humble's Range has no variance; 0.0 is Kilted's "variance unknown"
        variance=float(getattr(src, "variance", 0.0)),
    )


def _imu(src: Any) -> Any:
    return message_class("sensor_msgs/msg/Imu")(
        header=_header(src.header),
        orientation=_quaternion(src.orientation),
        orientation_covariance=_floats(src.orientation_covariance),
        angular_velocity=_vector3(src.angular_velocity),
        angular_velocity_covariance=_floats(src.angular_velocity_covariance),
        linear_acceleration=_vector3(src.linear_acceleration),
        linear_acceleration_covariance=_floats(src.linear_acceleration_covariance),
    )


def _nav_sat_fix(src: Any) -> Any:
    status = message_class("sensor_msgs/msg/NavSatStatus")(
        status=int(src.status.status), service=int(src.status.service)
    )
    return message_class("sensor_msgs/msg/NavSatFix")(
        header=_header(src.header),
        status=status,
        latitude=float(src.latitude),
        longitude=float(src.longitude),
        altitude=float(src.altitude),
        position_covariance=_floats(src.position_covariance),
        position_covariance_type=int(src.position_covariance_type),
    )


def _float64(src: Any) -> Any:
    return message_class("std_msgs/msg/Float64")(data=float(src.data))


REPLAYED_TYPES: dict[str, Converter] = {
    "nav_msgs/msg/Odometry": _odometry,
    "geometry_msgs/msg/TwistStamped": _twist_stamped,
    "sensor_msgs/msg/JointState": _joint_state,
    "sensor_msgs/msg/Range": _range,
    "sensor_msgs/msg/Imu": _imu,
    "sensor_msgs/msg/NavSatFix": _nav_sat_fix,
    "std_msgs/msg/Float64": _float64,
}
"""Message type -> its conversion from a rosbags object to the rclpy message."""


# -- the replay -------------------------------------------------------------------
@dataclass(frozen=True)
class ReplayResult(Result):
    """What a replay published.

    Attributes
    ----------
    bag
        The bag path.
    rate
        Pace factor (0: as fast as possible).
    topic_map
        The map used, ``{input: "topic[:joint]"}``.
    messages
        Messages published per topic.
    published
        Messages published in all.
    duration_s
        Wall time [s] from the first publication to the last acknowledgement (the
        replay returns only once every matched reader has acknowledged every message).
    bag_duration_s
        Receive time [s] from the first to the last replayed message.
    subscribers
        Fewest matched readers of any replayed topic when publishing started.
    """

    bag: str
    rate: float
    topic_map: dict[str, str]
    messages: dict[str, int]
    published: int
    duration_s: float
    bag_duration_s: float
    subscribers: int


def _mapped_topics(
    reader: Any, mapping: Mapping[str, str], source: str, bag: str
) -> dict[str, str]:
    """Return ``{topic: msgtype}`` of the map's topics, checked against the bag."""
    specs = parse_topic_map(mapping, source)
    bag_topics = reader.topics
    topics: dict[str, str] = {}
    for key, spec in specs.items():
        info = bag_topics.get(spec.topic)
        if info is None:
            listed = ", ".join(f"{name} [{i.msgtype}]" for name, i in bag_topics.items())
            raise InputError(
                f"bag has no topic '{spec.topic}' (mapped to {key}); its topics are: "
                f"{listed or '(none)'}",
                source=bag,
            )
        msgtype = str(info.msgtype)
        if msgtype not in SUPPORTED_TYPES[key]:
            raise InputError(
                f"topic '{spec.topic}' has type {msgtype}, not supported for {key} "
                f"(supported: {', '.join(SUPPORTED_TYPES[key])})",
                source=bag,
            )
        topics[spec.topic] = msgtype
    return topics


def planned_send_s(receive_ns: int, first_ns: int, rate: float) -> float:
    """When a message is due [s after the first one]: the bag's pace over ``rate``.

    Parameters
    ----------
    receive_ns
        The message's receive time in the bag [ns].
    first_ns
        The first replayed message's receive time [ns].
    rate
        Pace factor, > 0 (1: the recorded pace; 2: twice as fast).

    Returns
    -------
    float
        ``(receive_ns - first_ns) / 1e9 / rate`` [s].
    """
    return (receive_ns - first_ns) / 1e9 / rate


def subscribers_to_wait_for(rate: float, wait_for_subscribers: int | None) -> int:
    """How many matched readers of every topic a replay waits for before publishing.

    Parameters
    ----------
    rate
        The replay's pace factor (0: as fast as possible).
    wait_for_subscribers
        The number asked for, or None for the default: one at ``rate = 0`` (a
        replay as fast as possible is over before a reader that starts with it
        has matched: without a reader nothing would arrive), none at a pace.

    Returns
    -------
    int
        The number of readers.

    Examples
    --------
    >>> subscribers_to_wait_for(0.0, None), subscribers_to_wait_for(1.0, None)
    (1, 0)
    >>> subscribers_to_wait_for(0.0, 3)
    3
    """
    if wait_for_subscribers is not None:
        return wait_for_subscribers
    return 1 if rate == 0 else 0


def _wait_acked(session: RosSession, publishers: Mapping[str, Publisher[Any]]) -> None:
    """Wait until every message of every publisher is acknowledged (signals checked)."""
    from rclpy.duration import Duration

    poll = Duration(nanoseconds=int(_ACK_POLL_S * 1e9))
    for publisher in publishers.values():
        while not publisher.wait_for_all_acked(poll):
            session.check()
    session.check()


def replay_bag(
    path: str | Path,
    topics: Mapping[str, str] | str | Path | None = None,
    *,
    rate: float = 1.0,
    wait_for_subscribers: int | None = None,
    ros_args: list[str] | None = None,
    on_waiting: Callable[[list[str]], None] | None = None,
) -> ReplayResult:
    """Publish a bag's mapped topics into the ROS 2 graph, with their stamps and pace.

    Parameters
    ----------
    path
        Bag directory, ``.db3`` or ``.mcap`` file.
    topics
        Topic map ``{input: "topic[:joint]"}`` (:func:`terratrac.io.bag_topics.parse_topic_map`),
        or a TOML file with a ``[map]`` table; None: the bag's suggested map
        (:func:`terratrac.io.bag_inspect.inspect_bag`). Only the map's topics are published.
    rate
        Pace factor: 1.0 the recorded pace, 2.0 twice as fast, 0 as fast as possible.
    wait_for_subscribers
        Wait until every replayed topic has this many matched readers before
        the first message (0: start at once; a reader that joins later misses
        what was published before); None: :func:`subscribers_to_wait_for` (one
        at ``rate=0``, none at a pace).
    ros_args
        rclpy arguments (``["--ros-args", "-r", "__ns:=/robot"]``).
    on_waiting
        Called once, with the topics still short of readers, when the wait for
        readers lasts longer than :data:`WAIT_NOTICE_S` (a reader of another
        type or QoS never matches: the user should know what is awaited).

    Returns
    -------
    ReplayResult
        Counts and durations.

    Raises
    ------
    InputError
        Missing or unreadable bag, a bad map, a mapped topic missing from the
        bag or of an unsupported type, a negative rate.
    terratrac.ros.graph.RosUnavailableError
        If the ``ros`` extra is not installed.
    terratrac.ros.graph.Interrupted
        On SIGINT or SIGTERM (also while waiting for readers or acknowledgements).
    """
    from terratrac.io.bag_messages import open_bag  # the one way to open a bag

    bag = Path(path)
    if not (rate >= 0 and np.isfinite(rate)):
        raise InputError(f"rate must be a finite number >= 0, got {rate}")
    if isinstance(topics, str | Path):
        source = str(topics)
        mapping: Mapping[str, str] = load_topic_map(topics)
    elif topics is None:
        source = str(bag)
        mapping = inspect_bag(bag).suggested_mapping
    else:
        source, mapping = "topic map", topics
    wanted = subscribers_to_wait_for(rate, wait_for_subscribers)
    reader = open_bag(bag)  # bad input is refused before ROS starts
    try:
        replayed = _mapped_topics(reader, mapping, source, str(bag))
        with ros_session(ros_args) as session:
            node = session.node(NODE_NAME)
            publishers: dict[str, Publisher[Any]] = {
                topic: node.create_publisher(message_class(msgtype), topic, replay_qos())
                for topic, msgtype in replayed.items()
            }

            def short() -> list[str]:
                return [
                    topic for topic, p in publishers.items() if p.get_subscription_count() < wanted
                ]

            if not session.spin_until(lambda: not short(), timeout_s=WAIT_NOTICE_S):
                if on_waiting is not None:
                    on_waiting(short())
                session.spin_until(lambda: not short())
            subscribers = min((p.get_subscription_count() for p in publishers.values()), default=0)
            counts = dict.fromkeys(replayed, 0)
            connections = [c for c in reader.connections if c.topic in replayed]
            first_ns: int | None = None
            last_ns = 0
            start = time.monotonic()
            for connection, receive_ns, raw in reader.messages(connections=connections):
                session.check()
                if first_ns is None:
                    first_ns, start = int(receive_ns), time.monotonic()
                last_ns = int(receive_ns)
                msgtype = replayed[connection.topic]
                message = REPLAYED_TYPES[msgtype](reader.deserialize(raw, connection.msgtype))
                if rate > 0:
                    due = start + planned_send_s(last_ns, first_ns, rate)
                    wait = due - time.monotonic()
                    if wait > 0:
                        session.sleep(wait)
                publishers[connection.topic].publish(message)
                counts[connection.topic] += 1
            _wait_acked(session, publishers)
            duration_s = time.monotonic() - start
    finally:
        reader.close()
    return ReplayResult(
        bag=str(bag),
        rate=float(rate),
        topic_map=dict(mapping),
        messages=counts,
        published=sum(counts.values()),
        duration_s=duration_s,
        bag_duration_s=0.0 if first_ns is None else (last_ns - first_ns) / 1e9,
        subscribers=subscribers,
    )
