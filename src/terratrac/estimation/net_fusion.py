"""The fused peak with the net-traction route, row by row, compiled: for a chunk and for a sample.

Where the model routes' estimate is valid and the net route
(:class:`~terratrac.estimation.net_route.NetRoute`) has one, :func:`fused_peak`
puts the route into the fused peak:

* the net route's peak is observed: its peak is the fused one (a measurement
  of the curve wins over the models);
* it is extrapolated and the two intervals of mu_p overlap: the model's mu_p
  (S_p) clipped into the net interval, the interval their intersection;
* they do not overlap: the net route's point, the interval the span of both,
  and the row's ``model_mismatch`` raised (the models and the balance
  contradict each other);

and the envelope ``max_traction_kn`` and its bounds follow mu_p at the load.

A chunk runs :func:`fused_peak` over every row in the compiled loop
:func:`fuse_rows` (through :func:`~terratrac.estimation.net_route.fuse_net`); a
streamed sample runs it in the compiled step of every route
(:func:`~terratrac.estimation.log_step.fuse_held`, on the net route's held peak).
Each operation is the one NumPy's elementwise form of the rule took, NaN
included: ``numpy.minimum`` and ``numpy.maximum`` (and ``numpy.clip``) carry a
NaN through, ``numpy.fmin`` and ``numpy.fmax`` drop it (:func:`minimum`,
:func:`maximum`, :func:`fmin`, :func:`fmax`, :func:`clip`), so both give the
numbers NumPy gave.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from types import ModuleType
from typing import cast

import numpy as np
from numpy.typing import NDArray

from terratrac.jit import compiled, kernel
from terratrac.models.arrays import FloatArray

__all__ = [
    "HELD_OBSERVED",
    "HELD_SIZE",
    "HELD_VALID",
    "MODEL_FIELDS",
    "NET_FIELDS",
    "clip",
    "fmax",
    "fmin",
    "fuse_rows",
    "fused_peak",
    "maximum",
    "minimum",
    "rows_kernel",
]

Bounds = tuple[float, float, float]
"""A quantity's point, lower and upper bound."""

MODEL_FIELDS: tuple[str, ...] = (
    "mu_peak",
    "mu_peak_lo",
    "mu_peak_hi",
    "slip_peak",
    "slip_peak_lo",
    "slip_peak_hi",
    "max_traction_kn",
    "max_traction_kn_lo",
    "max_traction_kn_hi",
)
"""The fused columns the net route may change (with ``model_mismatch``), in the rows of
:func:`fuse_rows`'s model and output records."""

NET_FIELDS: tuple[str, ...] = (
    "mu_peak_net",
    "mu_peak_net_lo",
    "mu_peak_net_hi",
    "slip_peak_net",
    "slip_peak_net_lo",
    "slip_peak_net_hi",
)
"""The net route's columns the fusion reads (with ``valid_net`` and ``peak_observed``), in the
rows of :func:`fuse_rows`'s net record."""

HELD_OBSERVED = len(NET_FIELDS)
"""Slot of ``peak_observed`` (1.0 or 0.0) in the net route's held peak, after :data:`NET_FIELDS`."""
HELD_VALID = HELD_OBSERVED + 1
"""Slot of ``valid_net`` (1.0 or 0.0) in the net route's held peak."""
HELD_SIZE = HELD_VALID + 1
"""Length of the net route's held peak (:meth:`~terratrac.estimation.net_route.NetRoute.held`)."""


def minimum(a: float, b: float) -> float:
    """Return ``numpy.minimum(a, b)``: the smaller, NaN if either is."""
    return a if (a < b or math.isnan(a)) else b


def maximum(a: float, b: float) -> float:
    """Return ``numpy.maximum(a, b)``: the larger, NaN if either is."""
    return a if (a >= b or math.isnan(a)) else b


def fmin(a: float, b: float) -> float:
    """Return ``numpy.fmin(a, b)``: the smaller, ignoring a NaN (NaN only if both are)."""
    if math.isnan(a):
        return b
    return a if (math.isnan(b) or a < b) else b


def fmax(a: float, b: float) -> float:
    """Return ``numpy.fmax(a, b)``: the larger, ignoring a NaN (NaN only if both are)."""
    if math.isnan(a):
        return b
    return a if (math.isnan(b) or a > b) else b


def clip(x: float, lo: float, hi: float) -> float:
    """Return ``numpy.clip(x, lo, hi)``: ``x`` into ``[lo, hi]``, NaN if any is."""
    up = x if (math.isnan(x) or x > lo) else lo
    return up if (math.isnan(up) or up < hi) else hi


