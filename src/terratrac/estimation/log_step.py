"""The streamed step of a log with every route: the drive step, the net route's, the fused peak.

A streamed sample of a log that runs the net-traction route beside the fusion of
the model routes (:class:`~terratrac.estimation.front.LogEstimator`) takes one
compiled call, :func:`step_log`, instead of one per route and the fused peak in
Python:

1. the drive step and its outputs
   (:func:`~terratrac.estimation.fusion_step.stream_drive`) into the sample's row;
2. the net route's recursion (:func:`~terratrac.estimation.net_step.net_step`) on
   the same readings, each wheel at the load the Python path gave it (a
   one-wheel log's logged load, else its static one; otherwise each wheel's logged
   load, else its load transfer's);
3. the fused peak (:func:`~terratrac.estimation.net_fusion.fused_peak`) from the
   route's held peak, written over the row's model peak and ``model_mismatch``
   (:func:`fuse_held`).

When the net route's refit is due after the sample, step 3 waits: the call
returns the refit code, the caller refits the peak in Python and calls again
with :data:`FUSE` (step 3 alone, on the new peak). Each step is the plain
function the two-call path ran, so the rows are the same bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType
from typing import Protocol, cast

import numpy as np
from numpy.typing import NDArray

from terratrac.estimation import fusion_step, net_fusion, net_step, route_step
from terratrac.estimation.fusion import INPUT_FIELDS
from terratrac.estimation.fusion_step import N_RECORD, R_LOAD, R_MISMATCH, R_VALID
from terratrac.estimation.net_fusion import (
    HELD_OBSERVED,
    HELD_VALID,
    MODEL_FIELDS,
    fused_peak,
)
from terratrac.estimation.output_stage import LOAD_GIVEN
from terratrac.estimation.results import FLOAT_COLUMNS
from terratrac.jit import compiled, kernel
from terratrac.models.arrays import FloatArray

__all__ = ["FUSE", "STEP", "fuse_held", "step_kernel", "step_log"]

STEP = 0
""":func:`step_log` folds in the sample (and fuses its peak unless a refit is due)."""
FUSE = 1
""":func:`step_log` only fuses the sample's peak (after the refit of the net route)."""

SPEED, TORQUE, SLIP, LOAD = (
    INPUT_FIELDS.index(q) for q in ("wheel_speed_radps", "wheel_torque_nm", "slip", "wheel_load_kn")
)
"""The rows of the drive step's input record that the net route reads."""

MODEL_CELLS: tuple[int, ...] = tuple(N_RECORD + FLOAT_COLUMNS.index(n) for n in MODEL_FIELDS)
"""Where each of :data:`~terratrac.estimation.net_fusion.MODEL_FIELDS` lies in a streamed row."""


def fuse_held(held: FloatArray, row: FloatArray, dpar: FloatArray, static_load: float) -> None:
    """Write the fused peak of a streamed row over its model peak (the net route's held peak).

    ``held`` is the net route's peak record (``NET_FIELDS``, then its
    ``peak_observed`` and ``valid_net`` flags); the row is left as it is where
    either the row or the net route has no estimate.
    """
    if not (row[R_VALID] > 0.0 and held[HELD_VALID] > 0.0):
        return
    c = MODEL_CELLS
    mu, slip, traction, disagree = fused_peak(
        True,
        True,
        held[HELD_OBSERVED] > 0.0,
        (row[c[0]], row[c[1]], row[c[2]]),
        (row[c[3]], row[c[4]], row[c[5]]),
        (row[c[6]], row[c[7]], row[c[8]]),
        (held[0], held[1], held[2]),
        (held[3], held[4], held[5]),
        fusion_step.main_load(row, dpar, static_load),
    )
    row[c[0]], row[c[1]], row[c[2]] = mu
    row[c[3]], row[c[4]], row[c[5]] = slip
    row[c[6]], row[c[7]], row[c[8]] = traction
    if disagree:
        row[R_MISMATCH] = 1.0


def _signature(nb: ModuleType) -> object:
    """:func:`step_log`'s one numba signature."""
    f8, i8 = nb.float64, nb.int64
    vec, mat = nb.Array(f8, 1, "C"), nb.Array(f8, 2, "C")
    ivec = nb.Array(i8, 1, "C")
    drive = (*fusion_step.table_types(nb), vec, f8)
    return i8(i8, f8, f8, f8, f8, f8, mat, *drive, ivec, *net_step.record_types(nb), vec, vec)


