"""Open a drive log of any supported format: :func:`open_log` and :func:`read_log`."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from terratrac.errors import InputError
from terratrac.io._common import DEFAULT_CHUNK_ROWS, FloatArray, LogReader
from terratrac.io.bag import BAG_SUFFIXES, BagLogReader
from terratrac.io.bag_align import DEFAULT_MAX_GAP_S
from terratrac.io.bag_positions import OdomOrigin
from terratrac.io.bag_sinkage import SinkageOffset
from terratrac.io.csvlog import CsvLogReader
from terratrac.io.parquetlog import ParquetLogReader

__all__ = ["LOG_SUFFIXES", "open_log", "read_log"]

#: File suffixes :func:`open_log` recognises (a directory is a ROS 2 bag).
LOG_SUFFIXES = (".csv", ".csv.gz", ".parquet", ".pq", *BAG_SUFFIXES)

_SQLITE_MAGIC = b"SQLite format 3\x00"
_MCAP_MAGIC = b"\x89MCAP"


def _sniff(path: Path) -> str:
    """Guess the format of a file with an unknown suffix from its first bytes."""
    try:
        with path.open("rb") as stream:
            head = stream.read(16)
    except OSError as err:
        raise InputError(f"cannot read file: {err.strerror}", source=str(path)) from None
    if head.startswith(b"PAR1"):
        return "parquet"
    if head.startswith((_SQLITE_MAGIC, _MCAP_MAGIC)):
        raise InputError(
            "looks like a ROS 2 bag file; name it .db3 (sqlite3) or .mcap", source=str(path)
        )
    return "csv"


def open_log(
    path: str | Path,
    *,
    chunk_rows: int = DEFAULT_CHUNK_ROWS,
    topics: Mapping[str, str] | str | Path | None = None,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    use_receive_time: bool = False,
    validate: bool = True,
    sinkage_offset_m: SinkageOffset = None,
    sinkage_offset_window_s: tuple[float, float] | None = None,
    drop_incomplete_last_row: bool = False,
    odom_origin: OdomOrigin | None = None,
) -> LogReader:
    """Open a drive log for chunked reading; the format follows the path.

    Parameters
    ----------
    path
        ``.csv`` (or gzip-compressed ``.csv.gz``, decompressed as it
        streams), ``.parquet`` (or ``.pq``), a ROS 2 bag directory, or a
        ``.db3`` / ``.mcap`` bag file. Other suffixes are read as CSV unless
        the content is Parquet.
    chunk_rows
        Rows per :class:`~terratrac.io.LogChunk` (the last may be shorter).
    topics
        Bags only: topic map ``{input: "topic[:joint]"}`` or a TOML file with a
        ``[map]`` table; ``None`` guesses it (see :func:`~terratrac.io.inspect_bag`).
    max_gap_s
        Bags only: longest gap [s] across which a stream is interpolated.
    use_receive_time
        Bags only: stamp messages with the bag receive time, not ``header.stamp``.
    validate
        CSV and Parquet: check the drive-log contract (:func:`~terratrac.io.log_layout`).
        ``False`` opens any numeric table.
    sinkage_offset_m, sinkage_offset_window_s
        Bags with a ``sensor_msgs/Range`` sinkage topic: ``sinkage = offset -
        range`` with the offset given [m] or ``"learn"``-ed (see
        :mod:`terratrac.io.bag`).
    drop_incomplete_last_row
        CSV only: a last line with fewer values than the header (a log cut
        short, e.g. by a power loss) is dropped with a warning instead of
        refused (:class:`~terratrac.io.csvlog.CsvLogReader`).
    odom_origin
        Bags only: where the odometry frame sits on the map, for ``x_m``,
        ``y_m`` from an Odometry's pose (:mod:`terratrac.io.bag_positions`).

    Returns
    -------
    LogReader
        Knows ``columns`` and ``source``; iterate it for chunks.

    Raises
    ------
    InputError
        Any problem with the file, named in one line.
    """
    if chunk_rows < 1:
        raise InputError(f"chunk_rows must be at least 1, got {chunk_rows}", source="chunk_rows")
    p = Path(path)
    suffix = p.suffix.lower()
    if p.is_dir() or suffix in BAG_SUFFIXES:
        if not p.exists():
            raise InputError("bag not found (no such file or directory)", source=str(p))
        return BagLogReader(
            p,
            topics,
            chunk_rows=chunk_rows,
            max_gap_s=max_gap_s,
            use_receive_time=use_receive_time,
            sinkage_offset_m=sinkage_offset_m,
            sinkage_offset_window_s=sinkage_offset_window_s,
            odom_origin=odom_origin,
        )
    if topics:
        raise InputError("a topic map applies to ROS 2 bags only", source=str(p))
    if sinkage_offset_m is not None or sinkage_offset_window_s is not None:
        raise InputError(
            "a sinkage offset applies to ROS 2 bags with a sensor_msgs/Range sinkage topic; "
            "a CSV or Parquet log gives sinkage_m",
            source=str(p),
        )
    if odom_origin is not None:
        raise InputError(
            "an odometry origin (--odom-origin) applies to ROS 2 bags with a nav_msgs/Odometry; "
            "a CSV or Parquet log gives x_m, y_m",
            source=str(p),
        )
    if not p.exists():
        raise InputError("file not found", source=str(p))
    if suffix in (".parquet", ".pq") or (suffix != ".csv" and _sniff(p) == "parquet"):
        return ParquetLogReader(p, chunk_rows=chunk_rows, validate=validate)
    return CsvLogReader(
        p,
        chunk_rows=chunk_rows,
        validate=validate,
        drop_incomplete_last_row=drop_incomplete_last_row,
    )


def read_log(
    path: str | Path,
    *,
    topics: Mapping[str, str] | str | Path | None = None,
    max_gap_s: float = DEFAULT_MAX_GAP_S,
    use_receive_time: bool = False,
    validate: bool = True,
    sinkage_offset_m: SinkageOffset = None,
    sinkage_offset_window_s: tuple[float, float] | None = None,
    drop_incomplete_last_row: bool = False,
    odom_origin: OdomOrigin | None = None,
) -> dict[str, FloatArray]:
    """Read a whole (small) drive log into memory.

    Parameters
    ----------
    path, topics, max_gap_s, use_receive_time, validate
        As for :func:`open_log`.
    sinkage_offset_m, sinkage_offset_window_s, drop_incomplete_last_row, odom_origin
        As for :func:`open_log`.

    Returns
    -------
    dict[str, numpy.ndarray]
        Column name -> float64 array, in file column order.

    Raises
    ------
    InputError
        Any problem with the file.
    """
    reader = open_log(
        path,
        topics=topics,
        max_gap_s=max_gap_s,
        use_receive_time=use_receive_time,
        validate=validate,
        sinkage_offset_m=sinkage_offset_m,
        sinkage_offset_window_s=sinkage_offset_window_s,
        drop_incomplete_last_row=drop_incomplete_last_row,
        odom_origin=odom_origin,
    )
    parts: dict[str, list[FloatArray]] = {name: [] for name in reader.columns}
    for chunk in reader:
        for name, values in chunk.columns.items():
            parts[name].append(values)
    return {
        name: np.concatenate(arrays) if arrays else np.empty(0, dtype=np.float64)
        for name, arrays in parts.items()
    }
