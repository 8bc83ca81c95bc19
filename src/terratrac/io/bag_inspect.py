"""What a ROS 2 bag holds, and a guess at its topic map (``terratrac inspect``).

:func:`inspect_bag` lists the topics of a bag (type, message count, rate; the
joints of a JointState and whether it carries efforts) and suggests a topic
map (:mod:`terratrac.io.bag_topics`) from the message types and the names of
the topics and joints: a ``wheels`` map when a JointState carries two or four
wheels with efforts (the joints' names say the position: ``front_left_wheel``,
``wheel_fl``, ``FrontLeftWheel``, ``lf``), else a one-wheel map. Wheel
odometry is not suggested as the body speed (it comes from the wheel speed and
would hide the slip). A bag opened without a topic map is read with this
suggestion (:class:`~terratrac.io.bag.BagLogReader`).

The position keys are suggested apart (:func:`suggest_positions`), for a soil
map: ``gps`` for a ``sensor_msgs/NavSatFix``, ``position`` for a
``nav_msgs/Odometry`` (which also needs ``--odom-origin``, the odometry frame's
place on the map, that the bag cannot tell). They are not in the suggested map,
so a bag read without one has no position columns.
"""

from __future__ import annotations

import contextlib
import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from terratrac.errors import InputError
from terratrac.io.bag_messages import open_bag, value_extractor
from terratrac.io.bag_sinkage import suggest_offset_m
from terratrac.io.bag_topics import (
    FLOAT64,
    JOINT_STATE,
    NAV_SAT_FIX,
    ODOMETRY,
    RANGE,
    TWIST_STAMPED,
    Channel,
    map_channels,
    parse_topic_map,
    split_wheel_input,
)
from terratrac.models.axle import WHEEL_POSITIONS, wheel_column
from terratrac.results import JsonValue, json_value

__all__ = ["BagSummary", "TopicSummary", "inspect_bag", "suggest_mapping", "suggest_positions"]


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
    suggested_sinkage_offset_m
        When the suggested map's sinkage is a ``sensor_msgs/Range`` topic (a
        distance to the ground): an offset [m] for it, its first range when
        the robot stands at the start of the bag
        (:func:`~terratrac.io.bag_sinkage.suggest_offset_m`); else None.
    suggested_positions
        The position keys of a topic map (:func:`suggest_positions`): ``gps`` and
        ``position`` (needs ``--odom-origin``), when the bag has such topics.
    """

    source: str
    duration_s: float
    topics: list[TopicSummary]
    suggested_mapping: dict[str, str]
    suggested_sinkage_offset_m: float | None = None
    suggested_positions: dict[str, str] = field(default_factory=dict)

    @property
    def range_sinkage_topics(self) -> tuple[str, ...]:
        """The suggested map's sinkage topics that are ``sensor_msgs/Range`` (need an offset)."""
        types = {topic.name: topic.msgtype for topic in self.topics}
        return tuple(
            topic
            for key, topic in self.suggested_mapping.items()
            if split_wheel_input(key)[0] == "sinkage" and types.get(topic) == RANGE
        )

    def to_dict(self) -> dict[str, JsonValue]:
        """Return the summary as plain JSON-serialisable data.

        Returns
        -------
        dict
            ``source``, ``duration_s``, ``suggested_mapping``,
            ``suggested_sinkage_offset_m``, ``suggested_positions`` and ``topics``,
            a list of ``{name, type, count, rate_hz, joints, efforts, wheels}``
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

    states = of_type(JOINT_STATE)
    four = [
        (t, w)
        for t in states
        if efforts.get(t) and (w := _wheels_of(joints.get(t, []))) is not None
    ]
    if four:
        return _suggest_wheels(topics, *max(four, key=lambda tw: len(tw[1])))
    floats = of_type(FLOAT64)
    choose("sinkage", [t for t in floats if "sink" in t.lower()])
    if "sinkage" not in suggestion and (ranges := of_type(RANGE)):
        choose("sinkage", [_pick(ranges, ("sink", "laser", "range", "height"))])
    for name in ("load", "slip"):
        choose(name, [t for t in of_type(FLOAT64) if name in t.lower()])
    _suggest_body_speed(of_type(ODOMETRY, TWIST_STAMPED), suggestion)
    if states:
        topic = _pick(states, ("joint", "wheel"))
        names = joints.get(topic, [])
        wheels = [j for j in names if "wheel" in j.lower()] or names
        if wheels:
            choose("wheel_speed", [topic], f"{topic}:{wheels[0]}")
    return suggestion


_ODOMETRY_PREFERRED = ("gps", "ground", "visual", "filtered", "odom")
"""Words of an odometry topic's name, most wanted first (body speed and position)."""

_ODOMETRY_AVOIDED = ("wheel", "cmd")
"""Words of an odometry topic's name to avoid: wheel odometry comes from the wheel speed (it
hides the slip, and drifts with it), a command is not a measurement."""


def _suggest_body_speed(odoms: list[str], suggestion: dict[str, str]) -> None:
    if odoms:
        suggestion["body_speed"] = _pick(odoms, _ODOMETRY_PREFERRED, _ODOMETRY_AVOIDED)


