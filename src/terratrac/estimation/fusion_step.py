"""The four-wheel estimator's one step: loads, every wheel's routes, and their fusion, compiled.

:func:`advance_drive` folds one sample of every wheel into the state of
:class:`~terratrac.estimation.fusion.DriveEstimator` and writes its fused soil
estimate into one column of a record: the only place where the per-sample work
of the drive estimator is written. The batch (:func:`run_drive`) loops over it
in compiled code; the stream (:func:`step_drive`, the every-route streamed step
:func:`terratrac.estimation.log_step.step_log` too) calls it once and then the
output stage of the routes (:func:`terratrac.estimation.output_stage.emit`) for the
one-wheel columns and each wheel, as the batch does with
:func:`~terratrac.estimation.output_stage.emit_many`. Both run the same steps.

One step:

1. the body's acceleration: the logged one, else the backward difference of the
   body speed over ``decel_window_samples`` samples (0 where none can be formed);
2. the loads of one front and one rear wheel (eq. 12-13,
   :func:`~terratrac.models.load_transfer.wheel_loads_scalar`) with
   ``F_x = m (dV/dt + g sin beta) - F_d``; a wheel's logged load wins;
3. every component (one wheel's sinkage or torque route) advances by one sample
   at its wheel's load (:func:`terratrac.estimation.sinkage_step.advance`,
   :func:`terratrac.estimation.torque_step.advance_torque`) and its held ln RCI,
   sigmas below and above and the statistical part of the sigma are read;
4. a component is *fresh* while it is valid and its sensors were read (no
   non-finite, stuck, time or load fault) within ``gap_reset_s``;
5. within a route, the fresh components (or, where none is, the valid ones: the
   hold) are averaged with inverse-variance weights of their statistical
   variance, and their shared discrepancy terms are added back as a weighted
   mean (:func:`fuse_route`);
6. the two routes are combined (:func:`combine_routes`): inverse-variance weights;
   where they disagree beyond ``fusion.mismatch_sigma`` standard deviations of
   their gap, or one route's own data contradict its model, the interval spans
   both routes' intervals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import ModuleType
from typing import cast

import numpy as np
from numpy.typing import NDArray

from terratrac.estimation import output_stage, route_step
from terratrac.estimation.output_stage import (
    INPUT_NONFINITE,
    LOAD_GIVEN,
    LOAD_INVALID,
    OK,
    STUCK_SENSOR,
    TIME_INVALID,
    TIME_NOT_INCREASING,
    WARMING_UP,
)
from terratrac.estimation.route_step import SINKAGE, held
from terratrac.jit import compiled, kernel
from terratrac.models.arrays import FloatArray
from terratrac.models.load_transfer import wheel_loads_scalar

# -- the drive settings ----------------------------------------------------------------
(
    MASS,  # [kg]
    GRAVITY,  # [m/s^2]
    FRONT_AXLE,  # L_f [m]
    REAR_AXLE,  # L_r [m]
    CG_HEIGHT,  # L_h [m]
    PER_AXLE,  # wheels per axle
    DRAG_K,  # 1/2 C_d rho A [kg/m]
    MIN_LOAD_N,  # [N]
    GAP_RESET_S,
    WINDOW,  # samples of the acceleration's backward difference
    ROUTE_T,  # fusion.mismatch_sigma
    MISMATCH_MIN,
    Z_CONF,
    ONE_WHEEL,  # 1: a one-wheel log (no load transfer)
) = range(14)
N_DRIVE_SETTINGS = 14

# -- the drive state (then the window of times and speeds, then each component's last use)
HEAD = 0
N_DRIVE_HEAD = 1

# -- the record written per sample ----------------------------------------------------
(
    R_X,  # fused ln RCI
    R_SLO,  # its sigma below and above
    R_SHI,
    R_ROUTE,  # 0 none, 1 sinkage, 2 torque, 3 both
    R_WT,  # the torque route's weight
    R_GAP,  # ln RCI torque - sinkage
    R_XS,  # each route's ln RCI
    R_XT,
    R_VALID,
    R_USED,
    R_MISMATCH,
    R_REASON,
    R_SLIP,  # the first component's slip, band gap and own ln RCI
    R_BAND,
    R_RAW,
    R_LOAD,  # 4 rows: each wheel's load [kN]
    _L1,
    _L2,
    _L3,
    R_WVALID,  # 4 rows: each wheel valid (any of its routes)
    _V1,
    _V2,
    _V3,
    R_WREASON,  # 4 rows: each wheel's first route's reason (-1: not logged)
    _W1,
    _W2,
    _W3,
) = range(27)
N_RECORD = 27

SENSOR_FAULTS = (
    (1 << INPUT_NONFINITE)
    | (1 << STUCK_SENSOR)
    | (1 << TIME_INVALID)
    | (1 << TIME_NOT_INCREASING)
    | (1 << LOAD_INVALID)
)
"""The reasons (as bits) that mean a component's sensors were not read: it goes stale."""

