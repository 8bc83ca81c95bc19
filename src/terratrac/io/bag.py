"""ROS 2 bags (sqlite3 ``.db3`` and MCAP) as drive logs, read with :mod:`rosbags`.

No ROS installation is needed. :class:`BagLogReader` reads the topics of a
*topic map* (:mod:`terratrac.io.bag_topics`: which topic feeds which input,
the supported message types and fields), from the messages
(:mod:`terratrac.io.bag_messages`), aligned onto one timeline; without a map
it uses the map that :func:`~terratrac.io.bag_inspect.inspect_bag` suggests
(:mod:`terratrac.io.bag_inspect`).

Range sinkage topics (a distance to the ground, ``sinkage = offset - range``,
the offset given, learned or absent): :mod:`terratrac.io.bag_sinkage`.
Positions (an odometry's pose placed on the map by an origin, a
``NavSatFix``): :mod:`terratrac.io.bag_positions`.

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
(:func:`align_stream`), by :class:`~terratrac.io.bag_align.StreamAligner`, the
alignment the live node uses too (:mod:`terratrac.io.bag_align`). A row gets
NaN (a flagged sample, never an extrapolated one) for a stream when its time
is before the stream's first or after its last message, or when the two
messages that bracket it are more than ``max_gap_s`` (default 0.2 s) apart,
unless the time coincides with a message; a topic of positions only
(a GPS) across gaps up to 1.5 s
(:data:`~terratrac.io.bag_align.DEFAULT_POSITION_MAX_GAP_S`).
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

from array import array
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from terratrac.errors import InputError
from terratrac.estimation.layout import log_layout
from terratrac.io._common import DEFAULT_CHUNK_ROWS, FloatArray, LogChunk, LogReader
from terratrac.io.bag_align import DEFAULT_MAX_GAP_S, StreamAligner
from terratrac.io.bag_inspect import suggest_mapping
from terratrac.io.bag_messages import JointValue, message_stamp_ns, open_bag, value_extractor
from terratrac.io.bag_positions import FixCoordinate, OdomOrigin, place_odometry
from terratrac.io.bag_sinkage import (
    MIN_LEARN_SAMPLES,
    SinkageOffset,
    at_standstill,
)
from terratrac.io.bag_topics import (
    NAV_SAT_FIX_COLUMNS,
    RANGE,
    TIMELINE_ORDER,
    Channel,
    load_topic_map,
    map_channels,
    parse_topic_map,
    split_wheel_input,
)
from terratrac.models.axle import wheel_column

# The topic map's and the inspection's public names are importable from here too,
# as before they had modules of their own.
__all__ = ["BAG_SUFFIXES", "BagLogReader"]

#: File suffixes of single-file bags (a bag directory has ``metadata.yaml``).
BAG_SUFFIXES = (".db3", ".mcap")


def _topic_list(topics: Mapping[str, Any]) -> str:
    return ", ".join(f"{name} [{info.msgtype}]" for name, info in topics.items()) or "(none)"


@dataclass
class _Stream:
    channel: Channel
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
    map), and the positions ``x_m, y_m`` (``position``, or ``body_speed``
    with ``odom_origin``) and ``lat_deg, lon_deg`` (``gps``), each only for a
    mapped input. ``first_line`` is the 1-based row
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
    odom_origin
        Where the odometry frame sits on the map: the ``position`` topic's (or,
        without one, the ``body_speed`` Odometry's) pose gives ``x_m``, ``y_m``
        in the map's CRS (:mod:`terratrac.io.bag_positions`); None: no
        position from ``body_speed``, a ``position`` topic's frame as it is.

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
        a JointState of ``wheels`` without efforts, NavSatFix messages
        without a fix).
    range_sinkage
        Every Range sinkage column read as the sinkage itself (no offset
        given), with its topic (``{"sinkage_m": "/sinkage_laser"}``).
    no_fix_messages
        The ``gps`` topic's messages without a fix (NaN ``lat_deg``,
        ``lon_deg``), by topic; empty without ``gps``.

    Raises
    ------
    InputError
        Missing or unreadable bag, mapped topic not in the bag (the message
        lists the bag's topics), unsupported message type, missing joint (the
        message lists the joints), no messages on the timeline topic, a
        JointState mapped to a torque without efforts; an offset without a
        Range sinkage, or one that cannot be learned (too few reference
        samples, speeds not mapped); columns that break the log contract (a
        ``wheels`` JointState without efforts and no sinkage); an odometry
        origin without an Odometry to place (:func:`~terratrac.io.bag_positions.place_odometry`).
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
        odom_origin: OdomOrigin | None = None,
    ) -> None:
        self.source = Path(path)
        self.odom_origin = odom_origin
        self.no_fix_messages: dict[str, int] = {}
        self.chunk_rows = chunk_rows
        self.max_gap_s = max_gap_s
        self.use_receive_time = use_receive_time
        self.sinkage_offset_m: float | None = None
        self.sinkage_offset_samples: int | None = None
        self.sinkage_offsets_m: dict[str, float] = {}
        self.sinkage_offsets_samples: dict[str, int] = {}
        self.warnings: tuple[str, ...] = ()
        self.range_sinkage: dict[str, str] = {}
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
        reader = open_bag(self.source)
        try:
            bag_topics = reader.topics
            if topics is None:
                mapping = suggest_mapping(reader, bag_topics)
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
            msgtypes = {name: str(info.msgtype) for name, info in bag_topics.items()}
            specs = place_odometry(specs, msgtypes, odom_origin, src)
            self.topic_map = {name: str(spec) for name, spec in specs.items()}
            streams = self._read_streams(reader, bag_topics, map_channels(specs))
        finally:
            reader.close()
        no_effort = self._drop_missing_efforts(streams)
        self._count_no_fix(streams)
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
        self, reader: Any, bag_topics: Mapping[str, Any], channels: list[Channel]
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
            extract = value_extractor(channel, msgtype, src, self.odom_origin)
            stream = _Stream(channel, msgtype, extract)
            streams[channel.column] = stream
            by_topic.setdefault(topic, []).append(stream)
        connections = [c for c in reader.connections if c.topic in by_topic]
        try:
            for connection, receive_ns, raw in reader.messages(connections=connections):
                msg = reader.deserialize(raw, connection.msgtype)
                stamp = (
                    int(receive_ns) if self.use_receive_time else message_stamp_ns(msg, receive_ns)
                )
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
        return streams[next(c for c in TIMELINE_ORDER if c in streams)]

    def _count_no_fix(self, streams: Mapping[str, _Stream]) -> None:
        """Note the ``gps`` messages without a fix (NaN positions) in :attr:`warnings`."""
        stream = streams.get(NAV_SAT_FIX_COLUMNS[0])
        if stream is None or not isinstance(stream.extract, FixCoordinate):
            return
        topic, extract = stream.channel.spec.topic, stream.extract
        self.no_fix_messages[topic] = extract.no_fix
        if extract.no_fix:
            self.warnings = (
                *self.warnings,
                f"{self.source}: gps topic '{topic}' has {extract.no_fix} of {extract.messages} "
                "messages without a fix (status < 0): lat_deg and lon_deg are NaN there",
            )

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
            if not (isinstance(extract, JointValue) and stream.channel.effort):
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
        """Align the streams with the aligner of live topics, each topic fed sorted by stamp."""
        timeline = self._timeline(streams)
        aligner = StreamAligner([s.channel for s in streams.values()], max_gap_s=self.max_gap_s)
        line_ns = np.frombuffer(timeline.stamps, dtype=np.int64)
        origin_ns = int(line_ns.min())
        t_last_s = (int(line_ns.max()) - origin_ns) / 1e9
        batches = []
        for topic, columns in aligner.topic_columns.items():
            stamps = np.frombuffer(streams[columns[0]].stamps, dtype=np.int64)
            if topic != aligner.timeline_topic:
                relative_s = (stamps - origin_ns) / 1e9
                gap_s = aligner.max_gap_of(topic)
                self._check_overlap(topic, relative_s, t_last_s, timeline.channel, gap_s)
            order = np.argsort(stamps, kind="stable")
            values = [np.frombuffer(streams[c].values, dtype=np.float64)[order] for c in columns]
            batches.append(aligner.extend(topic, stamps[order], values))
        batches.append(aligner.flush())
        done = [b for b in batches if b is not None]
        self.time_origin_ns = origin_ns
        table: dict[str, FloatArray] = {"time_s": np.concatenate([b.time_s for b in done])}
        for column, stream in streams.items():
            extract = stream.extract
            if stream.channel.spec.topic == timeline.channel.spec.topic and not (
                not isinstance(extract, JointValue) or extract.seen or not stream.channel.effort
            ):
                continue  # a timeline JointState without efforts: no torque column
            table[column] = np.concatenate([b.columns[column] for b in done])
        return table

    def _ranges_to_sinkage(
        self,
        streams: Mapping[str, _Stream],
        offset: SinkageOffset,
        window_s: tuple[float, float] | None,
    ) -> None:
        """Turn every Range sinkage column into sinkage = offset - range."""
        sinkage = [s for s in streams.values() if split_wheel_input(s.channel.key)[0] == "sinkage"]
        ranges = [s for s in sinkage if s.msgtype == RANGE]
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
            f"a sinkage offset applies to a {RANGE} sinkage topic; {what}",
            source=str(self.source),
        )

    def _range_to_sinkage(
        self, channel: Channel, offset: SinkageOffset, window_s: tuple[float, float] | None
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
                f"{src}: sinkage topic '{topic}' is a {RANGE}, read as the sinkage itself; "
                "if it is the distance to the ground give --sinkage-offset-m M (or learn)",
            )
            self.range_sinkage[column] = topic
            return
        if offset is None or offset == "learn":
            t_s = self._table["time_s"]
            if window_s is not None:
                t0, t1 = window_s
                reference = (t_s >= t0) & (t_s <= t1)
                where = f"in the window {t0:g}..{t1:g} s"
            else:
                wheel = wheel_column("wheel_speed_radps", split_wheel_input(channel.key)[1])
                speeds = ("body_speed_mps", wheel)
                missing = [c for c in speeds if c not in self._table]
                if missing:
                    raise InputError(
                        "cannot learn the sinkage offset at standstill without "
                        f"{' and '.join(missing)}; give --sinkage-offset-m M or a window "
                        "(--sinkage-offset-window-s T0,T1)",
                        source=src,
                    )
                reference = at_standstill(self._table["body_speed_mps"], self._table[wheel])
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
        self, topic: str, stamps_s: FloatArray, t_last_s: float, timeline: Channel, gap_s: float
    ) -> None:
        """Refuse a stream whose time range is more than its gap from the timeline's 0..t_last_s."""
        if stamps_s.size == 0:
            raise InputError(f"topic '{topic}' has no messages", source=str(self.source))
        lo, hi = float(stamps_s.min()), float(stamps_s.max())
        if lo - t_last_s > gap_s or -hi > gap_s:
            hint = (
                ""
                if self.use_receive_time
                else "; header stamps and receive times may come from different clocks "
                "(try use_receive_time=True)"
            )
            raise InputError(
                f"topic '{topic}' covers {lo:.3f}..{hi:.3f} s, which does not overlap the "
                f"{timeline.key} topic's 0..{t_last_s:.3f} s{hint}",
                source=str(self.source),
            )

    def __iter__(self) -> Iterator[LogChunk]:
        for start in range(0, self.n_rows, self.chunk_rows):
            stop = min(start + self.chunk_rows, self.n_rows)
            columns = {name: values[start:stop] for name, values in self._table.items()}
            yield LogChunk(columns, start + 1, start)
