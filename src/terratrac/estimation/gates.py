"""What both single-wheel routes do with a sample around their own fold, written once.

The sinkage route (:func:`terratrac.estimation.sinkage_step.advance`) and the torque
route (:func:`terratrac.estimation.torque_step.advance_torque`) take one sample the
same way before and after the part that is theirs (the sinkage's Willoughby fit,
the torque's block fit):

1. :func:`check_time`: the time is finite and increasing; a gap longer than
   ``gap_reset_s`` restarts the route's filters;
2. :func:`slip_reading`: the slip (measured, or eq. 1 from the body and wheel
   speeds) and its noise, and the reading whose noise is learned from its
   differences (:func:`learned_slip_noise`; any reading's noise,
   :func:`learned_variance`);
3. :func:`wheel_load`: the load, measured or static;
4. :func:`stuck_sensor`: a sensor whose reading repeats bit for bit is stuck;
5. :func:`gate`: the first gate the sample fails, in one order for both routes
   (the route's own sign of braking and its own gate in their places);
6. :func:`settle`: after the fold, the gap restart and the warm-up, and whether
   the output is valid.

Every route's state record starts with the same slots (:data:`T_LAST`,
:data:`STUCK_LAST`, :data:`STUCK_RUN`), so these functions read and write them
in either. All are plain functions compiled with the routes' kernels
(:data:`HELPERS`); LLVM inlines them there.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from terratrac.estimation.output_stage import (
    BRAKING,
    GAP_RESET,
    GAP_RESET_S,
    GATE_SIGMA,
    INPUT_NONFINITE,
    LOAD_GIVEN,
    LOAD_INVALID,
    NOISE_FORGETTING,
    NOISE_PRIOR,
    OK,
    RADIUS,
    SLIP_GIVEN,
    SLIP_NOISE,
    SLIP_OUT_OF_RANGE,
    SPEED_NOISE,
    STANDSTILL,
    STANDSTILL_SPEED,
    STATIC_LOAD,
    STUCK_SAMPLES,
    STUCK_SENSOR,
    TIME_INVALID,
    TIME_NOT_INCREASING,
    WARMING_UP,
    WARMUP,
)
from terratrac.models.arrays import FloatArray
from terratrac.models.slip import slip_ratio_scalar

# -- the slots every route's state record starts with -------------------------------
T_LAST = 0
"""State slot: the time of the last sample in time order [s] (-inf before the first)."""
STUCK_LAST = 1
"""State slots (3): the last value of each input channel the stuck-sensor test watches."""
STUCK_RUN = 4
"""State slots (3): each channel's run of bit-for-bit repeats."""
N_SHARED_STATE = 7
"""Slots at the start of every route's state record (each route's own follow)."""

NOISE_CLIP = 9.0
"""A half squared difference of readings counts at most this many times the current
noise variance (3 sigma of the difference): a spike moves the learned noise little."""

NOISE_CLIP_MEAN = 0.9950073
"""E[min(X, 9)] for X ~ chi^2 with 1 degree of freedom (1 - integral over x > 9 of
(x - 9) f(x) dx, by scipy.integrate.quad): the mean of a clipped half squared
difference of Gaussian noise of unit variance."""


def start_shared(state: FloatArray) -> None:
    """Set the shared slots of a fresh state record: no sample yet, no repeats."""
    state[T_LAST] = -math.inf
    state[STUCK_LAST : STUCK_LAST + 3] = math.nan
    state[STUCK_RUN : STUCK_RUN + 3] = 0.0


def check_time(state: FloatArray, par: FloatArray, t: float) -> tuple[int, bool]:
    """Check a sample's time against the last one; keep it if it is in order.

    Returns
    -------
    tuple
        ``(reason code, reset)``: :data:`~terratrac.estimation.output_stage.OK`,
        ``TIME_INVALID`` (not finite) or ``TIME_NOT_INCREASING`` (at or before the
        last sample's time, which is kept); ``reset`` is True when the sample comes
        more than ``gap_reset_s`` after the last one (the route then restarts its
        filters).
    """
    t_last = state[T_LAST]
    if not math.isfinite(t):
        return TIME_INVALID, False
    if t <= t_last:
        return TIME_NOT_INCREASING, False
    state[T_LAST] = t
    return OK, t - t_last > par[GAP_RESET_S] and t_last > -math.inf