WHEEL_MODES = 4
"""Wheels per sample in the inputs (one-wheel logs use the first)."""

N_ROW = N_RECORD + (1 + WHEEL_MODES) * output_stage.N_OUTPUTS
"""Floats of a streamed row (:func:`step_drive`): the record, then its outputs' rows."""


def new_drive_state(window: int, components: int) -> FloatArray:
    """Return the drive state: the acceleration window (empty) and each component's last use."""
    state = np.full(N_DRIVE_HEAD + 2 * window + components, math.nan)
    state[HEAD] = 0.0
    state[N_DRIVE_HEAD + 2 * window :] = -math.inf
    return state


def acceleration(dstate: FloatArray, dpar: FloatArray, t: float, v: float) -> float:
    """Push (t, v) into the window; return the backward difference over it (0 if none)."""
    m = int(dpar[WINDOW])
    head = int(dstate[HEAD])
    base = N_DRIVE_HEAD
    t_old = dstate[base + head]
    v_old = dstate[base + m + head]
    dstate[base + head] = t
    dstate[base + m + head] = v
    dstate[HEAD] = head + 1.0 if head + 1 < m else 0.0
    acc = (v - v_old) / (t - t_old) if t - t_old > 0.0 else math.nan
    return acc if math.isfinite(acc) else 0.0


def fuse_route(
    x: FloatArray,
    s_lo: FloatArray,
    s_hi: FloatArray,
    stat: FloatArray,
    take: FloatArray,
    mismatch: FloatArray,
    route: NDArray[np.int64],
    which: int,
) -> tuple[float, float, float, bool, bool]:
    """Fuse one route's components: ``(ln RCI, var below, var above, any, flagged)``.

    ``1 / sum(w) + (sum(w d) / sum(w))^2`` on each side, ``w = 1 / stat^2``,
    ``d = sqrt(sigma^2 - stat^2)`` (the discrepancy terms, shared by the wheels).
    """
    info = 0.0
    total = 0.0
    shared_lo = 0.0
    shared_hi = 0.0
    flag = False
    for c in range(x.size):
        if route[c] != which or take[c] == 0.0:
            continue
        st = min(stat[c], s_lo[c])
        w = 1.0 / max(st * st, 1e-12)
        info += w
        total += w * x[c]
        shared_lo += w * math.sqrt(max(s_lo[c] * s_lo[c] - st * st, 0.0))
        shared_hi += w * math.sqrt(max(s_hi[c] * s_hi[c] - st * st, 0.0))
        flag = flag or mismatch[c] > 0.0
    if not info > 0.0:
        return math.nan, math.nan, math.nan, False, False
    lo = shared_lo / info
    hi = shared_hi / info
    return total / info, 1.0 / info + lo * lo, 1.0 / info + hi * hi, True, flag


