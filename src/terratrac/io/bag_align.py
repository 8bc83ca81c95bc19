"""The one alignment of ROS 2 topics onto the timeline, for a bag and for live topics alike.

:class:`StreamAligner` takes each topic's messages (a stamp [ns] and the
values of the log columns the topic feeds) and returns the *aligned rows*:
one per message of the timeline topic, with every other topic linearly
interpolated at its stamp (:func:`align_matrix`; a live message's one row:
:func:`align_row`, the same bit for bit in Python floats).
:class:`~terratrac.io.bag.BagLogReader` feeds it a whole bag (each topic
sorted by stamp) and :class:`~terratrac.ros.align.OnlineAligner` the messages
of a live graph one at a time, in the order they arrive: both get their rows
from this code, so the live node and ``terratrac estimate`` on a bag of the
same messages give the same numbers, bit for bit.

The rows
--------
- the *timeline* is the topic of the first sinkage (``sinkage``, then
  ``sinkage_fl``, ... ``sinkage_rr``), else of the first torque, else of the
  first current (:data:`~terratrac.io.bag_topics.TIMELINE_ORDER`); the other
  columns of the timeline topic are taken as sent;
- every other topic is linearly interpolated at each timeline stamp, with NaN
  before its first message, after its last one, and across a gap between two
  messages longer than ``max_gap_s`` (:data:`DEFAULT_MAX_GAP_S`), unless the
  stamp coincides with a message (:func:`align_stream`); of two messages with
  the same stamp the one that came last is kept;
- a topic that gives only positions (``x_m``, ``y_m``, ``lat_deg``,
  ``lon_deg``: a GPS at 1 to 10 Hz, a pose topic of its own) is interpolated
  the same way, across gaps up to ``position_max_gap_s``
  (:data:`DEFAULT_POSITION_MAX_GAP_S`, 1.5 s: a 1 Hz receiver's fixes with
  their jitter, not a lost fix). Interpolation, not sample-and-hold, as every
  other stream: a robot moves smoothly between fixes (at 1 m/s a held 1 Hz fix
  lags by up to 1 m, a linear one by the path's curvature), and a row then
  waits for the fix after it, as for any topic (below);
- ``time_s`` is in seconds since the first timeline message.

When a row is final
-------------------
A timeline message at stamp t becomes a row once every other topic is
*decided* at t, and rows leave in stamp order:

- the topic has a message stamped at or after t: with each topic's messages
  in stamp order, nothing that comes later can change its bracket of t, so
  the row is what the whole bag gives, however the topics' deliveries
  interleave (one topic far behind another, a replay at full speed);
- or the input ends (:meth:`StreamAligner.flush`): the rest is what is known,
  as at the end of a bag;
- or, live only (``quiet_after_s``), the topic is *quiet*: the timeline has
  run on by more than ``quiet_after_s`` of its stamps since the topic's last
  message arrived (or since the first timeline message, for a topic not heard
  yet; for a topic of positions only, by more than its gap too).
  Deliveries that lag behind each other do not make a topic quiet; a
  sensor that stopped does, and its rows then carry what is known (NaN past
  its last message) instead of waiting for it.

So a row waits for one message of each other topic at or after its stamp,
which is the latency the alignment costs (a 1 Hz GPS mapped live: up to a
second). Rows are emitted in *batches*
(:class:`AlignedBatch`): a bag gives one or two, a live message usually
completes none or one.

Memory
------
Each topic keeps its messages from the left bracket of the last emitted row
on (a live topic at most ``max_buffered``), 8 bytes per column and 8 for the
stamp per message; the held timeline rows as much.
"""

from __future__ import annotations

import math
from array import array
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from terratrac.io._common import FloatArray
from terratrac.io.bag_topics import (
    COLUMN_ORDER,
    NAV_SAT_FIX_COLUMNS,
    ODOMETRY_POSITION_COLUMNS,
    TIMELINE_ORDER,
    Channel,
)

__all__ = [
    "DEFAULT_MAX_GAP_S",
    "DEFAULT_POSITION_MAX_GAP_S",
    "AlignedBatch",
    "StreamAligner",
    "align_matrix",
    "align_row",
    "align_stream",
]

#: Longest gap [s] in a resampled stream across which it is interpolated.
DEFAULT_MAX_GAP_S = 0.2
#: Longest gap [s] across which a topic of positions only is interpolated (module docstring).
DEFAULT_POSITION_MAX_GAP_S = 1.5

_POSITION_COLUMNS = frozenset((*ODOMETRY_POSITION_COLUMNS, *NAV_SAT_FIX_COLUMNS))

