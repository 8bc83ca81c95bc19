"""One declarative schema for every configuration object: parse, validate and write TOML.

The configuration classes of terratrac (:class:`~terratrac.robot.Tire`,
:class:`~terratrac.robot.Robot`, :class:`~terratrac.terrain.TerrainProfile`,
:class:`~terratrac.simulation.scenario.Scenario`, ...) are frozen dataclasses
whose fields *declare* their constraints with :data:`typing.Annotated`, in the
spirit of scikit-learn's ``_param_validation``::

    @dataclass(frozen=True, slots=True)
    class Tire:
        width_m: Annotated[float, Positive, Unit("m")] = 0.25
        deflection_m: Annotated[float, Interval(0, "section_height_m", closed="left")] = 0.018

        def __post_init__(self) -> None:
            validate(self)

One engine reads those declarations:

* :func:`validate` checks a constructed object (types, then constraints) and is
  what ``__post_init__`` calls, so each range is written once, on its field;
* :func:`parse` builds the object from a parsed TOML document (nested tables
  become nested dataclasses, arrays of tables tuples of them, names of presets
  their objects); unknown keys are refused with a did-you-mean, and the checks
  are those of :func:`validate`;
* :func:`to_document` and :func:`to_toml` write the object back (TOML text by
  ``tomli-w``), so that ``parse(cls, tomllib.loads(to_toml(x))) == x``;
* :func:`replace_keys` replaces values by key path (``{"tire.width_m": 0.3}``).

Every error is a :class:`~terratrac.errors.ConfigError` naming the dotted key
path (``tire.width_m``, ``terrain.segments[1].rci_kpa``) and the source file.
A class may raise a subclass instead by declaring
``config_error: ClassVar[type[ConfigError]]`` (the robot uses
:class:`~terratrac.errors.RobotError`); nested tables inherit it.

Types understood: ``float`` (an int or float, never a bool; stored as float),
``int`` (never a bool or a float), ``bool``, ``str``, ``Literal[...]`` (one of
the values), ``X | None`` (None when the key is absent; not written), ``tuple[X,
...]`` (a TOML array) and dataclasses (a TOML table, or a name with
:class:`ByName`). This module sits below the four layers beside
:mod:`terratrac.errors`: it imports only that, the standard library and ``tomli-w``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import re
import types
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import (
    TYPE_CHECKING,
    Annotated,
    Generic,
    Literal,
    TypeVar,
    Union,
    cast,
    get_args,
    get_origin,
    get_type_hints,
)

import tomli_w

if TYPE_CHECKING:  # pragma: no cover - typing only
    from _typeshed import DataclassInstance

from terratrac.errors import ConfigError, InputError

__all__ = [
    "ByName",
    "Constraint",
    "FieldSpec",
    "Finite",
    "FormerKey",
    "Increasing",
    "Interval",
    "KeyRequired",
    "MultipleOf",
    "NonEmpty",
    "NonNegative",
    "Pattern",
    "Positive",
    "TomlValue",
    "Unit",
    "describe",
    "did_you_mean",
    "field_specs",
    "join_key",
    "parse",
    "replace_keys",
    "to_document",
    "to_toml",
    "validate",
]

T = TypeVar("T")
D = TypeVar("D", bound="DataclassInstance")

TomlValue = bool | int | float | str | list["TomlValue"] | dict[str, "TomlValue"]
"""A value that ``tomli_w`` writes: TOML has no null, so ``None`` never appears."""

Closed = Literal["left", "right", "both", "neither"]


# ------------------------------------------------------------------ declarations


class Constraint:
    """Base of the constraints declared on a field (the extras of ``Annotated``)."""

    __slots__ = ()

    def check(self, value: object, owner: object, /) -> str | None:
        """Return what is wrong with ``value`` (a message without the key), or None.

        Parameters
        ----------
        value
            The field's value, already of the field's type (never None).
        owner
            The object holding the field, for bounds that name another field.
        """
        raise NotImplementedError  # pragma: no cover - abstract

    def describe(self, owner: object | None = None, /) -> str:
        """Return the constraint as text (``> 0``), for messages and documentation."""
        raise NotImplementedError  # pragma: no cover - abstract


@dataclass(frozen=True, slots=True)
class Interval(Constraint):
    """A finite number in a range; a bound may name another field of the object.

    Parameters
    ----------
    left, right
        Bounds (None: unbounded), or the name of a numeric field of the same
        object (``"section_height_m"``).
    closed
        Which bounds belong to the range: ``"left"``, ``"right"``, ``"both"``
        or ``"neither"``.

    NaN and infinity are always refused (no quantity of terratrac is infinite).
    """

    left: float | str | None
    right: float | str | None
    closed: Closed = "both"

    def _bound(self, bound: float | str | None, owner: object | None) -> tuple[float | None, str]:
        if bound is None:
            return None, ""
        if isinstance(bound, str):
            if owner is None:  # described without an object: name the field only
                return math.nan, bound
            value = cast(float, getattr(owner, bound))
            return value, f"{bound}={value!r}"
        return bound, repr(bound)

    def describe(self, owner: object | None = None, /) -> str:
        """Return the range as text: ``> 0``, ``>= 0``, ``in [0, section_height_m=0.2)``."""
        lo, lo_text = self._bound(self.left, owner)
        hi, hi_text = self._bound(self.right, owner)
        left_in = self.closed in ("left", "both")
        right_in = self.closed in ("right", "both")
        if lo is not None and hi is not None:
            return f"in {'[' if left_in else '('}{lo_text}, {hi_text}{']' if right_in else ')'}"
        if lo is not None:
            return f"{'>=' if left_in else '>'} {lo_text}"
        if hi is not None:
            return f"{'<=' if right_in else '<'} {hi_text}"
        return "finite"

    def check(self, value: object, owner: object, /) -> str | None:
        """Return a message if ``value`` is not finite or outside the range."""
        number = cast(float, value)
        text = self.describe(owner)
        if not math.isfinite(number):
            return f"must be finite{'' if text == 'finite' else ' and ' + text}, got {number!r}"
        lo, _ = self._bound(self.left, owner)
        hi, _ = self._bound(self.right, owner)
        left_in = self.closed in ("left", "both")
        right_in = self.closed in ("right", "both")
        low_ok = lo is None or (number >= lo if left_in else number > lo)
        high_ok = hi is None or (number <= hi if right_in else number < hi)
        return None if low_ok and high_ok else f"must be {text}, got {number!r}"


Positive = Interval(0, None, closed="neither")
"""A finite number > 0."""

NonNegative = Interval(0, None, closed="left")
"""A finite number >= 0."""

Finite = Interval(None, None)
"""Any finite number."""


@dataclass(frozen=True, slots=True)
class MultipleOf(Constraint):
    """An integer that is a multiple of ``step`` (``MultipleOf(2)``: even)."""

    step: int

    def check(self, value: object, _owner: object, /) -> str | None:
        """Return a message if ``value`` is not a multiple of ``step``."""
        number = cast(int, value)
        return None if number % self.step == 0 else f"must be {self.describe()}, got {number}"

    def describe(self, _owner: object | None = None, /) -> str:
        """Return ``a multiple of <step>``."""
        return f"a multiple of {self.step}"


@dataclass(frozen=True, slots=True)
class NonEmpty(Constraint):
    """A sequence with at least one element."""

    def check(self, value: object, _owner: object, /) -> str | None:
        """Return a message if ``value`` is empty."""
        return None if len(cast(Sequence[object], value)) else "must not be empty"

    def describe(self, _owner: object | None = None, /) -> str:
        """Return ``not empty``."""
        return "not empty"


@dataclass(frozen=True, slots=True)
class Increasing(Constraint):
    """A sequence whose elements (or their attribute ``attr``) increase strictly."""

    attr: str | None = None

    def check(self, value: object, _owner: object, /) -> str | None:
        """Return a message naming the first pair that does not increase."""
        items = list(cast(Sequence[object], value))
        keys = [cast(float, getattr(v, self.attr) if self.attr else v) for v in items]
        suffix = f".{self.attr}" if self.attr else ""
        for i in range(1, len(keys)):
            if not keys[i] > keys[i - 1]:
                return (
                    f"must increase strictly: [{i}]{suffix} = {keys[i]!r} "
                    f"is not > [{i - 1}]{suffix} = {keys[i - 1]!r}"
                )
        return None

    def describe(self, _owner: object | None = None, /) -> str:
        """Return ``increasing`` (naming ``attr``)."""
        return f"{self.attr} increasing" if self.attr else "increasing"


@dataclass(frozen=True, slots=True)
class Pattern(Constraint):
    """A string matching the regular expression ``regex`` (:func:`re.match`)."""

    regex: str
    description: str

    def check(self, value: object, _owner: object, /) -> str | None:
        """Return a message if ``value`` does not match."""
        text = cast(str, value)
        return None if re.match(self.regex, text) else f"must be {self.description}, got {text!r}"

    def describe(self, _owner: object | None = None, /) -> str:
        """Return the pattern's description."""
        return self.description


