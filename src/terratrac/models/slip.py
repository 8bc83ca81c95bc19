"""Wheel slip ratio, paper eq. 1."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from terratrac.models._array import FloatOrArray, as_float, unwrap

STANDSTILL_MPS = 1e-3
"""Speed [m/s] below which both the body and the wheel rim count as standing still."""


def slip_ratio(
    body_speed_mps: ArrayLike,
    wheel_speed_radps: ArrayLike,
    wheel_radius_m: ArrayLike,
    *,
    standstill_mps: float = STANDSTILL_MPS,
) -> FloatOrArray:
    r"""Longitudinal slip ratio of a wheel, paper eq. 1.

    .. math:: S = \frac{r\omega - v_x}{\max(v_x, r\omega)}

    Driving (the rim is faster than the body) gives ``0 < S <= 1``; braking gives
    ``-1 <= S < 0``. Reversing is handled with speed magnitudes, so the sign of S
    always means driving (+) or braking (-).

    Parameters
    ----------
    body_speed_mps
        Longitudinal body speed v_x [m/s].
    wheel_speed_radps
        Wheel angular speed omega [rad/s].
    wheel_radius_m
        Rolling radius r [m], > 0.
    standstill_mps
        When both |v_x| and |r omega| are below this speed [m/s] eq. 1 is 0/0 and
        the slip is undefined.

    Returns
    -------
    float or numpy.ndarray
        Slip ratio S [-]. NaN at standstill, where the wheel turns against the
        direction of travel (outside eq. 1), where ``wheel_radius_m <= 0`` and
        where any input is NaN.
    """
    v = as_float(body_speed_mps)
    rim = as_float(wheel_speed_radps) * as_float(wheel_radius_m)
    r = as_float(wheel_radius_m)
    av = np.abs(v)
    arim = np.abs(rim)
    denom = np.maximum(av, arim)
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = (denom >= standstill_mps) & (v * rim >= 0.0) & (r > 0.0)
        s = np.where(ok, (arim - av) / np.where(ok, denom, 1.0), np.nan)
    return unwrap(np.asarray(s, dtype=np.float64))


def slip_ratio_scalar(
    body_speed_mps: float,
    wheel_speed_radps: float,
    wheel_radius_m: float,
    standstill_mps: float = STANDSTILL_MPS,
) -> float:
    """:func:`slip_ratio` for one sample, with plain floats (streaming hot path).

    Parameters
    ----------
    body_speed_mps
        Longitudinal body speed v_x [m/s].
    wheel_speed_radps
        Wheel angular speed omega [rad/s].
    wheel_radius_m
        Rolling radius r [m].
    standstill_mps
        Standstill threshold [m/s].

    Returns
    -------
    float
        Slip ratio S [-], NaN where :func:`slip_ratio` gives NaN.
    """
    rim = wheel_speed_radps * wheel_radius_m
    av = abs(body_speed_mps)
    arim = abs(rim)
    denom = max(av, arim)
    if not (denom >= standstill_mps and body_speed_mps * rim >= 0.0 and wheel_radius_m > 0.0):
        return math.nan
    return (arim - av) / denom
