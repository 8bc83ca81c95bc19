"""The topic map of a ROS 2 bag: which topic (and joint) feeds which input of the estimator.

A *topic map* says which topic feeds which input of the estimator::

    {"body_speed": "/odom", "wheel_speed": "/joint_states:rear_left_wheel",
     "sinkage": "/sinkage", "load": "/wheel_load"}

or, in a TOML file, ``[map]`` with the same keys (:func:`load_topic_map`); on
the command line ``--map key=/topic[:joint]``. ``wheel_speed`` takes
``topic:joint``; the joint may be left out when the JointState carries a single
joint. :func:`parse_topic_map` checks a map (:class:`TopicMap` names the key
that breaks a rule) and :func:`map_channels` expands it into the log columns
it gives, the columns that :class:`~terratrac.io.bag.BagLogReader` reads and
:class:`~terratrac.ros.align.OnlineAligner` aligns live.

Four wheels
-----------
The keys above describe one wheel (the unsuffixed columns of a one-wheel
log). For several wheels, one JointState topic gives every wheel's speed and
torque::

    {"body_speed": "/odom", "wheels": "/joint_states:J_fl,J_fr,J_rl,J_rr"}

with the joint names of the wheels fl, fr, rl, rr in that order (fewer names:
the first positions; or ``fl=J1,rr=J2``, see :func:`wheel_joints`):
``velocity[i]`` becomes ``wheel_speed_radps_<pos>`` and ``effort[i]``
``wheel_torque_nm_<pos>`` (a JointState without efforts gives no torque
column, with a warning; a message whose effort array is shorter gives NaN).
Each wheel also has its own keys ``wheel_speed_<pos>``, ``torque_<pos>``,
``current_<pos>``, ``sinkage_<pos>``, ``load_<pos>`` and ``slip_<pos>``; one
of them replaces what ``wheels`` gives for that wheel. On the command line
``--map wheels=/joint_states:J_fl,J_fr,J_rl,J_rr``; in TOML ``[map] wheels =
"..."``. A one-wheel input of one wheel of several is ``input=TOPIC@WHEEL``
(``sinkage=/laser@fl`` is ``sinkage_fl=/laser``: :func:`place_on_wheels`). A
map is one-wheel or per-wheel, never both, and every wheel needs a
route to the soil (sinkage, torque or current) and a slip (slip, or its wheel
speed with ``body_speed``), the rule of the log contract
(:mod:`terratrac.io._common`); :class:`TopicMap` names the key that breaks it.

Supported message types (see :data:`SUPPORTED_TYPES`; ``_<pos>`` keys as the
unsuffixed ones):

============  ======================================  ==========================
input         message type                            field
============  ======================================  ==========================
body_speed    nav_msgs/msg/Odometry                   twist.twist.linear.x [m/s]
body_speed    geometry_msgs/msg/TwistStamped          twist.linear.x [m/s]
wheel_speed   sensor_msgs/msg/JointState              velocity[joint] [rad/s]
torque        sensor_msgs/msg/JointState              effort[joint] [N m]
torque        std_msgs/msg/Float64                    data [N m]
current       std_msgs/msg/Float64                    data [A]
sinkage       sensor_msgs/msg/Range                   range [m], float32
sinkage       std_msgs/msg/Float64                    data [m]
load          std_msgs/msg/Float64                    data [kN]
slip          std_msgs/msg/Float64                    data [-]
wheels        sensor_msgs/msg/JointState              velocity[i], effort[i]
imu           sensor_msgs/msg/Imu                     linear_acceleration.x
                                                      [m/s^2], orientation
position      nav_msgs/msg/Odometry                   pose.pose.position.x, .y
                                                      [m]
gps           sensor_msgs/msg/NavSatFix               latitude, longitude [deg]
============  ======================================  ==========================

The body's inertial measurement unit
------------------------------------
``imu`` (one ``sensor_msgs/Imu`` topic, shared by every wheel like
``body_speed``) gives two columns: ``imu_accel_x_mps2``, its
``linear_acceleration.x`` as sent (the specific force along the robot's
forward axis, ``dV/dt + g sin(pitch)``: ``+g sin(pitch)`` standing nose up on
a slope), and ``pitch_deg``, the pitch **nose up positive** from its
``orientation`` quaternion (:func:`~terratrac.io.bag_messages.pitch_up_deg`).
In REP-103's body frame (x forward, y left, z up) a positive rotation about y
tilts the nose *down*, so ``pitch_deg`` is minus the ROS pitch of the
quaternion's roll-pitch-yaw: the elevation of the forward axis above the
horizontal, ``asin(2 (x z - w y))``, whatever the yaw and roll. An
orientation the IMU does not estimate (``orientation_covariance[0] = -1``, as
the message definition says) or a zero quaternion gives NaN pitch.

Positions
---------
``position`` (a ``nav_msgs/Odometry``, placed on the map by an odometry
origin, ``--odom-origin E,N,HEADING_DEG``) gives ``x_m`` and ``y_m``
(:data:`ODOMETRY_POSITION_COLUMNS`), ``gps`` (a ``sensor_msgs/NavSatFix``)
``lat_deg`` and ``lon_deg`` (:data:`NAV_SAT_FIX_COLUMNS`, NaN without a fix):
:mod:`terratrac.io.bag_positions`. Both are shared by every wheel, like
``body_speed``; neither is needed by the estimator.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, cast

from terratrac.config import Pattern, did_you_mean, parse, validate
from terratrac.errors import ConfigError
from terratrac.models.axle import WHEEL_POSITIONS, wheel_column
from terratrac.presets import read_toml

__all__ = [
    "COLUMN_ORDER",
    "FLOAT64",
    "IMU",
    "IMU_COLUMNS",
    "INPUT_COLUMNS",
    "JOINT_STATE",
    "NAV_SAT_FIX",
    "NAV_SAT_FIX_COLUMNS",
    "ODOMETRY",
    "ODOMETRY_POSITION_COLUMNS",
    "RANGE",
    "SUPPORTED_TYPES",
    "TIMELINE_ORDER",
    "TOPIC_COLUMNS",
    "TWIST_STAMPED",
    "Channel",
    "TopicMap",
    "TopicSpec",
    "load_topic_map",
    "map_channels",
    "parse_topic_map",
    "place_on_wheels",
    "split_wheel_input",
    "wheel_joints",
]

#: The message types a topic map accepts (:data:`SUPPORTED_TYPES`).
ODOMETRY = "nav_msgs/msg/Odometry"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
JOINT_STATE = "sensor_msgs/msg/JointState"
RANGE = "sensor_msgs/msg/Range"
FLOAT64 = "std_msgs/msg/Float64"
IMU = "sensor_msgs/msg/Imu"
NAV_SAT_FIX = "sensor_msgs/msg/NavSatFix"

#: Message types of each per-wheel input (``wheel_speed``, or ``wheel_speed_fl``, ...).
_WHEEL_INPUT_TYPES: dict[str, tuple[str, ...]] = {
    "wheel_speed": (JOINT_STATE,),
    "torque": (JOINT_STATE, FLOAT64),
    "current": (FLOAT64,),
    "sinkage": (RANGE, FLOAT64),
    "load": (FLOAT64,),
    "slip": (FLOAT64,),
}
#: The log quantity of each per-wheel input (:data:`~terratrac.models.axle.WHEEL_COLUMNS`).
_WHEEL_INPUT_QUANTITY: dict[str, str] = {
    "wheel_speed": "wheel_speed_radps",
    "torque": "wheel_torque_nm",
    "current": "motor_current_a",
    "sinkage": "sinkage_m",
    "load": "wheel_load_kn",
    "slip": "slip",
}

#: Message types accepted for each input of the topic map.
SUPPORTED_TYPES: dict[str, tuple[str, ...]] = {
    "body_speed": (ODOMETRY, TWIST_STAMPED),
    "wheel_speed": (JOINT_STATE,),
    "sinkage": (RANGE, FLOAT64),
    "load": (FLOAT64,),
    "slip": (FLOAT64,),
    "torque": (JOINT_STATE, FLOAT64),
    "current": (FLOAT64,),
    "wheels": (JOINT_STATE,),
    "imu": (IMU,),
    "position": (ODOMETRY,),
    "gps": (NAV_SAT_FIX,),
    **{
        f"{name}_{position}": types
        for position in WHEEL_POSITIONS
        for name, types in _WHEEL_INPUT_TYPES.items()
    },
}

#: The log columns of the ``imu`` input: the forward specific force, the pitch nose up.
IMU_COLUMNS: tuple[str, ...] = ("imu_accel_x_mps2", "pitch_deg")
#: The log columns of the ``position`` input: the odometry's easting and northing [m].
ODOMETRY_POSITION_COLUMNS: tuple[str, ...] = ("x_m", "y_m")
#: The log columns of the ``gps`` input: the fix's latitude and longitude [deg].
NAV_SAT_FIX_COLUMNS: tuple[str, ...] = ("lat_deg", "lon_deg")
#: The log columns of each body input that gives several (``wheels`` gives each wheel's).
TOPIC_COLUMNS: dict[str, tuple[str, ...]] = {
    "imu": IMU_COLUMNS,
    "position": ODOMETRY_POSITION_COLUMNS,
    "gps": NAV_SAT_FIX_COLUMNS,
}

#: Log column produced by each input (all but ``wheels`` and those of :data:`TOPIC_COLUMNS`).
INPUT_COLUMNS: dict[str, str] = {
    "body_speed": "body_speed_mps",
    **_WHEEL_INPUT_QUANTITY,
    **{
        f"{name}_{position}": wheel_column(quantity, position)
        for position in WHEEL_POSITIONS
        for name, quantity in _WHEEL_INPUT_QUANTITY.items()
    },
}


def split_wheel_input(name: str) -> tuple[str, str | None]:
    """Return ``(input, position)`` of a per-wheel input name (``("sinkage", "fl")``).

    Examples
    --------
    >>> split_wheel_input("sinkage_fl"), split_wheel_input("body_speed")
    (('sinkage', 'fl'), ('body_speed', None))
    """
    base, sep, position = name.rpartition("_")
    if sep and base in _WHEEL_INPUT_TYPES and position in WHEEL_POSITIONS:
        return base, position
    return name, None


@dataclass(frozen=True)
class TopicSpec:
    """One entry of a topic map: a topic and, for JointState, a joint name.

    For the ``wheels`` input the joint part lists the wheels' joints
    (:func:`wheel_joints`).
    """

    topic: str
    joint: str | None = None

    @classmethod
    def parse(cls, text: str) -> TopicSpec:
        """Parse ``"topic"`` or ``"topic:joint"``."""
        topic, sep, joint = text.strip().partition(":")
        return cls(topic.strip(), joint.strip() if sep and joint.strip() else None)

    def __str__(self) -> str:
        return f"{self.topic}:{self.joint}" if self.joint else self.topic


_WHEELS_EXAMPLE = (
    "'/joint_states:fl_joint,fr_joint,rl_joint,rr_joint' or '/joint_states:fl=J1,rr=J2'"
)


def wheel_joints(joints: str | None) -> dict[str, str]:
    """Parse the joint part of a ``wheels`` entry into ``{position: joint}``.

    Parameters
    ----------
    joints
        ``"J_fl,J_fr,J_rl,J_rr"``: joint names of the wheels fl, fr, rl, rr in
        that order (fewer names: the first positions), or ``"fl=J1,rr=J2"``:
        named positions.

    Returns
    -------
    dict[str, str]
        Position -> joint name, in the order of
        :data:`~terratrac.models.axle.WHEEL_POSITIONS`.

    Raises
    ------
    ConfigError
        Keyed ``wheels``: no joint names, an empty name, more than four names,
        an unknown or repeated position, a repeated joint, or both forms mixed.

    Examples
    --------
    >>> wheel_joints("a,b,c")
    {'fl': 'a', 'fr': 'b', 'rl': 'c'}
    >>> wheel_joints("rr=right_rear, fl=left_front")
    {'fl': 'left_front', 'rr': 'right_rear'}
    """
    if not joints:
        raise ConfigError(
            f"needs the wheels' joint names, e.g. {_WHEELS_EXAMPLE} (fl, fr, rl, rr in that order)",
            key="wheels",
        )
    items = [item.strip() for item in joints.split(",")]
    named = ["=" in item for item in items]
    if any(named) and not all(named):
        raise ConfigError(
            f"give every joint as position=joint or none (got '{joints}'), e.g. {_WHEELS_EXAMPLE}",
            key="wheels",
        )
    if not any(named):
        if len(items) > len(WHEEL_POSITIONS):
            raise ConfigError(
                f"has {len(items)} joints; a robot has at most four wheels (fl, fr, rl, rr)",
                key="wheels",
            )
        pairs = list(zip(WHEEL_POSITIONS, items, strict=False))
    else:
        pairs = []
        for item in items:
            position, _, joint = item.partition("=")
            position = position.strip()
            if position not in WHEEL_POSITIONS:
                hint = did_you_mean(position, WHEEL_POSITIONS)
                raise ConfigError(
                    f"unknown wheel position '{position}'{hint}; positions are fl, fr, rl, rr",
                    key="wheels",
                )
            if any(position == p for p, _ in pairs):
                raise ConfigError(f"gives wheel {position} twice", key="wheels")
            pairs.append((position, joint.strip()))
    if any(not joint for _, joint in pairs):
        raise ConfigError(f"has an empty joint name in '{joints}'", key="wheels")
    names = [joint for _, joint in pairs]
    if len(set(names)) < len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise ConfigError(f"names joint '{twice}' for two wheels", key="wheels")
    by_position = dict(pairs)
    return {p: by_position[p] for p in WHEEL_POSITIONS if p in by_position}


_TOPIC = Pattern(r"\s*/", "a topic name starting with '/'")
_NEEDS = "each wheel needs sinkage, torque or current, and slip or wheel_speed with body_speed"


@dataclass(frozen=True, slots=True)
class TopicMap:
    """The ``[map]`` table of a topic map: which topic feeds which estimator input.

    Each value is ``"topic"`` or, for a JointState, ``"topic:joint"``. The
    fields are the keys of :data:`SUPPORTED_TYPES`. A map describes one wheel
    (the unsuffixed keys ``wheel_speed``, ``torque``, ``current``, ``sinkage``,
    ``load``, ``slip``) or any of the four wheels (``wheels`` and the keys
    ending in ``_fl``, ``_fr``, ``_rl``, ``_rr``), not both; each wheel needs
    a route to the soil (``sinkage``, ``torque`` or ``current``) and a slip
    (``slip``, or ``wheel_speed`` with ``body_speed``), as the log contract of
    :mod:`terratrac.io._common` asks.

    Attributes
    ----------
    body_speed
        Odometry or TwistStamped topic of the body speed [m/s], shared by every wheel.
    wheel_speed
        JointState topic (and joint) of the wheel speed [rad/s].
    sinkage
        Range or Float64 topic of the sinkage [m].
    load
        Float64 topic of the wheel load [kN].
    slip
        Float64 topic of a measured slip [-].
    torque
        JointState topic and joint (its effort) or Float64 topic of the wheel torque [N m].
    current
        Float64 topic of the motor current [A].
    wheels
        One JointState topic for several wheels: ``"topic:J_fl,J_fr,J_rl,J_rr"``
        (:func:`wheel_joints`); velocity -> ``wheel_speed_radps_<pos>``, effort
        -> ``wheel_torque_nm_<pos>``.
    imu
        Imu topic of the body: ``linear_acceleration.x`` -> ``imu_accel_x_mps2``
        [m/s^2], the orientation's pitch (nose up) -> ``pitch_deg`` [deg].
    position
        Odometry topic of the body's pose: ``pose.pose.position`` -> ``x_m``,
        ``y_m`` [m], placed on the map by an odometry origin
        (:class:`~terratrac.io.bag_positions.OdomOrigin`).
    gps
        NavSatFix topic: ``latitude``, ``longitude`` -> ``lat_deg``, ``lon_deg``
        [deg], NaN without a fix.
    wheel_speed_fl, torque_fl, current_fl, sinkage_fl, load_fl, slip_fl, ...
        The inputs above for one wheel (``_fl``, ``_fr``, ``_rl``, ``_rr``); a
        per-wheel key replaces what ``wheels`` gives for that wheel.
    """

    body_speed: Annotated[str | None, _TOPIC] = None
    wheel_speed: Annotated[str | None, _TOPIC] = None
    sinkage: Annotated[str | None, _TOPIC] = None
    load: Annotated[str | None, _TOPIC] = None
    slip: Annotated[str | None, _TOPIC] = None
    torque: Annotated[str | None, _TOPIC] = None
    current: Annotated[str | None, _TOPIC] = None
    wheels: Annotated[str | None, _TOPIC] = None
    imu: Annotated[str | None, _TOPIC] = None
    position: Annotated[str | None, _TOPIC] = None
    gps: Annotated[str | None, _TOPIC] = None
    wheel_speed_fl: Annotated[str | None, _TOPIC] = None
    torque_fl: Annotated[str | None, _TOPIC] = None
    current_fl: Annotated[str | None, _TOPIC] = None
    sinkage_fl: Annotated[str | None, _TOPIC] = None
    load_fl: Annotated[str | None, _TOPIC] = None
    slip_fl: Annotated[str | None, _TOPIC] = None
    wheel_speed_fr: Annotated[str | None, _TOPIC] = None
    torque_fr: Annotated[str | None, _TOPIC] = None
    current_fr: Annotated[str | None, _TOPIC] = None
    sinkage_fr: Annotated[str | None, _TOPIC] = None
    load_fr: Annotated[str | None, _TOPIC] = None
    slip_fr: Annotated[str | None, _TOPIC] = None
    wheel_speed_rl: Annotated[str | None, _TOPIC] = None
    torque_rl: Annotated[str | None, _TOPIC] = None
    current_rl: Annotated[str | None, _TOPIC] = None
    sinkage_rl: Annotated[str | None, _TOPIC] = None
    load_rl: Annotated[str | None, _TOPIC] = None
    slip_rl: Annotated[str | None, _TOPIC] = None
    wheel_speed_rr: Annotated[str | None, _TOPIC] = None
    torque_rr: Annotated[str | None, _TOPIC] = None
    current_rr: Annotated[str | None, _TOPIC] = None
    sinkage_rr: Annotated[str | None, _TOPIC] = None
    load_rr: Annotated[str | None, _TOPIC] = None
    slip_rr: Annotated[str | None, _TOPIC] = None

    def __post_init__(self) -> None:
        validate(self)
        given = {name for name in SUPPORTED_TYPES if getattr(self, name) is not None}
        from_wheels: set[str] = set()
        if self.wheels is not None:
            from_wheels = set(wheel_joints(TopicSpec.parse(self.wheels).joint))
        one = sorted(n for n in given if n in _WHEEL_INPUT_TYPES)
        per = sorted(n for n in given if split_wheel_input(n)[1] is not None)
        if one and (per or from_wheels):
            several = "wheels" if from_wheels else per[0]
            raise ConfigError(
                f"mixes one-wheel keys ({one[0]}) with per-wheel keys ({several}): map one "
                "wheel without a suffix, or every wheel with wheels or _fl, _fr, _rl, _rr keys "
                f"(a sensor on one wheel of several: {one[0]}=TOPIC@fl, or {one[0]}_fl=TOPIC)"
            )
        positions: tuple[str | None, ...] = tuple(
            p for p in WHEEL_POSITIONS if p in from_wheels or any(n.endswith(f"_{p}") for n in per)
        ) or (None,)
        for position in positions:
            self._check_wheel(position, given, position in from_wheels)

    def _check_wheel(self, position: str | None, given: set[str], in_wheels: bool) -> None:
        """Raise unless the wheel at ``position`` has a route and a slip (class docstring)."""

        def key(name: str) -> str:
            return name if position is None else f"{name}_{position}"

        has_torque = in_wheels or key("torque") in given or key("current") in given
        has_speed = in_wheels or key("wheel_speed") in given
        missing: list[str] = []
        if key("sinkage") not in given and not has_torque:
            missing.append(f"{key('sinkage')}, {key('torque')} or {key('current')}")
        if key("slip") not in given:
            missing += [
                name
                for name, there in (
                    ("body_speed", "body_speed" in given),
                    (key("wheel_speed"), has_speed),
                )
                if not there
            ]
        if missing:
            wheel = "" if position is None else f"wheel {position} "
            raise ConfigError(
                f"{wheel}lacks {', '.join(missing)} ({_NEEDS})",
                key="wheels" if in_wheels else "",
            )


#: Spelled-out wheel positions accepted after ``@`` (``sinkage=/laser@front_left``).
_POSITION_NAMES = dict(
    zip(("front_left", "front_right", "rear_left", "rear_right"), WHEEL_POSITIONS, strict=True)
)


def place_on_wheels(mapping: Mapping[str, str]) -> dict[str, str]:
    """Turn each ``input=TOPIC@WHEEL`` of a one-wheel input into that wheel's key.

    ``sinkage=/laser@fl`` is ``sinkage_fl=/laser``: a sensor on one wheel of a
    robot whose other inputs are per wheel (a laser on the front-left wheel,
    encoders and torques of all four in ``wheels``). ``WHEEL`` is a position
    (``fl``, ``fr``, ``rl``, ``rr``, or ``front_left`` ... ``rear_right``) or a
    joint name of the map's ``wheels`` entry.

    Parameters
    ----------
    mapping
        ``{input: "topic[:joint][@wheel]"}``.

    Returns
    -------
    dict[str, str]
        The map with every ``@WHEEL`` entry under its wheel's key, in the same order.

    Raises
    ------
    ConfigError
        Keyed by the input: ``@`` on an input that is not one wheel's, an
        unknown wheel, or a wheel key given twice.

    Examples
    --------
    >>> place_on_wheels({"wheels": "/js:J_fl,J_fr", "sinkage": "/laser@J_fr"})
    {'wheels': '/js:J_fl,J_fr', 'sinkage_fr': '/laser'}
    """
    joints: dict[str, str] = {}
    wheels = mapping.get("wheels")
    if isinstance(wheels, str) and "@" not in wheels:
        try:
            joints = {j: p for p, j in wheel_joints(TopicSpec.parse(wheels).joint).items()}
        except ConfigError:
            joints = {}  # the map's own check names what is wrong with it
    out: dict[str, str] = {}
    for key, value in mapping.items():
        if not isinstance(value, str) or "@" not in value:
            out[key] = value
            continue
        text, _, wheel = value.rpartition("@")
        wheel = wheel.strip()
        if key not in _WHEEL_INPUT_TYPES:
            raise ConfigError(
                f"'@{wheel}' places a one-wheel input on a wheel ({', '.join(_WHEEL_INPUT_TYPES)});"
                f" {key} is not one",
                key=f"map.{key}",
            )
        position = _POSITION_NAMES.get(wheel, joints.get(wheel, wheel))
        if position not in WHEEL_POSITIONS:
            known = [*WHEEL_POSITIONS, *_POSITION_NAMES, *joints]
            raise ConfigError(
                f"unknown wheel '{wheel}'{did_you_mean(wheel, known)}; give fl, fr, rl, rr"
                " (front_left, ...) or a joint name of wheels",
                key=f"map.{key}",
            )
        placed = f"{key}_{position}"
        if placed in mapping or placed in out:
            raise ConfigError(
                f"puts {key} on wheel {position}, which {placed} maps too", key=f"map.{key}"
            )
        out[placed] = text
    return out


def parse_topic_map(mapping: Mapping[str, str], source: str = "topic map") -> dict[str, TopicSpec]:
    """Check a topic map and parse its entries.

    Parameters
    ----------
    mapping
        ``{input_name: "topic[:joint]"}`` with input names from :data:`SUPPORTED_TYPES`
        (the fields of :class:`TopicMap`).
    source
        Name used in error messages (a file name, a flag).

    Returns
    -------
    dict[str, TopicSpec]
        The parsed map, in the order of ``mapping`` (an ``input=TOPIC@WHEEL``
        under the wheel's key, ``sinkage_fl``).

    Raises
    ------
    ConfigError
        Naming the key (``map.sinkge``): an unknown input name (with the
        nearest one), a value that is not a topic, or missing inputs
        (``sinkage``, and ``slip`` or both ``body_speed`` and ``wheel_speed``);
        a bad ``@WHEEL`` (:func:`place_on_wheels`).
    """
    try:
        mapping = place_on_wheels(mapping)
    except ConfigError as err:
        raise ConfigError(err.message, source=source, key=err.key) from None
    table = parse(TopicMap, mapping, source=source, key="map")
    return {name: TopicSpec.parse(cast(str, getattr(table, name))) for name in mapping}


def load_topic_map(path: str | Path) -> dict[str, str]:
    """Read a topic map from a TOML file with a ``[map]`` table.

    Parameters
    ----------
    path
        TOML file, e.g.::

            [map]
            body_speed = "/odom"
            wheel_speed = "/joint_states:rear_left_wheel"
            sinkage = "/sinkage"

    Returns
    -------
    dict[str, str]
        The ``[map]`` table (checked with :func:`parse_topic_map`).

    Raises
    ------
    ConfigError
        Missing file, TOML syntax error, no ``[map]`` table or a bad entry.
    """
    src = str(path)
    document = read_toml(Path(path), "topic map")
    table = document.get("map")
    if not isinstance(table, dict):
        raise ConfigError('no [map] table (e.g. [map] sinkage = "/sinkage")', source=src)
    parse_topic_map(table, src)
    return {str(key): value for key, value in table.items()}


# -- the log columns of a map ----------------------------------------------------


@dataclass(frozen=True)
class Channel:
    """One output column of a bag: from which map key, topic (and joint) and field.

    Attributes
    ----------
    key
        The map key it comes from (``sinkage``, ``wheels``, ``torque_fl``).
    column
        The log column (``sinkage_m``, ``wheel_torque_nm_fl``).
    spec
        Topic and joint.
    effort
        A JointState's ``effort`` (a torque), not its ``velocity``.
    """

    key: str
    column: str
    spec: TopicSpec
    effort: bool = False


#: Output columns in the order of the log: the body, then each wheel's quantities.
COLUMN_ORDER: tuple[str, ...] = (
    "body_speed_mps",
    *IMU_COLUMNS,
    *ODOMETRY_POSITION_COLUMNS,
    *NAV_SAT_FIX_COLUMNS,
    *(
        wheel_column(quantity, position)
        for position in (None, *WHEEL_POSITIONS)
        for quantity in (
            "wheel_speed_radps",
            "wheel_torque_nm",
            "motor_current_a",
            "sinkage_m",
            "wheel_load_kn",
            "slip",
        )
    ),
)
#: Which column's topic sets the rows: the first sinkage, else torque, else current.
TIMELINE_ORDER: tuple[str, ...] = tuple(
    wheel_column(quantity, position)
    for quantity in ("sinkage_m", "wheel_torque_nm", "motor_current_a")
    for position in (None, *WHEEL_POSITIONS)
)


def map_channels(specs: Mapping[str, TopicSpec]) -> list[Channel]:
    """Expand a parsed topic map into output columns (a per-wheel key replaces ``wheels``).

    ``wheels`` gives each named wheel's speed and torque, ``imu``,
    ``position`` and ``gps`` their :data:`TOPIC_COLUMNS`; every other key its
    :data:`INPUT_COLUMNS` column.

    Parameters
    ----------
    specs
        A parsed topic map (:func:`parse_topic_map`).

    Returns
    -------
    list[Channel]
        One channel per log column, in :data:`COLUMN_ORDER`.
    """
    by_column: dict[str, Channel] = {}
    wheels = specs.get("wheels")
    if wheels is not None:
        for position, joint in wheel_joints(wheels.joint).items():
            spec = TopicSpec(wheels.topic, joint)
            speed = wheel_column("wheel_speed_radps", position)
            torque = wheel_column("wheel_torque_nm", position)
            by_column[speed] = Channel("wheels", speed, spec)
            by_column[torque] = Channel("wheels", torque, spec, effort=True)
    for key, spec in specs.items():
        if key in TOPIC_COLUMNS:
            for column in TOPIC_COLUMNS[key]:
                by_column[column] = Channel(key, column, spec)
        elif key != "wheels":
            column = INPUT_COLUMNS[key]
            by_column[column] = Channel(key, column, spec, split_wheel_input(key)[0] == "torque")
    return [by_column[column] for column in COLUMN_ORDER if column in by_column]
