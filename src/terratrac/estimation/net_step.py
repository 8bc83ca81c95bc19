r"""The net-traction route's per-sample recursion, compiled: blocks, balance, slip bins.

:class:`~terratrac.estimation.net_route.NetRoute` keeps its state in flat float64
records (indexed by the constants below) and calls one of two kernels, written
once as plain functions:

* :func:`net_step` (streaming): one sample (the batch loop calls it too);
* :func:`net_run` (batch): samples from ``start`` on, until one after which the
  peak's refit is due (or the chunk ends).

Per sample (:func:`net_step`) the forces are averaged over a block of
``net.block_s`` (the torque held from the sample before, the other forces by the
trapezoid); a closed block (:func:`close_block`) is one step of the force
balance's recursive least squares (eq. 10-11 and 16, :func:`fit_balance`) and,
for each wheel whose slip and load are steady, a point of its slip bin
(:func:`add_to_bins`). After each sample :func:`refit_code` applies the refit
rule (at most every ``net.refit_s``, once a bin has filled or the bins have
taken ``net.refit_growth`` of their weight since the last refit, with
``net.min_blocks`` blocks and three bins); the refit itself
(:mod:`terratrac.estimation.net_traction`, its curve fits compiled in
:mod:`terratrac.estimation.net_fit`) is called from Python.

Every operation is the one NumPy did in the route's uncompiled form, in the
same order: elementwise arithmetic, sums in NumPy's pairwise order
(:func:`pairwise_sum`) and the balance's three matrix-vector products by
``numpy.dot`` (BLAS, in NumPy and in numba alike), so compiled and plain runs
give the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import ModuleType
from typing import Protocol, cast

import numpy as np

from terratrac.jit import compiled, kernel
from terratrac.models.arrays import FloatArray
from terratrac.models.slip import STANDSTILL_MPS, slip_ratio_scalar
from terratrac.robot import GRAVITY_MPS2

# -- the state record (scalars) -----------------------------------------------------------
REF_T = 0
"""Time of the block's reference sample [s] (NaN: no block in progress)."""
LAST_T = 1
"""Time of the last sample with a finite time [s] (the gap test)."""
SAMPLES = 2
"""Samples folded into the block in progress."""
NOISE_VAR = 3
"""The balance's learned residual variance [N^2]."""
BLOCKS = 4
"""Blocks folded into the balance."""
FRESH = 5
"""Bin weight added since the last refit."""
NEW_BIN = 6
"""1.0 when a bin has filled since the last refit, else 0.0."""
REFIT_T = 7
"""Time of the last refit [s] (-inf: none yet)."""
STATE_SIZE = 8
"""Length of the state record."""

# -- the per-wheel record (one row per logged wheel) --------------------------------------
W_REF_OMEGA = 0
"""Wheel speed at the block's reference sample [rad/s]."""
W_LAST_SLIP = 1
"""Mean slip of the wheel's last block [-] (the steadiness test)."""
W_HELD_TORQUE = 2
"""Torque read at the last sample, driving the wheel until the next one [N m]."""
W_SUM_TORQUE = 3
"""Sum of the held torques over the block [N m]."""
W_OMEGA = 4
"""Wheel speed at the block's last sample [rad/s]."""
WHEEL_SIZE = 5
"""Columns of the per-wheel record."""

# -- the rows of the level record ``(3, 3 + 2 wheels)``: f_x, V|V|, cos(beta), loads, slips --
L_LAST = 0
"""The forces at the last sample."""
L_SUM = 1
"""Their trapezoid sum over the block."""
L_NEW = 2
"""The forces at the sample being folded in (scratch)."""

# -- the bins' records: ``sums`` (bins, SUMS_SIZE), ``moments`` (bins, MOMENTS_ROWS, 3) ------
B_LAST = 3
"""Columns 3-5 of ``sums``: the last point ``u`` that entered the bin (not faded)."""
B_PAIRS = 6
"""Column 6 of ``sums``: the faded count of the bin's lag pairs (a point and the one before it)."""
SUMS_SIZE = 7
"""Columns of ``sums``: columns 0-2 the faded sum of ``u``, then :data:`B_LAST`, :data:`B_PAIRS`."""
M_LAG = 3
"""Rows 3-5 of ``moments``: the faded sum of ``u_k u_{k-1}^T`` over the bin's lag pairs."""
MOMENTS_ROWS = 6
"""Rows of ``moments``: rows 0-2 the faded sum of ``u u^T``, then :data:`M_LAG`."""