_NS_PER_S = 1e9

IntArray = npt.NDArray[np.int64]


def align_matrix(
    t_target_s: FloatArray,
    t_source_s: FloatArray,
    values: FloatArray,
    *,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
) -> FloatArray:
    """Linearly interpolate the columns of one stream onto other times (:func:`align_stream`).

    The interpolation takes the steps of :func:`numpy.interp` (NumPy 2) on
    every column at once: ``slope * (t - t_lo) + v_lo`` with ``slope = (v_hi -
    v_lo) / (t_hi - t_lo)``, and where that is NaN ``slope * (t - t_hi) +
    v_hi``, then ``v_lo`` when both ends are equal; a target on a sample takes
    its value. Each column equals ``numpy.interp`` of it bit for bit.

    Parameters
    ----------
    t_target_s, t_source_s, max_gap_s
        As for :func:`align_stream`: target times [s], the stream's times [s]
        in any order, the longest gap [s] interpolated across.
    values
        The stream's values, one row per source time and one column per quantity.

    Returns
    -------
    numpy.ndarray
        ``(len(t_target_s), n_columns)``: each column as :func:`align_stream` gives it.
    """
    t_target = np.asarray(t_target_s, dtype=np.float64)
    t_source = np.asarray(t_source_s, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64).reshape(t_source.size, -1)
    if t_source.size == 0:
        return np.full((t_target.size, v.shape[1]), np.nan)
    order = np.argsort(t_source, kind="stable")
    t_src = t_source[order]
    last_of_run = np.ones(t_src.size, dtype=bool)  # of equal stamps, the last
    np.not_equal(t_src[1:], t_src[:-1], out=last_of_run[:-1])
    t_src, v_src = t_src[last_of_run], v[order][last_of_run]
    right = np.searchsorted(t_src, t_target, side="right")  # t_src[right-1] <= t < t_src[right]
    lo = np.maximum(right - 1, 0)  # right is in 0..size
    hi = np.minimum(right, t_src.size - 1)
    t_lo, t_hi = t_src[lo], t_src[hi]
    v_lo, v_hi = v_src[lo], v_src[hi]
    exact = t_lo == t_target
    inside = (t_target >= t_src[0]) & (t_target <= t_src[-1])
    ok = inside & (exact | (t_hi - t_lo <= max_gap_s))
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = (v_hi - v_lo) / (t_hi - t_lo)[:, None]
        out: FloatArray = slope * (t_target - t_lo)[:, None] + v_lo
        nan = np.isnan(out)
        if nan.any():  # as numpy.interp: from the other end, then a plateau
            out = np.where(nan, slope * (t_target - t_hi)[:, None] + v_hi, out)
            out = np.where(np.isnan(out) & (v_lo == v_hi), v_lo, out)
    out = np.where(exact[:, None], v_lo, out)
    out[~ok] = np.nan
    return out


def align_row(
    t_target_s: float,
    t_source_s: Sequence[float],
    values: Sequence[float],
    width: int,
    *,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
) -> list[float]:
    """Interpolate the columns of a sorted stream at one time, in Python floats.

    :func:`align_matrix` at one target, bit for bit (the same IEEE steps on the
    same doubles, ``numpy.interp``'s), without NumPy's cost per call: the live
    aligner's one row from a few buffered messages (:class:`StreamAligner`).
    The stream's times must be sorted, equal times in arrival order (the last
    of them is kept, as :func:`align_matrix` keeps it).

    Parameters
    ----------
    t_target_s
        The time to interpolate at [s].
    t_source_s
        The stream's times [s], sorted.
    values
        The stream's values row after row, ``width`` a time (row-major).
    width
        Columns of the stream.
    max_gap_s
        The longest gap [s] interpolated across (:func:`align_stream`).

    Returns
    -------
    list of float
        One value per column: NaN before the first time, after the last and
        inside a longer gap, unless ``t_target_s`` is on a time.
    """
    t = t_target_s
    right = bisect_right(t_source_s, t)  # t_source_s[right - 1] <= t < t_source_s[right]
    if right == 0:
        return [math.nan] * width
    t_lo = t_source_s[right - 1]
    lo = (right - 1) * width  # the last of equal times: bisect_right passed them all
    if t_lo == t:  # on a sample: its value
        return list(values[lo : lo + width])
    if right == len(t_source_s):
        return [math.nan] * width
    t_hi = t_source_s[right]
    dt = t_hi - t_lo
    if not dt <= max_gap_s:  # as align_matrix's test (a NaN limit interpolates nothing)
        return [math.nan] * width
    hi = (bisect_right(t_source_s, t_hi, right) - 1) * width  # the last of equal times
    out = []
    for v_lo, v_hi in zip(values[lo : lo + width], values[hi : hi + width], strict=True):
        slope = (v_hi - v_lo) / dt
        x = slope * (t - t_lo) + v_lo
        if math.isnan(x):  # as numpy.interp: from the other end, then a plateau
            x = slope * (t - t_hi) + v_hi
            if math.isnan(x) and v_lo == v_hi:
                x = v_lo
        out.append(x)
    return out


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
    column = np.asarray(values, dtype=np.float64).reshape(-1, 1)
    return align_matrix(t_target_s, t_source_s, column, max_gap_s=max_gap_s)[:, 0].copy()


