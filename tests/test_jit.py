"""The compiled kernels' one helper: marking, compiling once, caching and stale caches."""

import warnings

import numba
import numpy as np
import pytest

from terratrac.jit import compile_cached, compiled, drop_stale_cache, kernel


@kernel(lambda nb: nb.float64(nb.float64, nb.Array(nb.float64, 1, "C")))
def _weighted_sum(scale, values):
    total = 0.0
    for v in values:
        total += scale * v
    return total


def test_a_marked_kernel_stays_the_plain_function() -> None:
    assert _weighted_sum(2.0, np.array([1.0, 2.0])) == 6.0
    assert not isinstance(_weighted_sum, numba.core.registry.CPUDispatcher)


def test_compiled_gives_a_numba_dispatcher_with_the_plain_functions_result() -> None:
    fast = compiled(_weighted_sum)
    values = np.linspace(0.0, 1.0, 11)
    assert isinstance(fast, numba.core.registry.CPUDispatcher)
    assert fast(3.0, values) == _weighted_sum(3.0, values)


def test_compiled_builds_each_kernel_once_per_process() -> None:
    assert compiled(_weighted_sum) is compiled(_weighted_sum)


def test_compiled_refuses_a_function_not_marked_as_a_kernel() -> None:
    def unmarked(x):
        return x

    with pytest.raises(KeyError):
        compiled(unmarked)


def test_no_writable_cache_compiles_in_memory_without_a_warning(monkeypatch) -> None:
    # A locator list that finds no cache directory for a source file outside
    # IPython: numba raises at decoration, and compile_cached falls back.
    monkeypatch.setattr(numba.config, "CACHE_LOCATOR_CLASSES", "IPythonCacheLocator")

    def twice(x):
        return 2.0 * x

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RuntimeError, match="no locator"):
            numba.njit("float64(float64)", cache=True)(twice)
        compiled = compile_cached(twice, "float64(float64)")
    assert compiled(1.5) == 3.0


def test_a_cache_older_than_a_helper_source_is_dropped(tmp_path, monkeypatch):
    # numba's cache tracks only the compiled function's own file; compile_cached drops
    # cache files older than any helper's source so an edited model never runs stale.
    import importlib.util
    import os

    for name, body in (("kern", "def fn():\n    return 1\n"), ("help", "def h():\n    return 2\n")):
        (tmp_path / f"{name}.py").write_text(body, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    mods = {}
    for name in ("kern", "help"):
        spec = importlib.util.spec_from_file_location(name, tmp_path / f"{name}.py")
        mods[name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mods[name])
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    files = [cache / "kern.fn-1.py311.nbi", cache / "kern.fn-1.py311.1.nbc"]
    for f in files:
        f.write_bytes(b"x")
        os.utime(f, (1_000_000, 1_000_000))
    for name in ("kern", "help"):  # both sources older than the cache: kept
        os.utime(tmp_path / f"{name}.py", (900_000, 900_000))
    drop_stale_cache(mods["kern"].fn, (mods["help"].h,))
    assert all(f.exists() for f in files)
    os.utime(tmp_path / "help.py", (2_000_000, 2_000_000))  # the helper was edited
    drop_stale_cache(mods["kern"].fn, (mods["help"].h,))
    assert not any(f.exists() for f in files)


def test_compile_all_readies_every_marked_kernel_and_says_which_came_from_the_cache() -> None:
    from terratrac.jit import compile_all

    compiled(_weighted_sum)  # compiled once already: the second call is the same dispatcher
    ready = {k.name: k for k in compile_all()}
    name = f"{_weighted_sum.__module__}._weighted_sum"
    assert name in ready
    assert ready[name].seconds >= 0.0
    assert compiled(_weighted_sum)(2.0, np.array([1.0, 2.0])) == 6.0


def test_a_cache_file_dropped_by_another_process_meanwhile_is_not_an_error(tmp_path, monkeypatch):
    # two processes with a stale cache: the other one deletes a file this one listed
    import importlib.util
    import os
    from pathlib import Path

    (tmp_path / "kern.py").write_text("def fn():\n    return 1\n", encoding="utf-8")
    spec = importlib.util.spec_from_file_location("kern", tmp_path / "kern.py")
    kern = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(kern)
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    kept = cache / "kern.fn-1.py311.nbi"
    kept.write_bytes(b"x")
    os.utime(kept, (1_000_000, 1_000_000))
    gone = cache / "kern.fn-1.py311.1.nbc"  # listed, then deleted by the other process
    real_glob = Path.glob
    monkeypatch.setattr(Path, "glob", lambda self, pattern: [*real_glob(self, pattern), gone])
    os.utime(tmp_path / "kern.py", (2_000_000, 2_000_000))  # the source is newer
    drop_stale_cache(kern.fn, ())
    assert not kept.exists()