# -- the settings record --------------------------------------------------------------------
P_RADIUS = 0
"""Wheel radius r [m]."""
P_MIN_SPEED = 1
"""``net.min_speed_mps`` [m/s]."""
P_GAP = 2
"""``filter.gap_reset_s``: a longer time step ends the block [s]."""
P_BLOCK = 3
"""``net.block_s`` [s]."""
P_LAMBDA = 4
"""Forgetting per block, ``exp(-block_s / memory_s)`` [-]."""
P_INERTIA = 5
"""Wheel inertia J [kg m^2]."""
P_DRAG = 6
"""Drag factor k_d [kg/m] (``F_d = -k_d V|V|``)."""
P_MASS = 7
"""Robot mass m [kg] (used when the loads are not all logged)."""
P_LOADS_LOGGED = 8
"""1.0 when every wheel's load is logged: the balance's mass is their sum over g cos(beta)."""
P_STATIC_N = 9
"""Static wheel load [N] (the load band of the bins)."""
P_STEADY_SLIP = 10
"""``net.steady_slip`` [-]."""
P_LOAD_BAND = 11
"""``net.load_band`` [-]."""
P_SLIP_BIN = 12
"""``net.slip_bin`` [-]."""
P_REFIT_S = 13
"""``net.refit_s`` [s]."""
P_REFIT_GROWTH = 14
"""``net.refit_growth`` [-]."""
P_MIN_BLOCKS = 15
"""``net.min_blocks``."""
PAR_SIZE = 16
"""Length of the settings record."""

# -- what :func:`refit_code` says after a sample ------------------------------------------
NOT_DUE = 0
"""No refit after this sample."""
DUE = 1
"""The refit rule holds: the peak is refitted at this sample."""
ASK = 2
"""Every part of the rule holds but the growth of the bins, which has more bins than
:func:`pairwise_sum` adds in NumPy's order: the caller decides it with NumPy."""

PAIRWISE_BLOCK = 128
"""Longest array :func:`pairwise_sum` adds (NumPy's pairwise block; more bins: :data:`ASK`)."""


def pairwise_sum(a: FloatArray, n: int) -> float:
    """Return the sum of ``a[:n]`` (``n <= 128``) in NumPy's order, bit for bit as ``numpy.sum``.

    NumPy adds fewer than 8 values one after the other and up to 128 in eight
    interleaved partial sums, combined pairwise, then the remainder.
    """
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[0], a[1], a[2], a[3]
    r4, r5, r6, r7 = a[4], a[5], a[6], a[7]
    full = n - n % 8
    for i in range(8, full, 8):
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for i in range(full, n):
        res += a[i]
    return float(res)


def clear_block(state: FloatArray, wheel: FloatArray, level: FloatArray) -> None:
    """Empty the block in progress (its sums, its sample count, its last wheel speeds)."""
    state[SAMPLES] = 0.0
    level[L_SUM, :] = 0.0
    for i in range(wheel.shape[0]):
        wheel[i, W_SUM_TORQUE] = 0.0
        wheel[i, W_OMEGA] = math.nan


def restart_block(
    t: float,
    om: FloatArray,
    tq: FloatArray,
    state: FloatArray,
    wheel: FloatArray,
    level: FloatArray,
) -> None:
    """Drop the block in progress: the sample at ``t`` (its forces in ``L_NEW``) starts the next."""
    clear_block(state, wheel, level)
    state[REF_T] = t
    for i in range(wheel.shape[0]):
        wheel[i, W_REF_OMEGA] = om[i]
        wheel[i, W_HELD_TORQUE] = tq[i]
    level[L_LAST, :] = level[L_NEW, :]


def fit_balance(
    x: FloatArray,
    y: float,
    state: FloatArray,
    theta: FloatArray,
    cov: FloatArray,
    par: FloatArray,
) -> None:
    """One step of the balance's recursive least squares (a Kalman filter with forgetting).

    ``theta = (kappa, c_0, c_1)`` and its covariance ``cov`` (3 x 3) are updated
    in place from the block's regressors ``x`` and its ``y = m f_x + k_d V|V| +
    sum n J dw/dt / r`` [N]; the residual noise is learned from the innovation's
    excess over the parameters' share.
    """
    lam = par[P_LAMBDA]
    c = cov / lam
    px = np.dot(c, x)
    innovation = y - np.dot(x, theta)
    share = np.dot(x, px)
    s = share + state[NOISE_VAR]
    for i in range(3):
        gain = px[i] / s
        theta[i] = theta[i] + gain * innovation
        for j in range(3):
            cov[i, j] = c[i, j] - gain * px[j]
    excess = max(innovation * innovation - share, 0.0)
    state[NOISE_VAR] = max(0.98 * state[NOISE_VAR] + 0.02 * excess, 1.0)
    state[BLOCKS] += 1.0


