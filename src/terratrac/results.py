"""One way to turn a result object into a dict or a table.

Every result type of terratrac is a frozen dataclass with named fields. Mixing
in :class:`Result` gives it :meth:`Result.to_dict` (JSON-ready: NumPy scalars
become Python numbers, arrays become lists, paths become strings, nested
results become dicts) and :meth:`Result.to_pandas` (a one-row table, or a
table of the result's ``rows`` where the result is a collection). This module
sits beside :mod:`terratrac.errors` below the four layers: any layer may use it.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from collections.abc import Mapping, Sequence
from pathlib import PurePath
from types import ModuleType
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from pandas import DataFrame  # type: ignore[import-untyped,unused-ignore]
else:
    DataFrame = Any

__all__ = ["DataFrame", "JsonValue", "Result", "import_pandas", "json_value"]

JsonValue = None | bool | int | float | str | list["JsonValue"] | dict[str, "JsonValue"]
"""A value that :func:`json.dumps` writes as its natural JSON type."""


def json_value(value: object, *, finite: bool = False) -> JsonValue:  # noqa: PLR0911 - one return per JSON type
    """Return ``value`` as a plain JSON value of its natural type.

    Parameters
    ----------
    value
        A number, string, bool, None, path, NumPy scalar or array, mapping,
        sequence or :class:`Result`.
    finite
        Write NaN and infinity as ``None`` (JSON has no such numbers).

    Returns
    -------
    JsonValue
        The same value built from ``None``, ``bool``, ``int``, ``float``,
        ``str``, ``list`` and ``dict`` only.

    Examples
    --------
    >>> json_value({"bn": np.float64(10.0), "n": np.int64(3), "ok": np.bool_(True)})
    {'bn': 10.0, 'n': 3, 'ok': True}
    >>> json_value([1.0, float("nan")], finite=True)
    [1.0, None]
    """
    if isinstance(value, Result):
        return json_value(value.to_dict(), finite=finite)
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        number = float(value)
        return None if finite and not math.isfinite(number) else number
    if isinstance(value, PurePath):
        return str(value)
    if isinstance(value, np.ndarray):
        return json_value(value.tolist(), finite=finite)
    if isinstance(value, Mapping):
        return {str(k): json_value(v, finite=finite) for k, v in value.items()}
    if isinstance(value, Sequence):
        return [json_value(v, finite=finite) for v in value]
    msg = f"cannot write a {type(value).__name__} as JSON"
    raise TypeError(msg)


def import_pandas() -> ModuleType:
    """Import pandas lazily (an optional dependency of ``to_pandas``)."""
    # importlib keeps mypy --strict clean without pandas stubs
    return importlib.import_module("pandas")


class Result:
    """Mixin of the result dataclasses: ``to_dict()`` and ``to_pandas()``.

    A subclass that is a collection of rows names the field that holds them in
    ``_rows_field``; ``to_pandas`` then gives one row per element.
    """

    __slots__ = ()
    _rows_field: ClassVar[str | None] = None

    def to_dict(self) -> dict[str, JsonValue]:
        """Return the fields as a JSON-ready dict (see :func:`json_value`)."""
        if not dataclasses.is_dataclass(self):  # pragma: no cover - programming error
            msg = f"{type(self).__name__} must be a dataclass to use Result"
            raise TypeError(msg)
        return {
            f.name: json_value(getattr(self, f.name))
            for f in dataclasses.fields(self)
            if not f.name.startswith("_")
        }

    def to_pandas(self) -> DataFrame:
        """Return a :class:`pandas.DataFrame`: one row, or one per element of the rows."""
        pd = import_pandas()
        if self._rows_field is not None:
            rows = getattr(self, self._rows_field)
            return pd.DataFrame([json_value(r) for r in rows])
        return pd.DataFrame([self.to_dict()])
