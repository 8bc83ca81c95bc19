r"""The net-traction families' weighted least squares, compiled: a bounded Levenberg-Marquardt.

:func:`~terratrac.estimation.net_traction.fit_family` fits a curve family of
NT/W(S) to slip bins (means ``m_i`` with standard errors ``se_i``) by minimising
``1/2 sum r_i^2``, ``r_i = (f(S_i; x) - m_i) / se_i``, over a box of the fit's
coordinates ``x``. The bins are few (at most one per ``net.slip_bin``) and the
families have two or three parameters, so the work of a fit is its
iterations, not its arithmetic: this module runs them compiled
(:func:`fit_kernel`), with the families' exact Jacobians (:func:`model`).

The fit (:func:`fit_bins`) descends from each of the family's starts and from
one point found by a scan of the whole box, keeps the lowest cost, and writes
that minimum's peak with its standard errors (:func:`peak_errors`: the
covariance ``pinv(J^T J)`` and the delta method), so that a refit's fits are
one compiled call each:

* eq. 5 (:data:`BRIXIUS`): its nine starts and the best point of a
  :data:`GRID_POINTS` x :data:`GRID_POINTS` grid over ``(ln Bn, ln C3)``
  (:func:`grid_start`);
* the plateau families (:data:`SATURATING`, :data:`HYPERBOLIC`): no starts, the
  best point of their profile over the rate (:func:`profile_start`): ``a`` and
  ``c`` enter linearly, so at each of :data:`PROFILE_POINTS` rates their
  bounded weighted least squares is solved exactly. This replaces the three
  starts of the SciPy fit, whose descents crawl along the valley of a
  rate and a rise the bins cannot tell apart (hundreds of steps), and end in a
  worse local minimum on some bins.

The descent (:func:`descend`) is Levenberg-Marquardt with Marquardt's scaling
``diag(J^T J)``, projected on the box: a coordinate at a bound whose gradient
pushes it out is held there, the others take the damped Gauss-Newton step,
clipped into the box. A step is kept when it lowers the cost; the damping
then falls threefold where the decrease is more than 3/4 of the one the
Gauss-Newton model predicts (:func:`predicted_decrease`) and doubles where it
is less than 1/4, and a refused step raises it tenfold. The descent stops when
a kept step that the model predicted well (more than 1/4) lowers the cost by
at most :data:`FTOL` of it, a kept step moves no coordinate by more than
:data:`XTOL` of its size, the projected gradient is below :data:`GTOL` of
``|J| |r|``, no damping up to :data:`MAX_DAMPING` lowers the cost, or after
:data:`MAX_ITERATIONS` steps. These are the tolerances the fits had under
SciPy's trust-region reflective ``least_squares`` (1e-14 each, the same
meaning), so where both optimisers reach one minimum they stop at it to
within them.

Families (their codes, coordinates and exact derivatives):

* :data:`BRIXIUS`: eq. 5 in ``x = (ln Bn, ln C3)``, the other coefficients
  ``c = (C1, C2, C5, C6)``:
  ``f = C1 (1 - e^{-C2 Bn}) (1 - e^{-C3 S}) - C5/Bn - C6 S / sqrt(Bn)``;
* :data:`SATURATING`: ``f = a (1 - e^{-k S}) - c`` in ``x = (a, ln k, c)``;
* :data:`HYPERBOLIC`: ``f = a S / (s0 + S) - c`` in ``x = (a, ln s0, c)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol, cast

import numpy as np

from terratrac.jit import compiled, kernel
from terratrac.models.arrays import FloatArray
from terratrac.models.scalar import traction_peak_of, traction_peak_parts_of

BRIXIUS = 0
"""Code of eq. 5 with Bn and C3 free."""
SATURATING = 1
"""Code of the exponential saturation ``a (1 - e^{-k S}) - c``."""
HYPERBOLIC = 2
"""Code of the hyperbolic saturation ``a S / (s0 + S) - c``."""

FTOL = 1e-14
"""Relative decrease of the cost below which a kept step ends the descent [-]."""
XTOL = 1e-14
"""Relative step below which a kept step ends the descent [-]."""
GTOL = 1e-14
"""Projected gradient, relative to ``|J| |r|``, below which the descent ends [-]."""
MAX_ITERATIONS = 2000
"""Most kept or refused steps of one descent."""
GRID_POINTS = 16
"""Values of each coordinate of a two-parameter family's grid (:func:`grid_start`)."""
PROFILE_POINTS = 64
"""Rates of a plateau family's profile (:func:`profile_start`), evenly over its range."""
MAX_DAMPING = 1e16
"""Damping (relative to Marquardt's scaling) past which no step is sought [-]."""
SATURATION_FRACTION = 0.95
"""The plateau families' S_p: the slip where they reach this fraction of their rise."""
PEAK_STEP = 1e-6
"""Central-difference step of the peak's gradient in the fit's coordinates, relative to
``1 + |x_j|`` (:func:`peak_errors`): the peaks are smooth closed forms, so its truncation
error (~1e-12) and its rounding error (~eps / 1e-6 = 2e-10) stay far below any standard
error they are carried into."""


