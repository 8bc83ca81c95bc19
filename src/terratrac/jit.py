"""Compiled kernels: one place that compiles, caches and keeps numba's disk cache fresh.

Every compiled loop in terratrac (the estimator's routes, the simulator's
integrator, the mobility map's cells) is a plain Python function marked with
:func:`kernel`, which records the one signature it is compiled for and the
plain functions it calls; :func:`compiled` compiles it on first use and returns
the same dispatcher from then on. The functions stay plain Python: they can be
called, tested and debugged as they are, and ``NUMBA_DISABLE_JIT=1`` runs
every kernel uncompiled.

numba is imported only when a kernel is first compiled, so importing the
library stays fast. Each kernel is compiled with ``cache=True`` (loaded from
disk from the second process on); where no cache directory is writable numba
has no cache locator and the kernel is compiled in memory instead, without a
warning. numba's cache tracks only the source file of the compiled function:
:func:`compile_cached` drops a cache older than the source of any function the
kernel calls, so an edited model never runs from a stale cache.

Examples
--------
>>> @kernel(lambda nb: nb.float64(nb.float64))
... def twice(x):
...     return 2.0 * x
>>> twice(1.5)  # still the plain function
3.0
>>> compiled(twice)(1.5)
3.0
"""

from __future__ import annotations

import importlib
import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, TypeVar, cast

F = TypeVar("F", bound=Callable[..., Any])

SignatureFactory = Callable[[ModuleType], object]
"""Builds a kernel's numba signature from ``numba.core.types`` (passed in, imported lazily)."""

Helpers = tuple[Callable[..., object], ...] | Callable[[], tuple[Callable[..., object], ...]]
"""The plain functions a kernel calls: a tuple, or a function returning it (for a module whose
tuple of helpers is defined below the kernel)."""


@dataclass(frozen=True, slots=True)
class _Spec:
    signature: SignatureFactory
    helpers: Helpers


_SPECS: dict[Callable[..., object], _Spec] = {}
"""Each kernel's signature and helpers, as :func:`kernel` recorded them."""

_COMPILED: dict[Callable[..., object], Callable[..., object]] = {}
"""Each kernel's compiled dispatcher, once :func:`compiled` has built it in this process."""

_REGISTERED: set[Callable[..., object]] = set()
"""The plain functions already registered with numba as jitable (each once per process)."""


def kernel(signature: SignatureFactory, helpers: Helpers = ()) -> Callable[[F], F]:
    """Mark a plain function as a compiled kernel of one signature.

    Parameters
    ----------
    signature
        A function of ``numba.core.types`` returning the kernel's signature, for
        example ``lambda nb: nb.void(nb.float64, nb.Array(nb.float64, 1, "C"))``.
    helpers
        The plain functions the kernel calls (registered with numba as jitable
        before it is compiled), or a function returning them.

    Returns
    -------
    Callable
        A decorator that records the signature and returns the function unchanged.
    """

    def mark(fn: F) -> F:
        _SPECS[fn] = _Spec(signature, helpers)
        return fn

    return mark


def compiled(fn: F) -> F:
    """Return ``fn``, a function marked with :func:`kernel`, compiled (on the first call).

    Raises
    ------
    KeyError
        If ``fn`` was not marked with :func:`kernel`.
    """
    done = _COMPILED.get(fn)
    if done is None:
        spec = _SPECS[fn]
        helpers = spec.helpers() if callable(spec.helpers) else spec.helpers
        register_jitable_once(helpers)
        types = importlib.import_module("numba.core.types")
        done = compile_cached(fn, spec.signature(types), helpers)
        _COMPILED[fn] = done
    return cast(F, done)


@dataclass(frozen=True, slots=True)
class CompiledKernel:
    """One kernel made ready by :func:`compile_all`.

    Attributes
    ----------
    name
        The kernel's module and function, ``module.function``.
    seconds
        Wall time to compile it, or to load it from numba's disk cache [s].
    from_cache
        True when numba loaded it from its disk cache instead of compiling it.
    """

    name: str
    seconds: float
    from_cache: bool