@dataclass(frozen=True, slots=True)
class Unit:
    """The unit of a field (``Unit("m")``), for documentation; ``"-"`` is dimensionless."""

    symbol: str


@dataclass(frozen=True, slots=True)
class KeyRequired:
    """The key must be given in a document although the class has a default."""


@dataclass(frozen=True, slots=True)
class FormerKey:
    """An older name of the key that documents may still use (read, never written).

    ``Annotated[float, FormerKey("slip_sigma")]`` reads ``slip_sigma = 0.005``
    into the field; :func:`to_document` writes the current name. Giving both
    names is an error.
    """

    name: str


@dataclass(frozen=True, slots=True)
class ByName(Generic[T]):
    """A nested object that a document may give by name (a preset) instead of a table.

    Parameters
    ----------
    lookup
        Name to object; raises :class:`~terratrac.errors.InputError` on an
        unknown name.
    name_of
        Object to the name that :func:`to_document` writes, or None to write a
        table (default: always a table).
    key
        The document key of the name when it differs from the field's
        (``tire.type`` for ``Tire.coefficients``); the field's own key then
        takes only a table.
    """

    lookup: Callable[[str], T]
    name_of: Callable[[T], str | None] | None = None
    key: str | None = None


@dataclass(frozen=True, slots=True)
class FieldSpec:
    """What the schema knows of one dataclass field.

    Attributes
    ----------
    name
        Field name, which is also its key in a document.
    hint
        The field's type without ``Annotated``.
    constraints
        The declared constraints, checked in order.
    unit
        Declared unit, or None.
    by_name
        How the field may be given by name, or None.
    required
        The key must be present in a document.
    """

    name: str
    hint: object
    constraints: tuple[Constraint, ...]
    unit: str | None
    by_name: ByName[object] | None
    required: bool
    former: tuple[str, ...] = ()

    def describe(self) -> str:
        """Return the field as text: ``a number [m], > 0`` (for help texts and documentation)."""
        arm = _optional_arm(self.hint)
        text = _describe_type(self.hint if arm is None else arm)
        if self.unit is not None:
            text += f" [{self.unit}]"
        text = ", ".join([text, *(c.describe() for c in self.constraints)])
        if self.by_name is not None and self.by_name.key is None:
            text += ", or a name"
        return text + (", optional" if arm is not None else "")