def model(code: int, x: FloatArray, consts: FloatArray, s: FloatArray, jac: FloatArray) -> None:
    """Write each bin's derivatives of the family's curve into ``jac`` (module docstring).

    Parameters
    ----------
    code
        The family (:data:`BRIXIUS`, :data:`SATURATING` or :data:`HYPERBOLIC`).
    x
        The fit's coordinates.
    consts
        Eq. 5's fixed coefficients ``(C1, C2, C5, C6)`` (read by :data:`BRIXIUS`).
    s
        The bins' slips S [-], in [0, 1].
    jac
        Output, shape ``(bins, len(x) + 1)``: column 0 the curve f(S) [-], column
        ``1 + j`` its derivative in ``x[j]``.
    """
    if code == BRIXIUS:
        bn = math.exp(x[0])
        c3 = math.exp(x[1])
        c1, c2, c5, c6 = consts[0], consts[1], consts[2], consts[3]
        # the bin-free terms once (friction_coefficient_of's operation order, so the
        # curve is the same floats as eq. 5's): A, C5 / Bn, sqrt(Bn) and dA/d ln Bn's
        rise = c1 * -math.expm1(-c2 * bn)
        root = math.sqrt(bn)
        floor = c5 / bn
        d_rise = bn * c1 * c2 * math.exp(-c2 * bn)
        d_floor = bn * (c5 / bn**2)
        d_slope = 0.5 * c6 / root
        for i in range(s.size):
            g = -math.expm1(-c3 * s[i])
            jac[i, 0] = rise * g - (floor + c6 * s[i] / root)
            jac[i, 1] = d_rise * g + d_floor + d_slope * s[i]
            # e^{-C3 S} as 1 - g: exact to eps / e^{-C3 S} of itself, and where that is
            # large the term is below 1e-8 of the others
            jac[i, 2] = c3 * rise * s[i] * (1.0 - g)
    elif code == SATURATING:
        a, k, c = x[0], math.exp(x[1]), x[2]
        for i in range(s.size):
            g = -math.expm1(-k * s[i])
            jac[i, 0] = a * g - c
            jac[i, 1] = g
            jac[i, 2] = k * a * s[i] * math.exp(-k * s[i])
            jac[i, 3] = -1.0
    else:
        a, s0, c = x[0], math.exp(x[1]), x[2]
        for i in range(s.size):
            q = s[i] / (s0 + s[i])
            jac[i, 0] = a * q - c
            jac[i, 1] = q
            jac[i, 2] = -a * q * s0 / (s0 + s[i])
            jac[i, 3] = -1.0


def residuals(
    code: int,
    x: FloatArray,
    consts: FloatArray,
    s: FloatArray,
    m: FloatArray,
    se: FloatArray,
    jac: FloatArray,
    r: FloatArray,
) -> float:
    """Write the weighted residuals and their Jacobian at ``x``; return the cost.

    ``r_i = (f(S_i) - m_i) / se_i`` into ``r`` and ``dr_i/dx_j`` into ``jac[:, 1 + j]``
    (:func:`model`'s columns, divided by ``se_i``).

    Returns
    -------
    float
        The cost ``1/2 sum r_i^2`` [-].
    """
    model(code, x, consts, s, jac)
    cost = 0.0
    for i in range(s.size):
        r[i] = (jac[i, 0] - m[i]) / se[i]
        cost += 0.5 * r[i] * r[i]
        for j in range(1, jac.shape[1]):
            jac[i, j] = jac[i, j] / se[i]
    return cost


