"""The face every route to the soil shares: one wheel's samples in, estimates out.

A route (the sinkage route, :class:`~terratrac.estimation.sinkage.OnlineEstimator`;
the torque route, :class:`~terratrac.estimation.torque.TorqueEstimator`) is a
compiled recursion over one flat state record and settings record, and the
output stage every route shares (:mod:`terratrac.estimation.output_stage`).
:class:`RouteEstimator` holds them and runs them through the kernels both routes
share (:mod:`terratrac.estimation.route_step`): :meth:`RouteEstimator._update`
calls the streaming step once per sample, :meth:`RouteEstimator._update_many`
the compiled batch loop over a chunk and then the output stage over whole
arrays (a chunk longer than :data:`PIPELINE_BLOCK` samples block by block, the
output of one block in a second thread while the recursion runs on). The two
take the same steps (flags, reasons and slip bit for bit, the estimates to a few
ulps of ``exp``), and chunks of one log may be passed one after another (the
estimates are then those of one call, bit for bit) or mixed with single samples.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import ArrayLike

from terratrac.estimation import output_stage as o
from terratrac.estimation import route_step
from terratrac.estimation.results import (
    REASONS,
    Estimate,
    EstimateTable,
    new_estimate,
    table_of,
)
from terratrac.estimation.settings import EstimatorConfig
from terratrac.models.arrays import FloatArray, as_float
from terratrac.models.protocols import BrixiusTraction
from terratrac.robot import Robot

__all__ = ["PIPELINE_BLOCK", "RouteEstimator", "RouteKind"]

PIPELINE_BLOCK = 65536
"""Samples per block of a chunk longer than this, whose output is computed in a
second thread while the recursion runs on (with more than one core)."""

_OUTPUT_THREAD: list[ThreadPoolExecutor] = []
# A forked child (parallel_map's workers) inherits the executor but not its thread:
# drop it there, so that the child starts its own on first use instead of waiting forever.
os.register_at_fork(after_in_child=_OUTPUT_THREAD.clear)

_NOT_GIVEN = np.full(1, math.nan)
"""A column that is not given, for the batch loop (one value for every sample)."""
_NOT_GIVEN.flags.writeable = False


def _output_thread() -> ThreadPoolExecutor:
    """Return the one worker thread of the batch output stage (started on first use)."""
    if not _OUTPUT_THREAD:
        _OUTPUT_THREAD.append(ThreadPoolExecutor(1, thread_name_prefix="terratrac-output"))
    return _OUTPUT_THREAD[0]


def _cores() -> int:
    """Return the number of cores this process may run on."""
    affinity = getattr(os, "sched_getaffinity", None)
    return len(affinity(0)) if affinity is not None else os.cpu_count() or 1


def _column(values: ArrayLike | None, n: int | None, name: str) -> FloatArray:
    """Return one input column as a contiguous float64 array (or the not-given marker)."""
    if values is None:
        return _NOT_GIVEN
    arr = as_float(values).ravel()
    if n is not None and arr.size != n:
        msg = f"column '{name}' has {arr.size} values, time_s has {n}"
        raise ValueError(msg)
    return arr


def _mode(slip: object, load: object, wheel_speed: object) -> int:
    """Return the mode bits of what a sample carries (a measured slip, load, wheel speed)."""
    mode = 0
    if slip is not None:
        mode |= o.SLIP_GIVEN
    if load is not None:
        mode |= o.LOAD_GIVEN
    if wheel_speed is not None:
        mode |= o.SPEED_GIVEN
    return mode


@dataclass(frozen=True, slots=True)
class RouteKind:
    """What makes a route: its code in the shared kernels, its reset and its own reading.

    Attributes
    ----------
    code
        :data:`~terratrac.estimation.route_step.SINKAGE` or
        :data:`~terratrac.estimation.route_step.TORQUE`.
    reset
        Empties the route's filters in a state record (the input history is kept).
    signal
        The name of the route's own reading in error messages (``sinkage_m``, ...).
    """

    code: int
    reset: Callable[[FloatArray], None]
    signal: str


class RouteEstimator:
    """One route of one wheel: its recursion's state and settings, streaming and in chunks.

    Subclasses name the route's own reading (``sinkage_m``, ``torque_nm``) in
    their public ``update`` and ``update_many`` and say which route they are (:class:`RouteKind`).

    Parameters
    ----------
    robot
        The robot.
    config
        Estimator settings.
    settings
        The route's settings record (its first slots the shared ones,
        :data:`~terratrac.estimation.output_stage.N_SHARED_SETTINGS`).
    state
        The route's fresh state record.
    traction
        The traction model whose vectorised faces the batch output stage calls.
    route
        Which route it is.
    """

    def __init__(
        self,
        robot: Robot,
        config: EstimatorConfig,
        settings: FloatArray,
        state: FloatArray,
        traction: BrixiusTraction,
        route: RouteKind,
    ) -> None:
        self._route = route
        self.robot = robot
        self.config = config
        self._settings = settings
        self._peak = traction.peak  # the vectorised face of eq. 5, for the batch output
        # the locked wheel, read by the batch output in the physical form only
        self._braking = partial(traction.braking, form="physical")
        self._state = state
        self._out = np.empty(o.N_OUTPUTS)
        self._step: o.StepFunction | None = None  # compiled on the first update()

    def reset(self) -> None:
        """Forget the terrain (the input history for time order is kept)."""
        self._route.reset(self._state)

    @property
    def output_stage(self) -> tuple[FloatArray, o.PeakFunction, o.PeakFunction]:
        """The settings record and the peak and braking faces :func:`~o.emit_many` takes."""
        return self._settings, self._peak, self._braking

    def _update(
        self,
        time_s: float,
        signal: float,
        body_speed_mps: float | None,
        wheel_speed_radps: float | None,
        slip: float | None,
        wheel_load_kn: float | None,
    ) -> Estimate:
        """Fold in one sample and return the estimate after it (the subclasses' ``update``)."""
        step = self._step
        if step is None:
            step = self._step = route_step.step_kernel()
        out = self._out
        # NaN where a reading is not given, written out: this is the per-sample hot path
        code, valid, used, mismatch = step(
            self._route.code,
            float(time_s),
            float(signal),
            math.nan if body_speed_mps is None else float(body_speed_mps),
            math.nan if wheel_speed_radps is None else float(wheel_speed_radps),
            math.nan if slip is None else float(slip),
            math.nan if wheel_load_kn is None else float(wheel_load_kn),
            _mode(slip, wheel_load_kn, wheel_speed_radps),
            self._state,
            self._settings,
            out,
        )
        return new_estimate(Estimate, (*out.tolist(), valid, used, mismatch, REASONS[code]))

    def _update_many(
        self,
        time_s: ArrayLike,
        signal: ArrayLike,
        body_speed_mps: ArrayLike | None,
        wheel_speed_radps: ArrayLike | None,
        slip: ArrayLike | None,
        wheel_load_kn: ArrayLike | None,
    ) -> EstimateTable:
        """Fold in a chunk, continuing the current state (the subclasses' ``update_many``)."""
        t = _column(time_s, None, "time_s")
        n = t.size
        x = _column(signal, n, self._route.signal)
        v = _column(body_speed_mps, n, "body_speed_mps")
        om = _column(wheel_speed_radps, n, "wheel_speed_radps")
        s = _column(slip, n, "slip")
        w = _column(wheel_load_kn, n, "wheel_load_kn")
        mode = _mode(slip, wheel_load_kn, wheel_speed_radps)
        out = np.empty((o.N_OUTPUTS, n))
        valid = np.empty(n, dtype=bool)
        used = np.empty(n, dtype=bool)
        code = np.empty(n, dtype=np.int8)
        mismatch = np.empty(n, dtype=bool)
        run = route_step.run_kernel()
        route = self._route.code
        state, par, peak, braking = self._state, self._settings, self._peak, self._braking
        pending: Future[None] | None = None
        # The recursion of block k+1 (compiled, without the GIL) runs while another
        # thread computes the output of block k (NumPy, mostly without the GIL).
        block = PIPELINE_BLOCK if n > PIPELINE_BLOCK and _cores() > 1 else max(n, 1)
        for start in range(0, n, block):
            b = slice(start, min(start + block, n))
            run(
                route,
                t[b],
                x[b],
                v[b] if v.size == n else v,
                om[b] if om.size == n else om,
                s[b] if s.size == n else s,
                w[b] if w.size == n else w,
                mode,
                state,
                par,
                out[:, b],
                valid[b],
                used[b],
                code[b],
                mismatch[b],
            )
            if block == n:
                o.emit_many(par, peak, braking, out, valid)
                break
            if pending is not None:
                pending.result()
            pending = _output_thread().submit(o.emit_many, par, peak, braking, out[:, b], valid[b])
        if pending is not None:
            pending.result()
        return table_of(out, valid, used, code, mismatch)
