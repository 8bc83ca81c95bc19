"""Helpers for the io tests: building ROS 2 messages and writing bags with rosbags."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.LATEST)
T = TYPESTORE.types

# (topic, msgtype, receive_ns, message)
BagMessage = tuple[str, str, int, Any]


def header(stamp_ns: int) -> Any:
    stamp = T["builtin_interfaces/msg/Time"](
        sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
    )
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id="base")


def float64(value: float) -> Any:
    return T["std_msgs/msg/Float64"](data=float(value))


def odometry(stamp_ns: int, speed: float, x: float = 0.0, y: float = 0.0) -> Any:
    """An Odometry with a forward speed and its pose's position at ``(x, y)``."""
    vec = T["geometry_msgs/msg/Vector3"]
    twist = T["geometry_msgs/msg/Twist"](
        linear=vec(x=speed, y=0.0, z=0.0), angular=vec(0.0, 0.0, 0.0)
    )
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    return T["nav_msgs/msg/Odometry"](
        header=header(stamp_ns),
        child_frame_id="base",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def nav_sat_fix(stamp_ns: int, lat: float, lon: float, status: int = 0, types: Any = T) -> Any:
    """A NavSatFix at ``(lat, lon)`` [deg]; ``status`` -1 is the message's STATUS_NO_FIX."""
    return types["sensor_msgs/msg/NavSatFix"](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](
                sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
            ),
            frame_id="gps",
        ),
        status=types["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=lat,
        longitude=lon,
        altitude=300.0,
        position_covariance=np.zeros(9),
        position_covariance_type=0,
    )


def twist_stamped(stamp_ns: int, speed: float) -> Any:
    vec = T["geometry_msgs/msg/Vector3"]
    twist = T["geometry_msgs/msg/Twist"](
        linear=vec(x=speed, y=0.0, z=0.0), angular=vec(0.0, 0.0, 0.0)
    )
    return T["geometry_msgs/msg/TwistStamped"](header=header(stamp_ns), twist=twist)


def joint_state(stamp_ns: int, velocities: dict[str, float]) -> Any:
    return T["sensor_msgs/msg/JointState"](
        header=header(stamp_ns),
        name=list(velocities),
        position=np.zeros(len(velocities)),
        velocity=np.array(list(velocities.values()), dtype=np.float64),
        effort=np.zeros(0),
    )


def joint_state_efforts(
    stamp_ns: int, names: Sequence[str], velocity: Sequence[float], effort: Sequence[float]
) -> Any:
    """A JointState with velocities and efforts (either may be shorter than the names)."""
    return T["sensor_msgs/msg/JointState"](
        header=header(stamp_ns),
        name=list(names),
        position=np.zeros(0),
        velocity=np.asarray(velocity, dtype=np.float64),
        effort=np.asarray(effort, dtype=np.float64),
    )


def range_msg(stamp_ns: int, value: float) -> Any:
    return T["sensor_msgs/msg/Range"](
        header=header(stamp_ns),
        radiation_type=1,
        field_of_view=0.01,
        min_range=0.0,
        max_range=1.0,
        range=value,
        variance=0.0,
    )


def write_bag(path: Path, messages: Sequence[BagMessage], storage: str = "sqlite3") -> Path:
    """Write messages (in the given order) to a new bag directory."""
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    connections: dict[str, Any] = {}
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        for topic, msgtype, receive_ns, msg in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=TYPESTORE)
            writer.write(connections[topic], receive_ns, TYPESTORE.serialize_cdr(msg, msgtype))
    return path