def damped_step(
    a: FloatArray, g: FloatArray, scale: FloatArray, free: FloatArray, damping: float, d: FloatArray
) -> bool:
    """Solve ``(A + damping diag(scale)) d = -g`` over the free coordinates, by Cholesky.

    Parameters
    ----------
    a
        ``J^T J``, shape ``(p, p)``.
    g
        The gradient ``J^T r``.
    scale
        Marquardt's scaling (positive).
    free
        1.0 for a coordinate that moves, 0.0 for one held at its bound.
    damping
        The damping [-].
    d
        Output: the step (0 for the held coordinates).

    Returns
    -------
    bool
        False when the damped matrix is not positive definite (no step).
    """
    p = g.size
    low = np.zeros((p, p))
    for i in range(p):
        d[i] = 0.0
    for i in range(p):
        if free[i] == 0.0:
            continue
        for j in range(i + 1):
            if free[j] == 0.0:
                continue
            total = a[i, j] + (damping * scale[i] if i == j else 0.0)
            for k in range(j):
                total -= low[i, k] * low[j, k]
            if i == j:
                if not total > 0.0:
                    return False
                low[i, i] = math.sqrt(total)
            else:
                low[i, j] = total / low[j, j]
    for i in range(p):  # forward: L y = -g
        if free[i] != 0.0:
            total = -g[i]
            for k in range(i):
                total -= low[i, k] * d[k]
            d[i] = total / low[i, i]
    for i in range(p - 1, -1, -1):  # back: L^T d = y
        if free[i] != 0.0:
            total = d[i]
            for k in range(i + 1, p):
                total -= low[k, i] * d[k]
            d[i] = total / low[i, i]
    return True


def predicted_decrease(a: FloatArray, g: FloatArray, x: FloatArray, trial: FloatArray) -> float:
    """Return the cost's decrease the Gauss-Newton model predicts for the step ``trial - x``.

    ``-(g . d + d^T A d / 2)`` with ``d = trial - x`` (the clipped step), ``A = J^T J``
    and ``g = J^T r`` at ``x``.
    """
    p = g.size
    total = 0.0
    for i in range(p):
        di = trial[i] - x[i]
        quad = 0.0
        for j in range(p):
            quad += a[i, j] * (trial[j] - x[j])
        total += g[i] * di + 0.5 * di * quad
    return -total


def descend(
    code: int,
    x: FloatArray,
    consts: FloatArray,
    s: FloatArray,
    m: FloatArray,
    se: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    jac: FloatArray,
) -> float:
    """Run the bounded Levenberg-Marquardt descent from ``x`` (module docstring), in place.

    Parameters
    ----------
    code
        The family.
    x
        The start, clipped into the box; on return the minimum.
    consts
        Eq. 5's fixed coefficients (:func:`model`).
    s, m, se
        The bins' slips [-], mean DP/W [-] and standard errors [-].
    lower, upper
        The box of ``x``.
    jac
        Output: :func:`residuals`' columns at the returned ``x``.

    Returns
    -------
    float
        The cost ``1/2 sum r_i^2`` at the returned ``x``.
    """
    p = x.size
    n = s.size
    for j in range(p):
        x[j] = min(max(x[j], lower[j]), upper[j])
    r = np.empty(n)
    trial_r = np.empty(n)
    trial_jac = np.empty_like(jac)
    trial = np.empty(p)
    a = np.empty((p, p))
    g = np.empty(p)
    scale = np.empty(p)
    free = np.empty(p)
    d = np.empty(p)
    cost = residuals(code, x, consts, s, m, se, jac, r)
    damping = 1e-3
    iterations = 0
    while iterations < MAX_ITERATIONS:
        r_norm = math.sqrt(2.0 * cost)
        g_max = 0.0
        big = 0.0
        for i in range(p):
            total = 0.0
            col = 0.0
            for k in range(n):
                total += jac[k, 1 + i] * r[k]
                col += jac[k, 1 + i] * jac[k, 1 + i]
            g[i] = total
            a[i, i] = col
            for j in range(i):
                cross = 0.0
                for k in range(n):
                    cross += jac[k, 1 + i] * jac[k, 1 + j]
                a[i, j] = cross
                a[j, i] = cross
            held = (x[i] <= lower[i] and total > 0.0) or (x[i] >= upper[i] and total < 0.0)
            free[i] = 0.0 if held else 1.0
            if not held:
                g_max = max(g_max, abs(total))
            big = max(big, math.sqrt(col))
        if g_max <= GTOL * big * r_norm:
            return cost
        for i in range(p):
            scale[i] = max(a[i, i], 1e-30 * big * big, 1e-300)
        kept = False
        while iterations < MAX_ITERATIONS and damping <= MAX_DAMPING:
            iterations += 1
            if damped_step(a, g, scale, free, damping, d):
                step = 0.0
                size = 0.0
                for j in range(p):
                    trial[j] = min(max(x[j] + d[j], lower[j]), upper[j])
                    step = max(step, abs(trial[j] - x[j]))
                    size = max(size, abs(x[j]))
                trial_cost = residuals(code, trial, consts, s, m, se, trial_jac, trial_r)
                if trial_cost < cost:
                    ratio = (cost - trial_cost) / predicted_decrease(a, g, x, trial)
                    done = (cost - trial_cost <= FTOL * cost and ratio > 0.25) or (
                        step <= XTOL * (XTOL + size)
                    )
                    cost = trial_cost
                    x[:] = trial
                    r[:] = trial_r
                    jac[:, :] = trial_jac
                    if ratio > 0.75:
                        damping = max(damping / 3.0, 1e-15)
                    elif ratio < 0.25:
                        damping *= 2.0
                    if done:
                        return cost
                    kept = True
                    break
            damping *= 10.0
        if not kept:
            return cost
    return cost


