"""Atomic, chunked writers for CSV and Parquet tables.

:func:`open_writer` returns a context manager. Rows go to a hidden temporary
file in the destination directory (:class:`terratrac.io.atomic.AtomicFile`);
when the ``with`` block ends without an exception the file is renamed onto the
destination (atomic on POSIX and Windows), otherwise it is deleted and no
output is left. So a
reader of the destination sees either the old file or the complete new one.

CSV format (written by :func:`pyarrow.csv.write_csv`):

- floats in the shortest form that reads back to the identical float64
  (``0.1``, ``1e+300``, ``5e-324``), ``nan``, ``inf``, ``-inf``;
- booleans as ``true`` / ``false``;
- integer arrays as float64 (``3`` in CSV);
- text quoted with ``"`` (doubled inside), a missing text value (None) as an
  empty cell;
- a header line of column names (quoted only when needed), LF line ends, UTF-8.

Parquet: each :meth:`LogWriter.write` call becomes one row group, with the
column types of the first call (float64, bool or string).
"""

from __future__ import annotations

import contextlib
import csv
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, Self

import numpy as np
import numpy.typing as npt

from terratrac.errors import InputError
from terratrac.io.atomic import AtomicFile

__all__ = ["WRITER_SUFFIXES", "LogWriter", "open_writer"]

#: Output formats by file suffix.
WRITER_SUFFIXES = (".csv", ".parquet")


@dataclass(frozen=True, slots=True)
class Categorical:
    """A text column stored as integer codes into a short list of labels.

    Attributes
    ----------
    codes
        Index into ``categories`` for every row.
    categories
        The labels.
    """

    codes: np.ndarray
    categories: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.codes)