def slip_reading(
    par: FloatArray, mode: int, v: float, om: float, s_in: float
) -> tuple[float, float, float, float, bool]:
    """Return a sample's slip, its noise and the reading whose noise is learned.

    With :data:`~terratrac.estimation.output_stage.SLIP_GIVEN` the measured slip
    ``s_in`` with the configured slip noise; otherwise eq. 1 from the body speed
    ``v`` [m/s] and the wheel speed ``om`` [rad/s], with the speeds' noise over
    the larger speed.

    Returns
    -------
    tuple
        ``(slip, slip sigma, larger speed [m/s] (NaN with a measured slip), reading,
        readable)``: the reading is the slip itself or the slip velocity
        ``r omega - V`` [m/s] (whose noise is the speeds'), ``readable`` whether
        the inputs the slip comes from are finite.
    """
    if mode & SLIP_GIVEN:
        return s_in, par[SLIP_NOISE], math.nan, s_in, math.isfinite(s_in)
    radius = par[RADIUS]
    s = slip_ratio_scalar(v, om, radius, par[STANDSTILL_SPEED])  # eq. 1
    denom = max(abs(v), abs(om * radius))
    sig_s = par[SPEED_NOISE] / denom if denom > 0.0 else math.inf
    return s, sig_s, denom, om * radius - v, math.isfinite(v) and math.isfinite(om)


def noise_variance(
    state: FloatArray,
    total: int,
    prev_slot: int,
    value: float,
    prior_var: float,
    prior_samples: float,
    forgetting: float,
) -> float:
    """Fold a reading into its difference-based noise variance; return the variance.

    The variance of a sensor's white noise is half the mean squared difference
    of consecutive readings where the true signal moves little between samples
    (Rice, 1984): ``v = E[(x_k - x_(k-1))^2] / 2``. The sums are forgotten with
    ``forgetting`` and start from ``prior_samples`` pseudo-samples of the
    configured variance ``prior_var``; a half squared difference above
    :data:`NOISE_CLIP` times the current variance (a spike) counts at that
    bound, and every one is divided by :data:`NOISE_CLIP_MEAN`, the mean of the
    clipped value for Gaussian noise, so the estimate stays unbiased.
    ``total`` is the state slot of the sum (the count and the variance follow
    it), ``prev_slot`` that of the previous reading. Non-finite readings are
    skipped. Both routes learn their noise with it.
    """
    diff = value - state[prev_slot]
    if math.isfinite(value):
        state[prev_slot] = value
    if math.isfinite(diff):
        # clipped against the variance before this sample (1 division a sample)
        var = state[total + 2]
        if not var >= 0.0:  # the first difference: the prior alone
            var = prior_var
        half_sq = min(0.5 * diff * diff, NOISE_CLIP * var) / NOISE_CLIP_MEAN
        state[total] = forgetting * state[total] + half_sq
        state[total + 1] = forgetting * state[total + 1] + 1.0
    weight = prior_samples + state[total + 1]
    var = float((prior_samples * prior_var + state[total]) / weight) if weight > 0.0 else prior_var
    state[total + 2] = var
    return var


def learned_variance(
    state: FloatArray, par: FloatArray, total: int, prev_slot: int, value: float, prior_var: float
) -> float:
    """:func:`noise_variance` with the settings' prior weight and forgetting.

    ``prior_var`` is the configured variance of the reading (the prior, worth
    ``filter.noise_prior_samples`` samples), ``total`` and ``prev_slot`` the
    route's slots of the reading's sums and of its previous value.
    """
    return noise_variance(
        state, total, prev_slot, value, prior_var, par[NOISE_PRIOR], par[NOISE_FORGETTING]
    )


def learned_slip_noise(
    state: FloatArray,
    par: FloatArray,
    mode: int,
    total: int,
    prev_slot: int,
    reading: float,
    denom: float,
) -> float:
    """Return the slip's sigma learned from the differences of its reading.

    :func:`learned_variance` of the reading :func:`slip_reading` gave (the slip,
    or the slip velocity over the larger speed ``denom``), from the configured
    noise as its prior, at the route's slots ``total`` and ``prev_slot``.
    """
    prior_sd = par[SLIP_NOISE] if mode & SLIP_GIVEN else par[SPEED_NOISE]
    sd = math.sqrt(learned_variance(state, par, total, prev_slot, reading, prior_sd * prior_sd))
    if mode & SLIP_GIVEN:
        return sd
    return sd / denom if denom > 0.0 else math.inf