@kernel(_signature, lambda: HELPERS)
def step_log(
    phase: int,
    t: float,
    v: float,
    acc: float,
    pitch: float,
    accel_x: float,
    inputs: FloatArray,
    modes: NDArray[np.int64],
    comp_wheel: NDArray[np.int64],
    comp_route: NDArray[np.int64],
    comp_slot: NDArray[np.int64],
    sink_states: FloatArray,
    sink_par: FloatArray,
    torque_states: FloatArray,
    torque_par: FloatArray,
    dstate: FloatArray,
    dpar: FloatArray,
    out_par: FloatArray,
    static_load: float,
    net_wheels: NDArray[np.int64],
    state: FloatArray,
    theta: FloatArray,
    cov: FloatArray,
    wheel: FloatArray,
    level: FloatArray,
    weight: FloatArray,
    sums: FloatArray,
    moments: FloatArray,
    count: FloatArray,
    par: FloatArray,
    held: FloatArray,
    row: FloatArray,
) -> int:
    """Fold one sample into the drive and the net route and write its fused row (module docstring).

    Parameters
    ----------
    phase
        :data:`STEP` or :data:`FUSE`.
    t, v, acc, pitch, accel_x
        Sample time [s], body speed [m/s], body acceleration [m/s^2] (NaN: from
        the speed), pitch [deg] and forward specific force [m/s^2] (NaN: not given).
    inputs, modes
        The drive step's input record ``(5, 4)`` and each wheel's mode bits.
    comp_wheel, comp_route, comp_slot, sink_states, sink_par, torque_states, torque_par, \
dstate, dpar, out_par, static_load
        The drive step's tables, states and settings
        (:func:`~terratrac.estimation.fusion_step.stream_drive`).
    net_wheels
        The net route's wheels: their columns in the input record.
    state, theta, cov, wheel, level, weight, sums, moments, count, par
        The net route's records (:func:`~terratrac.estimation.net_step.net_step`).
    held
        The net route's held peak (:func:`fuse_held`).
    row
        The sample's row (``fusion_step.N_ROW`` floats), written.

    Returns
    -------
    int
        The net route's refit code after the sample (``net_step.NOT_DUE``: the
        row is fused; else the caller refits and calls with :data:`FUSE`).
    """
    if phase == STEP:
        fusion_step.stream_drive(
            t, v, acc, pitch, inputs, modes, comp_wheel, comp_route, comp_slot,
            sink_states, sink_par, torque_states, torque_par, dstate, dpar, out_par,
            static_load, row,
        )  # fmt: skip
        n = net_wheels.size
        om = np.empty(n)
        tq = np.empty(n)
        slip = np.empty(n)
        load = np.empty(n)
        one = dpar[fusion_step.ONE_WHEEL] > 0.0
        for i in range(n):
            k = net_wheels[i]
            om[i] = inputs[SPEED, k]
            tq[i] = inputs[TORQUE, k]
            slip[i] = inputs[SLIP, k]
            if not one:  # each wheel's logged load, else its load transfer's (the fusion's)
                load[i] = row[R_LOAD + k]
            elif modes[0] & LOAD_GIVEN:  # the one wheel's logged load, else the static one
                load[i] = inputs[LOAD, 0]
            else:
                load[i] = static_load
        code = net_step.net_step(
            t, v, accel_x, pitch, om, tq, slip, load,
            state, theta, cov, wheel, level, weight, sums, moments, count, par,
        )  # fmt: skip
        if code != net_step.NOT_DUE:
            return code
    fuse_held(held, row, dpar, static_load)
    return net_step.NOT_DUE


HELPERS: tuple[Callable[..., object], ...] = (
    *route_step.HELPERS,
    *fusion_step.HELPERS,
    *net_step.HELPERS,
    *net_fusion.HELPERS,
    fuse_held,
)
"""The plain functions :func:`step_log` calls, registered with numba (the routes' with them)."""


class StepFunction(Protocol):
    """The type of :func:`step_log`, plain or compiled."""

    def __call__(self, phase: int, *args: float | np.ndarray) -> int: ...


def step_kernel() -> StepFunction:
    """Return :func:`step_log`, compiled on the first call (``NUMBA_DISABLE_JIT=1``: plain)."""
    return cast(StepFunction, compiled(step_log))