def _narrow(model: Bounds, net: Bounds, observed: bool, disagree: bool) -> Bounds:
    """Return one quantity's fused point and bounds (the module docstring's three cases)."""
    point, lo, hi = model
    n_point, n_lo, n_hi = net
    if observed:
        point, new_lo, new_hi = n_point, n_lo, n_hi
    elif disagree:
        point, new_lo, new_hi = n_point, fmin(lo, n_lo), fmax(hi, n_hi)
    else:
        point, new_lo, new_hi = clip(point, n_lo, n_hi), fmax(lo, n_lo), fmin(hi, n_hi)
    return point, minimum(new_lo, point), maximum(new_hi, point)


def fused_peak(
    valid: bool,
    valid_net: bool,
    peak_observed: bool,
    mu: Bounds,
    slip: Bounds,
    traction: Bounds,
    net_mu: Bounds,
    net_slip: Bounds,
    load_kn: float,
) -> tuple[Bounds, Bounds, Bounds, bool]:
    """Return one row's fused mu_p, S_p and envelope, and whether the routes disagree.

    Parameters
    ----------
    valid
        The model routes' estimate is valid.
    valid_net, peak_observed
        The net route has an estimate; its peak is observed (model-free).
    mu, slip, traction
        The model routes' mu_p [-], S_p [-] and ``max_traction_kn`` [kN], each
        (point, lower, upper).
    net_mu, net_slip
        The net route's mu_p [-] and S_p [-], each (point, lower, upper).
    load_kn
        The load of the fused envelope [kN].

    Returns
    -------
    tuple
        The fused ``(mu, slip, traction, disagree)``: the model's unchanged where
        either route has no estimate; ``disagree`` raises ``model_mismatch``.
    """
    if not (valid and valid_net):
        return mu, slip, traction, False
    apart = mu[1] > net_mu[2] or mu[2] < net_mu[1]
    disagree = not peak_observed and apart
    mu = _narrow(mu, net_mu, peak_observed, disagree)
    slip = _narrow(slip, net_slip, peak_observed, disagree)
    return mu, slip, (mu[0] * load_kn, mu[1] * load_kn, mu[2] * load_kn), disagree


def _rows_signature(nb: ModuleType) -> object:
    """:func:`fuse_rows`' one numba signature."""
    flags = nb.Array(nb.boolean, 1, "C", readonly=True)
    mat_ro = nb.Array(nb.float64, 2, "C", readonly=True)
    vec_ro = nb.Array(nb.float64, 1, "C", readonly=True)
    return nb.void(
        flags,
        flags,
        flags,
        flags,
        mat_ro,
        mat_ro,
        vec_ro,
        nb.Array(nb.float64, 2, "C"),
        nb.Array(nb.boolean, 1, "C"),
    )


@kernel(_rows_signature, lambda: HELPERS)
def fuse_rows(
    valid: NDArray[np.bool_],
    mismatch: NDArray[np.bool_],
    valid_net: NDArray[np.bool_],
    peak_observed: NDArray[np.bool_],
    model: FloatArray,
    net: FloatArray,
    load_kn: FloatArray,
    out: FloatArray,
    out_mismatch: NDArray[np.bool_],
) -> None:
    """Run :func:`fused_peak` over a chunk's rows.

    ``model`` is ``(9, n)`` (:data:`MODEL_FIELDS`), ``net`` ``(6, n)``
    (:data:`NET_FIELDS`), ``load_kn`` ``(n,)``; ``out`` (``(9, n)``, the fused
    :data:`MODEL_FIELDS`) and ``out_mismatch`` (the fused ``model_mismatch``)
    receive the rows.
    """
    for i in range(valid.size):
        mu, slip, traction, disagree = fused_peak(
            valid[i],
            valid_net[i],
            peak_observed[i],
            (model[0, i], model[1, i], model[2, i]),
            (model[3, i], model[4, i], model[5, i]),
            (model[6, i], model[7, i], model[8, i]),
            (net[0, i], net[1, i], net[2, i]),
            (net[3, i], net[4, i], net[5, i]),
            load_kn[i],
        )
        out[0, i], out[1, i], out[2, i] = mu
        out[3, i], out[4, i], out[5, i] = slip
        out[6, i], out[7, i], out[8, i] = traction
        out_mismatch[i] = mismatch[i] or disagree


HELPERS: tuple[Callable[..., object], ...] = (
    minimum,
    maximum,
    fmin,
    fmax,
    clip,
    _narrow,
    fused_peak,
)
"""The plain functions :func:`fuse_rows` calls, registered with numba."""


def rows_kernel() -> Callable[..., None]:
    """Return :func:`fuse_rows`, compiled on the first call (``NUMBA_DISABLE_JIT=1``: plain)."""
    return cast("Callable[..., None]", compiled(fuse_rows))  # a string: no alias built per call