def suggest_positions(topics: Mapping[str, str]) -> dict[str, str]:
    """Guess the position keys of a topic map from ``{topic: msgtype}``.

    Parameters
    ----------
    topics
        The bag's topics and their message types.

    Returns
    -------
    dict[str, str]
        ``gps``: a ``sensor_msgs/NavSatFix`` topic (names with ``fix``, ``gps``,
        ``gnss`` first); ``position``: a ``nav_msgs/Odometry`` topic, by the body
        speed's preferences (placed on the map only with ``--odom-origin``, which
        the bag cannot tell). Empty without such topics.
    """
    suggestion: dict[str, str] = {}
    if fixes := [t for t, m in topics.items() if m == NAV_SAT_FIX]:
        suggestion["gps"] = _pick(fixes, ("fix", "gps", "gnss"))
    if odoms := [t for t, m in topics.items() if m == ODOMETRY]:
        suggestion["position"] = _pick(odoms, _ODOMETRY_PREFERRED, _ODOMETRY_AVOIDED)
    return suggestion


def _suggest_wheels(
    topics: Mapping[str, str], state: str, wheels: Mapping[str, str]
) -> dict[str, str]:
    """Return a per-wheel map: ``wheels`` from one JointState; per-wheel sinkage, load, slip."""
    suggestion = {"wheels": _wheels_value(state, wheels)}
    _suggest_body_speed(
        [t for t, m in topics.items() if m in (ODOMETRY, TWIST_STAMPED)], suggestion
    )
    floats = [t for t, m in topics.items() if m == FLOAT64]
    sinkage = [t for t in floats if "sink" in t.lower()] + [
        t for t, m in topics.items() if m == RANGE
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


def suggest_mapping(reader: Any, bag_topics: Mapping[str, Any]) -> dict[str, str]:
    """Guess the topic map of an open bag (the ``suggested_mapping`` of :func:`inspect_bag`).

    Parameters
    ----------
    reader
        The open bag (:func:`~terratrac.io.bag_messages.open_bag`); the first
        message of each JointState topic is read for its joints and efforts.
    bag_topics
        The bag's topics (``reader.topics``: name -> info with ``msgtype``).

    Returns
    -------
    dict[str, str]
        ``{input: "topic[:joint]"}``, possibly incomplete.
    """
    types = {name: str(info.msgtype) for name, info in bag_topics.items()}
    joints, efforts = _joint_names(reader, types)
    return _suggest_from(types, joints, efforts)


def _first_message(reader: Any, topic: str) -> Any | None:
    """Return the first message of a topic, deserialised (None: no message, or unreadable)."""
    connections = [c for c in reader.connections if c.topic == topic]
    for connection, _, raw in reader.messages(connections=connections):
        with contextlib.suppress(Exception):  # a message rosbags cannot decode: no guess
            return reader.deserialize(raw, connection.msgtype)
        break
    return None


def _joint_names(
    reader: Any, types: Mapping[str, str]
) -> tuple[dict[str, list[str]], dict[str, bool]]:
    """Joint names of every JointState topic and whether it carries efforts (first message)."""
    joints: dict[str, list[str]] = {}
    efforts: dict[str, bool] = {}
    for topic, msgtype in types.items():
        if msgtype != JOINT_STATE:
            continue
        msg = _first_message(reader, topic)
        if msg is not None:
            joints[topic] = list(msg.name)
            efforts[topic] = len(msg.effort) > 0
    return joints, efforts


def _first_value(reader: Any, channel: Channel, msgtype: str, source: str) -> float:
    """Return the value of a channel in the first message of its topic (NaN: unreadable)."""
    msg = _first_message(reader, channel.spec.topic)
    if msg is None:
        return math.nan
    try:
        return value_extractor(channel, msgtype, source)(msg)
    except InputError:  # a joint the message does not name, say: no suggestion
        return math.nan


def _suggest_sinkage_offset(
    reader: Any, types: Mapping[str, str], mapping: Mapping[str, str], source: str
) -> float | None:
    """Suggest the offset of the map's first Range sinkage topic from the start of the bag.

    The first range, the first body speed and the first speed of that wheel
    go to :func:`~terratrac.io.bag_sinkage.suggest_offset_m`; None without a
    Range sinkage topic, with an incomplete map or speeds that are not mapped.
    """
    try:
        channels = map_channels(parse_topic_map(mapping, source))
    except InputError:  # an incomplete suggestion
        return None
    by_column = {channel.column: channel for channel in channels}
    for channel in channels:
        name, position = split_wheel_input(channel.key)
        if name != "sinkage" or types.get(channel.spec.topic) != RANGE:
            continue
        body = by_column.get("body_speed_mps")
        wheel = by_column.get(wheel_column("wheel_speed_radps", position))
        if body is None or wheel is None:
            return None
        return suggest_offset_m(
            _first_value(reader, channel, RANGE, source),
            _first_value(reader, body, types[body.spec.topic], source),
            _first_value(reader, wheel, types[wheel.spec.topic], source),
        )
    return None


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
    the first message of each JointState topic for its joint names, and, for
    a Range sinkage topic, the first message of it and of the speed topics.
    """
    src = str(path)
    reader = open_bag(Path(path))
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
        suggestion = _suggest_from(types, joints, efforts)
        offset_m = _suggest_sinkage_offset(reader, types, suggestion, src)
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
    return BagSummary(src, duration_s, summaries, suggestion, offset_m, suggest_positions(types))