class LogWriter:
    """Write a table in chunks to a temporary file and publish it atomically.

    Use :func:`open_writer` to create one.

    Parameters
    ----------
    path
        Destination file (``.csv`` or ``.parquet``).
    columns
        Column names, in output order; every :meth:`write` gives all of them.

    Attributes
    ----------
    path
        The destination.
    columns
        The column names.
    rows_written
        Rows written so far.
    """

    def __init__(self, path: str | Path, columns: Sequence[str]) -> None:
        self.path = Path(path)
        self.columns = list(columns)
        self.rows_written = 0
        src = str(self.path)
        self._format = self.path.suffix.lower()
        if self._format not in WRITER_SUFFIXES:
            raise InputError(
                f"cannot write '{self.path.suffix}' files; use {' or '.join(WRITER_SUFFIXES)}",
                source=src,
            )
        if not self.columns:
            raise InputError("no columns to write", source=src)
        if len(set(self.columns)) != len(self.columns):
            dupes = sorted({c for c in self.columns if self.columns.count(c) > 1})
            raise InputError(f"duplicate output column(s) {', '.join(dupes)}", source=src)
        self._target = AtomicFile(self.path, suffix=".tmp")
        self._tmp = self._target.tmp
        self._sink: Any = None
        self._file: Any = None
        self._schema: Any = None
        self._closed = False

    # -- writing -------------------------------------------------------------

    def write(self, columns: Mapping[str, npt.ArrayLike]) -> None:
        """Append rows.

        Parameters
        ----------
        columns
            One array per column (exactly the writer's columns), all the same
            length: float, bool, int or str (``None`` allowed in text columns), or
            a categorical text column: any object with ``codes`` (integer
            indices) and ``categories`` (their labels), such as
            :class:`pandas.Categorical`.

        Raises
        ------
        ValueError
            Wrong column set or unequal lengths (a programming error).
        """
        import pyarrow as pa

        if self._closed:
            raise ValueError("write() after the writer was closed")
        if set(columns) != set(self.columns):
            missing = sorted(set(self.columns) - set(columns))
            extra = sorted(set(columns) - set(self.columns))
            raise ValueError(f"columns differ from the header: missing {missing}, extra {extra}")
        arrays = [self._to_arrow(name, columns[name]) for name in self.columns]
        lengths = {len(a) for a in arrays}
        if len(lengths) > 1:
            raise ValueError(f"columns have different lengths {sorted(lengths)}")
        if self._schema is None:
            self._schema = pa.schema(
                [(n, a.type) for n, a in zip(self.columns, arrays, strict=True)]
            )
            self._open_sink()
        table = pa.Table.from_arrays(arrays, schema=self._schema)
        self._sink.write_table(table)
        self.rows_written += table.num_rows

    def _to_arrow(self, name: str, values: npt.ArrayLike) -> Any:
        import pyarrow as pa

        codes = getattr(values, "codes", None)
        categories = getattr(values, "categories", None)
        if codes is not None and categories is not None:
            # A categorical text column (e.g. the estimator's ``reason``): written as
            # a dictionary array, no per-row Python strings.
            labels = [str(c).encode("utf-8") for c in categories]
            offsets = np.zeros(len(labels) + 1, dtype=np.int32)
            np.cumsum([len(b) for b in labels], out=offsets[1:])
            arrow = pa.DictionaryArray.from_arrays(
                _from_numpy(np.asarray(codes, dtype=np.int32)),
                pa.StringArray.from_buffers(
                    len(labels), pa.py_buffer(offsets), pa.py_buffer(b"".join(labels))
                ),
            )
            if self._schema is not None and arrow.type != self._schema.field(name).type:
                arrow = arrow.cast(self._schema.field(name).type)
            return arrow
        array = np.asarray(values)
        if array.ndim != 1:
            raise ValueError(f"column '{name}' must be one-dimensional")
        if array.dtype.kind in "US":
            arrow = pa.array(array.astype(str).tolist(), type=pa.string())
        elif array.dtype.kind == "O":
            arrow = pa.array(array.tolist())
            if pa.types.is_null(arrow.type):
                arrow = arrow.cast(pa.string())
        elif array.dtype.kind in "iuf":
            # Integers too: a column typed int by its first chunk could not take floats later.
            arrow = _from_numpy(array.astype(np.float64, copy=False))
        elif array.dtype.kind == "b":
            arrow = _from_numpy(array)
        else:
            arrow = pa.array(array)
        if self._schema is not None:
            wanted = self._schema.field(name).type
            if arrow.type != wanted:
                arrow = arrow.cast(wanted)
        return arrow

    def _open_sink(self) -> None:
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq

        if self._format == ".csv":
            import pyarrow as pa

            # Header written by hand so names are quoted only when needed.
            self._file = pa.OSFile(str(self._tmp), "wb")
            line = io.StringIO()
            csv.writer(line, lineterminator="\n").writerow(self.columns)
            self._file.write(line.getvalue().encode("utf-8"))
            self._sink = pacsv.CSVWriter(
                self._file,
                self._schema,
                write_options=pacsv.WriteOptions(include_header=False, quoting_style="needed"),
            )
        else:
            # Dictionary encoding only where it pays (text, flags): on float
            # measurements it costs five times the write time and saves nothing.
            import pyarrow as pa

            coded = [f.name for f in self._schema if not pa.types.is_floating(f.type)]
            self._sink = pq.ParquetWriter(str(self._tmp), self._schema, use_dictionary=coded)

    # -- finishing -----------------------------------------------------------

    def _close_sink(self) -> None:
        if self._sink is None:
            import pyarrow as pa

            # Nothing written: the header (CSV) or an empty table (Parquet), float64 columns.
            self._schema = pa.schema([(name, pa.float64()) for name in self.columns])
            self._open_sink()
        self._sink.close()
        self._sink = None
        if self._file is not None:
            self._file.close()
            self._file = None

    def commit(self) -> None:
        """Finish the file and rename it onto the destination."""
        if self._closed:
            return
        try:
            self._close_sink()
            self._target.commit()
        except BaseException:
            self.abort()
            raise
        self._closed = True

    def abort(self) -> None:
        """Drop the temporary file; the destination is left as it was."""
        if self._closed:
            return
        self._closed = True
        if self._sink is not None:
            with contextlib.suppress(Exception):
                self._sink.close()
            self._sink = None
        if self._file is not None:
            with contextlib.suppress(Exception):
                self._file.close()
            self._file = None
        self._target.abort()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.abort()


def _from_numpy(array: npt.NDArray[np.generic]) -> Any:
    """Wrap a 1-D float64, int32 or bool NumPy array as an Arrow array (no nulls).

    Built from the array's buffer (booleans bit-packed), not with
    :func:`pyarrow.array`, which imports pandas where it is installed (45 MB
    of a chunked job's memory); NaN stays NaN.
    """
    import pyarrow as pa

    if array.dtype == np.bool_:
        bits = np.packbits(array.astype(np.bool_, copy=False), bitorder="little")
        return pa.Array.from_buffers(pa.bool_(), array.size, [None, pa.py_buffer(bits)])
    kind = pa.from_numpy_dtype(array.dtype)
    data = pa.py_buffer(np.ascontiguousarray(array))
    return pa.Array.from_buffers(kind, array.size, [None, data])


def open_writer(path: str | Path, columns: Sequence[str]) -> LogWriter:
    """Open an atomic chunked writer for a ``.csv`` or ``.parquet`` table.

    Parameters
    ----------
    path
        Destination file; its suffix picks the format.
    columns
        Column names in output order.

    Returns
    -------
    LogWriter
        Use as ``with open_writer(path, names) as out: out.write({...})``.

    Raises
    ------
    InputError
        Unsupported suffix, missing output directory, duplicate column names.
    """
    return LogWriter(path, columns)
