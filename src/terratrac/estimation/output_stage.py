"""What every route's compiled step shares: reason codes, mode bits, settings slots, the output.

Both routes to the soil (the sinkage route, :mod:`terratrac.estimation.sinkage_step`,
and the torque route, :mod:`terratrac.estimation.torque_step`) leave the same
things after a sample: the held ln RCI, its sigmas below and above the estimate,
the sample's own ln RCI and the load it was taken at. The output stage here
turns them into the estimate's columns: RCI and its interval, the mobility
number of eq. 2, the exact peak of eq. 5, the braking limit of the configured
traction form and the traction envelope of eq. 17. :func:`emit` is its scalar
face (the streaming steps call it compiled), :func:`emit_many` its vectorised
face over whole arrays (the batch). So every route reports the same columns by
construction, and the stream and the batch of one route take the same steps.

Every route's settings record starts with the same slots (the output stage's
and the gates both routes read, :data:`N_SHARED_SETTINGS`), packed by
:func:`terratrac.estimation.records.shared_settings`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import ModuleType

import numpy as np
from numpy.typing import NDArray

from terratrac.models.arrays import FloatArray, FloatOrArray
from terratrac.models.scalar import (
    locked_wheel_of,
    locked_wheel_parts_of,
    traction_peak_of,
    traction_peak_parts_of,
)

REASONS: tuple[str, ...] = (
    "ok",
    "warming_up",
    "gap_reset",
    "time_invalid",
    "time_not_increasing",
    "input_nonfinite",
    "standstill",
    "slip_out_of_range",
    "braking",
    "sinkage_below_noise",
    "load_invalid",
    "stuck_sensor",
    "outlier",
    "slip_below_noise",
    "slip_changing",
)
"""Why a sample was or was not used, by code (the ``reason`` output column); the last
two are the torque route's (:mod:`terratrac.estimation.torque_step`)."""

(
    OK,
    WARMING_UP,
    GAP_RESET,
    TIME_INVALID,
    TIME_NOT_INCREASING,
    INPUT_NONFINITE,
    STANDSTILL,
    SLIP_OUT_OF_RANGE,
    BRAKING,
    SINKAGE_BELOW_NOISE,
    LOAD_INVALID,
    STUCK_SENSOR,
    OUTLIER,
    SLIP_BELOW_NOISE,
    SLIP_CHANGING,
) = range(len(REASONS))

# -- what a sample carries (the ``mode`` argument) -------------------------------
SLIP_GIVEN = 1
"""Mode bit: the slip is measured (else eq. 1 from the body and wheel speeds)."""
LOAD_GIVEN = 2
"""Mode bit: the wheel load is measured (else the robot's static load)."""
SPEED_GIVEN = 4
"""Mode bit: the wheel speed is given (the torque route: its derivative gives the inertia
term J domega/dt; the sinkage route reads it only for eq. 1)."""

# -- the settings every route's record starts with ---------------------------------
(
    Z_CONF,  # standard normal quantile of the interval (the output stage's, from here ...)
    BN_PER_RCI,  # tire factor k of eq. 2 [m^2]: Bn = k RCI / W
    C1,  # Brixius coefficients of eq. 3-5
    C2,
    C3,
    C5,
    C6,
    PHYSICAL_BRAKING,  # 1: braking limit of the physical form (locked wheel); 0: paper's mirror
    SCALE_FORGETTING,  # (... to here) forgetting of the running innovation scale
    OUTLIER2,  # outlier_sigma^2
    WARMUP,
    MIN_SNR,
    CHANGE_RUN,
    GATE_SIGMA,
    GAP_RESET_S,
    STUCK_SAMPLES,
    SLIP_NOISE,  # [-]
    SPEED_NOISE,  # hypot(body, r * wheel) speed noise [m/s]
    RADIUS,  # rolling radius r [m]
    STANDSTILL_SPEED,  # [m/s]
    STATIC_LOAD,  # [kN]
    LEARN_NOISE,  # 1: the noise is learned from the readings' differences
    NOISE_FORGETTING,  # forgetting factor of the learned noise
    NOISE_PRIOR,  # pseudo-samples of the configured noise the learned noise starts from
) = range(24)
N_SHARED_SETTINGS = 24
"""Slots at the start of every route's settings record (each route's own follow):
the output stage reads its own from any route's record."""

# -- the output record: the float fields of Estimate, in order ------------------------
(
    O_TIME,
    O_SLIP,
    O_GAP,
    O_RCI_RAW,
    O_RCI,
    O_RCI_LO,
    O_RCI_HI,
    O_BN,
    O_BN_LO,
    O_BN_HI,
    O_MU,
    O_MU_LO,
    O_MU_HI,
    O_SP,
    O_SP_LO,
    O_SP_HI,
    O_MU_BRAKING,
    O_SP_BRAKING,
    O_TRACTION,
    O_TRACTION_LO,
    O_TRACTION_HI,
    O_MIN_TRACTION,
) = range(22)
N_OUTPUTS = 22


