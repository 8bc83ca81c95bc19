r"""The net-traction peak, offline: mu_p and S_p from measured (slip, DP/W) points.

A wheel's net traction ratio NT/W = DP/W against its slip S is the curve whose
maximum is the soil's peak friction coefficient mu_p, reached at the optimal
slip S_p. This module estimates that peak from points, two ways:

* :func:`observed_peak`, model-free: the points are pooled into bins of equal
  slip (weighted means with their standard errors, from the noise given per
  point), and the peak is the largest bin mean. It is *observed* (see
  :func:`observed_peak` for the exact rule) when the data show the curve
  turning over or levelling off past that maximum.
* :func:`net_traction_peak`: the observed peak when it is observed; otherwise
  the Akaike-weighted average of the extrapolated peaks of the families of
  :data:`FAMILIES` (fitted by weighted least squares, compiled in
  :mod:`terratrac.estimation.net_fit`) that reach their peak below full slip,
  and an interval from the observed maximum's lower bound (a floor) to the
  largest upper confidence bound of the fitted families' extrapolated maxima.

Library functions only (no I/O); the streaming estimator's net-traction route
(:mod:`terratrac.estimation.net_route`) takes its peak from them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.estimation import net_fit
from terratrac.models.brixius import friction_coefficient
from terratrac.models.coefficients import BIAS_PLY, BrixiusCoefficients

__all__ = [
    "FAMILIES",
    "OBSERVED",
    "CurveFit",
    "Family",
    "NetTractionPeak",
    "SlipBins",
    "akaike_weights",
    "bin_points",
    "brixius_net_traction",
    "effective_sample_size",
    "fit_binned",
    "fit_family",
    "hyperbolic_net_traction",
    "net_traction_peak",
    "observed_of_bins",
    "observed_peak",
    "peak_of_bins",
    "quadratic_apex",
    "saturating_net_traction",
    "weighted_slope",
]

Family = Literal["brixius", "saturating", "hyperbolic"]
"""A curve family of NT/W(S) (see :func:`fit_family`)."""
FAMILIES: tuple[Family, ...] = ("brixius", "saturating", "hyperbolic")
"""The families :func:`net_traction_peak` fits when the peak is not observed."""
OBSERVED = "observed"
"""The ``family`` of a model-free peak (:func:`observed_peak`)."""

Z_DEFAULT = 2.0
"""Default half-width of the confidence intervals, in standard errors (about 95 %)."""
SLIP_RESOLUTION = 1e-6
"""Default width of a slip bin [-]: points closer in slip than this are pooled."""
SATURATION_FRACTION = net_fit.SATURATION_FRACTION
"""The plateau families' S_p: the slip where they reach this fraction of their rise."""


@dataclass(frozen=True, slots=True)
class NetTractionPeak:
    """The peak of a net-traction curve estimated from points, with its interval.

    Attributes
    ----------
    mu_peak, mu_peak_lo, mu_peak_hi
        Peak net traction ratio mu_p = max DP/W [-] and its interval.
    slip_peak, slip_peak_lo, slip_peak_hi
        Optimal slip S_p [-] and its interval, within [0, 1].
    peak_observed
        True when the data show the curve turning over or levelling off past
        the maximum (the rule of :func:`observed_peak`); the estimate is then
        model-free. False: the maximum is extrapolated by a fitted curve.
    family
        ``"observed"`` (model-free), or the fitted family with the largest
        Akaike weight in the point estimate (:data:`FAMILIES`; see
        :func:`net_traction_peak`).
    n_points
        Number of (slip, DP/W) points used.
    """

    mu_peak: float
    mu_peak_lo: float
    mu_peak_hi: float
    slip_peak: float
    slip_peak_lo: float
    slip_peak_hi: float
    peak_observed: bool
    family: str
    n_points: int

    def covers(self, mu: float) -> bool:
        """Whether ``mu_peak_lo <= mu <= mu_peak_hi``.

        Parameters
        ----------
        mu
            A peak net traction ratio [-].

        Returns
        -------
        bool
            True when the interval holds ``mu``.
        """
        return self.mu_peak_lo <= mu <= self.mu_peak_hi


