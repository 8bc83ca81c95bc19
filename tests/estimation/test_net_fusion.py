"""Tests of the fused peak with the net-traction route (:mod:`terratrac.estimation.net_fusion`)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from terratrac.estimation.net_fusion import (
    MODEL_FIELDS,
    NET_FIELDS,
    clip,
    fmax,
    fmin,
    fused_peak,
    maximum,
    minimum,
)
from terratrac.estimation.net_route import fuse_net

VALUES = (math.nan, -math.inf, -1.0, 0.3, 0.30000000000000004, 1.0, math.inf)
"""Operands: NaN, the infinities, ties one ulp apart."""


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


@pytest.mark.parametrize(
    ("plain", "ufunc"),
    [(minimum, np.minimum), (maximum, np.maximum), (fmin, np.fmin), (fmax, np.fmax)],
    ids=["minimum", "maximum", "fmin", "fmax"],
)
def test_the_scalar_comparisons_give_numpys_numbers_nan_included(plain, ufunc):
    for a, b in itertools.product(VALUES, VALUES):
        assert _same(plain(a, b), float(ufunc(np.float64(a), np.float64(b)))), (a, b)


def test_the_scalar_clip_gives_numpys_numbers_nan_included():
    for x, lo, hi in itertools.product(VALUES, VALUES, VALUES):
        assert _same(clip(x, lo, hi), float(np.clip(np.float64(x), lo, hi))), (x, lo, hi)


def _row(case: str) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """A model row and a net row: the net peak observed, agreeing or apart from the model's."""
    net_mu = {"observed": (0.35, 0.34, 0.36), "agree": (0.5, 0.32, 0.9), "apart": (0.5, 0.3, 0.9)}
    model_mu = (0.22, 0.2, 0.24) if case == "apart" else (0.33, 0.3, 0.36)
    model = dict(
        zip(MODEL_FIELDS, (*model_mu, 0.4, 0.35, 0.45, *(2.0 * m for m in model_mu)), strict=True)
    )
    net = dict(zip(NET_FIELDS, (*net_mu[case], 0.42, 0.3, 0.6), strict=True))
    columns = {k: np.array([v]) for k, v in model.items()}
    columns["valid"] = np.array([True])
    columns["model_mismatch"] = np.array([False])
    nets = {k: np.array([v]) for k, v in net.items()}
    nets["valid_net"] = np.array([True])
    nets["peak_observed"] = np.array([case == "observed"])
    return columns, nets


@pytest.mark.parametrize("case", ["observed", "agree", "apart"])
def test_a_samples_fused_peak_is_its_chunks_row(case):
    columns, net = _row(case)
    chunk = fuse_net(columns, net, 2.0)
    m = [float(columns[k][0]) for k in MODEL_FIELDS]
    n = [float(net[k][0]) for k in NET_FIELDS]
    mu, slip, traction, disagree = fused_peak(
        True,
        True,
        bool(net["peak_observed"][0]),
        (m[0], m[1], m[2]),
        (m[3], m[4], m[5]),
        (m[6], m[7], m[8]),
        (n[0], n[1], n[2]),
        (n[3], n[4], n[5]),
        2.0,
    )
    assert (*mu, *slip, *traction) == tuple(float(chunk[k][0]) for k in MODEL_FIELDS)
    assert disagree == bool(chunk["model_mismatch"][0])


def test_a_row_without_a_net_estimate_keeps_the_models_peak():
    model = ((0.33, 0.3, 0.36), (0.4, 0.35, 0.45), (0.66, 0.6, 0.72))
    net = ((0.5, 0.3, 0.9), (0.42, 0.3, 0.6))
    assert fused_peak(True, False, False, *model, *net, 2.0) == (*model, False)