@dataclass(frozen=True)
class AlignedBatch:
    """Aligned rows, in stamp order.

    Attributes
    ----------
    stamps_ns
        Each row's timeline stamp [ns].
    time_s
        Seconds since the first timeline message (of the run).
    columns
        Column -> values, in the order of :attr:`StreamAligner.columns` (without ``time_s``).
    """

    stamps_ns: IntArray
    time_s: FloatArray
    columns: dict[str, FloatArray]

    def __len__(self) -> int:
        return int(self.stamps_ns.size)


@dataclass
class _Buffer:
    """One topic's messages in stamp order: stamps [ns] and their values, one row each."""

    columns: list[str]
    #: the longest gap [s] across which this topic is interpolated
    max_gap_s: float = DEFAULT_MAX_GAP_S
    #: live: the least silence [ns] of timeline stamps that makes this topic quiet
    quiet_ns: int = 0
    stamps: array[int] = field(default_factory=lambda: array("q"))
    #: the rows one after another (row-major, ``len(columns)`` values a message)
    values: array[float] = field(default_factory=lambda: array("d"))
    newest_ns: int | None = None
    #: the timeline's newest stamp when this topic's last message arrived (None: not since
    #: the run's first timeline message)
    heard_ns: int | None = None

    def insert(self, stamp_ns: int, row: Sequence[float]) -> None:
        """Insert one message after those with a stamp at or before its own."""
        stamps = self.stamps
        if not stamps or stamp_ns >= stamps[-1]:
            stamps.append(stamp_ns)
            self.values.extend(row)
        else:
            i = bisect_right(stamps, stamp_ns)
            stamps.insert(i, stamp_ns)
            k = len(self.columns)
            self.values[i * k : i * k] = array("d", row)
        if self.newest_ns is None or stamp_ns > self.newest_ns:
            self.newest_ns = stamp_ns

    def extend(self, stamps_ns: IntArray, rows: Sequence[FloatArray]) -> None:
        """Append messages sorted by stamp (a stable sort keeps the later of equal stamps last)."""
        if not stamps_ns.size:
            return
        matrix = np.column_stack([np.asarray(r, dtype=np.float64) for r in rows])
        if self.stamps and int(stamps_ns[0]) < self.stamps[-1]:
            stamps = np.concatenate([self.view(), stamps_ns])
            order = np.argsort(stamps, kind="stable")
            merged = np.concatenate([self.matrix(), matrix])[order]
            self.clear()
            self.extend(stamps[order], [merged[:, j] for j in range(merged.shape[1])])
            return
        self.stamps.frombytes(np.ascontiguousarray(stamps_ns, dtype=np.int64).tobytes())
        self.values.frombytes(np.ascontiguousarray(matrix).tobytes())
        newest = int(stamps_ns.max())
        if self.newest_ns is None or newest > self.newest_ns:
            self.newest_ns = newest

    def view(self) -> IntArray:
        """Return a copy of the stamps [ns] as an array."""
        return np.frombuffer(self.stamps, dtype=np.int64).copy()

    def matrix(self) -> FloatArray:
        """Return a copy of the values, one row per message."""
        flat = np.frombuffer(self.values, dtype=np.float64).copy()
        return flat.reshape(len(self.stamps), len(self.columns))

    def drop_first(self, n: int) -> None:
        """Forget the ``n`` oldest messages."""
        if n > 0:
            del self.stamps[:n]
            del self.values[: n * len(self.columns)]

    def clear(self) -> None:
        """Forget every message."""
        self.drop_first(len(self.stamps))
        self.newest_ns = self.heard_ns = None


