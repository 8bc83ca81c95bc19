"""Shared fixtures: an independent reference implementation of the paper's equations.

The functions here are written from the paper's text (eq. 2-5, 8), scalar and with the
``math`` module only, so that the tests compare terratrac against numbers that do not
come from terratrac's own code. They know nothing about NaN handling or domains; the
tests call them on valid inputs only.
"""

from __future__ import annotations

import math
import signal
from types import SimpleNamespace

import pytest
from scipy.optimize import minimize_scalar


def pytest_configure(config: pytest.Config) -> None:
    """Give the tests' child processes a SIGINT that is not ignored.

    A test run started as a background job (``make test &``, ``nohup``) has SIGINT
    ignored, and every child inherits that disposition through exec: a
    ``terratrac`` child then ignores the Ctrl-C that the signal tests send it
    until it installs its own handler, and one sent earlier leaves it running.
    With a handler in this process, an exec'd child starts with the default.
    """
    del config
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


# Bias-ply coefficients as printed in the paper, section II (after eq. 5).
PAPER_C = (0.88, 0.1, 7.5, 0.04, 1.0, 0.5)


def ref_mobility_number(rci, b, d, w, h, delta):
    """Paper eq. 2."""
    return (rci * b * d / w) * ((1 + 5 * delta / h) / (1 + 3 * b / d))


def ref_gt(s, bn, c=PAPER_C):
    """Paper eq. 3 (driving branch, S >= 0), GT/W."""
    c1, c2, c3, c4, _, _ = c
    return c1 * (1 - math.exp(-c2 * bn)) * (1 - math.exp(-c3 * s)) + c4


def ref_mr(s, bn, c=PAPER_C):
    """Paper eq. 4 (driving branch, S >= 0), MR/W."""
    _, _, _, c4, c5, c6 = c
    return c5 / bn + c4 + c6 * s / math.sqrt(bn)


def ref_mu(s, bn, c=PAPER_C):
    """Paper eq. 5 (driving branch, S >= 0)."""
    c1, c2, c3, _, c5, c6 = c
    return c1 * (1 - math.exp(-c2 * bn)) * (1 - math.exp(-c3 * s)) - (
        c5 / bn + c6 * s / math.sqrt(bn)
    )


def numerical_peak(bn, c=PAPER_C):
    """Max of eq. 5 over 0 <= S <= 1 by bounded Brent search plus both end points.

    The bounded method never evaluates the end points themselves, so they are
    added as candidates: that is what lets the S_p = 0 and S_p = 1 cases be found
    exactly.
    """
    res = minimize_scalar(
        lambda s: -ref_mu(s, bn, c), bounds=(0.0, 1.0), method="bounded", options={"xatol": 1e-12}
    )
    candidates = [(ref_mu(float(res.x), bn, c), float(res.x)), (ref_mu(0.0, bn, c), 0.0)]
    candidates.append((ref_mu(1.0, bn, c), 1.0))
    mu, s = max(candidates)
    return mu, s


def ref_sinkage(rci, s, w, b, d, h, delta, n=1.0):
    """Paper eq. 8, written literally (bracket, then the 5/3 power)."""
    bracket = rci * b * d / (w * (1 - delta / h) ** 1.5 * s ** (1 / 5))
    return 5 * d * math.sqrt(n) / bracket ** (5 / 3)


@pytest.fixture(scope="session")
def ref():
    """Independent reference functions (see module docstring)."""
    return SimpleNamespace(
        C=PAPER_C,
        mobility_number=ref_mobility_number,
        gt=ref_gt,
        mr=ref_mr,
        mu=ref_mu,
        numerical_peak=numerical_peak,
        sinkage=ref_sinkage,
    )