def add_to_bins(
    drive: FloatArray,
    inertia: FloatArray,
    load: FloatArray,
    slip: FloatArray,
    steady: FloatArray,
    state: FloatArray,
    weight: FloatArray,
    sums: FloatArray,
    moments: FloatArray,
    par: FloatArray,
) -> None:
    """Fade the bins and add each wheel's steady block to the bin of its slip.

    A bin keeps the forgotten sums of ``u = (T/(r W), J dw/dt / (r W), S)`` and
    of ``u u^T`` (``sums``, ``moments``) and its weight; braking, a moving slip
    or a load far from static keeps a block off the curve. It also keeps its
    stream's lag-1 products: each point after the bin's first pairs with the
    point that entered the bin before it (:data:`B_LAST`), and the bin sums
    ``u_k u_{k-1}^T`` (:data:`M_LAG`) and counts the pairs (:data:`B_PAIRS`),
    faded alike, from which :meth:`~terratrac.estimation.net_route.NetRoute.points`
    estimates the autocorrelation of the bins' points.
    """
    lam = par[P_LAMBDA]
    bins = weight.size
    for j in range(bins):
        weight[j] *= lam
        sums[j, B_PAIRS] *= lam
        for a in range(3):
            sums[j, a] *= lam
            for b in range(3):
                moments[j, a, b] *= lam
                moments[j, M_LAG + a, b] *= lam
    width = par[P_SLIP_BIN]
    u = np.empty(3)
    for i in range(slip.size):
        s = slip[i]
        if not (0.0 <= s <= 1.0 and steady[i] > 0.0):
            continue
        j = min(int(s / width), bins - 1)
        u[0] = drive[i] / load[i]
        u[1] = inertia[i] / load[i]
        u[2] = s
        if weight[j] <= 0.5 < weight[j] + 1.0:
            state[NEW_BIN] = 1.0
        if weight[j] > 0.0:  # the bin has a point before this one
            sums[j, B_PAIRS] += 1.0
            for a in range(3):
                for b in range(3):
                    moments[j, M_LAG + a, b] += u[a] * sums[j, B_LAST + b]
        weight[j] += 1.0
        for a in range(3):
            sums[j, a] += u[a]
            sums[j, B_LAST + a] = u[a]
            for b in range(3):
                moments[j, a, b] += u[a] * u[b]
        state[FRESH] += 1.0


def close_block(
    t: float,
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
) -> None:
    """Fold the finished block into the balance and the bins (module docstring)."""
    n = wheel.shape[0]
    k = state[SAMPLES]
    r = par[P_RADIUS]
    dt = t - state[REF_T]
    f_x = level[L_SUM, 0] / k
    v_abs_v = level[L_SUM, 1] / k
    cos_beta = level[L_SUM, 2] / k
    drive = np.empty(n)
    inertia = np.empty(n)
    load = np.empty(n)
    slip = np.empty(n)
    for i in range(n):
        drive[i] = wheel[i, W_SUM_TORQUE] / k / r
        inertia[i] = par[P_INERTIA] * (wheel[i, W_OMEGA] - wheel[i, W_REF_OMEGA]) / dt / r
        load[i] = level[L_SUM, 3 + i] / k * 1000.0
        slip[i] = level[L_SUM, 3 + n + i] / k
    term = np.empty(n)
    for i in range(n):
        term[i] = count[i] * load[i]
    total_load = pairwise_sum(term, n)
    mass = total_load / (GRAVITY_MPS2 * cos_beta) if par[P_LOADS_LOGGED] > 0.0 else par[P_MASS]
    x = np.empty(3)
    for i in range(n):
        term[i] = count[i] * drive[i]
    x[0] = pairwise_sum(term, n)
    x[1] = -total_load
    for i in range(n):
        term[i] = count[i] * load[i] * abs(slip[i])
    x[2] = -pairwise_sum(term, n)
    for i in range(n):
        term[i] = count[i] * inertia[i]
    y = mass * f_x + par[P_DRAG] * v_abs_v + pairwise_sum(term, n)
    fit_balance(x, y, state, theta, cov, par)
    steady = np.empty(n)
    for i in range(n):
        still = abs(slip[i] - wheel[i, W_LAST_SLIP]) <= par[P_STEADY_SLIP]
        near = abs(load[i] / par[P_STATIC_N] - 1.0) <= par[P_LOAD_BAND]
        steady[i] = 1.0 if still and near else 0.0
        wheel[i, W_LAST_SLIP] = slip[i]
    add_to_bins(drive, inertia, load, slip, steady, state, weight, sums, moments, par)