def emit(
    par: FloatArray,
    t: float,
    s: float,
    x: float,
    load: float,
    valid: bool,
    ln_rci: float,
    sigma: float,
    sigma_hi: float,
    out: FloatArray,
) -> None:
    """Write the estimate after a sample into ``out`` (:data:`N_OUTPUTS` floats, by ``O_*``).

    ``sigma`` is the standard deviation of ln RCI below the estimate, ``sigma_hi``
    above it (the sinkage route's are equal; the torque route's interval is wider
    above, where its amplitude saturates).

    The held ln RCI and its interval ``ln RCI +/- z sigma`` map through the
    monotone chain RCI -> Bn = k RCI / W (eq. 2) -> (mu_p, S_p) (eq. 5) to the
    other intervals; the braking limit is the locked wheel
    (:func:`~terratrac.models.scalar.locked_wheel_of`, physical form) or
    the mirror of the driving peak (paper form), and the traction envelope of
    eq. 17 is ``[mu_brake W, mu_p W]``. NaN while not valid.
    ``x`` is the sample's own ln RCI (eq. 9), ``load`` its wheel load [kN].
    """
    out[O_TIME] = t
    out[O_SLIP] = s
    out[O_RCI_RAW] = math.exp(x)
    if not valid:
        for k in range(O_RCI, N_OUTPUTS):
            out[k] = math.nan
        return
    theta = ln_rci
    half = par[Z_CONF] * sigma
    rci = math.exp(theta)
    rci_lo = math.exp(theta - half)
    rci_hi = math.exp(theta + par[Z_CONF] * sigma_hi)
    k = par[BN_PER_RCI] / load
    bn = rci * k
    bn_lo = rci_lo * k
    bn_hi = rci_hi * k
    c1, c2, c3, c5, c6 = par[C1], par[C2], par[C3], par[C5], par[C6]
    mu, sp = traction_peak_of(bn, c1, c2, c3, c5, c6)
    mu_lo, sp_lo = traction_peak_of(bn_lo, c1, c2, c3, c5, c6)
    mu_hi, sp_hi = traction_peak_of(bn_hi, c1, c2, c3, c5, c6)
    if par[PHYSICAL_BRAKING] > 0.0:
        mu_b, sp_b = locked_wheel_of(bn, c1, c2, c3, c5, c6)
    else:
        mu_b, sp_b = -mu, -sp
    out[O_RCI] = rci
    out[O_RCI_LO] = rci_lo
    out[O_RCI_HI] = rci_hi
    out[O_BN] = bn
    out[O_BN_LO] = bn_lo
    out[O_BN_HI] = bn_hi
    out[O_MU] = mu
    out[O_MU_LO] = mu_lo
    out[O_MU_HI] = mu_hi
    out[O_SP] = sp
    out[O_SP_LO] = sp_lo
    out[O_SP_HI] = sp_hi
    out[O_MU_BRAKING] = mu_b
    out[O_SP_BRAKING] = sp_b
    out[O_TRACTION] = mu * load
    out[O_TRACTION_LO] = mu_lo * load
    out[O_TRACTION_HI] = mu_hi * load
    out[O_MIN_TRACTION] = mu_b * load


EMIT_BLOCK = 16384
"""Samples per block of :func:`emit_many`: its temporaries stay in the L2 cache."""

PeakFunction = Callable[[FloatArray], tuple[FloatOrArray, FloatOrArray]]
"""The vectorised face of the traction peak (eq. 5): Bn -> (mu_p, S_p), as
:meth:`terratrac.models.protocols.BrixiusTraction.peak`; and of the braking
limit: Bn -> (mu_brake, S_brake), as
:meth:`terratrac.models.protocols.BrixiusTraction.braking` in the physical form."""


