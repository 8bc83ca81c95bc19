"""ROS 2 bags (sqlite3 ``.db3`` and MCAP) as drive logs, read with :mod:`rosbags`.

No ROS installation is needed. A *topic map* says which topic feeds which
input of the estimator::

    {"body_speed": "/odom", "wheel_speed": "/joint_states:rear_left_wheel",
     "sinkage": "/sinkage", "load": "/wheel_load"}

or, in a TOML file, ``[map]`` with the same keys. ``wheel_speed`` takes
``topic:joint``; the joint may be left out when the JointState carries a single
joint.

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
"..."``. A map is one-wheel or per-wheel, never both, and every wheel needs a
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
============  ======================================  ==========================

Range sinkage: a distance to the ground
---------------------------------------
A ``sensor_msgs/msg/Range`` is what a laser or ultrasonic sensor on the wheel
measures: its distance to the ground. The sinkage is
``sinkage_m = offset - range`` with ``offset`` the range over undisturbed
ground (``sinkage_offset_m``):

- a number [m]: the offset, measured once on the robot (``0.35``);
- ``"learn"``: the median of the range over the *reference samples*, the
  samples on which the sinkage is taken as zero. By default these are the
  samples at standstill: both ``|body_speed_mps| < 0.01`` m/s and
  ``|wheel_speed_radps| < 0.03`` rad/s (:data:`LEARN_BODY_SPEED_MPS`,
  :data:`LEARN_WHEEL_SPEED_RADPS`; 1 cm/s at the rim of a 0.35 m wheel), so
  the body and wheel speeds must be mapped. With ``sinkage_offset_window_s =
  (t0, t1)`` they are instead the samples with ``t0 <= time_s <= t1`` (time
  since the first sinkage message), for a stretch where the robot stands or
  rolls on firm ground. At least :data:`MIN_LEARN_SAMPLES` finite ranges are
  needed. The Willoughby model (eq. 8) has no sinkage at zero slip, so a
  learned offset also absorbs the static sinkage of the standing wheel (the
  two add the same constant and cannot be told apart), and what is learned
  is stated in :attr:`BagLogReader.sinkage_offset_m` and
  :attr:`BagLogReader.sinkage_offset_samples` (the ``--json`` summary of
  ``terratrac estimate`` has both);
- ``None`` (default): the range is read as the sinkage itself, for drivers
  that publish a sinkage in a Range message, with a warning in
  :attr:`BagLogReader.warnings`.

With several sinkage topics (``sinkage_fl``, ``sinkage_rr``, ...) the offset
applies to each Range topic, and a learned one is learned per wheel, from its
own ranges at the standstill of the body and of that wheel
(``wheel_speed_radps_<pos>``); :attr:`BagLogReader.sinkage_offsets_m` has
every one. A ``std_msgs/msg/Float64`` sinkage topic is a sinkage already; an
offset for a map without a Range sinkage topic is refused.

Time and alignment
------------------
Each message is stamped with its ``header.stamp`` when it has a header (and the
stamp is not zero), otherwise with the time the bag received it. Each stream is
sorted by that time (stable sort), so messages recorded out of order are put
back in order; among messages with the same stamp on a resampled stream the
last one recorded is kept.

The output has one row per message of the *timeline* topic: the ``sinkage``
topic, the estimator's driving measurement (for several wheels the first of
``sinkage_fl``, ``sinkage_fr``, ``sinkage_rl``, ``sinkage_rr``); without
sinkage the topic of the first wheel's torque (``torque``, or that of fl,
fr, rl, rr in this order, from ``wheels`` or ``torque_<pos>``), else of its
current. The other inputs of the timeline topic are
taken as sent; every other stream is linearly interpolated onto those times
(:func:`align_stream`). A row gets NaN (a flagged sample, never an
extrapolated one) for a stream when its time is before the stream's first or
after its last message, or when the two messages that bracket it are more than
``max_gap_s`` (default 0.2 s) apart, unless the time coincides with a message.
A mapped stream whose time range lies entirely more than ``max_gap_s`` away
from the timeline's is refused (:class:`~terratrac.errors.InputError`):
that is nearly always header stamps on one clock (e.g. simulation time) and
receive times on another; ``use_receive_time=True`` stamps every message with
its receive time instead. ``time_s`` is in seconds since the first timeline message;
:attr:`BagLogReader.time_origin_ns` holds that origin as bag time in ns.

Memory
------
Messages are streamed one at a time; each stream keeps 16 bytes per message
(int64 stamp and float64 value) per mapped column and the aligned output is
``8 * n_columns * n_rows`` bytes (6 columns at 100 Hz: 17 MB per hour of
driving), all held by the reader after opening.
"""

from __future__ import annotations

import contextlib
import re
from array import array
from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal, cast

import numpy as np

from terratrac.config import Pattern, did_you_mean, parse, validate
from terratrac.errors import ConfigError, InputError
from terratrac.io._common import DEFAULT_CHUNK_ROWS, FloatArray, LogChunk, LogReader, log_layout
from terratrac.models.axle import WHEEL_POSITIONS, wheel_column
from terratrac.presets import read_toml
from terratrac.results import JsonValue, json_value