class StreamAligner:
    """Align topics onto the timeline topic's messages (module docstring).

    Parameters
    ----------
    channels
        The log columns and the topics that feed them
        (:func:`~terratrac.io.bag_topics.map_channels`).
    max_gap_s
        Longest gap [s] across which a topic is interpolated.
    position_max_gap_s
        The same for a topic that gives positions only (``x_m``, ``y_m``,
        ``lat_deg``, ``lon_deg``).
    quiet_after_s
        Live input: a topic not heard while the timeline ran on by this much
        [s] of its stamps (a topic of positions only: and by its gap) is quiet
        (its rows no longer wait for it); None (a bag) never.
    max_buffered
        Most messages kept per topic (a topic running on while the timeline is
        silent); None keeps all.

    Attributes
    ----------
    columns
        The aligned columns, ``time_s`` first, in the order of
        :data:`~terratrac.io.bag_topics.COLUMN_ORDER`.
    timeline_topic
        The topic whose messages are the rows.
    topic_columns
        Topic -> the columns it feeds, the timeline's first.
    late_samples
        Timeline messages dropped for a stamp before the last emitted row.
    """

    def __init__(
        self,
        channels: Sequence[Channel],
        *,
        max_gap_s: float = DEFAULT_MAX_GAP_S,
        position_max_gap_s: float = DEFAULT_POSITION_MAX_GAP_S,
        quiet_after_s: float | None = None,
        max_buffered: int | None = None,
    ) -> None:
        by_column = {c.column: c for c in channels}
        timeline_column = next(c for c in TIMELINE_ORDER if c in by_column)
        self.timeline_topic = by_column[timeline_column].spec.topic
        self.max_gap_s = max_gap_s
        self._quiet_ns = None if quiet_after_s is None else round(quiet_after_s * _NS_PER_S)
        self._max_buffered = max_buffered
        self.columns = ["time_s", *(c for c in COLUMN_ORDER if c in by_column)]
        topics: dict[str, list[str]] = {self.timeline_topic: []}
        for column in self.columns[1:]:
            topics.setdefault(by_column[column].spec.topic, []).append(column)
        self.topic_columns = topics
        self._buffers = {topic: _Buffer(cols) for topic, cols in topics.items()}
        for topic, buffer in self._buffers.items():
            if topic != self.timeline_topic and _POSITION_COLUMNS.issuperset(buffer.columns):
                buffer.max_gap_s = position_max_gap_s
                buffer.quiet_ns = round(position_max_gap_s * _NS_PER_S)
            else:
                buffer.max_gap_s = max_gap_s
        #: the held timeline rows, a buffer of their own (stamp order, arrival order for ties)
        self._pending = self._buffers[self.timeline_topic]
        self._others = [b for t, b in self._buffers.items() if t != self.timeline_topic]
        self.origin_ns: int | None = None
        self._timeline_newest_ns: int | None = None
        self._last_emitted_ns: int | None = None
        self.late_samples = 0

    @property
    def held(self) -> int:
        """Timeline rows waiting for other topics."""
        return len(self._pending.stamps)

    def max_gap_of(self, topic: str) -> float:
        """Return the longest gap [s] across which a topic is interpolated."""
        return self._buffers[topic].max_gap_s

    def newest_ns(self, topic: str) -> int | None:
        """Return the newest stamp [ns] a topic has given in this run (None: none yet)."""
        if topic == self.timeline_topic:
            return self._timeline_newest_ns
        return self._buffers[topic].newest_ns

    def add(self, topic: str, stamp_ns: int, row: Sequence[float]) -> AlignedBatch | None:
        """Take one message (its stamp and the values of the topic's columns).

        Returns
        -------
        AlignedBatch or None
            The rows it completes, if any.
        """
        if topic == self.timeline_topic:
            if not self._take_timeline(stamp_ns):
                return None
            self._pending.insert(stamp_ns, row)
        else:
            buffer = self._buffers[topic]
            buffer.insert(stamp_ns, row)
            buffer.heard_ns = self._timeline_newest_ns
            if self._max_buffered is not None and len(buffer.stamps) > self._max_buffered:
                buffer.drop_first(len(buffer.stamps) - self._max_buffered)
        return self._ready()

    def extend(
        self, topic: str, stamps_ns: IntArray, rows: Sequence[FloatArray]
    ) -> AlignedBatch | None:
        """Take many messages of one topic, sorted by stamp (a bag's stream).

        Parameters
        ----------
        topic
            The topic.
        stamps_ns
            Their stamps [ns], sorted.
        rows
            One array per column of the topic (:attr:`topic_columns`), aligned with the stamps.

        Returns
        -------
        AlignedBatch or None
            The rows they complete, if any.
        """
        if not stamps_ns.size:
            return None
        if topic == self.timeline_topic:
            first, newest = int(stamps_ns[0]), int(stamps_ns[-1])
            if self.origin_ns is None:
                self.origin_ns = first
            if self._timeline_newest_ns is None or newest > self._timeline_newest_ns:
                self._timeline_newest_ns = newest
        self._buffers[topic].extend(stamps_ns, rows)
        if topic != self.timeline_topic:
            self._buffers[topic].heard_ns = self._timeline_newest_ns
        return self._ready()

    def flush(self) -> AlignedBatch | None:
        """Emit every held row with what is known now (the end of the input)."""
        return self._emit(self.held)

    def restart(self) -> None:
        """Start a new run: a new time origin, no held rows (flush first to keep them)."""
        self._pending.clear()
        self.origin_ns = self._timeline_newest_ns = self._last_emitted_ns = None
        for buffer in self._others:
            buffer.heard_ns = None

    def clear(self, topic: str) -> None:
        """Forget a topic's messages (it restarted)."""
        self._buffers[topic].clear()

    # -- internals -----------------------------------------------------------------
    def _take_timeline(self, stamp_ns: int) -> bool:
        """Note a timeline stamp; False for one before the last emitted row (dropped)."""
        if self._timeline_newest_ns is None or stamp_ns > self._timeline_newest_ns:
            self._timeline_newest_ns = stamp_ns
        if self.origin_ns is None:
            self.origin_ns = stamp_ns
        if self._last_emitted_ns is not None and stamp_ns < self._last_emitted_ns:
            self.late_samples += 1
            return False
        return True

    def _quiet(self, buffer: _Buffer) -> bool:
        if self._quiet_ns is None:
            return False
        newest, origin = self._timeline_newest_ns, self.origin_ns
        assert newest is not None  # a row is held
        assert origin is not None
        heard = origin if buffer.heard_ns is None else buffer.heard_ns
        return newest - heard > max(self._quiet_ns, buffer.quiet_ns)

    def _ready(self) -> AlignedBatch | None:
        """Emit the leading held rows that every other topic has decided."""
        if not self.held:
            return None
        limit: int | None = None
        for buffer in self._others:
            if self._quiet(buffer):
                continue
            if buffer.newest_ns is None:
                return None
            limit = buffer.newest_ns if limit is None else min(limit, buffer.newest_ns)
        n = self.held if limit is None else bisect_right(self._pending.stamps, limit)
        return self._emit(n)

    def _emit(self, n: int) -> AlignedBatch | None:
        if n <= 0:
            return None
        if n == 1:  # a live message's one row: without NumPy's cost per call
            return self._emit_one()
        origin = self.origin_ns
        assert origin is not None
        pending = self._pending
        stamps = pending.view()[:n]
        t_s: FloatArray = (stamps - origin) / _NS_PER_S
        rows = pending.matrix()[:n]
        values = {c: rows[:, j] for j, c in enumerate(pending.columns)}
        for buffer in self._others:
            source_s = (buffer.view() - origin) / _NS_PER_S
            aligned = align_matrix(t_s, source_s, buffer.matrix(), max_gap_s=buffer.max_gap_s)
            values.update((c, aligned[:, j]) for j, c in enumerate(buffer.columns))
        return self._emitted(stamps, t_s, values)

    def _emit_one(self) -> AlignedBatch:
        """Emit the first held row as :meth:`_emit` does, in Python floats (:func:`align_row`)."""
        origin = self.origin_ns
        assert origin is not None
        pending = self._pending
        stamp = pending.stamps[0]
        t_s = (stamp - origin) / _NS_PER_S
        row = dict(zip(pending.columns, pending.values[: len(pending.columns)], strict=True))
        for buffer in self._others:
            source_s = [(s - origin) / _NS_PER_S for s in buffer.stamps]
            aligned = align_row(
                t_s, source_s, buffer.values, len(buffer.columns), max_gap_s=buffer.max_gap_s
            )
            row.update(zip(buffer.columns, aligned, strict=True))
        one = np.array([[row[c] for c in self.columns[1:]]])
        values = {c: one[:, j] for j, c in enumerate(self.columns[1:])}
        return self._emitted(np.array([stamp], dtype=np.int64), np.array([t_s]), values)

    def _emitted(
        self, stamps: IntArray, t_s: FloatArray, values: dict[str, FloatArray]
    ) -> AlignedBatch:
        """Drop the emitted rows and what no later row needs; return them as a batch."""
        self._pending.drop_first(stamps.size)
        last = int(stamps[-1])
        self._last_emitted_ns = last
        for buffer in self._others:  # all but the left bracket of the last row
            buffer.drop_first(bisect_right(buffer.stamps, last) - 1)
        return AlignedBatch(stamps, t_s, {c: values[c] for c in self.columns[1:]})