def wheel_load(par: FloatArray, mode: int, w_in: float) -> tuple[float, bool]:
    """Return the sample's wheel load [kN] and whether it is valid (the load gate).

    With :data:`~terratrac.estimation.output_stage.LOAD_GIVEN` the measured load
    ``w_in`` where it is finite and positive (else the sample is invalid, at the
    static load); without it the robot's static load.
    """
    if mode & LOAD_GIVEN:
        if math.isfinite(w_in) and w_in > 0.0:
            return w_in, True
        return par[STATIC_LOAD], False
    return par[STATIC_LOAD], True


def stuck_sensor(state: FloatArray, par: FloatArray, v0: float, v1: float, v2: float) -> bool:
    """Advance the repeat runs of three input channels; True if one is stuck.

    ``run_i = run_i + 1`` on a bit-for-bit repeat of channel i, else 0 (slots
    :data:`STUCK_LAST` and :data:`STUCK_RUN`); a run of ``stuck_samples`` samples
    (0 disables the check) is a stuck sensor. NaN never repeats.
    """
    n = par[STUCK_SAMPLES]
    r0 = state[STUCK_RUN] + 1.0 if v0 == state[STUCK_LAST] else 0.0
    r1 = state[STUCK_RUN + 1] + 1.0 if v1 == state[STUCK_LAST + 1] else 0.0
    r2 = state[STUCK_RUN + 2] + 1.0 if v2 == state[STUCK_LAST + 2] else 0.0
    state[STUCK_RUN] = r0
    state[STUCK_RUN + 1] = r1
    state[STUCK_RUN + 2] = r2
    state[STUCK_LAST] = v0
    state[STUCK_LAST + 1] = v1
    state[STUCK_LAST + 2] = v2
    return bool(n > 0.0 and (r0 >= n or r1 >= n or r2 >= n))


def gate(
    par: FloatArray,
    code: int,
    finite: bool,
    s: float,
    sig_s: float,
    denom: float,
    braking: bool,
    own: int,
    load_ok: bool,
    stuck: bool,
) -> int:
    """Return the reason code of the first gate a sample fails (``OK`` if it passes all).

    In order: a fault found before the gates (``code``, kept), a non-finite
    input, a slip that is undefined (eq. 1 at standstill, ``denom`` the larger of
    the speeds [m/s], or a wheel turning against travel: out of range), a slip out
    of [-1, 1], braking (a slip below ``-gate_sigma`` of its noise ``sig_s``, or
    the route's own sign of braking), the route's own gate (``own``, a reason
    code), an invalid load, a stuck sensor.
    """
    if code != OK:
        pass
    elif not finite:
        code = INPUT_NONFINITE
    elif math.isnan(s):  # slip from speeds undefined: wheel against travel or standstill
        code = SLIP_OUT_OF_RANGE if denom >= par[STANDSTILL_SPEED] else STANDSTILL
    elif s > 1.0 or s < -1.0:
        code = SLIP_OUT_OF_RANGE
    elif s < -par[GATE_SIGMA] * sig_s or braking:
        code = BRAKING
    elif own != OK:
        code = own
    elif not load_ok:
        code = LOAD_INVALID
    elif stuck:
        code = STUCK_SENSOR
    return code


def settle(
    par: FloatArray, code: int, reset: bool, accepted: float, held_ln_rci: float
) -> tuple[int, bool]:
    """Return the sample's final reason code and whether the route's output is valid.

    The output is valid once ``warmup`` samples (or blocks) were accepted since
    the last restart and a held estimate exists (``held_ln_rci`` not NaN). A
    sample that passed every gate and the fold (``code`` OK) reports
    ``GAP_RESET`` if it restarted the filters (``reset``), else ``WARMING_UP``
    while the output is not valid.
    """
    if code == OK and reset:
        code = GAP_RESET
    valid = accepted >= par[WARMUP] and not math.isnan(held_ln_rci)
    if code == OK and not valid:
        code = WARMING_UP
    return code, valid


HELPERS: tuple[Callable[..., object], ...] = (
    slip_ratio_scalar,
    check_time,
    slip_reading,
    noise_variance,
    learned_variance,
    learned_slip_noise,
    wheel_load,
    stuck_sensor,
    gate,
    settle,
)
"""The plain functions here, registered with numba as jitable by the kernels that call them."""