def combine_routes(
    dpar: FloatArray,
    xs: float,
    vs_lo: float,
    vs_hi: float,
    s_ok: bool,
    s_flag: bool,
    xt: float,
    vt_lo: float,
    vt_hi: float,
    t_ok: bool,
    t_flag: bool,
) -> tuple[float, float, float, int, float, float, bool]:
    """Combine the routes: ``(ln RCI, var below, var above, route, torque weight, gap, disagree)``.

    Inverse-variance weights from the mean of each route's two variances; where
    the routes disagree (a gap beyond ``fusion.mismatch_sigma`` sd of it, the
    sides that face each other, and beyond ``mismatch_min``) or one route's own
    data contradict its model, the interval reaches both routes' intervals.
    """
    if not (s_ok or t_ok):
        return math.nan, math.nan, math.nan, 0, math.nan, math.nan, False
    if not t_ok:
        return xs, vs_lo, vs_hi, 1, 0.0, math.nan, False
    if not s_ok:
        return xt, vt_lo, vt_hi, 2, 1.0, math.nan, False
    vs = 0.5 * (vs_lo + vs_hi)
    vt = 0.5 * (vt_lo + vt_hi)
    gap = xt - xs
    sd = math.sqrt(vs_hi + vt_lo) if gap > 0.0 else math.sqrt(vs_lo + vt_hi)
    disagree = abs(gap) > dpar[ROUTE_T] * sd and abs(gap) > dpar[MISMATCH_MIN]
    w_t = vs / (vs + vt)
    x = w_t * xt + (1.0 - w_t) * xs
    v_lo = vs_lo * vt_lo / (vs_lo + vt_lo)
    v_hi = vs_hi * vt_hi / (vs_hi + vt_hi)
    if disagree or s_flag or t_flag:
        z = dpar[Z_CONF]
        reach_lo = max(x - xs + z * math.sqrt(vs_lo), x - xt + z * math.sqrt(vt_lo), 0.0)
        reach_hi = max(xs - x + z * math.sqrt(vs_hi), xt - x + z * math.sqrt(vt_hi), 0.0)
        v_lo = (reach_lo / z) ** 2
        v_hi = (reach_hi / z) ** 2
    return x, v_lo, v_hi, 3, w_t, gap, disagree


def advance_drive(
    t: float,
    v: float,
    acc_in: float,
    pitch_deg: float,
    om: FloatArray,
    torque: FloatArray,
    z: FloatArray,
    s: FloatArray,
    w: FloatArray,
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
    rec: FloatArray,
    scratch: FloatArray,
) -> None:
    """Fold in one sample of every wheel (the module docstring's steps) into ``rec``.

    ``om``, ``torque``, ``z``, ``s``, ``w`` hold the sample of each of the
    :data:`WHEEL_MODES` wheels (NaN: not given), ``modes`` each wheel's mode bits
    (``SLIP_GIVEN``, ``LOAD_GIVEN``, ``SPEED_GIVEN``). ``rec`` (:data:`N_RECORD`
    floats) receives the fused estimate; ``scratch`` is ``(7, components)`` of work space.
    """
    n_comp = comp_wheel.size
    m = int(dpar[WINDOW])
    last = N_DRIVE_HEAD + 2 * m
    acc = acc_in if math.isfinite(acc_in) else acceleration(dstate, dpar, t, v)
    if math.isfinite(acc_in):
        acceleration(dstate, dpar, t, v)  # the window stays continuous
    beta = math.radians(pitch_deg) if math.isfinite(pitch_deg) else 0.0
    drag = -dpar[DRAG_K] * v * abs(v) if math.isfinite(v) else 0.0
    g = dpar[GRAVITY]
    weight = dpar[MASS] * g * math.cos(beta)
    fx = dpar[MASS] * (acc + g * math.sin(beta)) - drag
    w_f, w_r = wheel_loads_scalar(
        weight,
        fx,
        dpar[FRONT_AXLE],
        dpar[REAR_AXLE],
        dpar[CG_HEIGHT],
        int(dpar[PER_AXLE]),
        dpar[MIN_LOAD_N],
    )
    one = dpar[ONE_WHEEL] > 0.0
    for k in range(WHEEL_MODES):
        if modes[k] & LOAD_GIVEN or one:
            rec[R_LOAD + k] = w[k]
        else:
            rec[R_LOAD + k] = (w_f if k < 2 else w_r) / 1000.0
        rec[R_WVALID + k] = 0.0
        rec[R_WREASON + k] = -1.0
    x = scratch[0]
    s_lo = scratch[1]
    s_hi = scratch[2]
    stat = scratch[3]
    take = scratch[4]
    valid_c = scratch[5]
    mism = scratch[6]
    fresh_s = False
    fresh_t = False
    used_any = False
    reason = -1
    for c in range(n_comp):
        k = comp_wheel[c]
        mode = modes[k]
        load = rec[R_LOAD + k]
        if not one:
            mode |= LOAD_GIVEN
        slot = comp_slot[c]
        route = comp_route[c]
        if route == SINKAGE:
            state = sink_states[slot]
            signal = z[k]
            par = sink_par[slot]
        else:
            state = torque_states[slot]
            signal = torque[k]
            par = torque_par
        code, ok, used, mm, sl, xi, _ = route_step.advance(
            route, t, signal, v, om[k], s[k], load, mode, state, par
        )
        x[c], s_lo[c], s_hi[c], stat[c], band = held(route, state)
        if c == 0:
            rec[R_SLIP] = sl
            rec[R_BAND] = band
            rec[R_RAW] = xi
        read = not (1 << code) & SENSOR_FAULTS
        if read:
            dstate[last + c] = t
        fresh = ok and t - dstate[last + c] <= dpar[GAP_RESET_S]
        take[c] = 1.0 if fresh else 0.0
        valid_c[c] = 1.0 if ok else 0.0
        mism[c] = 1.0 if mm else 0.0
        if fresh and comp_route[c] == SINKAGE:
            fresh_s = True
        elif fresh:
            fresh_t = True
        used_any = used_any or used
        if reason < 0 or (reason != OK and code == OK):
            reason = code
        if ok:
            rec[R_WVALID + k] = 1.0
        if rec[R_WREASON + k] < 0.0:
            rec[R_WREASON + k] = code
    for c in range(n_comp):  # where no component of a route is fresh, its valid ones hold
        if not (fresh_s if comp_route[c] == SINKAGE else fresh_t):
            take[c] = valid_c[c]
    xs, vs_lo, vs_hi, s_ok, s_flag = fuse_route(x, s_lo, s_hi, stat, take, mism, comp_route, 0)
    xt, vt_lo, vt_hi, t_ok, t_flag = fuse_route(x, s_lo, s_hi, stat, take, mism, comp_route, 1)
    xf, v_lo, v_hi, route, w_t, gap, disagree = combine_routes(
        dpar, xs, vs_lo, vs_hi, s_ok, s_flag, xt, vt_lo, vt_hi, t_ok, t_flag
    )
    valid = route > 0
    rec[R_X] = xf
    rec[R_SLO] = math.sqrt(v_lo)
    rec[R_SHI] = math.sqrt(v_hi)
    rec[R_ROUTE] = route
    rec[R_WT] = w_t
    rec[R_GAP] = gap
    rec[R_XS] = xs
    rec[R_XT] = xt
    rec[R_VALID] = 1.0 if valid else 0.0
    rec[R_USED] = 1.0 if used_any else 0.0
    flagged = valid and (disagree or s_flag or t_flag)
    rec[R_MISMATCH] = 1.0 if flagged else 0.0
    if valid and used_any:
        reason = OK
    elif not valid and reason == OK:
        reason = WARMING_UP
    rec[R_REASON] = reason