def drive_messages(
    n: int = 20, period_ns: int = 10_000_000, start_ns: int = 1_700_000_000_000_000_000
) -> list[BagMessage]:
    """All four streams at one rate, same stamps: values are exactly recoverable."""
    out: list[BagMessage] = []
    for i in range(n):
        t = start_ns + i * period_ns
        out.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, 0.5 + 0.01 * i)))
        out.append(
            (
                "/joint_states",
                "sensor_msgs/msg/JointState",
                t,
                joint_state(t, {"front_wheel": 9.0, "rear_left_wheel": 1.5 + 0.02 * i}),
            )
        )
        out.append(("/sinkage", "sensor_msgs/msg/Range", t, range_msg(t, 0.01 + 0.001 * i)))
        out.append(("/wheel_load", "std_msgs/msg/Float64", t, float64(2.45 + 0.001 * i)))
    return out


def twist_drive_messages(n: int = 20) -> list[BagMessage]:
    """:func:`drive_messages` with the body speed a TwistStamped (no pose) on ``/odom``."""
    return [
        (topic, "geometry_msgs/msg/TwistStamped", t, twist_stamped(t, msg.twist.twist.linear.x))
        if topic == "/odom"
        else (topic, msgtype, t, msg)
        for topic, msgtype, t, msg in drive_messages(n)
    ]


DRIVE_MAP = {
    "body_speed": "/odom",
    "wheel_speed": "/joint_states:rear_left_wheel",
    "sinkage": "/sinkage",
    "load": "/wheel_load",
}


#: Joint names of the wheels fl, fr, rl, rr in the four-wheel bags.
FOUR_JOINTS = ("J_fl", "J_fr", "J_rl", "J_rr")


def four_wheel_source(n: int = 40) -> dict[str, np.ndarray]:
    """The signals the bag carries, per wheel position (independent of the reader)."""
    rng = np.random.default_rng(11)
    # time as the reader computes it from integer ns stamps: exact
    out = {"time_s": np.arange(n) * 10_000_000 / 1e9, "body_speed_mps": rng.uniform(0.5, 1.5, n)}
    for position in ("fl", "fr", "rl", "rr"):
        out[f"wheel_speed_radps_{position}"] = rng.uniform(1.0, 5.0, n)
        out[f"wheel_torque_nm_{position}"] = rng.normal(100.0, 20.0, n)
    return out


def four_wheel_messages(
    source: dict[str, np.ndarray],
    names: tuple[str, ...] = FOUR_JOINTS,
    *,
    efforts: bool = True,
    start_ns: int = 1_700_000_000_000_000_000,
) -> list[BagMessage]:
    """JointState (four joints, velocity and effort) and Odometry at one rate, same stamps."""
    by_joint = dict(zip(FOUR_JOINTS, ("fl", "fr", "rl", "rr"), strict=True))
    out: list[BagMessage] = []
    for i in range(source["time_s"].size):
        t = start_ns + i * 10_000_000
        velocity = [source[f"wheel_speed_radps_{by_joint[j]}"][i] for j in names]
        effort = [source[f"wheel_torque_nm_{by_joint[j]}"][i] for j in names] if efforts else []
        msg = joint_state_efforts(t, names, velocity, effort)
        out.append(("/joint_states", "sensor_msgs/msg/JointState", t, msg))
        out.append(("/odom", "nav_msgs/msg/Odometry", t, odometry(t, source["body_speed_mps"][i])))
    return out


def imu(
    stamp_ns: int,
    accel_x: float,
    orientation: tuple[float, float, float, float],
    orientation_covariance0: float = 0.0,
) -> Any:
    """A sensor_msgs/Imu with a forward specific force and an orientation (x, y, z, w)."""
    vec = T["geometry_msgs/msg/Vector3"]
    x, y, z, w = orientation
    covariance = np.zeros(9)
    covariance[0] = orientation_covariance0
    return T["sensor_msgs/msg/Imu"](
        header=header(stamp_ns),
        orientation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
        orientation_covariance=covariance,
        angular_velocity=vec(x=0.0, y=0.0, z=0.0),
        angular_velocity_covariance=np.zeros(9),
        linear_acceleration=vec(x=accel_x, y=0.0, z=9.81),
        linear_acceleration_covariance=np.zeros(9),
    )


