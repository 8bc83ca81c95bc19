"""Benchmark of the online estimator: batch throughput and streaming cost per update.

Run ``python bench/estimator_bench.py``. One run builds a seeded paper-mode log
of 10^6 samples (slip with 0.005 absolute noise, Willoughby sinkage at RCI 200
kPa with 5 % relative noise, default robot and :class:`EstimatorConfig`) and
measures, each as the best of 5 with :func:`time.perf_counter`:

* the batch path (:func:`estimate_batch`, every output column) in samples/s,
  against a baseline of one ``np.log`` pass over the same 10^6-sample array;
* the streaming path (:meth:`OnlineEstimator.update`) in microseconds per
  update over 10^5 updates, against a baseline of an empty Python function
  called with the same keyword arguments.

The baselines are measured in the same run so that the ratios stay meaningful
on a loaded machine. Both paths run the same compiled recursion
(:mod:`terratrac.estimation.sinkage_step`, through
:mod:`terratrac.estimation.route_step`); the batch path then computes the output
stage over whole arrays (:func:`~terratrac.estimation.output_stage.emit_many`). The
first batch call compiles the recursion (or loads it from numba's cache), and
that time is printed apart and not timed.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from terratrac.estimation import (
    ESTIMATE_COLUMNS,
    EstimatorConfig,
    OnlineEstimator,
    estimate_batch,
)
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.robot import load_robot

BATCH_SAMPLES = 1_000_000
STREAM_UPDATES = 100_000
REPEATS = 5
BATCH_TARGET_SPS = 10e6  # samples/s, at least
STREAM_TARGET_US = 5.0  # microseconds per update, at most


def paper_log(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Return a paper-mode log as in the tests: measured slip and Willoughby sinkage."""
    robot = load_robot("default")
    tire = robot.tire
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    s_true = 0.12 + 0.04 * np.sin(0.7 * t)
    z_true = willoughby_sinkage(
        200.0,
        s_true,
        robot.wheel_load_kn,
        tire.width_m,
        tire.diameter_m,
        tire.section_height_m,
        tire.deflection_m,
    )
    return {
        "time_s": t,
        "slip": s_true + rng.normal(0.0, 0.005, n),
        "sinkage_m": z_true * (1.0 + rng.normal(0.0, 0.05, n)),
    }


def best_of(fn: Callable[[], object], repeats: int = REPEATS) -> float:
    """Return the shortest wall time [s] of ``repeats`` calls of ``fn``."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def bench_batch(log: dict[str, np.ndarray]) -> None:
    """Print the batch throughput, its np.log baseline and the verdict."""
    robot = load_robot("default")
    config = EstimatorConfig()
    t, z, s = log["time_s"], log["sinkage_m"], log["slip"]
    n = t.size

    start = time.perf_counter()
    estimate_batch(robot, t[:10], z[:10], slip=s[:10], config=config)
    print(f"first batch call (step compile or cache load): {time.perf_counter() - start:.2f} s")

    table = estimate_batch(robot, t, z, slip=s, config=config)
    missing = [c for c in ESTIMATE_COLUMNS if c not in table.columns]
    if missing:
        raise SystemExit(f"estimate table lacks columns {missing}")

    def run() -> None:
        estimate_batch(robot, t, z, slip=s, config=config)

    batch_s = best_of(run)
    log_s = best_of(lambda: np.log(s))
    rate = n / batch_s
    print(
        f"batch: {rate / 1e6:.2f} M samples/s ({batch_s * 1e3:.1f} ms for {n:,} samples), "
        f"target >= {BATCH_TARGET_SPS / 1e6:.0f} M samples/s: {_verdict(rate >= BATCH_TARGET_SPS)}"
    )
    print(
        f"  baseline np.log pass: {log_s * 1e3:.2f} ms; batch = {batch_s / log_s:.0f} np.log passes"
    )


def _empty(
    time_s: float,
    sinkage_m: float,
    *,
    body_speed_mps: float | None = None,
    wheel_speed_radps: float | None = None,
    slip: float | None = None,
    wheel_load_kn: float | None = None,
) -> None:
    """Do nothing, with the signature of :meth:`OnlineEstimator.update`."""


def bench_stream(log: dict[str, np.ndarray]) -> None:
    """Print the streaming cost per update, its empty-call baseline and the verdict."""
    robot = load_robot("default")
    n = min(STREAM_UPDATES, log["time_s"].size)
    t = log["time_s"][:n].tolist()
    z = log["sinkage_m"][:n].tolist()
    s = log["slip"][:n].tolist()

    def run_update() -> None:
        update = OnlineEstimator(robot).update
        for i in range(n):
            update(t[i], z[i], slip=s[i])

    def run_empty() -> None:
        for i in range(n):
            _empty(t[i], z[i], slip=s[i])

    update_us = best_of(run_update) / n * 1e6
    empty_us = best_of(run_empty) / n * 1e6
    print(
        f"streaming: {update_us:.2f} us/update over {n:,} updates, "
        f"target <= {STREAM_TARGET_US:.0f} us: {_verdict(update_us <= STREAM_TARGET_US)}"
    )
    print(
        f"  baseline empty call: {empty_us * 1e3:.0f} ns; "
        f"update = {update_us / empty_us:.0f} empty calls"
    )


def main() -> None:
    """Build the log and run both benchmarks."""
    log = paper_log(BATCH_SAMPLES)
    bench_batch(log)
    bench_stream(log)


if __name__ == "__main__":
    main()