def compile_all() -> tuple[CompiledKernel, ...]:
    """Compile (or load from the disk cache) every kernel marked so far in this process.

    Only the kernels of the modules imported so far are marked:
    :func:`terratrac.jobs.compile_kernels` imports every module that has one.
    Compiling them ahead, on a robot at install time or on an idle core before
    the tests, leaves every later process to load them from numba's cache.

    Returns
    -------
    tuple of CompiledKernel
        One per kernel, in the order they were marked.
    """
    done: list[CompiledKernel] = []
    for fn in tuple(_SPECS):
        start = time.perf_counter()
        dispatcher = compiled(fn)
        seconds = time.perf_counter() - start
        stats = getattr(dispatcher, "stats", None)
        hits = sum(getattr(stats, "cache_hits", {}).values()) if stats is not None else 0
        done.append(CompiledKernel(f"{fn.__module__}.{fn.__name__}", seconds, hits > 0))
    return tuple(done)


def register_jitable_once(helpers: tuple[Callable[..., object], ...]) -> None:
    """Register plain functions with numba as callable from compiled code (each only once).

    Kernels of several modules share helpers (every estimator route calls the
    output stage); a function registered twice would have two overloads. The
    helpers are compiled with the kernels' error model, NumPy's (a float
    division by zero gives inf or NaN, as in the kernel itself): under numba's
    default, Python's, every division in a helper carries a zero test and an
    exception path, which kept the routes' shared gates from being inlined and
    cost their batch loop about a fifth of its speed.
    """
    extending = importlib.import_module("numba.extending")
    for helper in helpers:
        if helper not in _REGISTERED:
            extending.register_jitable(error_model="numpy")(helper)
            _REGISTERED.add(helper)


def compile_cached(
    fn: Callable[..., object],
    signature: object,
    helpers: tuple[Callable[..., object], ...] = (),
) -> Callable[..., object]:
    """Compile ``fn`` for ``signature`` with numba, cached on disk where possible.

    numba finds a cache directory next to the source or in the user's cache
    directory; where neither is writable it has no cache locator and raises
    RuntimeError (OSError where writing fails): ``fn`` is then compiled in
    memory, for this process only. A cached ``fn`` older than the source file
    of any of ``helpers`` is deleted first (:func:`drop_stale_cache`).
    """
    drop_stale_cache(fn, helpers)
    numba = importlib.import_module("numba")
    options = {"nogil": True, "error_model": "numpy"}
    try:
        return cast(Callable[..., object], numba.njit(signature, cache=True, **options)(fn))
    except (RuntimeError, OSError):  # "cannot cache function ...: no locator available"
        return cast(Callable[..., object], numba.njit(signature, cache=False, **options)(fn))


def drop_stale_cache(fn: Callable[..., object], helpers: tuple[Callable[..., object], ...]) -> None:
    """Delete numba's cache files of ``fn`` next to its source if a helper's source is newer.

    Another process (a worker of the same run, a second test worker) may drop the
    same files between their listing and their reading: a file gone by then is
    not counted.
    """
    source = Path(inspect.getfile(fn))
    cached = (source.parent / "__pycache__").glob(f"{source.stem}.{fn.__name__}-*.nb*")
    ages = [age for age in map(_mtime, cached) if age is not None]
    if not ages:
        return
    newest = max(Path(inspect.getfile(h)).stat().st_mtime for h in (fn, *helpers))
    if min(ages) < newest:
        for c in (source.parent / "__pycache__").glob(f"{source.stem}.{fn.__name__}-*.nb*"):
            c.unlink(missing_ok=True)


def _mtime(path: Path) -> float | None:
    """Return a file's modification time [s], or None where it no longer exists."""
    try:
        return path.stat().st_mtime
    except FileNotFoundError:
        return None