# -- bags of other ROS 2 releases: the user's drive, written with Humble's or Jazzy's types ----
#: Type stores of the releases whose bags are read (Humble's Range has no ``variance``).
STORES = {"humble": Stores.ROS2_HUMBLE, "jazzy": Stores.ROS2_JAZZY}
USER_JOINTS = ("J_fl", "J_fr", "J_rl", "J_rr")
#: One wheel (front left) of the user's drive, the Range sinkage the timeline.
USER_ONE_WHEEL_MAP = {
    "body_speed": "/odom",
    "wheel_speed": "/joint_states:J_fl",
    "torque": "/joint_states:J_fl",
    "sinkage": "/sinkage",
}
#: Four wheels' encoders and torques, the one laser on the front-left wheel.
USER_FOUR_WHEEL_MAP = {
    "body_speed": "/odom",
    "wheels": "/joint_states:" + ",".join(USER_JOINTS),
    "sinkage": "/sinkage@fl",
}
USER_OFFSET_M = 0.35
#: The user's drive's positions (``positions=True``): the odometry's pose, the GPS.
USER_POSITION_MAP = {"position": "/odom", "gps": "/fix"}
#: The GPS message of the user's drive without a fix (``status = -1``), by its index.
USER_NO_FIX = 12


def user_pose(t_s: float) -> tuple[float, float]:
    """The user's drive's odometry position [m] at ``t_s`` (a gentle left curve)."""
    return 0.9 * t_s + 0.05 * np.sin(t_s), 0.02 * t_s**2


def user_fix(t_s: float) -> tuple[float, float]:
    """The user's drive's GPS latitude and longitude [deg] at ``t_s``."""
    return 36.1 + 1e-5 * t_s + 1e-7 * np.sin(t_s), -97.5 + 2e-5 * t_s


