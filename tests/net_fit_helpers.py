"""The net-traction families' fits under SciPy, the independent optimiser of the compiled ones.

:func:`scipy_fit` is the fit :func:`~terratrac.estimation.net_traction.fit_family` ran
before it was compiled: :func:`scipy.optimize.least_squares` (trust-region reflective,
``x_scale="jac"``, ``ftol``, ``xtol`` and ``gtol`` 1e-14, a 2-point finite-difference
Jacobian) from the family's starts of that fit (:data:`SCIPY_STARTS`), the lowest cost
kept. :func:`assert_same_fit` holds
the compiled fit to it within the tolerances below.

Used by ``tests/estimation/test_net_fit.py`` and ``tests/estimation/test_net_route.py``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from terratrac.estimation import net_fit
from terratrac.estimation.net_traction import (
    _BRIXIUS_CONSTANTS,
    _SPECS,
    CurveFit,
    Family,
    SlipBins,
    solved_fit,
)

COST_RTOL = 1e-8
"""The compiled fit's chi2 is at most this much (relative) above SciPy's: never a worse
minimum. Both stop where a step lowers the cost by less than 1e-14 of it; along a valley
of a parameter the bins do not identify that can leave a few 1e-9 of the cost."""
PEAK_RTOL = 1e-5
"""mu_p and S_p of the two fits agree to this (relative) where the minimum is the same and
identified (:func:`identified`): a cost converged to about 1e-14 of itself leaves the
minimum's coordinates about ``sqrt(1e-14 cond)`` apart, up to 1e-5 for ``cond <= 1e8``
(measured on random bins: median 1e-9, largest 5e-6)."""
SE_RTOL = 1e-4
"""Their standard errors agree to this (relative) there: SciPy's finite-difference
Jacobian is off by about ``sqrt(eps) = 1.5e-8`` of it, the compiled one is exact, and the
covariance ``pinv(J^T J)`` magnifies the difference by up to the condition number."""
MAX_CONDITION = 1e8
"""Largest condition number of ``J^T J`` at the minimum counted as identified."""


SCIPY_STARTS: dict[Family, tuple[tuple[float, ...], ...]] = {
    "brixius": _SPECS["brixius"].starts,
    "saturating": tuple((0.5, math.log(k), 0.0) for k in (2.0, 10.0, 40.0)),
    "hyperbolic": tuple((0.5, math.log(s0), 0.0) for s0 in (0.02, 0.1, 0.5)),
}
"""The starts of the SciPy fits: the compiled fit's for eq. 5; for the plateau families
(which the compiled fit starts from their profile instead) those they had under SciPy."""


def scipy_fit(family: Family, bins: SlipBins) -> CurveFit:
    """Fit ``family`` to ``bins`` with SciPy's least squares (module docstring)."""
    spec = _SPECS[family]

    def residuals(x: np.ndarray) -> np.ndarray:
        return (spec.curve(bins.slip, spec.to_params(x)) - bins.mean) / bins.se

    best = None
    for start in SCIPY_STARTS[family]:
        result = least_squares(
            residuals,
            np.array(start),
            bounds=(spec.lower, spec.upper),
            method="trf",
            x_scale="jac",
            ftol=1e-14,
            xtol=1e-14,
            gtol=1e-14,
            max_nfev=2000,
        )
        if best is None or result.cost < best.cost:
            best = result
    assert best is not None
    return solved_fit(family, best.x, best.jac, best.cost)


def fit_coordinates(fit: CurveFit) -> np.ndarray:
    """Return a fit's parameters in the coordinates it is fitted in (logs of the rates)."""
    p = fit.params
    if fit.family == "brixius":
        return np.log(np.array(p))
    return np.array([p[0], np.log(p[1]), p[2]])


def identified(fit: CurveFit, bins: SlipBins) -> bool:
    """Whether the bins identify the fit: more bins than parameters, none at a bound of
    its box, and ``J^T J`` at the minimum conditioned within :data:`MAX_CONDITION`."""
    spec = _SPECS[fit.family]
    x = fit_coordinates(fit)
    if bins.slip.size <= x.size:
        return False
    if np.any(x <= np.array(spec.lower) + 1e-6) or np.any(x >= np.array(spec.upper) - 1e-6):
        return False
    jac = np.empty((bins.slip.size, x.size + 1))
    r = np.empty(bins.slip.size)
    net_fit.residuals(spec.code, x, _BRIXIUS_CONSTANTS, bins.slip, bins.mean, bins.se, jac, r)
    return bool(np.linalg.cond(jac[:, 1:].T @ jac[:, 1:]) <= MAX_CONDITION)


def assert_no_worse(fit: CurveFit, reference: CurveFit) -> None:
    """Assert that ``fit``'s chi2 is not above the reference's (within :data:`COST_RTOL`)."""
    assert fit.chi2 <= reference.chi2 * (1.0 + COST_RTOL) + 1e-12, (fit, reference)


def assert_same_fit(fit: CurveFit, reference: CurveFit) -> None:
    """Assert that two fits of one minimum give the same peak (module tolerances)."""
    for name, rtol in (
        ("mu_peak", PEAK_RTOL),
        ("slip_peak", PEAK_RTOL),
        ("mu_peak_se", SE_RTOL),
        ("slip_peak_se", SE_RTOL),
    ):
        new, old = getattr(fit, name), getattr(reference, name)
        assert abs(new - old) <= rtol * abs(old) + 1e-12, (name, new, old)