def refit_code(t: float, state: FloatArray, weight: FloatArray, par: FloatArray) -> int:
    """Return whether the peak's refit is due after the sample at ``t`` (:data:`NOT_DUE`, ...).

    Due at most every ``net.refit_s`` of log time, with new bin weight since the
    last refit, once a bin has filled or the new weight reaches ``net.refit_growth``
    of the bins' weight, and with ``net.min_blocks`` blocks and three bins.
    """
    if not (state[FRESH] > 0.0 and t - state[REFIT_T] >= par[P_REFIT_S]):
        return NOT_DUE
    filled = 0
    for j in range(weight.size):
        if weight[j] > 0.5:
            filled += 1
    if not (state[BLOCKS] >= par[P_MIN_BLOCKS] and filled >= 3):
        return NOT_DUE
    if state[NEW_BIN] > 0.0:
        return DUE
    if weight.size > PAIRWISE_BLOCK:
        return ASK
    grown = state[FRESH] >= par[P_REFIT_GROWTH] * pairwise_sum(weight, weight.size)
    return DUE if grown else NOT_DUE


def record_types(nb: ModuleType) -> tuple[object, ...]:
    """Return the numba types of the records both kernels take after their inputs."""
    f8 = nb.float64
    vec, mat = nb.Array(f8, 1, "C"), nb.Array(f8, 2, "C")
    vec_ro = nb.Array(f8, 1, "C", readonly=True)
    return (vec, vec, mat, mat, mat, vec, mat, nb.Array(f8, 3, "C"), vec_ro, vec_ro)


def _step_signature(nb: ModuleType) -> object:
    f8 = nb.float64
    return nb.int64(f8, f8, f8, f8, *(nb.Array(f8, 1, "C", readonly=True),) * 4, *record_types(nb))


def _run_signature(nb: ModuleType) -> object:
    f8, i8 = nb.float64, nb.int64
    vec_ro = nb.Array(f8, 1, "C", readonly=True)
    mat_ro = nb.Array(f8, 2, "C", readonly=True)
    return nb.UniTuple(i8, 2)(*(vec_ro,) * 4, *(mat_ro,) * 4, i8, *record_types(nb))