__all__ = [
    "BAG_SUFFIXES",
    "DEFAULT_MAX_GAP_S",
    "INPUT_COLUMNS",
    "LEARN_BODY_SPEED_MPS",
    "LEARN_WHEEL_SPEED_RADPS",
    "MIN_LEARN_SAMPLES",
    "SUPPORTED_TYPES",
    "BagLogReader",
    "BagSummary",
    "SinkageOffset",
    "TopicMap",
    "TopicSpec",
    "TopicSummary",
    "align_stream",
    "inspect_bag",
    "load_topic_map",
    "parse_topic_map",
    "wheel_joints",
]

#: File suffixes of single-file bags (a bag directory has ``metadata.yaml``).
BAG_SUFFIXES = (".db3", ".mcap")

#: Longest gap [s] in a resampled stream across which it is interpolated.
DEFAULT_MAX_GAP_S = 0.2

#: Body speed [m/s] below which a sample is a standstill reference for a learned offset.
LEARN_BODY_SPEED_MPS = 0.01
#: Wheel speed [rad/s] below which a sample is a standstill reference (1 cm/s at r 0.35 m).
LEARN_WHEEL_SPEED_RADPS = 0.03
#: Fewest finite ranges from which a sinkage offset is learned.
MIN_LEARN_SAMPLES = 10

#: Offset of a Range sinkage topic: metres, ``"learn"``, or None (the range is the sinkage).
SinkageOffset = float | Literal["learn"] | None

_ODOMETRY = "nav_msgs/msg/Odometry"
_TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
_JOINT_STATE = "sensor_msgs/msg/JointState"
_RANGE = "sensor_msgs/msg/Range"
_FLOAT64 = "std_msgs/msg/Float64"

#: Message types of each per-wheel input (``wheel_speed``, or ``wheel_speed_fl``, ...).
_WHEEL_INPUT_TYPES: dict[str, tuple[str, ...]] = {
    "wheel_speed": (_JOINT_STATE,),
    "torque": (_JOINT_STATE, _FLOAT64),
    "current": (_FLOAT64,),
    "sinkage": (_RANGE, _FLOAT64),
    "load": (_FLOAT64,),
    "slip": (_FLOAT64,),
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
    "body_speed": (_ODOMETRY, _TWIST_STAMPED),
    "wheel_speed": (_JOINT_STATE,),
    "sinkage": (_RANGE, _FLOAT64),
    "load": (_FLOAT64,),
    "slip": (_FLOAT64,),
    "torque": (_JOINT_STATE, _FLOAT64),
    "current": (_FLOAT64,),
    "wheels": (_JOINT_STATE,),
    **{
        f"{name}_{position}": types
        for position in WHEEL_POSITIONS
        for name, types in _WHEEL_INPUT_TYPES.items()
    },
}

SPEED_NAMES = ("body_speed_mps", "wheel_speed_radps")

#: Log column produced by each input (all but ``wheels``, which gives several).
INPUT_COLUMNS: dict[str, str] = {
    "body_speed": "body_speed_mps",
    **_WHEEL_INPUT_QUANTITY,
    **{
        f"{name}_{position}": wheel_column(quantity, position)
        for position in WHEEL_POSITIONS
        for name, quantity in _WHEEL_INPUT_QUANTITY.items()
    },
}


def _split_input(name: str) -> tuple[str, str | None]:
    """Return ``(input, position)`` of a per-wheel input name (``("sinkage", "fl")``)."""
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
        per = sorted(n for n in given if _split_input(n)[1] is not None)
        if one and (per or from_wheels):
            several = "wheels" if from_wheels else per[0]
            raise ConfigError(
                f"mixes one-wheel keys ({one[0]}) with per-wheel keys ({several}): map one "
                "wheel without a suffix, or every wheel with wheels or _fl, _fr, _rl, _rr keys"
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
        The parsed map, in the order of ``mapping``.

    Raises
    ------
    ConfigError
        Naming the key (``map.sinkge``): an unknown input name (with the
        nearest one), a value that is not a topic, or missing inputs
        (``sinkage``, and ``slip`` or both ``body_speed`` and ``wheel_speed``).
    """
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


# -- alignment ---------------------------------------------------------------


def align_stream(
    t_target_s: FloatArray,
    t_source_s: FloatArray,
    values: FloatArray,
    *,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
) -> FloatArray:
    """Linearly interpolate a stream onto other times, flagging what cannot be known.

    Parameters
    ----------
    t_target_s
        Times to resample at [s].
    t_source_s
        Times of the stream's samples [s], in any order.
    values
        The stream's values, same length as ``t_source_s``.
    max_gap_s
        Longest interval [s] between two source samples across which values
        are interpolated.

    Returns
    -------
    numpy.ndarray
        Values at ``t_target_s``: NaN before the first or after the last source
        sample, and inside a gap longer than ``max_gap_s`` (unless the target
        time coincides with a sample). NaN source values propagate to the
        targets they bracket. Duplicate source times keep the last sample.
    """
    t_target = np.asarray(t_target_s, dtype=np.float64)
    order = np.argsort(t_source_s, kind="stable")
    t_src = np.asarray(t_source_s, dtype=np.float64)[order]
    v_src = np.asarray(values, dtype=np.float64)[order]
    if t_src.size == 0:
        return np.full(t_target.shape, np.nan)
    last_of_run = np.append(t_src[1:] != t_src[:-1], True)
    t_src, v_src = t_src[last_of_run], v_src[last_of_run]
    out: FloatArray = np.interp(t_target, t_src, v_src)
    right = np.searchsorted(t_src, t_target, side="right")  # t_src[right-1] <= t < t_src[right]
    lo = np.clip(right - 1, 0, t_src.size - 1)
    hi = np.clip(right, 0, t_src.size - 1)
    exact = t_src[lo] == t_target
    inside = (t_target >= t_src[0]) & (t_target <= t_src[-1])
    ok = inside & (exact | (t_src[hi] - t_src[lo] <= max_gap_s))
    out[~ok] = np.nan
    return out


# -- reading -----------------------------------------------------------------


def _open_any_reader(path: Path) -> Any:
    """Open a bag with rosbags' AnyReader; every failure becomes an InputError."""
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


def _stamp_ns(msg: Any, receive_ns: int) -> int:
    header = getattr(msg, "header", None)
    if header is None:
        return int(receive_ns)
    stamp_ns = int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)
    return stamp_ns if stamp_ns != 0 else int(receive_ns)


