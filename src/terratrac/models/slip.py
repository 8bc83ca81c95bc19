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


def regularized_slip_scalar(
    body_speed_mps: float,
    wheel_speed_radps: float,
    wheel_radius_m: float,
    standstill_mps: float,
) -> tuple[float, float, float, float]:
    r"""Slip of eq. 1 made continuous through standstill, its partials and the fade (simulator).

    Eq. 1 is 0/0 at ``V = r omega = 0``. With ``u = max(|V|, |r omega|)`` and
    ``v0 = standstill_mps`` the denominator is ``u`` for ``u >= v0`` (eq. 1 exactly)
    and ``(u^2 + v0^2) / (2 v0)`` below (C1-continuous, never zero):

    .. math:: S = \frac{r\omega - V}{D(u)}, \qquad
              \varphi(u) = \frac{u}{v_0}\left(2 - \frac{u}{v_0}\right) \;(u < v_0),
              \quad 1 \;(u \ge v_0)

    clipped to [-1, 1]. ``phi`` fades the motion resistance of eq. 5 in from rest
    (:func:`~terratrac.models.brixius.resistance_factor_scalar`). Plain ``math``
    for the simulator's hot loop; :func:`regularized_slip` is the vectorized face.

    Parameters
    ----------
    body_speed_mps
        Body speed V [m/s].
    wheel_speed_radps
        Wheel angular speed omega [rad/s].
    wheel_radius_m
        Rolling radius r [m], > 0.
    standstill_mps
        Regularization speed v0 [m/s], > 0.

    Returns
    -------
    tuple of float
        ``(S, dS/domega [s/rad], dS/dV [s/m], phi)``; the partials are 0 where S
        is clipped.
    """
    v = body_speed_mps
    r = wheel_radius_m
    v0 = standstill_mps
    rim = r * wheel_speed_radps
    av = v if v >= 0.0 else -v
    ar = rim if rim >= 0.0 else -rim
    if ar >= av:
        u = ar
        du_dw = r if rim >= 0.0 else -r
        du_dv = 0.0
    else:
        u = av
        du_dw = 0.0
        du_dv = 1.0 if v >= 0.0 else -1.0
    if u >= v0:
        den, dden, phi = u, 1.0, 1.0
    else:
        inv_v0 = 1.0 / v0
        q = u * inv_v0
        den, dden, phi = 0.5 * (u * u * inv_v0 + v0), q, q * (2.0 - q)
    s = (rim - v) / den
    ds_dw = (r - s * dden * du_dw) / den
    ds_dv = (-1.0 - s * dden * du_dv) / den
    if s > 1.0:
        return 1.0, 0.0, 0.0, phi
    if s < -1.0:
        return -1.0, 0.0, 0.0, phi
    return s, ds_dw, ds_dv, phi


def regularized_slip(
    body_speed_mps: ArrayLike,
    wheel_speed_radps: ArrayLike,
    wheel_radius_m: float,
    standstill_mps: float,
) -> tuple[FloatOrArray, FloatOrArray]:
    """Vectorized :func:`regularized_slip_scalar`: the slip and the standstill fade.

    Parameters
    ----------
    body_speed_mps
        Body speed V [m/s].
    wheel_speed_radps
        Wheel angular speed omega [rad/s].
    wheel_radius_m
        Rolling radius r [m], > 0.
    standstill_mps
        Regularization speed v0 [m/s], > 0.

    Returns
    -------
    tuple
        ``(S, phi)``, floats for scalar input; NaN where an input is NaN.
    """
    v = as_float(body_speed_mps)
    rim = wheel_radius_m * as_float(wheel_speed_radps)
    v0 = standstill_mps
    u = np.maximum(np.abs(v), np.abs(rim))
    inv_v0 = 1.0 / v0
    q = u * inv_v0
    slow = u < v0
    den = np.where(slow, 0.5 * (u * u * inv_v0 + v0), u)
    phi = np.where(slow, q * (2.0 - q), 1.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip((rim - v) / den, -1.0, 1.0)
    phi = np.where(np.isnan(u), np.nan, phi)
    return unwrap(np.asarray(s, dtype=np.float64)), unwrap(np.asarray(phi, dtype=np.float64))