@kernel(_step_signature, lambda: HELPERS)
def net_step(
    t: float,
    v: float,
    accel_x: float,
    pitch_deg: float,
    om: FloatArray,
    tq: FloatArray,
    s_in: FloatArray,
    w_kn: FloatArray,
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
) -> int:
    """Fold one sample into the route's records and return :func:`refit_code` after it.

    A sample with a non-finite input, a speed below ``net.min_speed_mps`` or a
    load <= 0 ends the block in progress; a time gap longer than
    ``filter.gap_reset_s`` (and the first sample) starts a new one. A torque
    read at a sample drives the wheel until the next one (held), so it pairs
    with the forces between the two samples: their mean (the trapezoid).

    Parameters
    ----------
    t, v, accel_x, pitch_deg
        Sample time [s], body speed [m/s], forward specific force [m/s^2], pitch [deg].
    om, tq, s_in, w_kn
        Per logged wheel: speed [rad/s], torque [N m], measured slip [-] (NaN:
        eq. 1) and load [kN].
    state, theta, cov, wheel, level, weight, sums, moments
        The route's records (read and written; module constants).
    count, par
        The wheels' multiplicities in the balance and the settings record.

    Returns
    -------
    int
        :data:`NOT_DUE`, :data:`DUE` or :data:`ASK`.
    """
    n = om.size
    r = par[P_RADIUS]
    ok = math.isfinite(t) and math.isfinite(v) and math.isfinite(accel_x) and v >= par[P_MIN_SPEED]
    beta = math.radians(pitch_deg) if math.isfinite(pitch_deg) else 0.0
    level[L_NEW, 0] = accel_x
    level[L_NEW, 1] = v * abs(v)
    level[L_NEW, 2] = math.cos(beta)
    for i in range(n):
        s = s_in[i]
        if not math.isfinite(s):
            s = slip_ratio_scalar(v, om[i], r, STANDSTILL_MPS)
        level[L_NEW, 3 + i] = w_kn[i]
        level[L_NEW, 3 + n + i] = s
        ok = (
            ok
            and math.isfinite(om[i])
            and math.isfinite(tq[i])
            and math.isfinite(s)
            and math.isfinite(w_kn[i])
            and w_kn[i] > 0.0
        )
    gap = not (t - state[LAST_T] <= par[P_GAP])  # also the first sample (NaN)
    if math.isfinite(t):
        state[LAST_T] = t
    if not ok or gap or not math.isfinite(state[REF_T]):
        if ok:
            restart_block(t, om, tq, state, wheel, level)
        else:
            state[REF_T] = math.nan
            clear_block(state, wheel, level)
        return refit_code(t, state, weight, par)
    state[SAMPLES] += 1.0
    for i in range(n):
        wheel[i, W_SUM_TORQUE] += wheel[i, W_HELD_TORQUE]
        wheel[i, W_HELD_TORQUE] = tq[i]
        wheel[i, W_OMEGA] = om[i]
    for c in range(level.shape[1]):
        level[L_SUM, c] += 0.5 * (level[L_LAST, c] + level[L_NEW, c])
        level[L_LAST, c] = level[L_NEW, c]
    if t - state[REF_T] >= par[P_BLOCK] * (1.0 - 1e-9):
        close_block(t, state, theta, cov, wheel, level, weight, sums, moments, count, par)
        restart_block(t, om, tq, state, wheel, level)
    return refit_code(t, state, weight, par)


@kernel(_run_signature, lambda: HELPERS)
def net_run(
    t: FloatArray,
    v: FloatArray,
    accel_x: FloatArray,
    pitch_deg: FloatArray,
    om: FloatArray,
    tq: FloatArray,
    s_in: FloatArray,
    w_kn: FloatArray,
    start: int,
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
) -> tuple[int, int]:
    """Run :func:`net_step` over samples ``start, start + 1, ...`` until a refit is due.

    The per-wheel inputs have shape ``(samples, wheels)``; the other arguments
    are those of :func:`net_step`.

    Returns
    -------
    tuple of int
        ``(i, code)``: the sample after which :func:`refit_code` said
        :data:`DUE` or :data:`ASK`, and that code; ``(len(t), NOT_DUE)`` at the
        chunk's end.
    """
    for i in range(start, t.size):
        code = net_step(
            t[i], v[i], accel_x[i], pitch_deg[i], om[i], tq[i], s_in[i], w_kn[i],
            state, theta, cov, wheel, level, weight, sums, moments, count, par,
        )  # fmt: skip
        if code != NOT_DUE:
            return i, code
    return t.size, NOT_DUE


HELPERS: tuple[Callable[..., object], ...] = (
    slip_ratio_scalar,
    pairwise_sum,
    clear_block,
    restart_block,
    fit_balance,
    add_to_bins,
    close_block,
    refit_code,
    net_step,
)
"""The plain functions :func:`net_step` and :func:`net_run` call, registered with numba."""


class StepFunction(Protocol):
    """The type of :func:`net_step`, plain or compiled."""

    def __call__(  # noqa: D102
        self, t: float, v: float, accel_x: float, pitch_deg: float, *arrays: FloatArray
    ) -> int: ...


class RunFunction(Protocol):
    """The type of :func:`net_run`, plain or compiled."""

    def __call__(self, *args: FloatArray | int) -> tuple[int, int]: ...  # noqa: D102


def step_kernel() -> StepFunction:
    """Return :func:`net_step`, compiled on the first call (``NUMBA_DISABLE_JIT=1``: plain)."""
    return cast(StepFunction, compiled(net_step))


def run_kernel() -> RunFunction:
    """Return :func:`net_run`, compiled on the first call (``NUMBA_DISABLE_JIT=1``: plain)."""
    return cast(RunFunction, compiled(net_run))
