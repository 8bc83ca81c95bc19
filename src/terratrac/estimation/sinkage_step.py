"""The sinkage route's one step: its own gates and both filters, over one flat state.

:func:`advance` folds one sample into the sinkage route's state (steps 1-4
below). It is the only place where the route's recursion is written; the
kernels every route shares (:mod:`terratrac.estimation.route_step`) call it:
:func:`~terratrac.estimation.route_step.step` once per sample, then the output
stage's scalar face (:func:`~terratrac.estimation.output_stage.emit`, step 5),
for :meth:`~terratrac.estimation.sinkage.OnlineEstimator.update`; and
:func:`~terratrac.estimation.route_step.run` over every sample of a chunk, then
:func:`~terratrac.estimation.output_stage.emit_many`, the output over the whole
chunk, for :meth:`~terratrac.estimation.sinkage.OnlineEstimator.update_many`. The
output stage is not a recursion, so the batch computes it with the vectorised
faces of the models (NumPy's SIMD ufuncs; ``emit`` runs libm's scalar ``exp``
and ``expm1`` about sixteen times a sample, more than the recursion costs), and
the stream with their scalar faces. The stream and the batch therefore take the
same steps by construction: the flags, reasons, slip and held ln RCI are the
same floats, and the outputs agree to the rounding of those functions (<= 1 ulp
each, a few ulps through eq. 5).

In order, one step (steps 1-3 and the end through the gates both routes share,
:mod:`terratrac.estimation.gates`; the rest is the sinkage route's own):

1. checks the time (finite, increasing; a gap longer than ``gap_reset_s``
   restarts the filters);
2. gets the slip (measured, or eq. 1 from the speeds) and its noise, the
   stuck-sensor runs and the body's deceleration over the last
   ``decel_window_samples`` samples, the wheel load and the sinkage variance;
3. gates the sample (non-finite input, standstill, slip out of range,
   braking, sinkage below its noise, invalid load, stuck sensor), giving the
   first failing gate as the reason code;
4. folds it (:func:`fold`): the outlier test of its own ln RCI (eq. 9)
   against filter A, change detection, the innovation scale, one RLS step
   (:func:`~terratrac.estimation.rls.rls_step`) of the fast filter A and of the
   slow filter C with their sandwich variances, and the ``min_snr`` hold;
5. writes the output (:func:`~terratrac.estimation.output_stage.emit`): RCI and
   its interval, the mobility number of eq. 2 (RCI times the tire factor over the
   load), the exact peak of
   eq. 5, the braking limit of the configured traction form and the traction
   envelope of eq. 17.

State and settings are float64 arrays indexed by the constants below, so one
compiled function serves the object (which owns the arrays), the batch loop and
the four-wheel fusion (:mod:`terratrac.estimation.fusion_step`). The functions are
plain Python, compiled with numba by the kernels that call them.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from terratrac.estimation import gates
from terratrac.estimation.gates import (
    check_time,
    gate,
    learned_slip_noise,
    learned_variance,
    settle,
    slip_reading,
    start_shared,
    stuck_sensor,
    wheel_load,
)
from terratrac.estimation.output_stage import (
    CHANGE_RUN,
    GATE_SIGMA,
    LEARN_NOISE,
    MIN_SNR,
    N_SHARED_SETTINGS,
    OK,
    OUTLIER,
    OUTLIER2,
    SCALE_FORGETTING,
    SINKAGE_BELOW_NOISE,
    SLIP_GIVEN,
    SPEED_NOISE,
    STANDSTILL,
    STANDSTILL_SPEED,
)
from terratrac.estimation.rls import EMPTY_INFORMATION, rls_step
from terratrac.models.arrays import FloatArray
from terratrac.models.scalar import (
    willoughby_load_terms,
    willoughby_log_rci,
    willoughby_regressor,
)

# -- the state record ------------------------------------------------------------
# the shared slots first (gates: T_LAST, STUCK_LAST, STUCK_RUN), then the route's own
A_THETA = 7  # filter A (fast): theta = RCI^5 [kPa^5] and its covariance P
A_P = 8
C_THETA = 9  # filter C (slow)
C_P = 10
Q_A = 11  # sandwich sums lambda^(2(k-i)) a_i phi_i^2 Var(e_i) of A and C
Q_C = 12
SCALE_SUM = 13  # forgotten sum of accepted normalised squared innovations
SCALE_COUNT = 14  # and its forgotten count
ACCEPTED = 15  # accepted samples since the last (re)start
REJECTS = 16  # consecutive rejected samples (a run of them is a terrain change)
HOLD_LN_RCI = 17  # held output ln RCI and its standard deviation
HOLD_SIGMA = 18
DECEL_HEAD = 19  # oldest slot of the deceleration window
LOAD_LAST = 20  # the load [kN] of the last informative sample, and its terms of eq. 8-9
LOG_CW = 21
GW = 22
NZ_SUM = 23  # forgotten sum of half squared differences of the sinkage [m^2], its count
NZ_CNT = 24  # and the variance they give
NZ_VAR = 25
NS_SUM = 26  # the same of the slip (or of r omega - V with speeds)
NS_CNT = 27
NS_VAR = 28
Z_PREV = 29  # the previous sinkage reading and slip (or r omega - V) reading
D_PREV = 30
LO_THETA = 31  # band filters: theta, P, Q and count of the low-slip band, then the high-slip band
LO_P = 32
LO_Q = 33
LO_N = 34
HI_THETA = 35
HI_P = 36
HI_Q = 37
HI_N = 38
SLIP_EMA = 39  # smoothed slip of the samples before this one (the band of the next sample)
SLIP_SUM = 40  # forgotten sum and count of the used slips (the band boundary)
SLIP_CNT = 41
GAP = 42  # ln RCI of the high-slip band minus the low-slip band's, and its standard deviation
GAP_SD = 43
OUT_SIGMA = 44  # the output's sigma of ln RCI: the held sigma with the discrepancy terms
LO_S = 45  # forgotten sums of the slip in the low and the high band
HI_S = 46
Z_SUM = 47  # forgotten sum and count of the accepted sinkages (their level, for the offset term)
Z_CNT = 48
ZS_SUM = 49  # the zero-slip sinkage: the mean reading of the last confirmed rest (zero
ZS_CNT = 50  # slip by definition) [m], and its count of readings
ZC_SUM = 51  # the same of the rest in progress (a candidate until it ends plausibly)
ZC_CNT = 52
REST_STATE = 53  # 0 moving; 1 at rest, entered plausibly; -1 at rest, entered by a jump
REST_SPEED = 54  # the speed [m/s] and time [s] of the previous sample, for the jump test
REST_T = 55
SPEEDS = 56  # window times [s], then as many body speeds [m/s]

SCALE_PRIOR = 5.0
"""Pseudo-samples of unit normalised innovation the innovation scale starts from."""

# -- the settings record: the shared slots (output_stage), then the sinkage route's own ----
(
    FORGETTING,  # lambda of A (paper: 0.93)
    SLOW_FORGETTING,  # lambda of C; NaN for the paper's single filter
    POWER,  # p of theta = RCI^p (5)
    DS2,  # (d ln RCI / d ln S)^2 of eq. 9
    DZ2,  # (d ln RCI / d ln z)^2 of eq. 9
    GATE2,  # gate_sigma^2
    BRAKING_DECEL,  # [m/s^2]
    DECEL_WINDOW,  # samples
    Z_FLOOR,  # sinkage at or below this is a fault [m]
    VAR_REL,  # rel^2 / (1 + rel^2) of the sinkage noise
    VAR_ABS,  # abs^2 of the sinkage noise [m^2]
    LOG_C,  # ln c of eq. 9
    G,  # G of eq. 8 cubed
    DISCREPANCY2,  # model discrepancy sigma_d^2 of ln RCI, added to every interval
    WIDEN,  # kappa: the band gap beyond its noise, times this, widens the interval
    MISMATCH_T,  # |gap| / sd(gap) above this (and above MISMATCH_MIN) is a model mismatch
    MISMATCH_MIN,  # [ln RCI]
    BAND_SMOOTH,  # smoothing factor of the slip that picks a sample's band
    BAND_MIN,  # samples each band needs before the gap is tested
    OFFSET_SD,  # standard deviation of an unknown zero-slip sinkage [m]
    BAND_FORGETTING,  # forgetting factor of the two slip-band filters
    LEARN_REST,  # 1: the sinkage at rest is the zero-slip sinkage, subtracted from the readings
    REST_ACCEL,  # [m/s^2] a speed that changes faster than this into or out of rest is a fault
) = range(N_SHARED_SETTINGS, N_SHARED_SETTINGS + 23)
N_SETTINGS = N_SHARED_SETTINGS + 23


def new_state(decel_window: int) -> FloatArray:
    """Return the state record of a fresh estimator (empty filters, no input history)."""
    state = np.full(SPEEDS + 2 * decel_window, math.nan)
    start_shared(state)
    state[DECEL_HEAD] = 0.0
    state[NZ_SUM] = state[NZ_CNT] = state[NS_SUM] = state[NS_CNT] = 0.0
    state[NZ_VAR] = state[NS_VAR] = math.nan
    state[ZS_SUM] = state[ZS_CNT] = 0.0
    state[ZC_SUM] = state[ZC_CNT] = 0.0
    state[REST_STATE] = 0.0
    state[REST_SPEED] = state[REST_T] = math.nan
    reset_filters(state)
    return state


def reset_filters(state: FloatArray) -> None:
    """Forget the terrain: empty filters, prior innovation scale, no held output."""
    state[A_THETA] = math.nan
    state[A_P] = math.inf
    state[C_THETA] = math.nan
    state[C_P] = math.inf
    state[Q_A] = 0.0
    state[Q_C] = 0.0
    state[SCALE_SUM] = SCALE_PRIOR
    state[SCALE_COUNT] = SCALE_PRIOR
    state[ACCEPTED] = 0.0
    state[REJECTS] = 0.0
    state[HOLD_LN_RCI] = math.nan
    state[HOLD_SIGMA] = math.nan
    reset_bands(state)
    state[OUT_SIGMA] = math.nan


def reset_bands(state: FloatArray) -> None:
    """Empty the two slip-band filters and forget the band boundary and the gap."""
    for k in (LO_THETA, HI_THETA):
        state[k] = math.nan  # theta
        state[k + 1] = math.inf  # P
        state[k + 2] = 0.0  # Q
        state[k + 3] = 0.0  # count
    state[SLIP_EMA] = math.nan
    state[SLIP_SUM] = 0.0
    state[SLIP_CNT] = 0.0
    state[GAP] = math.nan
    state[GAP_SD] = math.nan
    state[LO_S] = 0.0
    state[HI_S] = 0.0
    state[Z_SUM] = 0.0
    state[Z_CNT] = 0.0


def fold_bands(
    state: FloatArray,
    par: FloatArray,
    s: float,
    z: float,
    n: float,
    d: float,
    phi_var: float,
    noise_y: float,
) -> bool:
    """Fold an accepted sample into its slip band; update the gap; True on a model mismatch.

    The samples are split by the smoothed slip of the samples *before* each
    one (so the split does not depend on the sample's own noise) against the
    forgotten mean slip: low-slip samples (cruise) feed one filter, high-slip
    samples (acceleration, climbing) the other, each the RLS of eq. 8 cubed
    with ``band_forgetting`` (a memory that spans a cruise and a climb). Eq. 8
    predicts the same RCI from both; a zero-slip sinkage (static sinkage, laser
    offset), another slip exponent or a soil that changed between them does not.
    The gap ``ln RCI_high - ln RCI_low`` and its standard deviation (from the
    two sandwich variances) are kept in the state; a gap beyond ``mismatch_t``
    standard deviations and beyond ``mismatch_min`` is a model mismatch.
    ``z`` is the sample's sinkage [m] (its forgotten mean is the sinkage level of
    :func:`output_sigma`), ``n`` and ``d`` the sample's ``a phi y`` and
    ``a phi^2`` (0: the sample is not used, only forgets).
    """
    lam = par[BAND_FORGETTING]
    ema = state[SLIP_EMA]
    band = -1
    if d > 0.0 and not math.isnan(ema) and state[SLIP_CNT] > 0.0:
        band = HI_THETA if ema > state[SLIP_SUM] / state[SLIP_CNT] else LO_THETA
    for k in (LO_THETA, HI_THETA):
        na = n if k == band else 0.0
        da = d if k == band else 0.0
        th, p, q = filter_step(state[k], state[k + 1], state[k + 2], lam, na, da, noise_y, phi_var)
        state[k] = th
        state[k + 1] = p
        state[k + 2] = q
        state[k + 3] = lam * state[k + 3] + (1.0 if k == band else 0.0)
        sums = LO_S if k == LO_THETA else HI_S
        state[sums] = lam * state[sums] + (s if k == band else 0.0)
    if d > 0.0:
        state[Z_SUM] = lam * state[Z_SUM] + z
        state[Z_CNT] = lam * state[Z_CNT] + 1.0
        alpha = par[BAND_SMOOTH]
        state[SLIP_EMA] = s if math.isnan(ema) else ema + alpha * (s - ema)
        state[SLIP_SUM] = lam * state[SLIP_SUM] + s
        state[SLIP_CNT] = lam * state[SLIP_CNT] + 1.0
    lo, hi = state[LO_THETA], state[HI_THETA]
    # Forgetting alone leaves Q P^2 (the sandwich variance) and theta as they were, so
    # the gap moves only when a band takes a sample (and with the innovation scale).
    if band >= 0 and lo > 0.0 and hi > 0.0 and min(state[LO_N], state[HI_N]) >= par[BAND_MIN]:
        scale = state[SCALE_SUM] / state[SCALE_COUNT]
        power = par[POWER]
        v_lo = scale * state[LO_Q] * state[LO_P] ** 2 / (power * lo) ** 2
        v_hi = scale * state[HI_Q] * state[HI_P] ** 2 / (power * hi) ** 2
        state[GAP] = math.log(hi / lo) / power
        state[GAP_SD] = math.sqrt(v_lo + v_hi)
    gap = abs(state[GAP])
    return bool(gap > par[MISMATCH_T] * state[GAP_SD] and gap > par[MISMATCH_MIN])


def at_rest(par: FloatArray, mode: int, v: float, s: float, sig_s: float, denom: float) -> bool:
    """Return True for a sample taken at rest, where the slip is zero by definition.

    From the speeds: both below ``standstill_mps`` (eq. 1 is 0/0 there). With a
    measured slip: the body speed is given and below ``standstill_mps`` and the
    slip within ``gate_sigma`` of its noise of zero (a wheel spinning in place is
    not at rest).
    """
    if mode & SLIP_GIVEN:
        return bool(abs(v) < par[STANDSTILL_SPEED] and abs(s) <= par[GATE_SIGMA] * sig_s)
    return bool(denom < par[STANDSTILL_SPEED])


def fold_rest(
    state: FloatArray, par: FloatArray, rest: bool, t: float, speed: float, z: float
) -> bool:
    """Collect the sinkage readings of a rest; commit them as the zero-slip sinkage when it ends.

    A rest counts only if the speed entered it and leaves it as a robot can:
    changing by at most ``rest_max_accel_mps2`` times the time step (plus
    ``gate_sigma`` of the speed noise) from the sample before, which must have
    been read (after a sample with a non-finite input the time before is set
    to +inf: no jump is plausible). A speed reading
    that drops to zero while the robot drives, or rises from zero to cruise in
    one sample (a sensor that drops out), is a fault whose "rest" readings are
    the sinkage of a moving wheel: they are discarded. The readings of the last
    plausible rest replace those of the one before (``ZS_*``); the first sample
    of a log may start a rest. Returns True when this sample is at rest.
    """
    prev = state[REST_SPEED]
    dt = t - state[REST_T]
    # a log's first sample has no speed before it: its jump is plausible
    plausible = not (abs(speed - prev) > par[REST_ACCEL] * dt + par[GATE_SIGMA] * par[SPEED_NOISE])
    state[REST_SPEED] = speed
    state[REST_T] = t
    if rest:
        if state[REST_STATE] == 0.0:  # entering: a new candidate
            state[REST_STATE] = 1.0 if plausible else -1.0
            state[ZC_SUM] = state[ZC_CNT] = 0.0
        state[ZC_SUM] += z
        state[ZC_CNT] += 1.0
        return True
    if state[REST_STATE] != 0.0:  # leaving: commit a rest entered and left plausibly
        if state[REST_STATE] > 0.0 and plausible and state[ZC_CNT] > 0.0:
            state[ZS_SUM] = state[ZC_SUM] / state[ZC_CNT]
            state[ZS_CNT] = state[ZC_CNT]
        state[REST_STATE] = 0.0
    return False


def output_sigma(state: FloatArray, par: FloatArray) -> float:
    """Return the output's sigma of ln RCI: the filter's, the discrepancies and the band gap.

    ``sigma^2 = sigma_C^2 + sigma_d^2 + (3/5 sigma_a / z)^2
    + (kappa g max(|gap| - 2 sd(gap), 0))^2``: the sandwich sigma of the held
    estimate; the model discrepancy that no number of samples removes
    (``model_discrepancy``); an unknown zero-slip sinkage of standard deviation
    ``sigma_a`` (``zero_slip_sinkage_sd_m``: a laser offset, a static sinkage;
    it stays when the readings at rest have been subtracted, since a wheel's
    sinkage at rest need not be its sinkage rolling at zero slip) at the
    sinkage level z, through eq. 9 (ln RCI = ... - 3/5 ln z); and the
    part of the gap between the slip bands that their noise does not explain,
    times its gain g onto the pooled estimate (from the bands' mean slips) and
    ``mismatch_widening`` (what the data say the model misses widens the
    interval instead of biasing it silently).
    """
    sigma = state[HOLD_SIGMA]
    excess = abs(state[GAP]) - 2.0 * state[GAP_SD]
    var = sigma * sigma + par[DISCREPANCY2]
    if state[Z_CNT] > 0.0 and state[Z_SUM] > 0.0:
        offset = 0.6 * par[OFFSET_SD] * state[Z_CNT] / state[Z_SUM]
        var += offset * offset
    if excess > 0.0:
        # A zero-slip sinkage a biases a band's ln RCI by about (3/5) a / (beta u_b),
        # u = S^(1/3) (eq. 8: z = a + beta u), so the pooled estimate (mostly
        # low-slip samples) is off by gap / (1 - u_lo / u_hi), u_lo / u_hi from the
        # bands' mean slips (computed here, where it is used: only off the model).
        gain = 1.0
        s_lo = state[LO_S] / state[LO_N]
        s_hi = state[HI_S] / state[HI_N]
        if s_lo > 0.0 and s_hi > s_lo:
            gain = 1.0 / (1.0 - (s_lo / s_hi) ** (1.0 / 3.0))
        widen = par[WIDEN] * excess * gain
        var += widen * widen
    return math.sqrt(var)


def decelerating(state: FloatArray, par: FloatArray, t: float, v: float) -> bool:
    """Push (t, v) into the deceleration window; True if the body brakes over it.

    Braking is a body speed that fell faster than ``braking_decel_mps2`` since
    the oldest sample of the window (``decel_window_samples`` samples ago).
    NaN speeds or times never brake.
    """
    m = int(par[DECEL_WINDOW])
    head = int(state[DECEL_HEAD])
    t_old = state[SPEEDS + head]
    v_old = state[SPEEDS + m + head]
    state[SPEEDS + head] = t
    state[SPEEDS + m + head] = v
    state[DECEL_HEAD] = head + 1.0 if head + 1 < m else 0.0
    return bool(t - t_old > 0.0 and (v - v_old) < -par[BRAKING_DECEL] * (t - t_old))


def filter_step(
    theta: float,
    p: float,
    q: float,
    forgetting: float,
    y_phi: float,
    phi_sq: float,
    noise_y: float,
    phi_var: float,
) -> tuple[float, float, float]:
    """One RLS step of a filter (A or C) and its sandwich sum; returns (theta, P, Q).

    ``Q_k = lambda^2 Q_{k-1} + a^2 phi^2 Var(e)``, with ``a phi^2 = phi_sq``
    and ``Var(e) = noise_y + theta^2 phi_var`` at the updated estimate (0 for a
    sample that carries no information).
    """
    theta, p, _ = rls_step(theta, p, forgetting, y_phi, phi_sq)
    qa = phi_sq * (noise_y + theta * theta * phi_var) / noise_y if phi_sq > 0.0 else 0.0
    return theta, p, forgetting * forgetting * q + qa


def fold(
    state: FloatArray,
    par: FloatArray,
    y: float,
    phi: float,
    d: float,
    phi_var: float,
    noise_y: float,
    x: float,
    x_var: float,
) -> bool:
    """Fold one sample into the filters: outlier test against A, A, the scale, C, the hold.

    ``y`` is the slip, ``phi`` its regressor, ``d = phi^2 / noise_y`` the
    sample's bias-compensated information (0 for a sample not used),
    ``phi_var`` the regressor's variance and ``noise_y`` the slip variance.
    The outlier test compares the sample's own ln RCI ``x`` (eq. 9) with filter
    A's, where both A's predicted slip (``theta_A phi``, free of the slip noise,
    so the choice of the tested samples does not depend on it) and the sinkage
    are clear of their noise; ``x_var`` is the sinkage part of the sample's
    ln RCI variance (0: no test). ``change_samples`` rejections in a row mean
    the terrain changed: the filters restart from the current sample. The
    output (C, or A without a slow filter) is held while its signal-to-noise
    ratio theta / sigma_theta is below ``min_snr``.

    Returns True when an informative sample was accepted.
    """
    a_th = state[A_THETA]
    a_p = state[A_P]
    lam_s = par[SCALE_FORGETTING]
    s_sum = state[SCALE_SUM]
    s_cnt = state[SCALE_COUNT]
    power = par[POWER]
    accept = False
    tested = False
    change = False
    n = 0.0
    q = 0.0
    if d > 0.0:
        n = phi * y / noise_y  # a phi y, a = 1 / noise_y
        accept = True
        s_pred = a_th * phi  # slip A predicts from the sinkage: no slip noise in it
        if (
            x_var > 0.0
            and a_th > 0.0
            and s_pred * s_pred > par[GATE2] * noise_y
            and a_p * EMPTY_INFORMATION <= 1.0
        ):
            # normalised squared innovation in ln RCI: the sample against A's prior
            e = x - math.log(a_th) / power
            v = par[DS2] * noise_y / (s_pred * s_pred) + x_var
            q = e * e / (v + a_p / (power * power * a_th * a_th))
            accept = q <= par[OUTLIER2] * (s_sum / s_cnt)
            tested = True
            if accept:
                state[REJECTS] = 0.0
            else:
                state[REJECTS] += 1.0
                if state[REJECTS] >= par[CHANGE_RUN]:  # the terrain changed: start afresh
                    change = True
                    accept = True
    if tested and accept and not change:
        s_sum = lam_s * s_sum + q
        s_cnt = lam_s * s_cnt + 1.0
    else:
        s_sum = lam_s * s_sum
        s_cnt = lam_s * s_cnt
    state[SCALE_SUM] = s_sum
    state[SCALE_COUNT] = s_cnt
    lam_c = par[SLOW_FORGETTING]
    has_c = not math.isnan(lam_c)
    q_a = state[Q_A]
    if change:
        a_th = math.nan
        a_p = math.inf
        q_a = 0.0
        state[REJECTS] = 0.0
        if has_c:
            state[C_THETA] = math.nan
            state[C_P] = math.inf
            state[Q_C] = 0.0
        reset_bands(state)
    na = da = 0.0
    if accept:
        na = n
        da = d
    a_th, a_p, q_a = filter_step(a_th, a_p, q_a, par[FORGETTING], na, da, noise_y, phi_var)
    state[A_THETA] = a_th
    state[A_P] = a_p
    state[Q_A] = q_a
    theta = a_th
    var = s_sum / s_cnt * q_a * a_p * a_p
    if has_c:
        c_th, c_p, q_c = filter_step(
            state[C_THETA], state[C_P], state[Q_C], lam_c, na, da, noise_y, phi_var
        )
        state[C_THETA] = c_th
        state[C_P] = c_p
        state[Q_C] = q_c
        theta = c_th
        var = s_sum / s_cnt * q_c * c_p * c_p
    if accept:
        state[ACCEPTED] += 1.0
    sd = math.sqrt(var)
    if theta > 0.0 and theta >= par[MIN_SNR] * sd:
        state[HOLD_LN_RCI] = math.log(theta) / power
        state[HOLD_SIGMA] = sd / (power * theta)
    return accept


def advance(
    t: float,
    z: float,
    v: float,
    om: float,
    s_in: float,
    w_in: float,
    mode: int,
    state: FloatArray,
    par: FloatArray,
) -> tuple[int, bool, bool, bool, float, float, float]:
    """Fold in one sample (steps 1-4 of the module docstring).

    The arguments are those of :func:`terratrac.estimation.route_step.step`, the
    sinkage ``z`` [m] its reading.

    Returns
    -------
    tuple
        ``(reason code, valid, used, mismatch, slip, x, load)``: the flags
        (``mismatch``: the slip bands disagree, see :func:`fold_bands`), the slip [-],
        the sample's own ln RCI (eq. 9, NaN where it has none) and the wheel
        load [kN] it was taken at, for :func:`~terratrac.estimation.output_stage.emit`.
    """
    code, reset = check_time(state, par, t)
    if reset:
        reset_filters(state)
    s, sig_s, denom, reading, readable = slip_reading(par, mode, v, om, s_in)
    finite = readable and math.isfinite(z)
    if mode & SLIP_GIVEN:
        stuck = stuck_sensor(state, par, z, s, math.nan)
    else:
        stuck = stuck_sensor(state, par, z, v, om)
    if par[LEARN_NOISE] > 0.0 and code == OK:
        # the configured noise is the prior; the readings' differences update it
        sig_s = learned_slip_noise(state, par, mode, NS_SUM, D_PREV, reading, denom)
    decel = decelerating(state, par, t, v)
    load, load_ok = wheel_load(par, mode, w_in)
    # variance of the sinkage reading: abs^2 + rel^2 z^2 / (1 + rel^2), where the
    # division makes rel^2 z^2 an unbiased estimate at the true sinkage
    var_z = par[VAR_ABS] + par[VAR_REL] * (z * z)
    if par[LEARN_NOISE] > 0.0 and code == OK:
        var_z = learned_variance(state, par, NZ_SUM, Z_PREV, z, var_z)
    if par[LEARN_REST] > 0.0:
        # At rest the slip is zero by definition, so the reading is the zero-slip sinkage
        # (static sinkage plus laser offset): learned there, subtracted from every reading.
        if code == OK and finite:
            speed = abs(v) if mode & SLIP_GIVEN else denom
            if fold_rest(state, par, at_rest(par, mode, v, s, sig_s, denom), t, speed, z):
                code = STANDSTILL
        else:
            # a sample whose speeds or sinkage cannot be read breaks the speed history:
            # the next speed's jump cannot be judged, so a rest it would enter or end is
            # not trusted (a fault's zero speeds after a run of NaN would otherwise pass)
            state[REST_T] = math.inf
        z = z - state[ZS_SUM]  # 0 until a rest is confirmed
    below_noise = not (
        z > par[Z_FLOOR]
        if par[LEARN_NOISE] == 0.0
        else z > 0.0 or z * z < par[GATE2] * var_z  # z > -gate sigma_z
    )
    own = SINKAGE_BELOW_NOISE if below_noise else OK
    code = gate(par, code, finite, s, sig_s, denom, decel, own, load_ok, stuck)
    x = math.nan
    x_var = 0.0
    phi = phi_sq = phi_var = 0.0
    noise_s = sig_s * sig_s
    d = 0.0
    if code == OK:
        if load != state[LOAD_LAST]:  # the load's terms, kept while it does not change
            state[LOG_CW], state[GW] = willoughby_load_terms(load, par[LOG_C], par[G])
            state[LOAD_LAST] = load
        if s != 0.0 and z > 0.0:
            x = willoughby_log_rci(s, z, state[LOG_CW])  # eq. 9
        if not math.isnan(x) and z * z > par[GATE2] * var_z:
            # sinkage part of Var(ln RCI) of this sample alone (the outlier test)
            x_var = par[DZ2] * var_z / (z * z)
        phi, phi_sq, phi_var = willoughby_regressor(z, var_z, state[GW])  # eq. 8 cubed
        d = phi_sq / noise_s
    accept = fold(state, par, s, phi, d, phi_var, noise_s, x, x_var)
    if accept:
        mismatch = fold_bands(state, par, s, z, phi * s / noise_s, d, phi_var, noise_s)
    else:
        mismatch = fold_bands(state, par, s, z, 0.0, 0.0, phi_var, noise_s)
    state[OUT_SIGMA] = output_sigma(state, par)
    used = code == OK
    if used and not accept:
        code = OUTLIER
    code, valid = settle(par, code, reset, state[ACCEPTED], state[HOLD_LN_RCI])
    return code, valid, used, mismatch and valid, s, x, load


HELPERS: tuple[Callable[..., object], ...] = (
    rls_step,
    willoughby_load_terms,
    willoughby_log_rci,
    willoughby_regressor,
    reset_bands,
    reset_filters,
    at_rest,
    fold_rest,
    *gates.HELPERS,
    fold_bands,
    output_sigma,
    decelerating,
    filter_step,
    fold,
    advance,
)
"""The plain functions :func:`advance` calls, and itself (registered with numba as jitable by
the kernels that call it, :mod:`terratrac.estimation.route_step` and
:mod:`terratrac.estimation.fusion_step`)."""