@dataclass(frozen=True)
class _Channel:
    """One output column of a bag: from which map key, topic (and joint) and field."""

    key: str
    column: str
    spec: TopicSpec
    effort: bool = False


#: Output columns in the order of the log: the body, then each wheel's quantities.
_COLUMN_ORDER: tuple[str, ...] = (
    "body_speed_mps",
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
_TIMELINE_ORDER: tuple[str, ...] = tuple(
    wheel_column(quantity, position)
    for quantity in ("sinkage_m", "wheel_torque_nm", "motor_current_a")
    for position in (None, *WHEEL_POSITIONS)
)


def _channels(specs: Mapping[str, TopicSpec]) -> list[_Channel]:
    """Expand a parsed topic map into output columns (a per-wheel key replaces ``wheels``)."""
    by_column: dict[str, _Channel] = {}
    wheels = specs.get("wheels")
    if wheels is not None:
        for position, joint in wheel_joints(wheels.joint).items():
            spec = TopicSpec(wheels.topic, joint)
            speed = wheel_column("wheel_speed_radps", position)
            torque = wheel_column("wheel_torque_nm", position)
            by_column[speed] = _Channel("wheels", speed, spec)
            by_column[torque] = _Channel("wheels", torque, spec, effort=True)
    for key, spec in specs.items():
        if key != "wheels":
            column = INPUT_COLUMNS[key]
            by_column[column] = _Channel(key, column, spec, _split_input(key)[0] == "torque")
    return [by_column[column] for column in _COLUMN_ORDER if column in by_column]


class _JointValue:
    """``velocity[joint]`` or ``effort[joint]`` of a JointState; NaN where the array is shorter."""

    def __init__(self, spec: TopicSpec, effort: bool, source: str) -> None:
        self.spec = spec
        self.field = "effort" if effort else "velocity"
        self.source = source
        #: Some message carried this joint's value (False: the array was always shorter).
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
        names = list(msg.name)
        if names != self._names:
            self._index = self._find(names)
            self._names = names
        values = getattr(msg, self.field)
        if len(values) > self._index:
            self.seen = True
            return float(values[self._index])
        return float("nan")


def _extractor(channel: _Channel, msgtype: str, source: str) -> Callable[[Any], float]:
    """Return a function message -> value for one output column."""
    supported = SUPPORTED_TYPES[channel.key]
    if msgtype not in supported:
        raise InputError(
            f"topic '{channel.spec.topic}' has type {msgtype}, not supported for "
            f"{channel.key} (supported: {', '.join(supported)})",
            source=source,
        )
    if msgtype == _ODOMETRY:
        return lambda msg: float(msg.twist.twist.linear.x)
    if msgtype == _TWIST_STAMPED:
        return lambda msg: float(msg.twist.linear.x)
    if msgtype == _RANGE:
        return lambda msg: float(msg.range)
    if msgtype == _FLOAT64:
        return lambda msg: float(msg.data)
    return _JointValue(channel.spec, channel.effort, source)


def _topic_list(topics: Mapping[str, Any]) -> str:
    return ", ".join(f"{name} [{info.msgtype}]" for name, info in topics.items()) or "(none)"


@dataclass
class _Stream:
    channel: _Channel
    msgtype: str
    extract: Callable[[Any], float]
    stamps: array[int] = field(default_factory=lambda: array("q"))
    values: array[float] = field(default_factory=lambda: array("d"))


class BagLogReader(LogReader):
    """A ROS 2 bag (directory, ``.db3`` or ``.mcap``) read as a drive log.

    The bag is read and aligned when the reader is created (see the module
    docstring for time ordering, alignment and memory); iteration then yields
    chunks of the aligned table with columns ``time_s``, ``body_speed_mps``
    and each wheel's ``wheel_speed_radps, wheel_torque_nm, motor_current_a,
    sinkage_m, wheel_load_kn, slip`` (suffixed ``_fl`` ... for a multi-wheel
    map), each only for a mapped input. ``first_line`` is the 1-based row
    number. The columns meet the log contract (:func:`~terratrac.io.log_layout`).

    Parameters
    ----------
    path
        Bag directory, ``.db3`` or ``.mcap`` file.
    topics
        Topic map ``{input: "topic[:joint]"}``, or a path to a TOML file with a
        ``[map]`` table; ``None`` uses :attr:`BagSummary.suggested_mapping`.
    chunk_rows
        Rows per chunk.
    max_gap_s
        Longest gap [s] in a resampled stream across which it is interpolated.
    use_receive_time
        Stamp every message with its bag receive time, ignoring header stamps
        (for bags whose header stamps come from another clock).
    sinkage_offset_m
        Range sinkage topics: the range [m] over undisturbed ground, ``"learn"``
        to learn it (for each wheel from its own ranges), or None to read the
        range as the sinkage (module docstring).
    sinkage_offset_window_s
        ``(t0, t1)`` [s]: learn the offset from the samples in this time window
        instead of those at standstill.

    Attributes
    ----------
    topic_map
        The map used.
    time_origin_ns
        Bag time [ns] of ``time_s == 0`` (the first message of the timeline topic).
    n_rows
        Number of rows.
    sinkage_offset_m
        The offset [m] used for the first Range sinkage column
        (``sinkage = offset - range``), None when the sinkage was used as read.
    sinkage_offset_samples
        Number of samples that offset was learned from (None unless learned).
    sinkage_offsets_m
        Every Range sinkage column's offset [m] (``{"sinkage_m_fl": 0.35}``).
    sinkage_offsets_samples
        Every learned offset's number of samples, by column.
    warnings
        One line per thing the user should know (a Range read as a sinkage,
        a JointState of ``wheels`` without efforts).

    Raises
    ------
    InputError
        Missing or unreadable bag, mapped topic not in the bag (the message
        lists the bag's topics), unsupported message type, missing joint (the
        message lists the joints), no messages on the timeline topic, a
        JointState mapped to a torque without efforts; an offset without a
        Range sinkage, or one that cannot be learned (too few reference
        samples, speeds not mapped); columns that break the log contract (a
        ``wheels`` JointState without efforts and no sinkage).
    """

    def __init__(
        self,
        path: str | Path,
        topics: Mapping[str, str] | str | Path | None = None,
        *,
        chunk_rows: int = DEFAULT_CHUNK_ROWS,
        max_gap_s: float = DEFAULT_MAX_GAP_S,
        use_receive_time: bool = False,
        sinkage_offset_m: SinkageOffset = None,
        sinkage_offset_window_s: tuple[float, float] | None = None,
    ) -> None:
        self.source = Path(path)
        self.chunk_rows = chunk_rows
        self.max_gap_s = max_gap_s
        self.use_receive_time = use_receive_time
        self.sinkage_offset_m: float | None = None
        self.sinkage_offset_samples: int | None = None
        self.sinkage_offsets_m: dict[str, float] = {}
        self.sinkage_offsets_samples: dict[str, int] = {}
        self.warnings: tuple[str, ...] = ()
        src = str(self.source)
        if isinstance(topics, str | Path):
            mapping: Mapping[str, str] = load_topic_map(topics)
            map_source = str(topics)
        elif topics is None:
            mapping = {}
            map_source = src
        else:
            mapping = topics
            map_source = "topic map"
        reader = _open_any_reader(self.source)
        try:
            bag_topics = reader.topics
            if topics is None:
                mapping = _suggest_mapping(reader, bag_topics)
                try:
                    specs = parse_topic_map(mapping, map_source)
                except InputError as err:
                    raise InputError(
                        f"cannot guess the topic map ({err.message}); give one. "
                        f"Topics: {_topic_list(bag_topics)}",
                        source=src,
                    ) from None
            else:
                specs = parse_topic_map(mapping, map_source)
            self.topic_map = {name: str(spec) for name, spec in specs.items()}
            streams = self._read_streams(reader, bag_topics, _channels(specs))
        finally:
            reader.close()
        no_effort = self._drop_missing_efforts(streams)
        self._table = self._align(streams)
        self._ranges_to_sinkage(streams, sinkage_offset_m, sinkage_offset_window_s)
        self.columns = list(self._table)
        self.n_rows = int(self._table["time_s"].shape[0])
        try:
            log_layout(self.columns, src)
        except InputError as err:
            hint = f"; {no_effort}" if no_effort else ""
            raise InputError(f"{err.message}{hint}", source=src) from None

    def _read_streams(
        self, reader: Any, bag_topics: Mapping[str, Any], channels: list[_Channel]
    ) -> dict[str, _Stream]:
        src = str(self.source)
        by_topic: dict[str, list[_Stream]] = {}
        streams: dict[str, _Stream] = {}
        for channel in channels:
            topic = channel.spec.topic
            info = bag_topics.get(topic)
            if info is None:
                raise InputError(
                    f"bag has no topic '{topic}' (mapped to {channel.key}); "
                    f"its topics are: {_topic_list(bag_topics)}",
                    source=src,
                )
            msgtype = str(info.msgtype)
            stream = _Stream(channel, msgtype, _extractor(channel, msgtype, src))
            streams[channel.column] = stream
            by_topic.setdefault(topic, []).append(stream)
        connections = [c for c in reader.connections if c.topic in by_topic]
        try:
            for connection, receive_ns, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, connection.msgtype)
                stamp = int(receive_ns) if self.use_receive_time else _stamp_ns(msg, receive_ns)
                for stream in by_topic[connection.topic]:
                    stream.stamps.append(stamp)
                    stream.values.append(stream.extract(msg))
        except InputError:
            raise
        except Exception as err:  # corrupt data inside the bag
            raise InputError(f"cannot read bag messages: {err}", source=src) from None
        timeline = self._timeline(streams)
        if not timeline.stamps:
            raise InputError(
                f"{timeline.channel.key} topic '{timeline.channel.spec.topic}' has no messages",
                source=src,
            )
        return streams

    @staticmethod
    def _timeline(streams: Mapping[str, _Stream]) -> _Stream:
        """Return the stream whose messages are the rows (the map's routes make one exist)."""
        return streams[next(c for c in _TIMELINE_ORDER if c in streams)]

    def _drop_missing_efforts(self, streams: dict[str, _Stream]) -> str | None:
        """Drop the torques of ``wheels`` whose joints carry no efforts; refuse explicit ones.

        Returns what was dropped (``"JointState topic '/js' carries no efforts for
        joints J_rl, J_rr"``, also in :attr:`warnings`), else None.
        """
        topic: str | None = None
        joints: list[str] = []
        columns: list[str] = []
        timeline = self._timeline(streams)
        for column, stream in list(streams.items()):
            extract = stream.extract
            if not (isinstance(extract, _JointValue) and stream.channel.effort):
                continue
            if extract.seen or not stream.stamps:
                continue
            if stream.channel.key != "wheels":
                raise InputError(
                    f"JointState topic '{stream.channel.spec.topic}' carries no effort for joint "
                    f"'{extract.spec.joint}' (mapped to {stream.channel.key}); "
                    "map a std_msgs/Float64 torque topic instead",
                    source=str(self.source),
                )
            topic = stream.channel.spec.topic
            joints.append(str(extract.spec.joint))
            columns.append(column)
            if stream is not timeline:  # the timeline's messages still set the rows
                del streams[column]
        if topic is None:
            return None
        what = f"JointState topic '{topic}' carries no efforts for joints {', '.join(joints)}"
        self.warnings = (
            *self.warnings,
            f"{self.source}: {what} (map.wheels): no {', '.join(columns)}",
        )
        return what

    def _align(self, streams: Mapping[str, _Stream]) -> dict[str, FloatArray]:
        timeline = self._timeline(streams)
        line_ns = np.frombuffer(timeline.stamps, dtype=np.int64)
        order = np.argsort(line_ns, kind="stable")
        line_ns = line_ns[order]
        self.time_origin_ns = int(line_ns[0])
        t_s = (line_ns - self.time_origin_ns) / 1e9
        table: dict[str, FloatArray] = {"time_s": t_s}
        for column, stream in streams.items():
            values = np.frombuffer(stream.values, dtype=np.float64)
            topic = stream.channel.spec.topic
            if topic == timeline.channel.spec.topic:
                # the same messages as the rows: every value as it was sent
                extract = stream.extract
                if (
                    not isinstance(extract, _JointValue)
                    or extract.seen
                    or not stream.channel.effort
                ):
                    table[column] = values[order].copy()
                continue
            stamps = (np.frombuffer(stream.stamps, dtype=np.int64) - self.time_origin_ns) / 1e9
            self._check_overlap(topic, stamps, t_s, timeline.channel)
            table[column] = align_stream(t_s, stamps, values, max_gap_s=self.max_gap_s)
        return table

    def _ranges_to_sinkage(
        self,
        streams: Mapping[str, _Stream],
        offset: SinkageOffset,
        window_s: tuple[float, float] | None,
    ) -> None:
        """Turn every Range sinkage column into sinkage = offset - range."""
        sinkage = [s for s in streams.values() if _split_input(s.channel.key)[0] == "sinkage"]
        ranges = [s for s in sinkage if s.msgtype == _RANGE]
        if ranges:
            for stream in ranges:
                self._range_to_sinkage(stream.channel, offset, window_s)
            return
        if offset is None and window_s is None:
            return
        what = (
            f"'{sinkage[0].channel.spec.topic}' is {sinkage[0].msgtype}, a sinkage already"
            if sinkage
            else "the topic map has no sinkage topic"
        )
        raise InputError(
            f"a sinkage offset applies to a {_RANGE} sinkage topic; {what}",
            source=str(self.source),
        )

    def _range_to_sinkage(
        self, channel: _Channel, offset: SinkageOffset, window_s: tuple[float, float] | None
    ) -> None:
        """Turn the ranges of one Range sinkage column into sinkage = offset - range."""
        src = str(self.source)
        column, topic = channel.column, channel.spec.topic
        ranges = self._table[column]
        if isinstance(offset, float | int) and window_s is not None:
            raise InputError(
                "give a sinkage offset or a window to learn it from, not both", source=src
            )
        if offset is None and window_s is None:
            self.warnings = (
                *self.warnings,
                f"{src}: sinkage topic '{topic}' is a {_RANGE}, read as the sinkage itself; "
                "if it is the distance to the ground give --sinkage-offset-m M (or learn)",
            )
            return
        if offset is None or offset == "learn":
            t_s = self._table["time_s"]
            if window_s is not None:
                t0, t1 = window_s
                reference = (t_s >= t0) & (t_s <= t1)
                where = f"in the window {t0:g}..{t1:g} s"
            else:
                wheel = wheel_column("wheel_speed_radps", _split_input(channel.key)[1])
                speeds = ("body_speed_mps", wheel)
                missing = [c for c in speeds if c not in self._table]
                if missing:
                    raise InputError(
                        "cannot learn the sinkage offset at standstill without "
                        f"{' and '.join(missing)}; give --sinkage-offset-m M or a window "
                        "(--sinkage-offset-window-s T0,T1)",
                        source=src,
                    )
                with np.errstate(invalid="ignore"):
                    reference = (np.abs(self._table["body_speed_mps"]) < LEARN_BODY_SPEED_MPS) & (
                        np.abs(self._table[wheel]) < LEARN_WHEEL_SPEED_RADPS
                    )
                where = "at standstill"
            values = ranges[reference & np.isfinite(ranges)]
            if values.size < MIN_LEARN_SAMPLES:
                raise InputError(
                    f"cannot learn the sinkage offset: {values.size} finite ranges of '{topic}' "
                    f"{where} (need {MIN_LEARN_SAMPLES}); give --sinkage-offset-m M or a "
                    "window where the robot stands or rolls on firm ground "
                    "(--sinkage-offset-window-s T0,T1)",
                    source=src,
                )
            offset_m = float(np.median(values))
            self.sinkage_offsets_samples[column] = int(values.size)
        else:
            offset_m = float(offset)
        if not self.sinkage_offsets_m:
            self.sinkage_offset_m = offset_m
            self.sinkage_offset_samples = self.sinkage_offsets_samples.get(column)
        self.sinkage_offsets_m[column] = offset_m
        self._table[column] = offset_m - ranges

    def _check_overlap(
        self, topic: str, stamps_s: FloatArray, t_s: FloatArray, timeline: _Channel
    ) -> None:
        """Refuse a stream whose time range is far from the timeline's (clock mismatch)."""
        if stamps_s.size == 0:
            raise InputError(f"topic '{topic}' has no messages", source=str(self.source))
        lo, hi = float(stamps_s.min()), float(stamps_s.max())
        if lo - float(t_s[-1]) > self.max_gap_s or float(t_s[0]) - hi > self.max_gap_s:
            hint = (
                ""
                if self.use_receive_time
                else "; header stamps and receive times may come from different clocks "
                "(try use_receive_time=True)"
            )
            raise InputError(
                f"topic '{topic}' covers {lo:.3f}..{hi:.3f} s, which does not overlap the "
                f"{timeline.key} topic's 0..{float(t_s[-1]):.3f} s{hint}",
                source=str(self.source),
            )

    def __iter__(self) -> Iterator[LogChunk]:
        for start in range(0, self.n_rows, self.chunk_rows):
            stop = min(start + self.chunk_rows, self.n_rows)
            columns = {name: values[start:stop] for name, values in self._table.items()}
            yield LogChunk(columns, start + 1, start)


