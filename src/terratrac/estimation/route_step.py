"""Either single-wheel route's compiled step and batch loop, written once for both routes.

A route to the soil (the sinkage route, :func:`terratrac.estimation.sinkage_step.advance`,
or the torque route, :func:`terratrac.estimation.torque_step.advance_torque`) folds one
sample into its own state record and leaves, after it, a held ln RCI with its sigmas.
This module turns that into the estimator's two faces, for whichever route a
``route`` code names (:data:`SINKAGE` or :data:`TORQUE`):

* :func:`step` (streaming): one sample, then the output stage's scalar face
  (:func:`~terratrac.estimation.output_stage.emit`) writes the estimate after it;
* :func:`run` (batch): the recursion alone over a chunk of samples, leaving in
  each sample's column what the output stage's vectorised face
  (:func:`~terratrac.estimation.output_stage.emit_many`) then reads over whole
  arrays.

:func:`held` is what both faces, and the four-wheel fusion
(:mod:`terratrac.estimation.fusion_step`), read of a route after a sample. The
route code is the same for every sample of a call, so the branch on it costs
nothing measurable against the recursion. :func:`step_kernel` and
:func:`run_kernel` compile the two faces with numba on first use
(:func:`terratrac.jit.compiled`: cached on disk, in memory where no cache
directory is writable).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import cast

import numpy as np
from numpy.typing import NDArray

from terratrac.estimation import output_stage, sinkage_step, torque_step
from terratrac.estimation.output_stage import (
    O_BN,
    O_GAP,
    O_MU,
    O_RCI,
    O_RCI_HI,
    O_RCI_LO,
    O_RCI_RAW,
    O_SLIP,
    O_TIME,
    RunFunction,
    StepFunction,
    emit,
    run_signature,
    step_signature,
)
from terratrac.jit import compiled, kernel
from terratrac.models.arrays import FloatArray

SINKAGE = 0
"""Route code: the sinkage route (:mod:`terratrac.estimation.sinkage_step`)."""
TORQUE = 1
"""Route code: the torque route (:mod:`terratrac.estimation.torque_step`)."""


def advance(
    route: int,
    t: float,
    signal: float,
    v: float,
    om: float,
    s_in: float,
    w_in: float,
    mode: int,
    state: FloatArray,
    par: FloatArray,
) -> tuple[int, bool, bool, bool, float, float, float]:
    """Fold one sample into the state of the route ``route`` (its own reading ``signal``).

    ``signal`` is the sinkage [m] (:data:`SINKAGE`) or the wheel torque [N m]
    (:data:`TORQUE`); the other arguments and the returned ``(reason code, valid,
    used, mismatch, slip, x, load)`` are those of
    :func:`terratrac.estimation.sinkage_step.advance`.
    """
    if route == SINKAGE:
        return sinkage_step.advance(t, signal, v, om, s_in, w_in, mode, state, par)
    return torque_step.advance_torque(t, signal, v, om, s_in, w_in, mode, state, par)


def held(route: int, state: FloatArray) -> tuple[float, float, float, float, float]:
    """Return what the route ``route`` holds after a sample, from its state record.

    Returns
    -------
    tuple
        ``(ln RCI, sigma below, sigma above, statistical sigma, slip-band gap)``:
        the held estimate of ln RCI [ln kPa], the sigmas of ln RCI below and above
        it (the output's, with the model's discrepancy terms), the sigma's
        statistical part alone (what fusing wheels weighs by) and the gap of the
        sinkage route's slip bands [ln kPa] (NaN: the torque route has none).
    """
    if route == SINKAGE:
        sigma = state[sinkage_step.OUT_SIGMA]
        return (
            state[sinkage_step.HOLD_LN_RCI],
            sigma,
            sigma,
            state[sinkage_step.HOLD_SIGMA],
            state[sinkage_step.GAP],
        )
    return (
        state[torque_step.HOLD_LN_RCI],
        state[torque_step.OUT_SIGMA_T],
        state[torque_step.OUT_SIGMA_HI],
        state[torque_step.HOLD_SIGMA],
        math.nan,
    )


@kernel(step_signature, lambda: HELPERS)
def step(
    route: int,
    t: float,
    signal: float,
    v: float,
    om: float,
    s_in: float,
    w_in: float,
    mode: int,
    state: FloatArray,
    par: FloatArray,
    out: FloatArray,
) -> tuple[int, bool, bool, bool]:
    """Fold in one sample and write the estimate after it: a route's whole recursion.

    Parameters
    ----------
    route
        :data:`SINKAGE` or :data:`TORQUE`.
    t
        Sample time [s].
    signal
        The route's own reading: sinkage [m] or wheel torque [N m].
    v, om
        Body speed [m/s] and wheel angular speed [rad/s] (NaN: not given).
    s_in
        Measured slip [-] (read when ``mode`` has
        :data:`~terratrac.estimation.output_stage.SLIP_GIVEN`).
    w_in
        Wheel load [kN] (read when ``mode`` has
        :data:`~terratrac.estimation.output_stage.LOAD_GIVEN`).
    mode
        The mode bits of :mod:`terratrac.estimation.output_stage`.
    state
        The route's state record (read and written).
    par
        The route's settings record.
    out
        Output buffer of :data:`~terratrac.estimation.output_stage.N_OUTPUTS` floats
        (indexed by the ``O_*`` constants).

    Returns
    -------
    tuple
        ``(reason code, valid, used, model mismatch)``.
    """
    code, valid, used, mismatch, s, x, load = advance(
        route, t, signal, v, om, s_in, w_in, mode, state, par
    )
    ln_rci, below, above, _, gap = held(route, state)
    emit(par, t, s, x, load, valid, ln_rci, below, above, out)
    out[O_GAP] = gap
    return code, valid, used, mismatch


@kernel(run_signature, lambda: HELPERS)
def run(
    route: int,
    t: FloatArray,
    signal: FloatArray,
    v: FloatArray,
    om: FloatArray,
    s: FloatArray,
    w: FloatArray,
    mode: int,
    state: FloatArray,
    par: FloatArray,
    out: FloatArray,
    valid: NDArray[np.bool_],
    used: NDArray[np.bool_],
    code: NDArray[np.int8],
    mismatch: NDArray[np.bool_],
) -> None:
    """Run :func:`advance` over a chunk of samples, leaving what the output stage needs in ``out``.

    ``t`` and ``signal`` have one value per sample; ``v``, ``om``, ``s`` and ``w``
    one per sample or a single value for all (a column that is not given).
    ``out`` has shape ``(22, len(t))`` (22 rows of estimates, any strides: a
    block of columns of a larger table); ``valid``, ``used``, ``code`` and
    ``mismatch`` receive the flags and the reason codes. ``out`` receives, per
    sample, what the output stage reads: the time, the slip and the slip-band gap
    in their own rows, and in rows that
    :func:`~terratrac.estimation.output_stage.emit_many` then overwrites with the
    estimates, the sample's own ln RCI in ``rci_raw_kpa``'s, the wheel load [kN]
    in ``mobility_number``'s and :func:`held`'s ln RCI and sigmas (below, above
    and the statistical part) in ``rci_kpa``'s, ``rci_kpa_lo``'s, ``mu_peak``'s
    and ``rci_kpa_hi``'s. Only the recursion runs here, sample by sample; the
    output stage is not a recursion and runs over whole arrays.
    """
    n = t.size
    dv = 1 if v.size == n else 0
    dom = 1 if om.size == n else 0
    ds = 1 if s.size == n else 0
    dw = 1 if w.size == n else 0
    if route == SINKAGE:
        for i in range(n):
            done = sinkage_step.advance(
                t[i], signal[i], v[i * dv], om[i * dom], s[i * ds], w[i * dw], mode, state, par
            )
            keep(out, valid, used, code, mismatch, i, t[i], done, held(SINKAGE, state))
    else:
        for i in range(n):
            done = torque_step.advance_torque(
                t[i], signal[i], v[i * dv], om[i * dom], s[i * ds], w[i * dw], mode, state, par
            )
            keep(out, valid, used, code, mismatch, i, t[i], done, held(TORQUE, state))


def keep(
    out: FloatArray,
    valid: NDArray[np.bool_],
    used: NDArray[np.bool_],
    code: NDArray[np.int8],
    mismatch: NDArray[np.bool_],
    i: int,
    t: float,
    done: tuple[int, bool, bool, bool, float, float, float],
    kept: tuple[float, float, float, float, float],
) -> None:
    """Leave sample ``i`` of a batch, at time ``t``, in the flags and in column ``i`` of ``out``.

    ``done`` is what :func:`advance` returned for it, ``kept`` what :func:`held` read
    after it; the rows are those :func:`run` describes.
    """
    c, ok, u, mm, s_i, x_i, load = done
    ln_rci, below, above, stat, gap = kept
    code[i] = c
    valid[i] = ok
    used[i] = u
    mismatch[i] = mm
    out[O_GAP, i] = gap
    out[O_TIME, i] = t
    out[O_SLIP, i] = s_i
    out[O_RCI_RAW, i] = x_i
    out[O_BN, i] = load
    out[O_RCI, i] = ln_rci
    out[O_RCI_LO, i] = below
    out[O_MU, i] = above
    out[O_RCI_HI, i] = stat


HELPERS: tuple[Callable[..., object], ...] = (
    *output_stage.HELPERS,
    *sinkage_step.HELPERS,
    *torque_step.HELPERS,
    advance,
    held,
    keep,
)
"""The plain functions :func:`step` and :func:`run` call, registered with numba as jitable."""


def step_kernel() -> StepFunction:
    """Return :func:`step`, compiled on the first call (what the streaming object calls).

    numba is imported here, not at module import, and each of :func:`step` and
    :func:`run` is compiled only when first needed (a batch-only process never
    loads the streaming kernel, and the reverse). With ``NUMBA_DISABLE_JIT=1``
    in the environment they run as plain Python (the same results, for
    debugging; about a hundred times slower).
    """
    return cast(StepFunction, compiled(step))


def run_kernel() -> RunFunction:
    """Return :func:`run`, compiled on the first call (the batch loop); see :func:`step_kernel`."""
    return cast(RunFunction, compiled(run))