def table_types(nb: ModuleType) -> tuple[object, ...]:
    """Return the component tables and route records both drive kernels take."""
    f8, i8 = nb.float64, nb.int64
    vec, mat, ivec = nb.Array(f8, 1, "C"), nb.Array(f8, 2, "C"), nb.Array(i8, 1, "C")
    return (ivec, ivec, ivec, ivec, mat, mat, mat, vec, vec, vec)


def _run_drive_signature(nb: ModuleType) -> object:
    """:func:`run_drive`'s one numba signature."""
    mat = nb.Array(nb.float64, 2, "C")
    vec_ro = nb.Array(nb.float64, 1, "C", readonly=True)
    return nb.void(vec_ro, vec_ro, vec_ro, vec_ro, mat, mat, mat, mat, mat, *table_types(nb), mat)


def _step_drive_signature(nb: ModuleType) -> object:
    """:func:`step_drive`'s one numba signature."""
    f8 = nb.float64
    vec, mat = nb.Array(f8, 1, "C"), nb.Array(f8, 2, "C")
    return nb.void(f8, f8, f8, f8, mat, *table_types(nb), vec, f8, vec)


def _helpers() -> tuple[Callable[..., object], ...]:
    return (*route_step.HELPERS, *HELPERS)


@kernel(_run_drive_signature, _helpers)
def run_drive(
    t: FloatArray,
    v: FloatArray,
    acc: FloatArray,
    pitch: FloatArray,
    om: FloatArray,
    torque: FloatArray,
    z: FloatArray,
    s: FloatArray,
    w: FloatArray,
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
    rec: FloatArray,
) -> None:
    """Run :func:`advance_drive` over a chunk (``om`` ... ``w`` ``(n, 4)``, ``rec`` ``(n, 27)``)."""
    n = t.size
    scratch = np.empty((7, comp_wheel.size))
    for i in range(n):
        advance_drive(
            t[i],
            v[i],
            acc[i],
            pitch[i],
            om[i],
            torque[i],
            z[i],
            s[i],
            w[i],
            modes,
            comp_wheel,
            comp_route,
            comp_slot,
            sink_states,
            sink_par,
            torque_states,
            torque_par,
            dstate,
            dpar,
            rec[i],
            scratch,
        )