# -- inspection --------------------------------------------------------------


@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag.

    Attributes
    ----------
    name, msgtype
        Topic name and message type.
    count
        Number of messages.
    rate_hz
        Mean message rate [Hz] from the first and last receive times (NaN with
        fewer than two messages).
    joints
        Joint names of a JointState topic (from its first message), else None.
    efforts
        JointState: whether its first message carries efforts (torques), else None.
    wheels
        JointState whose joints look like two or four wheels: the ``wheels``
        entry of a topic map for them (``"/joint_states:J_fl,J_fr,J_rl,J_rr"``,
        fl, fr, rl, rr order), else None.
    """

    name: str
    msgtype: str
    count: int
    rate_hz: float
    joints: list[str] | None = None
    efforts: bool | None = None
    wheels: str | None = None


@dataclass(frozen=True)
class BagSummary:
    """What a bag holds, and a guess at its topic map.

    Attributes
    ----------
    source
        The bag path.
    duration_s
        Time [s] from the first to the last message.
    topics
        One :class:`TopicSummary` per topic, sorted by name.
    suggested_mapping
        A topic map guessed from the types and names (may be incomplete): a
        ``wheels`` map when a JointState carries two or four wheels with
        efforts, else a one-wheel map.
    """

    source: str
    duration_s: float
    topics: list[TopicSummary]
    suggested_mapping: dict[str, str]

    def to_dict(self) -> dict[str, JsonValue]:
        """Return the summary as plain JSON-serialisable data.

        Returns
        -------
        dict
            ``source``, ``duration_s``, ``suggested_mapping`` and ``topics``, a
            list of ``{name, type, count, rate_hz, joints, efforts, wheels}``
            (``rate_hz`` is None when it cannot be measured).
        """
        data = asdict(self)
        for topic in data["topics"]:
            topic["type"] = topic.pop("msgtype")
        return {str(k): json_value(v, finite=True) for k, v in data.items()}  # NaN rate: None


def _pick(candidates: list[str], preferred: tuple[str, ...], avoid: tuple[str, ...] = ()) -> str:
    def score(name: str) -> tuple[int, int]:
        low = name.lower()
        return (
            -sum(word in low for word in preferred),
            sum(word in low for word in avoid),
        )

    return min(candidates, key=score)


#: Words of a joint or topic name and the wheel position, axle or side they name.
_POSITION_WORDS: dict[str, str] = {
    **{code: code for code in WHEEL_POSITIONS},
    "lf": "fl",
    "rf": "fr",
    "lr": "rl",
    "bl": "rl",
    "lb": "rl",
    "br": "rr",
    "rb": "rr",
}
_AXLE_WORDS: dict[str, str] = {
    "front": "f",
    "fore": "f",
    "f": "f",
    "rear": "r",
    "back": "r",
    "hind": "r",
    "b": "r",
}
_SIDE_WORDS: dict[str, str] = {"left": "l", "l": "l", "right": "r", "r": "r"}
_WHEEL_WORDS = ("wheel", "whl", "tire", "tyre")


def _name_words(name: str) -> list[str]:
    """Split ``front_left_wheel``, ``FrontLeftWheel`` or ``/base/wheel_fl`` into lowercase words."""
    spaced = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", name)
    return [w for w in re.split(r"[^a-z0-9]+", spaced.lower()) if w]


def _wheel_position(name: str) -> tuple[str | None, str | None, bool]:
    """Return ``(axle, side, wheel)`` a name spells: ``("f", "l", True)`` for ``front_left_wheel``.

    ``axle`` is ``"f"``/``"r"`` or None, ``side`` ``"l"``/``"r"`` or None, and
    ``wheel`` whether a word says wheel (or tire); contradictory words give None.
    """
    axles: set[str] = set()
    sides: set[str] = set()
    wheel = False
    for word in _name_words(name):
        stripped = word.rstrip("0123456789")
        if any(stripped.startswith(w) or stripped.endswith(w) for w in _WHEEL_WORDS):
            wheel = True
        if stripped in _POSITION_WORDS:
            code = _POSITION_WORDS[stripped]
            axles.add(code[0])
            sides.add(code[1])
        elif stripped in _AXLE_WORDS:
            axles.add(_AXLE_WORDS[stripped])
        elif stripped in _SIDE_WORDS:
            sides.add(_SIDE_WORDS[stripped])
    axle = axles.pop() if len(axles) == 1 else None
    side = sides.pop() if len(sides) == 1 else None
    return axle, side, wheel


def _wheels_of(joints: list[str]) -> dict[str, str] | None:
    """Return ``{position: joint}`` when two or four joints look like wheels, else None."""
    full: dict[str, str] = {}
    sides: dict[str, str] = {}
    n_wheels = 0
    for joint in joints:
        axle, side, wheel = _wheel_position(joint)
        if axle is not None and side is not None:
            position = f"{axle}{side}"
            if position in full:
                return None
            full[position] = joint
            n_wheels += 1
        elif side is not None and wheel:
            if side in sides:
                return None
            sides[side] = joint
            n_wheels += 1
    if n_wheels not in (2, 4):
        return None
    if len(full) == n_wheels:
        return {p: full[p] for p in WHEEL_POSITIONS if p in full}
    if not full and len(sides) == 2:  # a left and a right wheel: the first axle
        return {"fl": sides["l"], "fr": sides["r"]}
    return None


def _wheels_value(topic: str, wheels: Mapping[str, str]) -> str:
    """Write a ``wheels`` entry: positional when the wheels are the first positions."""
    if tuple(wheels) == WHEEL_POSITIONS[: len(wheels)]:
        return f"{topic}:{','.join(wheels.values())}"
    return f"{topic}:{','.join(f'{p}={j}' for p, j in wheels.items())}"


def _suggest_from(
    topics: Mapping[str, str],
    joints: Mapping[str, list[str]],
    efforts: Mapping[str, bool] | None = None,
) -> dict[str, str]:
    """Guess a topic map from ``{topic: msgtype}``, JointState joint names and efforts."""
    used: set[str] = set()
    suggestion: dict[str, str] = {}
    efforts = efforts or {}

    def of_type(*types: str) -> list[str]:
        return [t for t, m in topics.items() if m in types and t not in used]

    def choose(input_name: str, names: list[str], value: str | None = None) -> None:
        if names:
            topic = names[0]
            used.add(topic)
            suggestion[input_name] = value or topic

    states = of_type(_JOINT_STATE)
    four = [
        (t, w)
        for t in states
        if efforts.get(t) and (w := _wheels_of(joints.get(t, []))) is not None
    ]
    if four:
        return _suggest_wheels(topics, *max(four, key=lambda tw: len(tw[1])))
    floats = of_type(_FLOAT64)
    choose("sinkage", [t for t in floats if "sink" in t.lower()])
    if "sinkage" not in suggestion and (ranges := of_type(_RANGE)):
        choose("sinkage", [_pick(ranges, ("sink", "laser", "range", "height"))])
    for name in ("load", "slip"):
        choose(name, [t for t in of_type(_FLOAT64) if name in t.lower()])
    _suggest_body_speed(of_type(_ODOMETRY, _TWIST_STAMPED), suggestion)
    if states:
        topic = _pick(states, ("joint", "wheel"))
        names = joints.get(topic, [])
        wheels = [j for j in names if "wheel" in j.lower()] or names
        if wheels:
            choose("wheel_speed", [topic], f"{topic}:{wheels[0]}")
    return suggestion


def _suggest_body_speed(odoms: list[str], suggestion: dict[str, str]) -> None:
    if odoms:
        # Wheel odometry is derived from wheel speed and would hide the slip.
        suggestion["body_speed"] = _pick(
            odoms, ("gps", "ground", "visual", "filtered", "odom"), ("wheel", "cmd")
        )


def _suggest_wheels(
    topics: Mapping[str, str], state: str, wheels: Mapping[str, str]
) -> dict[str, str]:
    """Return a per-wheel map: ``wheels`` from one JointState; per-wheel sinkage, load, slip."""
    suggestion = {"wheels": _wheels_value(state, wheels)}
    _suggest_body_speed(
        [t for t, m in topics.items() if m in (_ODOMETRY, _TWIST_STAMPED)], suggestion
    )
    floats = [t for t, m in topics.items() if m == _FLOAT64]
    sinkage = [t for t in floats if "sink" in t.lower()] + [
        t for t, m in topics.items() if m == _RANGE
    ]
    for name, candidates in (
        ("sinkage", sinkage),
        ("load", [t for t in floats if "load" in t.lower()]),
        ("slip", [t for t in floats if "slip" in t.lower()]),
    ):
        unplaced: list[str] = []
        for topic in candidates:
            axle, side, _ = _wheel_position(topic)
            position = f"{axle}{side}" if axle and side else None
            if position is None:
                unplaced.append(topic)
            elif position in wheels:
                suggestion.setdefault(f"{name}_{position}", topic)
        if name == "sinkage" and unplaced and "fl" in wheels:
            # one sinkage laser of unnamed wheel: the measured wheel is the front-left one
            suggestion.setdefault("sinkage_fl", unplaced[0])
    return suggestion


def _suggest_mapping(reader: Any, bag_topics: Mapping[str, Any]) -> dict[str, str]:
    types = {name: str(info.msgtype) for name, info in bag_topics.items()}
    joints, efforts = _joint_names(reader, types)
    return _suggest_from(types, joints, efforts)


def _joint_names(
    reader: Any, types: Mapping[str, str]
) -> tuple[dict[str, list[str]], dict[str, bool]]:
    """Joint names of every JointState topic and whether it carries efforts (first message)."""
    joints: dict[str, list[str]] = {}
    efforts: dict[str, bool] = {}
    for topic, msgtype in types.items():
        if msgtype != _JOINT_STATE:
            continue
        connections = [c for c in reader.connections if c.topic == topic]
        for connection, _, raw in reader.messages(connections=connections):
            with contextlib.suppress(Exception):
                msg = reader.deserialize(raw, connection.msgtype)
                joints[topic] = list(msg.name)
                efforts[topic] = len(msg.effort) > 0
            break
    return joints, efforts


def inspect_bag(path: str | Path) -> BagSummary:
    """Summarise a ROS 2 bag: topics, types, message counts, rates and a topic map.

    Parameters
    ----------
    path
        Bag directory, ``.db3`` or ``.mcap`` file.

    Returns
    -------
    BagSummary
        Topics with counts and rates, and a suggested topic map.

    Raises
    ------
    InputError
        Missing or unreadable bag.

    Notes
    -----
    Reads every message's receive time (not its payload) to measure rates,
    and the first message of each JointState topic for its joint names.
    """
    src = str(path)
    reader = _open_any_reader(Path(path))
    try:
        bag_topics = reader.topics
        types = {name: str(info.msgtype) for name, info in bag_topics.items()}
        first: dict[str, int] = {}
        last: dict[str, int] = {}
        counts: dict[str, int] = dict.fromkeys(types, 0)
        try:
            for connection, receive_ns, _ in reader.messages():
                topic = connection.topic
                first.setdefault(topic, int(receive_ns))
                last[topic] = int(receive_ns)
                counts[topic] = counts.get(topic, 0) + 1
        except Exception as err:  # corrupt data inside the bag
            raise InputError(f"cannot read bag messages: {err}", source=src) from None
        joints, efforts = _joint_names(reader, types)
        duration_s = (max(last.values()) - min(first.values())) / 1e9 if first else 0.0
    finally:
        reader.close()
    summaries = []
    for name in sorted(types):
        count = counts.get(name, 0)
        span_s = (last[name] - first[name]) / 1e9 if count > 1 else 0.0
        rate = (count - 1) / span_s if span_s > 0 else float("nan")
        wheels = _wheels_of(joints.get(name, []))
        summaries.append(
            TopicSummary(
                name,
                types[name],
                count,
                rate,
                joints.get(name),
                efforts.get(name),
                None if wheels is None else _wheels_value(name, wheels),
            )
        )
    return BagSummary(src, duration_s, summaries, _suggest_from(types, joints, efforts))
