"""Online alignment of live ROS 2 topics onto the timeline: the bag reader's alignment, live.

:class:`OnlineAligner` takes messages one at a time, as a node receives them,
and returns the *aligned samples*: one per message of the timeline topic, with
the columns of a drive log. The rows come from
:class:`~terratrac.io.bag_align.StreamAligner`, the code that aligns a bag for
:class:`~terratrac.io.bag.BagLogReader` (the timeline, the interpolation, when a
row is final: :mod:`terratrac.io.bag_align`); this module reads the messages
(the topic map's fields, :func:`~terratrac.io.bag_messages.value_extractor`),
stamps them (``header.stamp``, or the receive time where there is no header or
the stamp is zero), turns a ``sensor_msgs/Range`` sinkage into
``sinkage_offset_m - range`` with a given offset, places an odometry's pose on
the map with a given origin (:mod:`terratrac.io.bag_positions`, as a bag's),
and restarts on a clock jump.

What equals what
----------------
The samples equal the rows ``terratrac estimate`` aligns from a bag holding
the messages the aligner was given (the same receive times for a message
without header), bit for bit, when

- each topic's messages arrive in stamp order (one reliable publisher does
  that), however the topics interleave: a sample waits until every other
  topic has a message at or after its stamp, so a topic far behind another (a
  replay at ``--rate 0``, an executor taking one message per topic in turn)
  changes when a sample leaves, not its values;
- no topic's delivery lags the timeline by more than ``quiet_after_s``
  (:data:`QUIET_AFTER_S`, 1 s of timeline stamps): a topic not heard for
  that long is *quiet*, and the samples no longer wait for it (a stopped
  sensor gives NaN past its last message instead of holding the estimate);
- the input ends with :meth:`OnlineAligner.flush` where the bag ends (the
  node flushes after :data:`~terratrac.ros.node.IDLE_FLUSH_S` without messages).

A node that starts (or restarts) in the middle of a drive, or that misses
messages, equals ``terratrac estimate`` on the bag of what it received: the
bag without the messages before its start, without the messages it missed.

Where the online result differs from a bag's
--------------------------------------------
- *late timeline messages*: one whose stamp is before the last emitted sample
  (but by less than ``clock_jump_s``) is dropped and counted in
  :attr:`OnlineAligner.late_samples`; in a bag it is a row of its own;
- *late messages of other topics*: one stamped before an emitted sample is
  used for the samples still to come; in a bag it could also have changed the
  emitted sample;
- a topic whose delivery lags the timeline by more than ``quiet_after_s`` is
  taken as quiet where a bag interpolates it;
- a ``wheels`` JointState without efforts gives NaN torques online (a bag
  drops those columns), and a learned sinkage offset is an offline feature.

A clock jump backwards
----------------------
A message stamped more than ``clock_jump_s`` (default 1 s) before the newest
message of its topic means the source restarted (a replayed bag starting
again, a simulation reset). Held samples are emitted first (with what is
known); then the topic's buffer starts again. When the timeline jumps, the
alignment restarts: a new time origin, the buffers of topics still in the old
run are emptied, and the next sample has :attr:`AlignedSample.restart` set, so
that the caller restarts its estimator. The samples of each run equal a bag of
that run's messages when the runs do not overlap in delivery (the input
pauses, or is flushed, between them).

Memory
------
Each topic keeps the messages from the last one at or before the oldest sample
still needed, and at most :data:`MAX_BUFFERED` messages.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from terratrac.io.bag_align import DEFAULT_MAX_GAP_S, AlignedBatch, StreamAligner
from terratrac.io.bag_messages import message_stamp_ns, value_extractor
from terratrac.io.bag_positions import FixCoordinate, OdomOrigin, place_odometry
from terratrac.io.bag_topics import RANGE, TopicSpec, map_channels, split_wheel_input

__all__ = ["CLOCK_JUMP_S", "MAX_BUFFERED", "QUIET_AFTER_S", "AlignedSample", "OnlineAligner"]

#: A message this much [s] before its topic's newest message restarts the alignment.
CLOCK_JUMP_S = 1.0
#: Most messages kept per topic (a topic running ahead of a silent timeline).
MAX_BUFFERED = 4096
#: A topic not heard while the timeline ran on by this much [s] is quiet (module docstring).
QUIET_AFTER_S = 1.0

_NS_PER_S = 1e9


@dataclass(frozen=True, slots=True)
class AlignedSample:
    """One aligned sample: a row of the drive log a bag of the same messages gives.

    Attributes
    ----------
    stamp_ns
        The timeline message's stamp [ns] (header stamp, or receive time).
    time_s
        Seconds since the first timeline message (since the restart).
    values
        Column -> value (``body_speed_mps``, ``sinkage_m_fl``, ...) in the
        offline reader's column order, without ``time_s``; NaN for what cannot
        be known (:func:`~terratrac.io.bag_align.align_stream`).
    restart
        The first sample after a clock jump backwards: restart the estimator.
    """

    stamp_ns: int
    time_s: float
    values: dict[str, float]
    restart: bool = False


class OnlineAligner:
    """Align live messages onto the timeline topic, as :class:`~terratrac.io.bag.BagLogReader`.

    Parameters
    ----------
    topic_map
        ``{input: TopicSpec}`` (:func:`~terratrac.io.bag_topics.parse_topic_map`).
    msgtypes
        Topic -> its message type (``"nav_msgs/msg/Odometry"``), for every mapped topic.
    max_gap_s
        Longest gap [s] across which a topic is interpolated.
    sinkage_offset_m
        Range sinkage topics: the range [m] over undisturbed ground
        (``sinkage = offset - range``), or None to read the range as the sinkage.
    clock_jump_s
        A message this much [s] before its topic's newest one restarts (module docstring).
    use_receive_time
        Stamp every message with its receive time, ignoring header stamps.
    quiet_after_s
        A topic not heard while the timeline ran on by this much [s] of its
        stamps no longer holds the samples (module docstring).
    odom_origin
        Where the odometry frame sits on the map: the ``position`` topic's (or
        the ``body_speed`` Odometry's) pose gives ``x_m``, ``y_m``, as
        :class:`~terratrac.io.bag.BagLogReader` reads them.

    Attributes
    ----------
    columns
        The aligned columns, ``time_s`` first, in the offline reader's order.
    timeline_topic
        The topic whose messages are the samples.
    restarts
        Number of clock jumps backwards of the timeline.

    Raises
    ------
    terratrac.errors.InputError
        A topic's type is not supported for its input; an odometry origin
        without an Odometry to place.
    """

    def __init__(
        self,
        topic_map: Mapping[str, TopicSpec],
        msgtypes: Mapping[str, str],
        *,
        max_gap_s: float = DEFAULT_MAX_GAP_S,
        sinkage_offset_m: float | None = None,
        clock_jump_s: float = CLOCK_JUMP_S,
        use_receive_time: bool = False,
        quiet_after_s: float = QUIET_AFTER_S,
        odom_origin: OdomOrigin | None = None,
    ) -> None:
        channels = map_channels(place_odometry(topic_map, msgtypes, odom_origin, "topic map"))
        self._core = StreamAligner(
            channels, max_gap_s=max_gap_s, quiet_after_s=quiet_after_s, max_buffered=MAX_BUFFERED
        )
        self.timeline_topic = self._core.timeline_topic
        self.columns = self._core.columns
        self.max_gap_s = max_gap_s
        self.use_receive_time = use_receive_time
        self._jump_ns = round(clock_jump_s * _NS_PER_S)
        by_column = {c.column: c for c in channels}
        self._extract: dict[str, list[Callable[[Any], float]]] = {
            topic: [
                value_extractor(by_column[c], msgtypes[topic], topic, odom_origin) for c in columns
            ]
            for topic, columns in self._core.topic_columns.items()
        }
        #: the gps topic's latitude (it counts the messages without a fix), else None
        self._fix = next(
            (f for fs in self._extract.values() for f in fs if isinstance(f, FixCoordinate)), None
        )
        self._offsets: dict[str, float] = {}
        for channel in channels:
            is_sinkage = split_wheel_input(channel.key)[0] == "sinkage"
            if (
                is_sinkage
                and msgtypes[channel.spec.topic] == RANGE
                and sinkage_offset_m is not None
            ):
                self._offsets[channel.column] = float(sinkage_offset_m)
        self._restart = False
        self.restarts = 0

    @property
    def topics(self) -> tuple[str, ...]:
        """The topics to subscribe to, the timeline first."""
        return tuple(self._core.topic_columns)

    @property
    def held(self) -> int:
        """Timeline samples waiting for other topics."""
        return self._core.held

    @property
    def no_fix_messages(self) -> int:
        """Messages of the ``gps`` topic without a fix (NaN ``lat_deg``, ``lon_deg``)."""
        return 0 if self._fix is None else self._fix.no_fix

    @property
    def late_samples(self) -> int:
        """Timeline messages dropped for arriving after a later sample was emitted."""
        return self._core.late_samples

    def stamp_of(self, msg: Any, receive_ns: int) -> int:
        """Return a message's stamp [ns]: its header stamp, else (or if zero) ``receive_ns``."""
        return int(receive_ns) if self.use_receive_time else message_stamp_ns(msg, receive_ns)

    def add(self, topic: str, msg: Any, receive_ns: int) -> list[AlignedSample]:
        """Take one message and return the samples it completes (often none or one).

        Parameters
        ----------
        topic
            The topic it came on (one of :attr:`topics`).
        msg
            The message (rclpy or rosbags: the same field names).
        receive_ns
            Its receive time [ns], the stamp of a message without header stamp.

        Returns
        -------
        list of AlignedSample
            The samples now decided, in stamp order.
        """
        stamp = self.stamp_of(msg, receive_ns)
        row = [f(msg) for f in self._extract[topic]]
        core = self._core
        out: list[AlignedSample] = []
        newest = core.newest_ns(topic)
        if newest is not None and stamp < newest - self._jump_ns:
            out += self.flush()
            if topic == self.timeline_topic:
                self._restart_timeline(stamp)
            else:
                core.clear(topic)
        out += self._samples(core.add(topic, stamp, row))
        return out

    def flush(self) -> list[AlignedSample]:
        """Emit every held sample with what is known now (end of input, restart)."""
        return self._samples(self._core.flush())

    def reset(self) -> None:
        """Forget everything, as a new aligner (the counters stay)."""
        self._core.restart()
        for topic in self.topics:
            self._core.clear(topic)
        self._restart = False

    # -- internals -----------------------------------------------------------------
    def _restart_timeline(self, stamp: int) -> None:
        self.restarts += 1
        core = self._core
        core.restart()
        for topic in self.topics[1:]:  # topics still in the old run
            newest = core.newest_ns(topic)
            if newest is not None and newest > stamp + self._jump_ns:
                core.clear(topic)
        self._restart = True

    def _samples(self, batch: AlignedBatch | None) -> list[AlignedSample]:
        if batch is None:
            return []
        columns = {c: v.tolist() for c, v in batch.columns.items()}
        for column, offset in self._offsets.items():
            columns[column] = [offset - v for v in columns[column]]
        names = list(columns)
        out = [
            AlignedSample(stamp, t_s, dict(zip(names, values, strict=True)))
            for stamp, t_s, *values in zip(
                batch.stamps_ns.tolist(), batch.time_s.tolist(), *columns.values(), strict=True
            )
        ]
        if self._restart:
            out[0] = AlignedSample(out[0].stamp_ns, out[0].time_s, out[0].values, restart=True)
            self._restart = False
        return out