def describe(cls: type, prefix: str = "") -> dict[str, str]:
    """Return every key of a configuration class with its description, by key path.

    Parameters
    ----------
    cls
        A dataclass.
    prefix
        Key path of ``cls`` in its document.

    Returns
    -------
    dict of str to str
        ``{"tire.width_m": "a number [m], > 0", ...}``; nested dataclasses are
        listed key by key, arrays of tables as ``key[]``.

    Examples
    --------
    >>> from terratrac.robot import Robot
    >>> describe(Robot)["tire.width_m"]
    'a number [m], > 0'
    >>> describe(Robot)["wheels"]
    'an integer, >= 2, a multiple of 2'
    """
    out: dict[str, str] = {}
    for spec in field_specs(cls):
        key = join_key(prefix, spec.name)
        arm = _optional_arm(spec.hint)
        hint = spec.hint if arm is None else arm
        item = get_args(hint)[0] if get_origin(hint) is tuple else None
        if spec.by_name is not None:
            name_key = join_key(prefix, spec.by_name.key) if spec.by_name.key else key
            out[name_key] = "a name" + (", or a table" if name_key == key else "")
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            out.update(describe(hint, key))
        elif isinstance(item, type) and dataclasses.is_dataclass(item):
            out.update(describe(item, f"{key}[]"))
        else:
            out[key] = spec.describe()
    return out


_SPECS: dict[type, tuple[FieldSpec, ...]] = {}