def profile_start(
    code: int,
    consts: FloatArray,
    s: FloatArray,
    m: FloatArray,
    se: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    x: FloatArray,
) -> None:
    """Write into ``x`` the best point of a plateau family's profile over its rate.

    For :data:`SATURATING` and :data:`HYPERBOLIC`, ``f = a phi(S; x_1) - c`` is
    linear in ``a`` and ``c``: at each of :data:`PROFILE_POINTS` values of ``x_1``
    evenly over its range, the weighted least squares in ``(a, c)`` within their
    box is solved exactly (the unconstrained solution where it is inside, else
    the best of the four edges, each a clipped one-dimensional fit), and the
    point with the lowest cost is written.
    """
    n = s.size
    jac = np.empty((n, 4))
    here = np.empty(3)
    best = math.inf
    for k in range(PROFILE_POINTS):
        here[0] = 1.0
        here[1] = lower[1] + (upper[1] - lower[1]) * k / (PROFILE_POINTS - 1)
        here[2] = 0.0
        model(code, here, consts, s, jac)
        sw = sp = spp = sm = spm = 0.0
        for i in range(n):
            w = 1.0 / (se[i] * se[i])
            phi = jac[i, 1]
            sw += w
            sp += w * phi
            spp += w * phi * phi
            sm += w * m[i]
            spm += w * phi * m[i]
        det = spp * sw - sp * sp
        pairs = np.empty((5, 2))
        pairs[0, 0] = (spm * sw - sp * sm) / det if det > 0.0 else math.nan
        pairs[0, 1] = (spm * sp - spp * sm) / det if det > 0.0 else math.nan
        for e in range(2):
            a = lower[0] if e == 0 else upper[0]
            pairs[1 + e, 0] = a
            pairs[1 + e, 1] = min(max((a * sp - sm) / sw, lower[2]), upper[2])
            c = lower[2] if e == 0 else upper[2]
            pairs[3 + e, 0] = (
                min(max((spm + c * sp) / spp, lower[0]), upper[0]) if spp > 0.0 else lower[0]
            )
            pairs[3 + e, 1] = c
        for q in range(5):
            a, c = pairs[q, 0], pairs[q, 1]
            if not (lower[0] <= a <= upper[0] and lower[2] <= c <= upper[2]):
                continue  # the unconstrained solution outside the box (or none)
            cost = 0.0
            for i in range(n):
                res = (a * jac[i, 1] - c - m[i]) / se[i]
                cost += 0.5 * res * res
            if cost < best:
                best = cost
                x[0] = a
                x[1] = here[1]
                x[2] = c