@kernel(_step_drive_signature, _helpers)
def step_drive(
    t: float,
    v: float,
    acc: float,
    pitch: float,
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
    row: FloatArray,
) -> None:
    """Fold in one sample and write its outputs into ``row`` (the stream; other kernels call it).

    ``inputs`` is ``(5, 4)``: the rows ``om``, ``torque``, ``z``, ``s``, ``w`` of
    :func:`advance_drive`. ``row`` (:data:`N_ROW` floats) is the step's record
    (its first :data:`N_RECORD`) and then the outputs ``(5, 22)``
    (:func:`row_outputs`): row 0 the one-wheel columns (at the one wheel's load,
    or the robot's static load ``static_load``), rows 1-4 each wheel's, by
    :func:`terratrac.estimation.output_stage.emit` (the output stage of the routes).
    """
    rec = row[:N_RECORD]
    out = row_outputs(row)
    scratch = np.empty((7, comp_wheel.size))
    advance_drive(
        t,
        v,
        acc,
        pitch,
        inputs[0],
        inputs[1],
        inputs[2],
        inputs[3],
        inputs[4],
        modes,
        comp_wheel,
        comp_route,
        comp_slot,
        sink_states,
        sink_par,
        torque_states,
        torque_par,
        dstate,
        dpar,
        rec,
        scratch,
    )
    valid = rec[R_VALID] > 0.0
    x = rec[R_X]
    lo = rec[R_SLO]
    hi = rec[R_SHI]
    main = main_load(rec, dpar, static_load)
    output_stage.emit(out_par, t, rec[R_SLIP], rec[R_RAW], main, valid, x, lo, hi, out[0])
    out[0, output_stage.O_GAP] = rec[R_BAND]
    for k in range(WHEEL_MODES):
        load = wheel_load(rec, k, static_load)
        # the left and right wheels of an axle often share a load (eq. 12-13): a wheel
        # at the load of one before it takes that wheel's outputs (emit is a function
        # of its arguments, and they are the same, the load's sign too)
        same = -1
        for j in range(k):
            other = wheel_load(rec, j, static_load)
            if other == load and math.copysign(1.0, other) == math.copysign(1.0, load):
                same = j
                break
        if same < 0:
            output_stage.emit(out_par, t, math.nan, math.nan, load, valid, x, lo, hi, out[1 + k])
        else:
            out[1 + k, :] = out[1 + same, :]


def wheel_load(rec: FloatArray, k: int, static_load: float) -> float:
    """Return the load [kN] of wheel ``k``'s streamed outputs: its record's, else static."""
    load = rec[R_LOAD + k]
    return load if math.isfinite(load) else static_load


def main_load(rec: FloatArray, dpar: FloatArray, static_load: float) -> float:
    """Return the load [kN] of a streamed row's one-wheel columns: a one-wheel log's, or static."""
    one = dpar[ONE_WHEEL] > 0.0
    return rec[R_LOAD] if one and math.isfinite(rec[R_LOAD]) else static_load


def row_outputs(row: FloatArray) -> FloatArray:
    """Return the outputs ``(1 + WHEEL_MODES, N_OUTPUTS)`` of a streamed row, a view of it."""
    return row[N_RECORD:].reshape((1 + WHEEL_MODES, output_stage.N_OUTPUTS))


HELPERS: tuple[Callable[..., object], ...] = (
    acceleration,
    fuse_route,
    combine_routes,
    advance_drive,
    wheel_loads_scalar,
    main_load,
    wheel_load,
    row_outputs,
    step_drive,
)
"""The plain functions the drive kernels call (the routes' come from their modules)."""


def run_kernel() -> Callable[..., None]:
    """Return :func:`run_drive`, compiled on the first call."""
    return cast("Callable[..., None]", compiled(run_drive))  # a string: no alias built per call


def step_kernel() -> Callable[..., None]:
    """Return :func:`step_drive`, compiled on the first call."""
    return cast("Callable[..., None]", compiled(step_drive))  # a string: no alias built per call