def field_specs(cls: type) -> tuple[FieldSpec, ...]:
    """Return the schema of a dataclass: one :class:`FieldSpec` per init field, in order.

    Parameters
    ----------
    cls
        A dataclass (with or without declared constraints).

    Returns
    -------
    tuple of FieldSpec
        The fields (cached per class).
    """
    cached = _SPECS.get(cls)
    if cached is not None:
        return cached
    hints = get_type_hints(cls, include_extras=True)
    specs = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        hint: object = hints[f.name]
        extras: tuple[object, ...] = ()
        if get_origin(hint) is Annotated:
            hint, *rest = get_args(hint)
            extras = tuple(rest)
        has_default = (
            f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
        )
        specs.append(
            FieldSpec(
                name=f.name,
                hint=hint,
                constraints=tuple(e for e in extras if isinstance(e, Constraint)),
                unit=next((e.symbol for e in extras if isinstance(e, Unit)), None),
                by_name=next((e for e in extras if isinstance(e, ByName)), None),
                required=not has_default or any(isinstance(e, KeyRequired) for e in extras),
                former=tuple(e.name for e in extras if isinstance(e, FormerKey)),
            )
        )
    _SPECS[cls] = tuple(specs)
    return _SPECS[cls]


# ---------------------------------------------------------------------- helpers


def join_key(prefix: str, key: str) -> str:
    """Join key paths: ``join_key("tire", "width_m") == "tire.width_m"``; indices attach."""
    if not prefix:
        return key
    if not key:
        return prefix
    return f"{prefix}{key}" if key.startswith("[") else f"{prefix}.{key}"


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """Return `` (did you mean 'x'?)`` for the closest of ``known``, or ``""``."""
    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _error_type(cls: type, inherited: type[ConfigError] = ConfigError) -> type[ConfigError]:
    declared = getattr(cls, "config_error", None)
    if isinstance(declared, type) and issubclass(declared, ConfigError):
        return declared
    return inherited


def _rekey(exc: ConfigError, prefix: str, error: type[ConfigError] = ConfigError) -> ConfigError:
    """Return the same error with its key placed under ``prefix``.

    A plain :class:`ConfigError` takes the type ``error`` of the enclosing table.
    """
    kind = error if type(exc) is ConfigError else type(exc)
    return kind(exc.message, key=join_key(prefix, exc.key), source=exc.source)