def grid_start(
    consts: FloatArray,
    s: FloatArray,
    m: FloatArray,
    se: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    x: FloatArray,
) -> None:
    """Write into ``x`` the lowest-cost point of a grid over eq. 5's box (:data:`BRIXIUS`).

    :data:`GRID_POINTS` values of each coordinate, ln Bn and ln C3, evenly over
    its range (both ends included). Each point's cost is :func:`residuals`' (the
    same floats), with the curve's slip terms ``1 - e^{-C3 S}`` computed once
    per value of C3 and its load terms once per value of Bn: the scan is then
    arithmetic, not :data:`GRID_POINTS` squared evaluations of every bin's
    exponentials.
    """
    n = s.size
    c1, c2, c5, c6 = consts[0], consts[1], consts[2], consts[3]
    ln_c3 = np.empty(GRID_POINTS)
    rises = np.empty((GRID_POINTS, n))
    for v in range(GRID_POINTS):
        ln_c3[v] = lower[1] + (upper[1] - lower[1]) * v / (GRID_POINTS - 1)
        c3 = math.exp(ln_c3[v])
        for i in range(n):
            rises[v, i] = -math.expm1(-c3 * s[i])
    best = math.inf
    for u in range(GRID_POINTS):
        ln_bn = lower[0] + (upper[0] - lower[0]) * u / (GRID_POINTS - 1)
        bn = math.exp(ln_bn)
        rise = c1 * -math.expm1(-c2 * bn)
        root = math.sqrt(bn)
        floor = c5 / bn
        for v in range(GRID_POINTS):
            cost = 0.0
            for i in range(n):
                r = (rise * rises[v, i] - (floor + c6 * s[i] / root) - m[i]) / se[i]
                cost += 0.5 * r * r
            if cost < best:
                best = cost
                x[0] = ln_bn
                x[1] = ln_c3[v]


def peak_of(code: int, x: FloatArray, consts: FloatArray) -> tuple[float, float]:
    """Return the fitted curve's peak ``(mu_p, S_p)`` at the coordinates ``x``.

    * :data:`BRIXIUS`: eq. 5's exact maximum over S in [0, 1]
      (:func:`~terratrac.models.scalar.traction_peak_of`);
    * :data:`SATURATING`, :data:`HYPERBOLIC` (no interior maximum): mu_p the value
      at S = 1, the maximum over [0, 1], and S_p the slip where the curve reaches
      :data:`SATURATION_FRACTION` of its rise, ``ln(20) / k`` and ``19 s0``, at most 1.

    Parameters
    ----------
    code
        The family.
    x
        The fit's coordinates (module docstring).
    consts
        Eq. 5's fixed coefficients ``(C1, C2, C5, C6)``.

    Returns
    -------
    tuple of float
        (mu_p [-], S_p [-]).
    """
    if code == BRIXIUS:
        bn, c3 = math.exp(x[0]), math.exp(x[1])
        return traction_peak_of(bn, consts[0], consts[1], c3, consts[2], consts[3])
    if code == SATURATING:
        a, k, c = x[0], math.exp(x[1]), x[2]
        return a * -math.expm1(-k) - c, min(1.0, -math.log(1.0 - SATURATION_FRACTION) / k)
    a, s0, c = x[0], math.exp(x[1]), x[2]
    fraction = SATURATION_FRACTION
    return a / (s0 + 1.0) - c, min(1.0, s0 * fraction / (1.0 - fraction))


def peak_errors(
    code: int, x: FloatArray, consts: FloatArray, normal: FloatArray, out: FloatArray
) -> None:
    """Write the fit's peak and its standard errors: ``(mu_p, se, S_p, se)`` into ``out``.

    The parameters' covariance is ``pinv(J^T J)`` (the weighted residuals'
    Jacobian at the minimum, ``normal = J^T J``; the pseudo-inverse keeps a
    direction the bins do not identify from blowing up the others), carried to
    (mu_p, S_p) by the delta method with the central-difference gradient of
    :func:`peak_of` (:data:`PEAK_STEP`).

    Parameters
    ----------
    code
        The family.
    x
        The minimum in the fit's coordinates.
    consts
        Eq. 5's fixed coefficients.
    normal
        ``J^T J`` at ``x``, shape ``(p, p)``.
    out
        Output, length 4: mu_p [-], its standard error, S_p [-], its standard error.
    """
    p = x.size
    cov = np.linalg.pinv(normal)
    grad = np.empty((2, p))
    probe = x.copy()
    for j in range(p):
        h = PEAK_STEP * (1.0 + abs(x[j]))
        probe[j] = x[j] + h
        mu_up, s_up = peak_of(code, probe, consts)
        probe[j] = x[j] - h
        mu_dn, s_dn = peak_of(code, probe, consts)
        probe[j] = x[j]
        grad[0, j] = (mu_up - mu_dn) / (2.0 * h)
        grad[1, j] = (s_up - s_dn) / (2.0 * h)
    mu_p, s_p = peak_of(code, x, consts)
    for q in range(2):
        var = 0.0
        for i in range(p):
            for j in range(p):
                var += grad[q, i] * cov[i, j] * grad[q, j]
        out[2 * q + 1] = math.sqrt(max(var, 0.0))
    out[0] = mu_p
    out[2] = s_p


