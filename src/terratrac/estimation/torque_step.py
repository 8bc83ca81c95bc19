"""The torque route's one step: wheel torque and slip in, the soil's ln RCI out.

The recursion of :class:`~terratrac.estimation.torque.TorqueEstimator`, written
once and compiled with numba like the sinkage route's
(:mod:`terratrac.estimation.sinkage_step`), over one flat state record. Its output
half is the sinkage route's: the step leaves the held ln RCI, its sigma, the
sample's own ln RCI and its load in the same output record, and
:func:`terratrac.estimation.output_stage.emit` (streaming) or
:func:`~terratrac.estimation.output_stage.emit_many` (batch) turn them into RCI, Bn
(eq. 2), the peak (eq. 5) and the envelope (eq. 17), so both routes report the
same columns by construction.

One step:

1. checks the time (finite, increasing; a gap longer than ``gap_reset_s``
   restarts the filter);
2. gets the slip (measured, or eq. 1 from the speeds) and its noise (learned
   from the differences of ``r omega - V``,
   :func:`~terratrac.estimation.gates.learned_slip_noise`) and the torque noise
   (learned from the torque's differences, :func:`~terratrac.estimation.gates.learned_variance`);
3. gates the sample: non-finite input, standstill (and, with the slip from the
   speeds, a speed below ``torque.min_speed_mps``), slip out of range, braking (a
   torque that is not positive, or a slip below ``-gate_sigma`` of its noise), an
   invalid load, a stuck sensor;
4. adds a good sample to the block being averaged (its torque, load, each
   sample's unbiased ``e^(-C3 S)`` and its variance); a fault ends the block;
5. when the block spans ``torque.block_s``, fits it (:func:`fold_block`): the
   gross traction ratio ``y = (T - J domega/dt) / (r W) - C4`` (eq. 16 and 3, the
   wheel's mean acceleration from its speed across the block) against the
   regressor ``g(S)`` scaled to the static load, ``y = A rho g(S)``; a block whose
   slip noise swamps g (``slip_below_noise``) or whose slip moved
   (``slip_changing``) only waits; the others enter a scalar Kalman filter of A on
   a random walk (:func:`fold_torque`) with the outlier test and change detection;
6. maps A to ln RCI at the static load (eq. 3 inverted, capped at ``bn_max``,
   eq. 2): the interval of A, widened by ``torque.amplitude_discrepancy``, maps
   through the same monotone inversion to sigmas below and above the estimate
   (:func:`amplitude_interval`). The estimate is held while A's signal-to-noise
   ratio is below ``min_snr``.

``model_mismatch`` is raised when the innovation scale (the mean normalised
squared innovation, 1 when the residuals are the noise the step expects) exceeds
``torque.mismatch_scale``, or when the amplitude lies beyond C1 by more than its
interval: the points do not lie on the gross-traction curve of eq. 3.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from terratrac.estimation import gates
from terratrac.estimation.output_stage import (
    BN_PER_RCI,
    C1,
    C2,
    C3,
    CHANGE_RUN,
    LEARN_NOISE,
    MIN_SNR,
    N_SHARED_SETTINGS,
    OK,
    OUTLIER,
    OUTLIER2,
    RADIUS,
    SCALE_FORGETTING,
    SLIP_BELOW_NOISE,
    SLIP_CHANGING,
    SLIP_GIVEN,
    SPEED_GIVEN,
    STANDSTILL,
    STATIC_LOAD,
    WARMUP,
    Z_CONF,
)
from terratrac.estimation.sinkage_step import SCALE_PRIOR
from terratrac.models.arrays import FloatArray

# -- the state record ----------------------------------------------------------------
# the shared slots first (gates: T_LAST; STUCK_LAST and STUCK_RUN watch the torque, the
# wheel speed and the body speed or the measured slip), then the route's own
(
    THETA,  # the amplitude A of eq. 3
    INFO,  # its information (bias-compensated: sum of w g2_hat, discounted by the walk)
    INFO_RAW,  # the same with w g_hat^2: INFO_RAW / INFO^2 is the sandwich variance of A
    _U1,
    _U2,
    _U3,
    _U4,
    _U5,
    SCALE_SUM,  # forgotten sum and count of accepted normalised squared innovations
    SCALE_COUNT,
    ACCEPTED,
    REJECTS,
    HOLD_LN_RCI,
    HOLD_SIGMA,
    OM_PREV,  # previous wheel speed [rad/s] and its time [s]
    OM_T,
    NT_SUM,  # learned torque noise: sum, count, variance, previous reading
    NT_CNT,
    NT_VAR,
    NT_PREV,
    NS_SUM,  # learned slip (or r omega - V) noise: sum, count, variance, previous reading
    NS_CNT,
    NS_VAR,
    NS_PREV,
    _U6,
    _U7,
    _U8,
    _U9,
    AMP_SD,  # sandwich standard deviation of A
    B_N,  # samples in the block being averaged
    B_T0,  # time [s] and wheel speed [rad/s] of the sample before the block (its reference)
    B_OM0,
    B_TORQUE,  # sums over the block: torque [N m], e^(-C3 S) (unbiased) and its variance,
    B_V,  # slip, load [kN], torque variance [N^2 m^2] and slip variance
    B_OM,
    B_S,
    B_LOAD,
    B_VAR_T,
    B_VAR_S,
    T_FOLD,  # time of the last fold [s] (the random walk's dt)
    OUT_SIGMA_T,  # the output's sigma of ln RCI, with the amplitude discrepancy
    OUT_SIGMA_HI,  # the same above the estimate (wider: the amplitude saturates)
    AMP_MAX,  # the largest amplitude eq. 3 allows: C1 (1 - exp(-C2 Bn_max))
    B_SPREV,  # the mean slip of the previous block (the steady-slip test)
) = range(gates.N_SHARED_STATE, 51)
N_STATE = 51

# -- the settings record: the shared slots (output_stage), then the torque route's own -----
(
    WALK,  # relative random walk of A [1/sqrt(s)]
    WHEEL_SPEED_NOISE,  # [rad/s]
    INERTIA,  # J [kg m^2]
    TORQUE_NOISE,  # [N m]
    C4,  # the constant of eq. 3 (rolling resistance): GT/W = A g(S) + C4
    BN_MAX,
    MISMATCH_SCALE,
    SLIP_SNR,  # k: a sample is used where the slip noise in g(S) is at most 1/k of g
    BLOCK_S,  # [s] the samples are averaged over blocks this long before they are fitted
    AMP_DISCREPANCY,  # relative sd of the gross-traction amplitude the model cannot tell
    STEADY_SLIP,  # a block's slip within this fraction of the last block's is steady
    MIN_SPEED,  # [m/s] below this the speeds' slip is not used (the contact's relaxation)
) = range(N_SHARED_SETTINGS, N_SHARED_SETTINGS + 12)
N_SETTINGS = N_SHARED_SETTINGS + 12

AMPLITUDE_GUESS = 0.5
"""The amplitude A used in the weights before the first estimate (mid-range of eq. 3)."""


def new_state() -> FloatArray:
    """Return the state record of a fresh torque route (empty filter, no input history)."""
    state = np.full(N_STATE, math.nan)
    gates.start_shared(state)
    state[B_N] = 0.0
    state[T_FOLD] = math.nan
    state[AMP_MAX] = math.nan  # set by the first fold (from the settings)
    state[B_SPREV] = math.nan
    for k in (NT_SUM, NS_SUM):
        state[k] = state[k + 1] = 0.0
    reset_filter(state)
    return state


def reset_filter(state: FloatArray) -> None:
    """Forget the terrain: empty information, prior innovation scale, no held output."""
    state[THETA] = math.nan
    for k in (INFO, INFO_RAW, ACCEPTED, REJECTS):
        state[k] = 0.0
    state[SCALE_SUM] = SCALE_PRIOR
    state[SCALE_COUNT] = SCALE_PRIOR
    state[HOLD_LN_RCI] = math.nan
    state[HOLD_SIGMA] = math.nan
    state[OUT_SIGMA_T] = math.nan
    state[OUT_SIGMA_HI] = math.nan
    state[AMP_SD] = math.nan
    state[B_N] = 0.0
    state[B_T0] = math.nan
    state[B_SPREV] = math.nan


def load_factor(par: FloatArray, amp_static: float, load: float) -> float:
    """Return ``A(W) / A(W_0)`` at the soil of the static-load amplitude ``amp_static``.

    Eq. 2 and 3: ``A(W) = C1 (1 - exp(-C2 Bn_0 W_0 / W))``; a heavier wheel has a
    smaller Bn and amplitude. An amplitude at or above C1 is saturated (Bn_max);
    one that is not positive is taken at :data:`AMPLITUDE_GUESS`.
    """
    c1 = par[C1]
    c2 = par[C2]
    if amp_static >= c1:  # saturated: the amplitude does not move with the load
        bn0 = par[BN_MAX]
    else:
        amp = amp_static if amp_static > 0.0 else AMPLITUDE_GUESS
        bn0 = min(-math.log1p(-amp / c1) / c2, par[BN_MAX])
    return -math.expm1(-c2 * bn0 * par[STATIC_LOAD] / load) / -math.expm1(-c2 * bn0)


def ln_rci_of_amplitude(par: FloatArray, amp: float, load: float) -> float:
    """Ln RCI of an amplitude A at the load W [kN]: eq. 3 inverted, capped at ``bn_max``, eq. 2."""
    c1 = par[C1]
    bn = par[BN_MAX] if amp >= c1 else -math.log1p(-amp / c1) / par[C2]
    bn = min(bn, par[BN_MAX])
    if not bn > 0.0:
        return math.nan
    return math.log(bn * load / par[BN_PER_RCI])


def amplitude_interval(par: FloatArray, amp: float, sd: float) -> tuple[float, float, float]:
    """Return ln RCI of an amplitude and its sigmas below and above (eq. 3 inverted).

    The interval ``amp +/- z sd`` maps through the monotone inversion (capped at
    ``bn_max``) to an interval of ln RCI that is wider above than below (the
    amplitude saturates on firm soil): ``(ln RCI(amp), (ln RCI(amp) - lo) / z,
    (hi - ln RCI(amp)) / z)``, so that the reported interval is the amplitude's.
    """
    z = par[Z_CONF]
    load0 = par[STATIC_LOAD]
    mid = ln_rci_of_amplitude(par, amp, load0)
    lo = ln_rci_of_amplitude(par, amp - z * sd, load0)
    hi = ln_rci_of_amplitude(par, amp + z * sd, load0)
    return mid, (mid - lo) / z, (hi - mid) / z


def fold_torque(
    state: FloatArray,
    par: FloatArray,
    y: float,
    g: float,
    g2: float,
    var_e: float,
    dt: float,
) -> bool:
    """Fold one sample of ``y - C4 = A g`` into the filter; return True when it was accepted.

    A scalar Kalman filter of A on a random walk: between samples the variance
    of A grows by ``(walk A)^2 dt`` (``torque.walk_per_sqrt_s``: how fast the
    soil may change), which discounts the information by ``1 / (1 + q I)``, a
    forgetting factor that forgets little when little is known; then the sample
    adds ``g2 / var_e`` to the information with the bias-compensated regressor
    (``g``, ``g2``: unbiased g(S) and g(S)^2 of the slip reading; ``var_e`` the
    variance of its residual from the torque, inertia and slip noise, 0 for a
    sample that only waits). So a cruise on firm soil, whose slip is within its
    noise and says little, does not wipe out what an acceleration said. The
    variance of A is the sandwich ``scale INFO_RAW / INFO^2`` (``INFO_RAW`` sums
    the uncompensated ``g^2``), with the running innovation scale. The innovation
    against the current A, normalised by its variance, is tested against
    ``outlier_sigma^2`` times the scale once the filter has warmed up;
    ``change_samples`` rejections in a row restart it.
    """
    lam_s = par[SCALE_FORGETTING]
    if math.isnan(state[AMP_MAX]):
        state[AMP_MAX] = -par[C1] * math.expm1(-par[C2] * par[BN_MAX])
    theta = state[THETA]
    info = state[INFO]
    raw = state[INFO_RAW]
    if info > 0.0 and theta > 0.0 and dt > 0.0:
        walk = par[WALK] * theta
        f = 1.0 / (1.0 + walk * walk * dt * info)
        info *= f
        raw *= f
    scale = state[SCALE_SUM] / state[SCALE_COUNT]
    accept = var_e > 0.0
    tested = False
    q = 0.0
    if accept and state[ACCEPTED] >= par[WARMUP] and theta > 0.0 and info > 0.0:
        e = y - theta * g
        q = e * e / (var_e + g * g * scale * raw / (info * info))
        tested = True
        accept = q <= par[OUTLIER2] * scale
        if accept:
            state[REJECTS] = 0.0
        else:
            state[REJECTS] += 1.0
            if state[REJECTS] >= par[CHANGE_RUN]:  # the terrain changed: start afresh
                reset_filter(state)
                theta = math.nan
                info = raw = 0.0
                accept = True
                tested = False
    if tested and accept:
        state[SCALE_SUM] = lam_s * state[SCALE_SUM] + q
        state[SCALE_COUNT] = lam_s * state[SCALE_COUNT] + 1.0
    else:
        state[SCALE_SUM] = lam_s * state[SCALE_SUM]
        state[SCALE_COUNT] = lam_s * state[SCALE_COUNT]
    if accept:
        d = g2 / var_e
        new_info = info + d
        if new_info > 0.0:
            prior = info * theta if info > 0.0 else 0.0
            theta = (prior + g * y / var_e) / new_info
            info = new_info
            raw += g * g / var_e
        state[ACCEPTED] += 1.0
    state[THETA] = theta
    state[INFO] = info
    state[INFO_RAW] = raw
    scale = state[SCALE_SUM] / state[SCALE_COUNT]
    sd = math.sqrt(scale * raw) / info if info > 0.0 else math.nan
    state[AMP_SD] = sd
    if theta > 0.0 and theta >= par[MIN_SNR] * sd:
        # A cannot exceed C1 (the saturated amplitude, at Bn_max): an estimate beyond it
        # is projected onto the bound, keeping its spread, so that the interval reaches
        # down to what the data allow instead of collapsing at the cap
        amp = min(theta, state[AMP_MAX])
        # with the discrepancy of the gross-traction curve itself (a few per cent of A
        # that no number of samples removes), mapped through the same inversion; the
        # statistical sigma alone (for fusing wheels) at the same centre
        disc = par[AMP_DISCREPANCY] * amp
        mid, below, above = amplitude_interval(par, amp, math.sqrt(sd * sd + disc * disc))
        _, stat, _ = amplitude_interval(par, amp, sd)
        state[HOLD_LN_RCI] = mid
        state[OUT_SIGMA_T] = below
        state[OUT_SIGMA_HI] = above
        state[HOLD_SIGMA] = min(stat, below)
    return accept


def advance_torque(
    t: float,
    torque: float,
    v: float,
    om: float,
    s_in: float,
    w_in: float,
    mode: int,
    state: FloatArray,
    par: FloatArray,
) -> tuple[int, bool, bool, bool, float, float, float]:
    """Fold in one sample (steps 1-5 of the module docstring).

    Returns
    -------
    tuple
        ``(reason code, valid, used, mismatch, slip, x, load)`` as
        :func:`terratrac.estimation.sinkage_step.advance`: ``x`` is the sample's own
        ln RCI (its y alone against the current offset), NaN where it has none.
    """
    code, reset = gates.check_time(state, par, t)
    if reset:
        reset_filter(state)
    s, sig_s, denom, reading, readable = gates.slip_reading(par, mode, v, om, s_in)
    finite = readable and math.isfinite(torque)
    stuck = gates.stuck_sensor(state, par, torque, om, v if not mode & SLIP_GIVEN else s)
    var_t = par[TORQUE_NOISE] * par[TORQUE_NOISE]
    if par[LEARN_NOISE] > 0.0 and code == OK:
        sig_s = gates.learned_slip_noise(state, par, mode, NS_SUM, NS_PREV, reading, denom)
        var_t = gates.learned_variance(state, par, NT_SUM, NT_PREV, torque, var_t)
    load, load_ok = gates.wheel_load(par, mode, w_in)
    # too slow: the contact lags the speeds by sigma / V
    own = STANDSTILL if not mode & SLIP_GIVEN and denom < par[MIN_SPEED] else OK
    code = gates.gate(par, code, finite, s, sig_s, denom, torque <= 0.0, own, load_ok, stuck)
    x = math.nan
    folded = False
    if code != OK or (mode & SPEED_GIVEN and not math.isfinite(om)):
        state[B_N] = 0.0  # a fault ends the block; the next good sample starts one
        state[B_T0] = math.nan
    elif math.isnan(state[B_T0]) and mode & SPEED_GIVEN:
        # the first good sample is the block's reference: its wheel speed starts the
        # difference whose mean over the block is the wheel's acceleration
        state[B_T0] = t
        state[B_OM0] = om
    else:
        if math.isnan(state[B_T0]):  # no wheel speed: no reference needed
            state[B_T0] = t
        state[B_N] += 1.0
        state[B_TORQUE] = (state[B_TORQUE] if state[B_N] > 1.0 else 0.0) + torque
        # e^(-C3 S) per sample, unbiased under the slip noise (E e^(-cX) = e^(-cS + c^2 s^2/2)),
        # and its variance: averaged over the block they give g of the block, whatever the
        # slip did inside it (g is concave: g of the mean slip would not be the mean g)
        c3 = par[C3]
        cs = c3 * sig_s
        e1 = math.exp(-c3 * s - 0.5 * cs * cs)
        state[B_V] = (state[B_V] if state[B_N] > 1.0 else 0.0) + e1
        state[B_OM] = (state[B_OM] if state[B_N] > 1.0 else 0.0) + (cs * e1) ** 2
        state[B_S] = (state[B_S] if state[B_N] > 1.0 else 0.0) + s
        state[B_LOAD] = (state[B_LOAD] if state[B_N] > 1.0 else 0.0) + load
        state[B_VAR_T] = (state[B_VAR_T] if state[B_N] > 1.0 else 0.0) + var_t
        state[B_VAR_S] = (state[B_VAR_S] if state[B_N] > 1.0 else 0.0) + sig_s * sig_s
        if t - state[B_T0] >= par[BLOCK_S] * (1.0 - 1e-9):
            x, code = fold_block(state, par, mode, t, om)
            folded = True
    used = code == OK or code == OUTLIER  # noqa: PLR1714 - numba compiles this form
    if not folded:
        x = math.nan
    code, valid = gates.settle(par, code, reset, state[ACCEPTED], state[HOLD_LN_RCI])
    # the data contradict eq. 3: residuals beyond their noise, or an amplitude beyond C1
    mismatch = valid and (
        state[SCALE_SUM] > par[MISMATCH_SCALE] * state[SCALE_COUNT]
        or state[THETA] - par[Z_CONF] * math.hypot(state[AMP_SD], par[AMP_DISCREPANCY] * par[C1])
        > par[C1]
    )
    return code, valid, used, mismatch, s, x, load


def fold_block(
    state: FloatArray, par: FloatArray, mode: int, t: float, om: float
) -> tuple[float, int]:
    """Fit the block that ends at this sample: its means through eq. 16 and 3 into the filter.

    Over a block of n samples (``block_s`` long, after the reference sample before it)
    the means of the torque, the speeds (or the slip) and the load are taken, the
    wheel's mean acceleration is the difference of its speed across the block over
    its duration (exactly the mean of d omega / dt), the slip is eq. 1 of the mean
    speeds, and every noise variance is the sample's over n: averaging first is
    what makes the slip noise small against g(S) at a cruise, where the
    errors-in-variables correction of a single sample would be as large as its
    signal. Returns ``(the block's own ln RCI, reason code)``; the next
    block's reference is this sample.
    """
    n = state[B_N]
    radius = par[RADIUS]
    torque = state[B_TORQUE] / n
    load = state[B_LOAD] / n
    var_t = state[B_VAR_T] / (n * n)
    sig_s = math.sqrt(state[B_VAR_S] / n / n)
    s = state[B_S] / n
    e1 = state[B_V] / n
    acc = 0.0
    var_acc = 0.0
    span = t - state[B_T0]
    if mode & SPEED_GIVEN:
        acc = (om - state[B_OM0]) / span
        sw = par[WHEEL_SPEED_NOISE]
        var_acc = 2.0 * sw * sw / (span * span)
    state[B_N] = 0.0
    state[B_T0] = t
    state[B_OM0] = om
    dt = t - state[T_FOLD] if not math.isnan(state[T_FOLD]) else 0.0
    state[T_FOLD] = t
    code = OK
    x = math.nan
    inertia = par[INERTIA]
    force = radius * 1000.0 * load  # r W [N m]
    y = (torque - inertia * acc) / force - par[C4]  # eq. 16 and 3: GT/W - C4
    var_y = (var_t + inertia * inertia * var_acc) / (force * force)
    c3 = par[C3]
    g = 1.0 - e1
    g2 = g * g - state[B_OM] / (n * n)  # unbiased for g^2: less the variance of the mean
    # The amplitude the weights and the block choice use: the estimate once it is clear
    # of its noise (min_snr), else C1, the amplitude's bound (a first block alone can be
    # wild; with C1 the g the torque predicts is a lower bound, never above 1), and never
    # above C1 (a wild estimate must not starve the filter of the blocks that would
    # correct it). rho: A at this load over A at the static load
    # (eq. 2: Bn = k RCI / W), so that the filter estimates one soil.
    amp = state[THETA]
    if not (amp > 0.0 and amp >= par[MIN_SNR] * state[AMP_SD]):
        amp = par[C1]  # the amplitude's bound: g from the torque is then never overstated
    amp = min(amp, par[C1])
    # rho at the estimate as it stands, however rough (the guess before any): scaling at
    # the bound C1 would take every early block at rho = 1
    rough = state[THETA]
    rho = load_factor(par, rough if rough > 0.0 else AMPLITUDE_GUESS, load)
    amp *= rho
    slope = amp * c3 * math.exp(-c3 * s)  # d(A g)/dS
    var_e = var_y + slope * slope * sig_s * sig_s
    if g > 0.0:
        x = ln_rci_of_amplitude(par, y / g, load)
    # The slip noise makes g(S) a noisy regressor; its correction is exact only for the
    # noise assumed, and where g(S) is within its noise a small error in that noise biases
    # A without bound. Such blocks wait, chosen on the g that the *torque* predicts (not on
    # the noisy slip): g_t / (1 - g_t) >= k C3 sigma_S, the slip noise at most 1/k of g.
    g_t = y / amp
    if not (g_t < 1.0 and g_t >= par[SLIP_SNR] * c3 * (1.0 - g_t) * sig_s):
        code = SLIP_BELOW_NOISE
        var_e = 0.0
    # While the slip changes the contact force lags the speeds (the tire's relaxation
    # length over the speed): a block whose slip moved from the last one's by more than
    # a tenth (and beyond the noise of both) is left out; the steady stretches decide.
    prev = state[B_SPREV]
    state[B_SPREV] = s
    steady = par[STEADY_SLIP]
    if steady > 0.0 and not abs(s - prev) <= max(steady * abs(s), 4.0 * sig_s):
        code = SLIP_CHANGING if code == OK else code
        var_e = 0.0
    accept = fold_torque(state, par, y, g * rho, g2 * rho * rho, var_e, dt)
    if code == OK and not accept:
        code = OUTLIER
    return x, code


HELPERS: tuple[Callable[..., object], ...] = (
    *gates.HELPERS,
    reset_filter,
    load_factor,
    ln_rci_of_amplitude,
    fold_torque,
    fold_block,
    advance_torque,
    amplitude_interval,
)
"""The plain functions :func:`advance_torque` calls, and itself (the sinkage route's helpers it
shares are in :data:`terratrac.estimation.sinkage_step.HELPERS`)."""