@dataclass(frozen=True, slots=True, eq=False)
class SlipBins:
    """Points pooled by slip: weighted means and their standard errors.

    Attributes
    ----------
    slip
        Slip of each bin [-] (the weighted mean of its points' slips), ascending.
    mean
        Inverse-variance weighted mean DP/W of each bin [-].
    se
        Standard error of that mean [-], ``1 / sqrt(sum 1/sd^2)``.
    count
        Points in each bin.
    """

    slip: NDArray[np.float64]
    mean: NDArray[np.float64]
    se: NDArray[np.float64]
    count: NDArray[np.int64]


def _points(
    slip: ArrayLike, ratio: ArrayLike, sd: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Check and broadcast the points: finite, slip in [0, 1], sd > 0."""
    s = np.asarray(slip, dtype=np.float64).ravel()
    y = np.asarray(ratio, dtype=np.float64).ravel()
    if s.shape != y.shape or s.size == 0:
        msg = f"slip and ratio need the same non-zero length, got {s.size} and {y.size}"
        raise ValueError(msg)
    e = np.broadcast_to(np.asarray(sd, dtype=np.float64), s.shape).astype(np.float64)
    if not (np.isfinite(s).all() and np.isfinite(y).all() and np.isfinite(e).all()):
        msg = "slip, ratio and sd must be finite"
        raise ValueError(msg)
    if s.min() < 0.0 or s.max() > 1.0:
        msg = f"slip must lie in [0, 1], got [{s.min():g}, {s.max():g}]"
        raise ValueError(msg)
    if not e.min() > 0.0:
        msg = f"sd must be > 0, got {e.min():g}"
        raise ValueError(msg)
    return s, y, e


def bin_points(
    slip: ArrayLike,
    ratio: ArrayLike,
    sd: ArrayLike,
    *,
    slip_resolution: float = SLIP_RESOLUTION,
) -> SlipBins:
    """Pool points of equal slip into bins (inverse-variance weighted means).

    Parameters
    ----------
    slip
        Slip S of each point [-], in [0, 1].
    ratio
        Net traction ratio DP/W of each point [-].
    sd
        Noise standard deviation of DP/W [-]: one per point or one for all, > 0.
    slip_resolution
        Bin width in slip [-]: points with the same ``floor(S / slip_resolution)``
        share a bin (default 1e-6: equal slips).

    Returns
    -------
    SlipBins
        One bin per distinct slip, ascending.

    Raises
    ------
    ValueError
        Lengths differ, a value is not finite, a slip is outside [0, 1] or an sd
        is not positive.
    """
    s, y, e = _points(slip, ratio, sd)
    keys = np.floor(s / slip_resolution).astype(np.int64)
    _, index = np.unique(keys, return_inverse=True)
    w = 1.0 / e**2
    wsum = np.bincount(index, weights=w)
    return SlipBins(
        slip=np.bincount(index, weights=w * s) / wsum,
        mean=np.bincount(index, weights=w * y) / wsum,
        se=1.0 / np.sqrt(wsum),
        count=np.bincount(index).astype(np.int64),
    )


MAX_CORRELATION = 1.0 - 1e-6
"""Largest lag-1 autocorrelation :func:`effective_sample_size` takes (its closed form
divides by ``1 - rho``; at this correlation it is within 1e-9 of its limit 1) [-]."""


def effective_sample_size(n: ArrayLike, rho: float) -> NDArray[np.float64]:
    r"""Return the effective sample size of the mean of ``n`` samples of an AR(1) series.

    The mean of ``n`` samples of a stationary series with variance
    :math:`\sigma^2` and lag-k autocorrelation :math:`\rho^k` (a first-order
    autoregression) has the variance

    .. math:: \operatorname{var}(\bar x) = \frac{\sigma^2}{n}\Big[1 + 2\sum_{k=1}^{n-1}
              \Big(1 - \frac{k}{n}\Big)\rho^k\Big]
              = \frac{\sigma^2}{n}\Big[\frac{1+\rho}{1-\rho}
              - \frac{2\rho(1-\rho^n)}{n(1-\rho)^2}\Big],

    that of ``n_eff = sigma^2 / var`` independent samples: ``n (1 - rho) / (1 + rho)``
    for a long series, 1 for ``rho -> 1`` (every sample the same). The closed
    form is taken for a real ``n`` too (a faded weight). A negative ``rho`` is
    taken as 0 (no narrower than independent samples) and a ``rho`` above
    :data:`MAX_CORRELATION` as that; the bracket is at least 1.

    Parameters
    ----------
    n
        Samples (or their faded weight) [-], > 0.
    rho
        Lag-1 autocorrelation of the samples [-].

    Returns
    -------
    numpy.ndarray
        The effective sample size [-], at most ``n``.

    Examples
    --------
    >>> effective_sample_size([1.0, 2.0, 1e6], 0.5).round(3).tolist()
    [1.0, 1.333, 333333.778]
    """
    size = np.asarray(n, dtype=np.float64)
    r = min(max(float(rho), 0.0), MAX_CORRELATION)
    bracket = (1.0 + r) / (1.0 - r) - 2.0 * r * (1.0 - r**size) / (size * (1.0 - r) ** 2)
    return np.asarray(size / np.maximum(bracket, 1.0), dtype=np.float64)


def _pooled(mean: NDArray[np.float64], se: NDArray[np.float64]) -> tuple[float, float]:
    """Inverse-variance pooled mean and its standard error."""
    w = 1.0 / se**2
    return float(np.sum(w * mean) / np.sum(w)), float(1.0 / math.sqrt(np.sum(w)))


def weighted_slope(
    slip: NDArray[np.float64], mean: NDArray[np.float64], se: NDArray[np.float64]
) -> tuple[float, float]:
    """Return the weighted least-squares slope d(DP/W)/dS [-] and its standard error.

    Parameters
    ----------
    slip, mean, se
        Bins' slips [-], mean DP/W [-] and standard errors [-] (at least two slips).

    Returns
    -------
    tuple of float
        The slope [-] and its standard error [-], weights ``1 / se^2``.
    """
    w = 1.0 / se**2
    x = slip - np.sum(w * slip) / np.sum(w)
    sxx = float(np.sum(w * x**2))
    return float(np.sum(w * x * mean) / sxx), 1.0 / math.sqrt(sxx)


def quadratic_apex(
    slip: NDArray[np.float64], mean: NDArray[np.float64], se: NDArray[np.float64]
) -> tuple[float, float, float] | None:
    r"""Return the apex of the weighted least-squares parabola through bins, with its error.

    The parabola :math:`m(S) = a + b x + c x^2`, ``x = S - S_bar`` (``S_bar`` the
    weighted mean slip, for conditioning), is fitted with weights ``1 / se^2``; its
    apex is at :math:`x^* = -b / (2c)` with the value :math:`m^* = a - b^2 / (4c)`,
    whose standard error is the delta method on the fit's covariance
    ``(X^T W X)^{-1}``, gradient :math:`(1, -b/(2c), b^2/(4c^2))` in ``(a, b, c)``.
    A smoothed maximum: it pools the bins near the top instead of picking the
    largest of their noisy means.

    Parameters
    ----------
    slip, mean, se
        Bins' slips [-], mean DP/W [-] and standard errors [-] (> 0).

    Returns
    -------
    tuple of float or None
        ``(S*, m*, se(m*))`` [-]: the apex's slip, its DP/W and that value's
        standard error. None when fewer than three distinct slips are given or
        the parabola is not concave (``c >= 0``: no maximum).
    """
    if np.unique(slip).size < 3:
        return None
    w = 1.0 / se**2
    centre = float(np.sum(w * slip) / np.sum(w))
    x = slip - centre
    design = np.column_stack((np.ones_like(x), x, x**2))
    cov = np.linalg.inv(design.T @ (w[:, None] * design))
    a, b, c = (float(v) for v in cov @ (design.T @ (w * mean)))
    if not c < 0.0:
        return None
    grad = np.array([1.0, -b / (2.0 * c), b * b / (4.0 * c * c)])
    value_se = math.sqrt(max(float(grad @ cov @ grad), 0.0))
    return centre - b / (2.0 * c), a - b * b / (4.0 * c), value_se


def _is_observed(bins: SlipBins, top: int, z: float) -> bool:
    """Apply the rule of :func:`observed_peak` to the maximum at bin ``top``."""
    beyond = slice(top + 1, None)
    n_beyond = bins.slip.size - top - 1
    if top == 0 or n_beyond == 0:
        return False
    if n_beyond >= 2:
        slope, slope_se = weighted_slope(bins.slip[beyond], bins.mean[beyond], bins.se[beyond])
        return slope - z * slope_se <= 0.0  # not rising significantly past the maximum
    m_beyond, se_beyond = _pooled(bins.mean[beyond], bins.se[beyond])
    return bool(m_beyond + z * se_beyond < bins.mean[top] - z * bins.se[top])


def observed_of_bins(bins: SlipBins, z: float) -> NetTractionPeak:
    """Return the model-free peak of points already binned (:func:`observed_peak`'s rule).

    Parameters
    ----------
    bins
        The points' bins (:func:`bin_points`).
    z
        Half-width of the intervals in standard errors.

    Returns
    -------
    NetTractionPeak
        With ``family = "observed"``.
    """
    n_points = int(bins.count.sum())
    top = int(np.argmax(bins.mean))
    lower = bins.mean - z * bins.se
    upper = bins.mean + z * bins.se
    mu_lo = float(lower.max())
    near = bins.slip[upper >= mu_lo]
    return NetTractionPeak(
        mu_peak=float(bins.mean[top]),
        mu_peak_lo=mu_lo,
        mu_peak_hi=float(upper.max()),
        slip_peak=float(bins.slip[top]),
        slip_peak_lo=float(near.min()),
        slip_peak_hi=float(near.max()),
        peak_observed=_is_observed(bins, top, z),
        family=OBSERVED,
        n_points=n_points,
    )


def observed_peak(
    slip: ArrayLike,
    ratio: ArrayLike,
    sd: ArrayLike,
    *,
    z: float = Z_DEFAULT,
    slip_resolution: float = SLIP_RESOLUTION,
) -> NetTractionPeak:
    r"""Find the model-free peak: the largest binned mean of DP/W, without a curve family.

    The points are pooled by slip (:func:`bin_points`): bin i has mean m_i and
    standard error se_i. The peak is the bin with the largest mean (the first
    one on a tie): ``mu_peak = m_top`` at ``slip_peak = S_top``.

    Interval (simultaneous over the bins, so it does not suffer from picking the
    largest of noisy means): ``mu_peak_lo = max_i(m_i - z se_i)`` and
    ``mu_peak_hi = max_i(m_i + z se_i)``; the slip interval spans every bin
    whose upper bound ``m_i + z se_i`` reaches ``mu_peak_lo`` (the bins that may
    hold the maximum).

    ``peak_observed`` is True when all of these hold:

    1. the maximum is inside the observed slip range: there are bins below and
       above ``slip_peak``;
    2. past the maximum the curve is turned over or flat within noise:

       * with two or more bins past the maximum, their weighted least-squares
         slope is not significantly positive (``slope - z se_slope <= 0``);
       * with one bin past it, that bin is significantly lower:
         ``m_next + z se_next < m_top - z se_top``.

    Parameters
    ----------
    slip
        Slip S of each point [-], in [0, 1].
    ratio
        Net traction ratio DP/W of each point [-].
    sd
        Noise standard deviation of DP/W [-]: one per point or one for all, > 0.
    z
        Half-width of the intervals in standard errors (default 2, about 95 %).
    slip_resolution
        Bin width in slip [-] (:func:`bin_points`).

    Returns
    -------
    NetTractionPeak
        With ``family = "observed"``.
    """
    bins = bin_points(slip, ratio, sd, slip_resolution=slip_resolution)
    return observed_of_bins(bins, z)


def brixius_net_traction(
    slip: ArrayLike, bn: float, c3: float, coefficients: BrixiusCoefficients = BIAS_PLY
) -> NDArray[np.float64]:
    r"""Brixius net traction NT/W (paper eq. 5) with the slip-shape coefficient C3 free.

    .. math:: NT/W = C_1(1-e^{-C_2 B_n})(1-e^{-C_3 S}) - \frac{C_5}{B_n}
              - \frac{C_6 S}{\sqrt{B_n}}

    Parameters
    ----------
    slip
        Slip S [-], in [0, 1].
    bn
        Mobility number Bn [-], > 0.
    c3
        Slip-shape coefficient C3 [-], > 0 (in place of ``coefficients.c3``).
    coefficients
        The other coefficients (default: the paper's bias-ply set).

    Returns
    -------
    numpy.ndarray
        NT/W [-] at each slip.
    """
    c = replace(coefficients, c3=c3)
    return np.asarray(friction_coefficient(np.asarray(slip, dtype=np.float64), bn, c), np.float64)


def saturating_net_traction(slip: ArrayLike, a: float, k: float, c: float) -> NDArray[np.float64]:
    r"""Exponential saturation of net traction, ``NT/W = a (1 - e^{-k S}) - c``.

    A plateau family (no decline past the peak): a [-] is the rise, k [-] the
    slip rate and c [-] the resistance at zero slip.

    Parameters
    ----------
    slip
        Slip S [-].
    a, k, c
        Rise a [-], rate k [-] (> 0) and offset c [-].

    Returns
    -------
    numpy.ndarray
        NT/W [-] at each slip.
    """
    s = np.asarray(slip, dtype=np.float64)
    return np.asarray(a * -np.expm1(-k * s) - c, dtype=np.float64)


def hyperbolic_net_traction(slip: ArrayLike, a: float, s0: float, c: float) -> NDArray[np.float64]:
    r"""Hyperbolic saturation of net traction, ``NT/W = a S / (s0 + S) - c``.

    A plateau family with a slow tail (its approach to the plateau goes as 1/S,
    like the integrated Janosi-Hanamoto shear of a long contact, where the
    exponential family saturates fast): a [-] is the rise, s0 [-] the slip of
    half the rise, c [-] the resistance at zero slip.

    Parameters
    ----------
    slip
        Slip S [-], >= 0.
    a, s0, c
        Rise a [-], half-rise slip s0 [-] (> 0) and offset c [-].

    Returns
    -------
    numpy.ndarray
        NT/W [-] at each slip.
    """
    s = np.asarray(slip, dtype=np.float64)
    return np.asarray(a * s / (s0 + s) - c, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class CurveFit:
    """One curve family fitted by weighted least squares, and its extrapolated peak.

    Attributes
    ----------
    family
        The family (:data:`FAMILIES`).
    params
        Fitted parameters: ``(Bn, C3)`` for ``"brixius"``, ``(a, k, c)`` for
        ``"saturating"``, ``(a, s0, c)`` for ``"hyperbolic"``.
    chi2
        Weighted residual sum of squares, ``sum((f(S_i) - m_i)^2 / se_i^2)`` [-].
    aic
        Akaike's criterion with known noise, ``chi2 + 2 * len(params)``.
    mu_peak, mu_peak_se
        The curve's maximum over S in [0, 1] [-] and its standard error (delta
        method on the fit's covariance).
    slip_peak, slip_peak_se
        Its slip [-] and standard error. For ``"brixius"`` the exact peak of eq. 5
        (:func:`~terratrac.models.brixius.traction_peak`); for ``"saturating"``
        and ``"hyperbolic"`` (no interior maximum; the maximum over [0, 1] is at
        S = 1) the slip where they reach :data:`SATURATION_FRACTION` of their
        rise, ``ln(20) / k`` and ``19 s0``, at most 1. ``slip_peak = 1`` means the
        curve is still rising at full slip (:attr:`peaks_in_domain` False).
    """

    family: Family
    params: tuple[float, ...]
    chi2: float
    aic: float
    mu_peak: float
    mu_peak_se: float
    slip_peak: float
    slip_peak_se: float

    @property
    def peaks_in_domain(self) -> bool:
        """Whether the curve reaches its peak at a slip below 1.

        True when ``slip_peak < 1``: Brixius' maximum is interior, a plateau family
        reaches :data:`SATURATION_FRACTION` of its rise before full slip. False: the
        curve is still rising at S = 1, and its maximum over [0, 1] is where the slip
        domain ends, not a peak of the curve.
        """
        return self.slip_peak < 1.0

    def curve(self, slip: ArrayLike) -> NDArray[np.float64]:
        """Evaluate the fitted NT/W [-] at the slips ``slip`` [-].

        Parameters
        ----------
        slip
            Slip S [-].

        Returns
        -------
        numpy.ndarray
            NT/W [-].
        """
        return _SPECS[self.family].curve(np.asarray(slip, dtype=np.float64), self.params)


Params = tuple[float, ...]


@dataclass(frozen=True, slots=True)
class _Spec:
    """A family: its curve, its compiled fit's code (``net_fit``, with its peak), box, starts."""

    curve: Callable[[NDArray[np.float64], Params], NDArray[np.float64]]
    to_params: Callable[[NDArray[np.float64]], Params]
    code: int
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    starts: tuple[tuple[float, ...], ...]


_SPECS: dict[Family, _Spec] = {
    # fitted in (ln Bn, ln C3)
    "brixius": _Spec(
        curve=lambda s, p: brixius_net_traction(s, p[0], p[1]),
        to_params=lambda x: (math.exp(x[0]), math.exp(x[1])),
        code=net_fit.BRIXIUS,
        lower=(math.log(0.1), math.log(0.1)),
        upper=(math.log(1e4), math.log(1e3)),
        starts=tuple(
            (math.log(bn), math.log(c3)) for bn in (3.0, 15.0, 80.0) for c3 in (3.0, 10.0, 30.0)
        ),
    ),
    # fitted in (a, ln k, c)
    "saturating": _Spec(
        curve=lambda s, p: saturating_net_traction(s, p[0], p[1], p[2]),
        to_params=lambda x: (float(x[0]), math.exp(x[1]), float(x[2])),
        code=net_fit.SATURATING,
        lower=(0.0, math.log(0.05), -2.0),
        upper=(10.0, math.log(500.0), 2.0),
        starts=(),  # the profile over the rate (net_fit.profile_start) instead
    ),
    # fitted in (a, ln s0, c)
    "hyperbolic": _Spec(
        curve=lambda s, p: hyperbolic_net_traction(s, p[0], p[1], p[2]),
        to_params=lambda x: (float(x[0]), math.exp(x[1]), float(x[2])),
        code=net_fit.HYPERBOLIC,
        lower=(0.0, math.log(1e-3), -2.0),
        upper=(10.0, math.log(10.0), 2.0),
        starts=(),  # the profile over the half-rise slip instead
    ),
}


def solved_fit(
    family: Family, x: NDArray[np.float64], jac: NDArray[np.float64], cost: float
) -> CurveFit:
    """Return the fit of a family at its least-squares minimum, with its peak's errors.

    Parameters
    ----------
    family
        The family.
    x
        The minimum in the fit's coordinates.
    jac
        The weighted residuals' Jacobian at ``x``, shape ``(bins, len(x))``.
    cost
        The cost ``1/2 chi2`` at ``x`` [-].

    Returns
    -------
    CurveFit
        The parameters, chi2, AIC and the extrapolated peak; the covariance is
        ``pinv(J^T J)``, carried to (mu_p, S_p) by the delta method
        (:func:`~terratrac.estimation.net_fit.peak_errors`, run as plain Python:
        the reference the compiled fit is held to).
    """
    x = np.asarray(x, dtype=np.float64)
    jac = np.asarray(jac, dtype=np.float64)
    peak = np.empty(4)
    net_fit.peak_errors(_SPECS[family].code, x, _BRIXIUS_CONSTANTS, jac.T @ jac, peak)
    return _curve_fit(family, x, cost, peak)


def _curve_fit(
    family: Family, x: NDArray[np.float64], cost: float, peak: NDArray[np.float64]
) -> CurveFit:
    """Return the :class:`CurveFit` of a minimum ``x``, its cost and its peak with errors."""
    params = _SPECS[family].to_params(x)
    chi2 = 2.0 * float(cost)
    return CurveFit(
        family=family,
        params=params,
        chi2=chi2,
        aic=chi2 + 2.0 * len(params),
        mu_peak=float(peak[0]),
        mu_peak_se=float(peak[1]),
        slip_peak=float(peak[2]),
        slip_peak_se=float(peak[3]),
    )


_BRIXIUS_CONSTANTS = np.array([BIAS_PLY.c1, BIAS_PLY.c2, BIAS_PLY.c5, BIAS_PLY.c6])
"""Eq. 5's coefficients held fixed in the ``"brixius"`` fit, ``(C1, C2, C5, C6)``."""


def fit_binned(family: Family, bins: SlipBins) -> CurveFit:
    """Fit one family to points already binned (:func:`fit_family`, without its checks).

    Parameters
    ----------
    family
        The family (:data:`FAMILIES`).
    bins
        The points' bins (:func:`bin_points`), at least as many as the family has
        parameters.

    Returns
    -------
    CurveFit
        The fit and its extrapolated peak.
    """
    spec = _SPECS[family]
    x = np.empty(len(spec.lower))
    jac = np.empty((bins.slip.size, x.size + 1))
    peak = np.empty(4)
    cost = net_fit.fit_kernel()(
        spec.code,
        np.ascontiguousarray(bins.slip),
        np.ascontiguousarray(bins.mean),
        np.ascontiguousarray(bins.se),
        _BRIXIUS_CONSTANTS,
        np.array(spec.starts, dtype=np.float64).reshape(-1, x.size),
        np.array(spec.lower),
        np.array(spec.upper),
        x,
        jac,
        peak,
    )
    return _curve_fit(family, x, cost, peak)


def fit_family(
    family: Family,
    slip: ArrayLike,
    ratio: ArrayLike,
    sd: ArrayLike,
    *,
    slip_resolution: float = SLIP_RESOLUTION,
) -> CurveFit:
    """Fit one curve family to (slip, DP/W) points by weighted least squares.

    The points are binned (:func:`bin_points`) and the family fitted to the bin
    means weighted by their standard errors by the compiled bounded
    Levenberg-Marquardt of :mod:`terratrac.estimation.net_fit` (exact
    Jacobians, within bounds; eq. 5 from nine starts and the best point of a
    grid over its box, the two plateau families from the best point of their
    profile over the rate, where their rise and offset are solved exactly; the
    lowest cost is kept). Its tolerances are the 1e-14 (relative cost decrease, step and
    gradient) the fit had under SciPy's trust-region reflective
    ``least_squares``, which the tests use as the independent optimiser. The
    parameters' covariance is ``pinv(J^T J)`` with the exact Jacobian at the
    minimum. Families:

    * ``"brixius"``: :func:`brixius_net_traction`, Bn in [0.1, 1e4] and C3 in
      [0.1, 1e3] free, the other coefficients the paper's bias-ply set;
    * ``"saturating"``: :func:`saturating_net_traction`, a in [0, 10], k in
      [0.05, 500], c in [-2, 2];
    * ``"hyperbolic"``: :func:`hyperbolic_net_traction`, a in [0, 10], s0 in
      [1e-3, 10], c in [-2, 2].

    Parameters
    ----------
    family
        The family.
    slip
        Slip S of each point [-], in [0, 1].
    ratio
        Net traction ratio DP/W of each point [-].
    sd
        Noise standard deviation of DP/W [-]: one per point or one for all, > 0.
    slip_resolution
        Bin width in slip [-].

    Returns
    -------
    CurveFit
        The fit and its extrapolated peak.

    Raises
    ------
    ValueError
        Bad points (:func:`bin_points`), an unknown family, or fewer bins than
        the family has parameters.
    """
    if family not in _SPECS:
        msg = f"family must be one of {', '.join(FAMILIES)}, got {family!r}"
        raise ValueError(msg)
    bins = bin_points(slip, ratio, sd, slip_resolution=slip_resolution)
    n_params = len(_SPECS[family].lower)
    if bins.slip.size < n_params:
        msg = f"the {family} family needs {n_params} distinct slips, got {bins.slip.size}"
        raise ValueError(msg)
    return fit_binned(family, bins)


def akaike_weights(aic: ArrayLike) -> NDArray[np.float64]:
    r"""Return the Akaike weights of candidate models from their AIC values.

    .. math:: w_i = \frac{e^{-(AIC_i - AIC_{min})/2}}{\sum_j e^{-(AIC_j - AIC_{min})/2}}

    the relative likelihood of each model given the data, normalised over the
    candidates (Burnham and Anderson, *Model Selection and Multimodel
    Inference*, 2002, sec. 2.9).

    Parameters
    ----------
    aic
        AIC of each candidate [-] (finite, at least one).

    Returns
    -------
    numpy.ndarray
        The weights [-], non-negative, summing to 1.
    """
    a = np.asarray(aic, dtype=np.float64).ravel()
    w = np.exp(-0.5 * (a - a.min()))
    return np.asarray(w / w.sum(), dtype=np.float64)


def net_traction_peak(
    slip: ArrayLike,
    ratio: ArrayLike,
    sd: ArrayLike,
    *,
    z: float = Z_DEFAULT,
    slip_resolution: float = SLIP_RESOLUTION,
) -> NetTractionPeak:
    """Estimate the soil's peak from (slip, DP/W) points: observed, else extrapolated.

    When :func:`observed_peak` sees the peak (``peak_observed``), that model-free
    estimate is returned. Otherwise every family of :data:`FAMILIES` with no
    more parameters than distinct slips is fitted (:func:`fit_family`), and:

    * the point is the Akaike-weighted average (:func:`akaike_weights` of the
      fits' AIC) of the extrapolated peaks of the families that reach their peak
      below full slip (:attr:`CurveFit.peaks_in_domain`), renormalised over
      them. ``mu_peak`` is that average of their mu_p, but not below the
      observed maximum bin mean; ``slip_peak`` the same average of their S_p;
      ``family`` the one with the largest weight among them (the first of
      :data:`FAMILIES` on a tie). When none does, the data place no peak (below):
      the point is the observed one, ``mu_peak`` and ``slip_peak`` of the largest
      bin and ``family`` ``"observed"``, what has been seen, with the intervals
      below (their upper ends from the families);
    * ``mu_peak_lo`` is the observed floor, the observed peak's ``mu_peak_lo``;
    * ``mu_peak_hi`` is the largest ``mu_peak + z mu_peak_se`` over all the
      fitted families, those still rising at full slip too (and at least the
      observed peak's ``mu_peak_hi``): the upper confidence bound of the more
      optimistic extrapolation;
    * ``slip_peak_lo`` is the smaller of the observed peak's ``slip_peak_lo``
      and ``slip_peak``; ``slip_peak_hi`` the largest ``S_p + z se`` over the
      families, at most 1.

    Why the point is not simply the lowest-AIC family's maximum:

    * a family still rising at S = 1 has no peak the data place: its maximum
      over [0, 1] is its value where the slip domain ends, a continuation of the
      observed rise out to full spin. From points at low slip that rise nearly
      linearly, the two-parameter Brixius fit (C3 small: a straight line) or a
      plateau family far from its plateau carry the rise to S = 1, several times
      the observed slip range away (on the smooth KLS-1 wheel, from S <= 0.3, a
      DP/W of 0.15 where 0.04 was measured; on simulated drives that stay below
      S = 0.1, DP/W above 2). Such a family can still be the truth (a curve that
      rises to full spin), so it keeps its place in the interval's upper bound,
      but it gives no point (when every family is such, their maxima at S = 1
      were 2.5-5 times the truth on Bekker-Wong drives that never passed the
      peak; the largest bin is the answer that stays within the data);
    * AIC ranks the families but, with a handful of bins, rarely by much (three
      families fit three points about equally well): picking the best one makes
      the point jump between families' extrapolations, far apart, on a change of
      the data within its noise. The Akaike-weighted average is the estimate that
      carries that model-selection uncertainty (Burnham and Anderson 2002, sec.
      4.2); it is the best family's maximum when that family holds all the weight.

    With fewer distinct slips than any family needs, the observed peak is
    returned as it is (``peak_observed`` False, ``family = "observed"``).

    Parameters
    ----------
    slip
        Slip S of each point [-], in [0, 1].
    ratio
        Net traction ratio DP/W of each point [-].
    sd
        Noise standard deviation of DP/W [-]: one per point or one for all, > 0.
    z
        Half-width of the intervals in standard errors (default 2).
    slip_resolution
        Bin width in slip [-] (:func:`bin_points`).

    Returns
    -------
    NetTractionPeak
        The estimate and its intervals.
    """
    return peak_of_bins(bin_points(slip, ratio, sd, slip_resolution=slip_resolution), z=z)


def peak_of_bins(bins: SlipBins, *, z: float = Z_DEFAULT) -> NetTractionPeak:
    """Return :func:`net_traction_peak`'s estimate from points already binned.

    Parameters
    ----------
    bins
        The points' bins (:func:`bin_points`).
    z
        Half-width of the intervals in standard errors (default 2).

    Returns
    -------
    NetTractionPeak
        The estimate and its intervals.
    """
    observed = observed_of_bins(bins, z)
    if observed.peak_observed:
        return observed
    fits = [
        fit_binned(family, bins)
        for family in FAMILIES
        if len(_SPECS[family].lower) <= bins.slip.size
    ]
    if not fits:
        return observed
    mu_peak_hi = max(observed.mu_peak_hi, *(f.mu_peak + z * f.mu_peak_se for f in fits))
    slip_peak_hi = min(1.0, max(f.slip_peak + z * f.slip_peak_se for f in fits))
    point = [f for f in fits if f.peaks_in_domain]
    if not point:
        return replace(
            observed, mu_peak_hi=mu_peak_hi, slip_peak_hi=max(slip_peak_hi, observed.slip_peak_hi)
        )
    weight = akaike_weights([f.aic for f in point])
    slip_peak = float(weight @ np.array([f.slip_peak for f in point]))
    return NetTractionPeak(
        mu_peak=max(float(weight @ np.array([f.mu_peak for f in point])), observed.mu_peak),
        mu_peak_lo=observed.mu_peak_lo,
        mu_peak_hi=mu_peak_hi,
        slip_peak=slip_peak,
        slip_peak_lo=min(observed.slip_peak_lo, slip_peak),
        slip_peak_hi=slip_peak_hi,
        peak_observed=False,
        family=point[int(np.argmax(weight))].family,
        n_points=observed.n_points,
    )