def _as_written(value: object) -> str:
    """Return ``value`` as a TOML file spells it (``true``, not ``True``) for messages."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def _describe_type(hint: object) -> str:  # noqa: PLR0911 - one return per kind
    if hint is float:
        return "a number"
    if hint is int:
        return "an integer"
    if hint is bool:
        return "true or false"
    if hint is str:
        return "a string"
    if get_origin(hint) is Literal:
        return "one of " + ", ".join(repr(o) for o in get_args(hint))
    if get_origin(hint) is tuple:
        item = _describe_type(get_args(hint)[0])
        return f"a list of {item.split(' ', 1)[1]}s" if item.startswith("a") else "a list"
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return "a table"
    return str(hint)  # pragma: no cover - unsupported hint


def _optional_arm(hint: object) -> object | None:
    """``X`` for ``X | None``, else None."""
    if get_origin(hint) in (Union, types.UnionType):
        arms = [a for a in get_args(hint) if a is not type(None)]
        if len(arms) == 1 and len(get_args(hint)) == 2:
            arm: object = arms[0]
            return arm
    return None


def _convert(  # noqa: PLR0911 - one branch per kind of type
    value: object,
    hint: object,
    key: str,
    error: type[ConfigError],
    *,
    document: bool,
    by_name: ByName[object] | None = None,
) -> object:
    """Check ``value`` against ``hint`` and return it normalized (int->float, list->tuple).

    With ``document`` set, tables and names are turned into dataclasses
    (:func:`parse`); otherwise nested objects must already be instances.
    """
    arm = _optional_arm(hint)
    if arm is not None:
        if value is None:
            return None
        return _convert(value, arm, key, error, document=document, by_name=by_name)
    wrong = f"must be {_describe_type(hint)}, got {_as_written(value)}"
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise error(wrong, key=key)
        return float(value)  # the same object for a float; a NumPy float becomes a float
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise error(wrong, key=key)
        return int(value)
    if hint is bool:
        if not isinstance(value, bool):
            raise error(wrong, key=key)
        return value
    if hint is str:
        if not isinstance(value, str):
            raise error(wrong, key=key)
        return value
    if get_origin(hint) is Literal:
        options = get_args(hint)
        if not isinstance(value, str) or value not in options:
            shown = ", ".join(repr(o) for o in options)
            raise error(f"must be one of {shown}, got {value!r}", key=key)
        return value
    if get_origin(hint) is tuple:
        args = get_args(hint)
        if len(args) != 2 or args[1] is not Ellipsis:  # pragma: no cover - programming error
            raise TypeError(f"only tuple[X, ...] is supported, got {hint}")
        if isinstance(value, str | bytes) or not isinstance(value, Sequence):
            raise error(wrong, key=key)
        items = [
            _convert(v, args[0], f"{key}[{i}]", error, document=document)
            for i, v in enumerate(value)
        ]
        if isinstance(value, tuple) and all(a is b for a, b in zip(items, value, strict=True)):
            return value
        return tuple(items)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if isinstance(value, hint):
            return value
        if document and isinstance(value, Mapping):
            return _parse(hint, value, key, error)
        if document and by_name is not None and by_name.key is None and isinstance(value, str):
            return _lookup(by_name, value, key, error)
        if document and by_name is not None and by_name.key is None:
            raise error(f"must be a name or a table, got {value!r}", key=key)
        raise error(wrong if document else f"must be a {hint.__name__}, got {value!r}", key=key)
    raise TypeError(f"unsupported field type {hint!r}")  # pragma: no cover


def _lookup(by_name: ByName[object], name: object, key: str, error: type[ConfigError]) -> object:
    if not isinstance(name, str):
        raise error(f"must be a name, got {name!r}", key=key)
    try:
        return by_name.lookup(name)
    except InputError as exc:
        # str(): an error inside a referenced file keeps its own file and key
        raise error(str(exc), key=key) from None


# ---------------------------------------------------------------------- engine


def validate(obj: object) -> None:
    """Check a configuration object against its declared schema (call from ``__post_init__``).

    First every field is checked against its type and normalized in place (an
    int in a float field becomes a float, a list in a tuple field a tuple);
    then every declared constraint is checked, in field order.

    Parameters
    ----------
    obj
        A dataclass instance (frozen or not).

    Raises
    ------
    ConfigError
        (or the class's ``config_error``) naming the field as its key.
    """
    cls = type(obj)
    error = _error_type(cls)
    specs = field_specs(cls)
    for spec in specs:
        value = getattr(obj, spec.name)
        normal = _convert(value, spec.hint, spec.name, error, document=False)
        if normal is not value:
            object.__setattr__(obj, spec.name, normal)
    for spec in specs:
        value = getattr(obj, spec.name)
        if value is None:
            continue
        for constraint in spec.constraints:
            message = constraint.check(value, obj)
            if message is not None:
                raise error(message, key=spec.name)


def _parse(
    cls: type[T], data: Mapping[str, object], prefix: str, inherited: type[ConfigError]
) -> T:
    error = _error_type(cls, inherited)
    if not isinstance(data, Mapping):
        raise error(f"must be a table, got {data!r}", key=prefix)
    specs = field_specs(cls)
    known = [s.name for s in specs] + [s.by_name.key for s in specs if s.by_name and s.by_name.key]
    former = {old: s.name for s in specs for old in s.former}
    for k in data:
        if k not in known and k not in former:
            hint = did_you_mean(str(k), known)
            raise error(
                f"unknown key{hint}; known keys: {', '.join(known)}", key=join_key(prefix, k)
            )
    if former:
        data = dict(data)
        for old, name in former.items():
            if old in data:
                if name in data:
                    msg = f"give either {join_key(prefix, name)} or its former name {old}, not both"
                    raise error(msg, key=join_key(prefix, old))
                data[name] = data.pop(old)
    kwargs: dict[str, object] = {}
    for spec in specs:
        key = join_key(prefix, spec.name)
        name_key = spec.by_name.key if spec.by_name else None
        if name_key is not None and name_key in data:
            if spec.name in data:
                msg = f"give either {join_key(prefix, name_key)} or {key}, not both"
                raise error(msg, key=prefix)
            assert spec.by_name is not None
            kwargs[spec.name] = _lookup(
                spec.by_name, data[name_key], join_key(prefix, name_key), error
            )
        elif spec.name in data:
            kwargs[spec.name] = _convert(
                data[spec.name], spec.hint, key, error, document=True, by_name=spec.by_name
            )
        elif spec.required:
            raise error("required key is missing", key=key)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        raise _rekey(exc, prefix, error) from None
    except (InputError, ValueError) as exc:
        # a class without a declared schema checks itself (SpeedProfile, BrixiusCoefficients)
        message = exc.message if isinstance(exc, InputError) else str(exc)
        raise error(message, key=prefix) from None


def parse(
    cls: type[T], data: Mapping[str, object], *, source: str | None = None, key: str = ""
) -> T:
    """Build a configuration object from a parsed TOML document (or any mapping).

    Parameters
    ----------
    cls
        The dataclass to build.
    data
        The table: keys are field names; nested tables build nested
        dataclasses, arrays build tuples, strings name presets (:class:`ByName`).
        Absent keys take the field's default.
    source
        Where the document came from (a file name), named in errors.
    key
        Key path of ``data`` inside its document (``"map"`` for a ``[map]``
        table), prefixed to every key in errors.

    Returns
    -------
    object of type ``cls``
        The validated object.

    Raises
    ------
    ConfigError
        (or the class's ``config_error``) on an unknown or missing key, a wrong
        type or a value outside its range, naming ``source`` and the key path.

    Examples
    --------
    >>> from terratrac.robot import Robot
    >>> parse(Robot, {"mass_kg": 500, "tire": {"width_m": 0.3, "type": "radial-ply"}}).mass_kg
    500.0
    >>> parse(Robot, {"tire": {"width_m": -1}}, source="robot.toml")
    Traceback (most recent call last):
    ...
    terratrac.errors.RobotError: robot.toml: tire.width_m: must be > 0, got -1.0
    """
    try:
        return _parse(cls, data, key, ConfigError)
    except ConfigError as exc:
        if source is None or exc.source is not None:
            raise
        raise type(exc)(exc.message, key=exc.key, source=source) from None


def replace_keys(obj: D, changes: Mapping[str, object]) -> D:
    """Return a copy of ``obj`` with values replaced by key path (``{"tire.width_m": 0.3}``).

    Parameters
    ----------
    obj
        A configuration object.
    changes
        Dotted key paths of fields (also of nested dataclasses) and their new values.

    Returns
    -------
    object of the type of ``obj``
        The new, validated object.

    Raises
    ------
    ConfigError
        On an unknown key (with a did-you-mean) or an invalid value, naming the key path.

    Examples
    --------
    >>> from terratrac.robot import Robot
    >>> replace_keys(Robot(), {"tire.width_m": 0.3, "mass_kg": 800.0}).tire.width_m
    0.3
    """
    error = _error_type(type(obj))
    names = [s.name for s in field_specs(type(obj))]
    direct: dict[str, object] = {}
    nested: dict[str, dict[str, object]] = {}
    for path, value in changes.items():
        head, _, rest = path.partition(".")
        if head not in names:
            raise error(f"unknown key{did_you_mean(head, names)}", key=path)
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[head] = value
    for head, sub in nested.items():
        base = direct.get(head, getattr(obj, head))
        if not dataclasses.is_dataclass(base) or isinstance(base, type):
            raise error("has no keys to replace", key=head)
        try:
            direct[head] = replace_keys(base, sub)
        except ConfigError as exc:
            raise _rekey(exc, head) from None
    try:
        return dataclasses.replace(obj, **direct)
    except ConfigError:
        raise
    except (InputError, ValueError) as exc:
        raise error(exc.message if isinstance(exc, InputError) else str(exc)) from None


def _document_value(value: object) -> TomlValue:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_document(value)
    if isinstance(value, tuple | list):
        return [_document_value(v) for v in value]
    if isinstance(value, bool | int | float | str):
        return value
    raise TypeError(f"cannot write {value!r} as TOML")  # pragma: no cover


def to_document(obj: object) -> dict[str, TomlValue]:
    """Return a configuration object as a TOML-ready mapping (the inverse of :func:`parse`).

    Every field is written, in declaration order, except those that are None
    (their absence reads back as None); nested objects become tables, or their
    name where :class:`ByName` gives one.

    Parameters
    ----------
    obj
        A dataclass instance.

    Returns
    -------
    dict
        Keys and values of the TOML document.
    """
    out: dict[str, TomlValue] = {}
    for spec in field_specs(type(obj)):
        value = getattr(obj, spec.name)
        if value is None:
            continue
        by_name = spec.by_name
        if by_name is not None and by_name.name_of is not None:
            name = by_name.name_of(value)
            if name is not None:
                out[by_name.key or spec.name] = name
                continue
        out[spec.name] = _document_value(value)
    return out


def to_toml(obj: object) -> str:
    """Return a configuration object as TOML text (written by ``tomli-w``).

    Parameters
    ----------
    obj
        A dataclass instance.

    Returns
    -------
    str
        TOML that :func:`parse` (after :func:`tomllib.loads`) reads back equal.

    Examples
    --------
    >>> from terratrac.terrain import uniform
    >>> print(to_toml(uniform(200.0, name="sand")))
    segments = [
        { start_m = 0.0, rci_kpa = 200.0, slope_deg = 0.0, name = "sand" },
    ]
    name = "sand"
    <BLANKLINE>
    """
    return tomli_w.dumps(to_document(obj))