def user_drive_messages(
    store_name: str,
    seconds: float = 6.0,
    start_ns: int = 1_765_000_000_000_000_000,
    *,
    positions: bool = False,
) -> list[BagMessage]:
    """A drive as a robot records it, in one release's message types, in receive order.

    Odometry at 50 Hz; a JointState of four wheels (speed and torque) at 100 Hz,
    stamped 1.3 ms later; a ``sensor_msgs/Range`` sinkage (the distance to the
    ground, ``USER_OFFSET_M - sinkage``) at 20 Hz, 4 ms later; an IMU at 100 Hz
    that no map uses. Each message is received 2 ms after its stamp, the
    sinkage 7 ms (receive times are not the stamps). The signals are smooth
    functions of time with a speed-up and a sinking wheel, different per wheel.
    With ``positions``, the odometry's pose moves (:func:`user_pose`) and a
    ``sensor_msgs/NavSatFix`` ``/fix`` at 5 Hz, stamped 3 ms later and received
    40 ms after its stamp, gives :func:`user_fix`, its message
    :data:`USER_NO_FIX` without a fix.
    """
    store = get_typestore(STORES[store_name])
    types = store.types

    def stamped(ns: int) -> Any:
        time = types["builtin_interfaces/msg/Time"](
            sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000
        )
        return types["std_msgs/msg/Header"](stamp=time, frame_id="base")

    vec = types["geometry_msgs/msg/Vector3"]
    quaternion = types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
    range_fields = types["sensor_msgs/msg/Range"].__dataclass_fields__
    out: list[BagMessage] = []
    for i in range(round(seconds * 100) + 1):
        t = start_ns + i * 10_000_000
        t_s = i / 100
        speed = 1.2 * (1 - np.exp(-t_s / 0.8))
        slip = 0.02 + 0.1 * (1 - np.exp(-t_s / 2.0)) + 0.01 * np.sin(3 * t_s)
        omegas = [speed / (0.35 * (1 - slip - 0.01 * k)) for k in range(4)]
        torques = [
            40.0 + 60.0 * slip / 0.12 + 3.0 * k + 2.0 * np.sin(7 * t_s + k) for k in range(4)
        ]
        js = t + 1_300_000
        msg = types["sensor_msgs/msg/JointState"](
            header=stamped(js),
            name=list(USER_JOINTS),
            position=np.zeros(4),
            velocity=np.asarray(omegas, dtype=np.float64),
            effort=np.asarray(torques, dtype=np.float64),
        )
        out.append(("/joint_states", "sensor_msgs/msg/JointState", js + 2_000_000, msg))
        if i % 2 == 0:
            twist = types["geometry_msgs/msg/Twist"](
                linear=vec(x=speed, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=0.0)
            )
            x, y = user_pose(t_s) if positions else (0.0, 0.0)
            pose = types["geometry_msgs/msg/Pose"](
                position=types["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                orientation=quaternion,
            )
            odom = types["nav_msgs/msg/Odometry"](
                header=stamped(t),
                child_frame_id="base",
                pose=types["geometry_msgs/msg/PoseWithCovariance"](
                    pose=pose, covariance=np.zeros(36)
                ),
                twist=types["geometry_msgs/msg/TwistWithCovariance"](
                    twist=twist, covariance=np.zeros(36)
                ),
            )
            out.append(("/odom", "nav_msgs/msg/Odometry", t + 2_000_000, odom))
        if i % 5 == 0:
            z = t + 4_000_000
            sinkage = 0.004 + 0.02 * (1 - np.exp(-t_s / 1.5)) * (1 + slip)
            fields = {
                "header": stamped(z),
                "radiation_type": 1,
                "field_of_view": 0.01,
                "min_range": 0.0,
                "max_range": 1.0,
                "range": USER_OFFSET_M - sinkage,
            }
            if "variance" in range_fields:
                fields["variance"] = 0.0
            out.append(
                (
                    "/sinkage",
                    "sensor_msgs/msg/Range",
                    z + 7_000_000,
                    types["sensor_msgs/msg/Range"](**fields),
                )
            )
        if positions and i % 20 == 0:
            f = t + 3_000_000
            status = -1 if i // 20 == USER_NO_FIX else 0
            fix = nav_sat_fix(f, *user_fix((f - start_ns) / 1e9), status, types)
            out.append(("/fix", "sensor_msgs/msg/NavSatFix", f + 40_000_000, fix))
        imu = types["sensor_msgs/msg/Imu"](
            header=stamped(t + 500_000),
            orientation=quaternion,
            orientation_covariance=np.zeros(9),
            angular_velocity=vec(x=0.0, y=0.0, z=0.0),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=vec(x=0.0, y=0.0, z=9.81),
            linear_acceleration_covariance=np.zeros(9),
        )
        out.append(("/imu", "sensor_msgs/msg/Imu", t + 2_500_000, imu))
    return sorted(out, key=lambda m: m[2])


def write_store_bag(path: Path, messages: Sequence[BagMessage], store_name: str) -> Path:
    """Write one release's messages to a bag, of the version that release's rosbag2 writes."""
    store = get_typestore(STORES[store_name])
    version = 8 if store_name == "humble" else 9
    connections: dict[str, Any] = {}
    with Writer(path, version=version, storage_plugin=StoragePlugin.SQLITE3) as writer:
        for topic, msgtype, receive_ns, msg in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=store)
            writer.write(connections[topic], receive_ns, store.serialize_cdr(msg, msgtype))
    return path


def write_positions_bag(path: Path, seconds: float = 2.0) -> Path:
    """Write :func:`user_drive_messages` with positions (``/odom``'s pose, ``/fix``) at ``path``."""
    return write_store_bag(path, user_drive_messages("humble", seconds, positions=True), "humble")


def read_bag_messages(path: Path) -> list[tuple[str, int, Any]]:
    """Every message of a bag as (topic, receive_ns, message), in the bag's order."""
    from rosbags.highlevel import AnyReader

    with AnyReader([path], default_typestore=TYPESTORE) as reader:
        return [
            (c.topic, int(receive), reader.deserialize(raw, c.msgtype))
            for c, receive, raw in reader.messages()
        ]