def emit_many(
    par: FloatArray,
    peak: PeakFunction,
    braking: PeakFunction,
    out: FloatArray,
    valid: NDArray[np.bool_],
) -> None:
    """Write the estimates of a chunk over whole arrays: :func:`emit`, vectorised.

    The output stage is not a recursion: each sample's estimate depends only on
    what a route's batch loop (:func:`terratrac.estimation.route_step.run`) left
    for it in ``out`` (shape ``(22, n)``), so it is
    computed block by block with NumPy's ufuncs and the traction model's
    vectorised face ``peak`` (eq. 5), one call for the estimate and both interval
    bounds (rows side by side in the output record), in the
    operation order of :func:`emit`: RCI and its interval
    ``exp(ln RCI +/- z sigma)``, Bn = k RCI / W (eq. 2), the peak at the
    estimate and at both interval bounds, the braking limit (``braking``, the
    locked wheel, with :data:`PHYSICAL_BRAKING`; else the mirror of the peak,
    which is the paper form's limit) and the envelope ``[mu_brake W, mu_p W]``
    of eq. 17; NaN from the RCI on where not ``valid``.

    NumPy's SIMD ``exp``, ``expm1`` and ``log`` differ from the :mod:`math`
    module's (which the streaming :func:`emit` uses) by at most one unit in the
    last place, so the two faces agree to rounding, not bit for bit; the
    recursion's outputs (time, slip, the flags and the held ln RCI) are the same
    floats. ``tests/estimation_helpers.py`` states the tolerance.
    """
    n = valid.size
    if n == 0:
        return
    z_conf = par[Z_CONF]
    bn_per_rci = par[BN_PER_RCI]
    physical = par[PHYSICAL_BRAKING] > 0.0
    m = min(n, EMIT_BLOCK)
    load_buf = np.empty(m)
    k_buf = np.empty(m)
    # rows side by side in the output record: estimate, lower and upper bound
    rci = slice(O_RCI, O_RCI_HI + 1)
    bn = slice(O_BN, O_BN_HI + 1)
    mu = slice(O_MU, O_MU_HI + 1)
    sp = slice(O_SP, O_SP_HI + 1)
    traction = slice(O_TRACTION, O_TRACTION_HI + 1)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for start in range(0, n, m):
            stop = min(start + m, n)
            block = out[:, start:stop]
            load = load_buf[: stop - start]
            k = k_buf[: stop - start]
            np.exp(block[O_RCI_RAW], out=block[O_RCI_RAW])
            np.copyto(load, block[O_BN])
            theta = block[O_RCI]
            half = block[O_RCI_LO]
            np.multiply(half, z_conf, out=half)  # z sigma below the estimate
            np.multiply(block[O_MU], z_conf, out=block[O_MU])  # and above it
            np.add(theta, block[O_MU], out=block[O_RCI_HI])
            np.subtract(theta, half, out=block[O_RCI_LO])
            np.exp(block[rci], out=block[rci])
            np.divide(bn_per_rci, load, out=k)  # eq. 2: Bn = k RCI / W
            np.multiply(block[rci], k, out=block[bn])
            block[mu], block[sp] = peak(block[bn])  # eq. 5
            np.multiply(block[mu], load, out=block[traction])  # eq. 17
            if physical:  # the locked wheel
                block[O_MU_BRAKING], block[O_SP_BRAKING] = braking(block[O_BN])
            else:  # the paper's mirror of the driving peak
                np.negative(block[O_MU], out=block[O_MU_BRAKING])
                np.negative(block[O_SP], out=block[O_SP_BRAKING])
            np.multiply(block[O_MU_BRAKING], load, out=block[O_MIN_TRACTION])
            ok = valid[start:stop]
            if not ok.all():
                block[O_RCI:, ~ok] = math.nan


def step_signature(nb: ModuleType) -> object:
    """Return the one numba signature of every route's streaming step.

    ``(route, t, signal, v, om, s, w, mode, state, par, out) -> (code, valid, used,
    mismatch)``.
    """
    f8, i8, b1 = nb.float64, nb.int64, nb.boolean
    vec = nb.Array(f8, 1, "C")
    return nb.Tuple((i8, b1, b1, b1))(i8, f8, f8, f8, f8, f8, f8, i8, vec, vec, vec)


def run_signature(nb: ModuleType) -> object:
    """Return the one numba signature of every route's batch loop.

    Read-only inputs accept writable arrays too.
    """
    f8, i8, b1 = nb.float64, nb.int64, nb.boolean
    vec = nb.Array(f8, 1, "C")
    vec_ro = nb.Array(f8, 1, "C", readonly=True)
    return nb.void(
        i8,
        *(vec_ro,) * 6,
        i8,
        vec,
        vec,
        nb.Array(f8, 2, "A"),
        nb.Array(b1, 1, "C"),
        nb.Array(b1, 1, "C"),
        nb.Array(nb.int8, 1, "C"),
        nb.Array(b1, 1, "C"),
    )


StepFunction = Callable[
    [int, float, float, float, float, float, float, int, FloatArray, FloatArray, FloatArray],
    tuple[int, bool, bool, bool],
]
"""The streaming step of a route, compiled (:func:`step_signature`)."""
RunFunction = Callable[
    [
        int,
        FloatArray,
        FloatArray,
        FloatArray,
        FloatArray,
        FloatArray,
        FloatArray,
        int,
        FloatArray,
        FloatArray,
        FloatArray,
        NDArray[np.bool_],
        NDArray[np.bool_],
        NDArray[np.int8],
        NDArray[np.bool_],
    ],
    None,
]
"""The batch loop of a route, compiled (:func:`run_signature`)."""


HELPERS: tuple[Callable[..., object], ...] = (
    traction_peak_of,
    traction_peak_parts_of,
    locked_wheel_of,
    locked_wheel_parts_of,
    emit,
)
"""The plain functions the output stage's scalar face calls (registered with numba)."""