@kernel(
    lambda nb: nb.float64(
        nb.int64,
        nb.Array(nb.float64, 1, "C"),
        nb.Array(nb.float64, 1, "C"),
        nb.Array(nb.float64, 1, "C"),
        nb.Array(nb.float64, 1, "C"),
        nb.Array(nb.float64, 2, "C"),
        nb.Array(nb.float64, 1, "C"),
        nb.Array(nb.float64, 1, "C"),
        nb.Array(nb.float64, 1, "C"),
        nb.Array(nb.float64, 2, "C"),
        nb.Array(nb.float64, 1, "C"),
    ),
    lambda: HELPERS,
)
def fit_bins(
    code: int,
    s: FloatArray,
    m: FloatArray,
    se: FloatArray,
    consts: FloatArray,
    starts: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    x: FloatArray,
    jac: FloatArray,
    peak: FloatArray,
) -> float:
    """Descend from every start, keep the lowest cost (the first on a tie), and its peak.

    After the given starts, one more descent starts from the scan of the box:
    :func:`grid_start` for eq. 5, :func:`profile_start` for the plateau
    families (module docstring).

    Parameters
    ----------
    code
        The family (:data:`BRIXIUS`, :data:`SATURATING` or :data:`HYPERBOLIC`).
    s, m, se
        The bins' slips [-], mean DP/W [-] and standard errors [-] (> 0).
    consts
        Eq. 5's fixed coefficients ``(C1, C2, C5, C6)``.
    starts
        The starts, one row each, in the fit's coordinates.
    lower, upper
        The box of the coordinates.
    x
        Output: the best minimum.
    jac
        Output, shape ``(bins, len(x) + 1)``: the curve and the residuals'
        Jacobian at ``x`` (:func:`residuals`).
    peak
        Output, length 4: the peak at ``x`` and its standard errors
        (:func:`peak_errors`).

    Returns
    -------
    float
        The best cost ``1/2 sum r_i^2`` [-].
    """
    best = math.inf
    here = np.empty(x.size)
    here_jac = np.empty_like(jac)
    for k in range(starts.shape[0] + 1):
        if k < starts.shape[0]:
            here[:] = starts[k]
        elif code == BRIXIUS:
            grid_start(consts, s, m, se, lower, upper, here)
        else:
            profile_start(code, consts, s, m, se, lower, upper, here)
        cost = descend(code, here, consts, s, m, se, lower, upper, here_jac)
        if cost < best:
            best = cost
            x[:] = here
            jac[:, :] = here_jac
    p = x.size
    normal = np.empty((p, p))
    for i in range(p):
        for j in range(p):
            total = 0.0
            for k in range(s.size):
                total += jac[k, 1 + i] * jac[k, 1 + j]
            normal[i, j] = total
    peak_errors(code, x, consts, normal, peak)
    return best


HELPERS: tuple[Callable[..., object], ...] = (
    traction_peak_parts_of,
    traction_peak_of,
    model,
    residuals,
    damped_step,
    predicted_decrease,
    descend,
    profile_start,
    grid_start,
    peak_of,
    peak_errors,
)
"""The plain functions :func:`fit_bins` calls, registered with numba."""


class FitFunction(Protocol):
    """The type of :func:`fit_bins`, plain or compiled."""

    def __call__(self, code: int, *arrays: FloatArray) -> float: ...  # noqa: D102


def fit_kernel() -> FitFunction:
    """Return :func:`fit_bins`, compiled on the first call (``NUMBA_DISABLE_JIT=1``: plain)."""
    return cast(FitFunction, compiled(fit_bins))
