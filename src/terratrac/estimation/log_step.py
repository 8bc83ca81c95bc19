"""The streamed step of a log with every route: the drive step, the net route's, the fused peak.

A streamed sample of a log that runs the net-traction route beside the fusion of
the model routes (:class:`~terratrac.estimation.front.LogEstimator`) takes one
compiled call, :func:`step_log`, instead of one per route and the fused peak in
Python:

1. the drive step and its outputs
   (:func:`~terratrac.estimation.fusion_step.step_drive`) into the sample's row;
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
from terratrac.estimation.records import part1, part2, part3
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


(
    F_SINK_STATES,
    F_SINK_PAR,
    F_TORQUE_STATES,
    F_TORQUE_PAR,
    F_DSTATE,
    F_DPAR,
    F_OUT_PAR,
    F_INPUTS,
) = range(8)
"""The drive's float records in its buffer
(:attr:`~terratrac.estimation.fusion.DriveEstimator.stream_buffers`)."""
I_MODES, I_COMP_WHEEL, I_COMP_ROUTE, I_COMP_SLOT = range(4)
"""The drive's int records in its buffer."""
(
    N_STATE,
    N_THETA,
    N_COV,
    N_WHEEL,
    N_LEVEL,
    N_WEIGHT,
    N_SUMS,
    N_MOMENTS,
    N_COUNT,
    N_PAR,
    N_HELD,
) = range(11)
"""The net route's records in its buffer
(:attr:`~terratrac.estimation.net_route.NetRoute.stream_buffer`)."""


def _signature(nb: ModuleType) -> object:
    """:func:`step_log`'s one numba signature."""
    f8, i8 = nb.float64, nb.int64
    vec, ivec, imat = nb.Array(f8, 1, "C"), nb.Array(i8, 1, "C"), nb.Array(i8, 2, "C")
    return i8(i8, f8, f8, f8, f8, f8, f8, vec, imat, ivec, imat, vec, imat, ivec, vec)


@kernel(_signature, lambda: HELPERS)
def step_log(
    phase: int,
    t: float,
    v: float,
    acc: float,
    pitch: float,
    accel_x: float,
    static_load: float,
    floats: FloatArray,
    float_layout: NDArray[np.int64],
    ints: NDArray[np.int64],
    int_layout: NDArray[np.int64],
    net: FloatArray,
    net_layout: NDArray[np.int64],
    net_wheels: NDArray[np.int64],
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
    static_load
        The robot's static wheel load [kN].
    floats, float_layout, ints, int_layout
        The drive's records, the sample's input record and mode bits among them
        (:attr:`~terratrac.estimation.fusion.DriveEstimator.stream_buffers`; ``F_*``, ``I_*``).
    net, net_layout
        The net route's records and held peak
        (:attr:`~terratrac.estimation.net_route.NetRoute.stream_buffer`; ``N_*``).
    net_wheels
        The net route's wheels: their columns in the input record.
    row
        The sample's row (``fusion_step.N_ROW`` floats), written.

    Returns
    -------
    int
        The net route's refit code after the sample (``net_step.NOT_DUE``: the
        row is fused; else the caller refits and calls with :data:`FUSE`).
    """
    dpar = part1(floats, float_layout, F_DPAR)
    held = part1(net, net_layout, N_HELD)
    if phase == STEP:
        inputs = part2(floats, float_layout, F_INPUTS)
        modes = part1(ints, int_layout, I_MODES)
        fusion_step.step_drive(
            t,
            v,
            acc,
            pitch,
            inputs,
            modes,
            part1(ints, int_layout, I_COMP_WHEEL),
            part1(ints, int_layout, I_COMP_ROUTE),
            part1(ints, int_layout, I_COMP_SLOT),
            part2(floats, float_layout, F_SINK_STATES),
            part2(floats, float_layout, F_SINK_PAR),
            part2(floats, float_layout, F_TORQUE_STATES),
            part1(floats, float_layout, F_TORQUE_PAR),
            part1(floats, float_layout, F_DSTATE),
            dpar,
            part1(floats, float_layout, F_OUT_PAR),
            static_load,
            row,
        )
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
            t,
            v,
            accel_x,
            pitch,
            om,
            tq,
            slip,
            load,
            part1(net, net_layout, N_STATE),
            part1(net, net_layout, N_THETA),
            part2(net, net_layout, N_COV),
            part2(net, net_layout, N_WHEEL),
            part2(net, net_layout, N_LEVEL),
            part1(net, net_layout, N_WEIGHT),
            part2(net, net_layout, N_SUMS),
            part3(net, net_layout, N_MOMENTS),
            part1(net, net_layout, N_COUNT),
            part1(net, net_layout, N_PAR),
        )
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
    part1,
    part2,
    part3,
)
"""The plain functions :func:`step_log` calls, registered with numba (the routes' with them)."""


class StepFunction(Protocol):
    """The type of :func:`step_log`, plain or compiled."""

    def __call__(self, phase: int, *args: float | np.ndarray) -> int: ...


def step_kernel() -> StepFunction:
    """Return :func:`step_log`, compiled on the first call (``NUMBA_DISABLE_JIT=1``: plain)."""
    return cast(StepFunction, compiled(step_log))
