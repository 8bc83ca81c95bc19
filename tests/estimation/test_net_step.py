"""Tests of the net-traction route's compiled recursion (:mod:`terratrac.estimation.net_step`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terratrac.estimation import EstimatorConfig, net_step
from terratrac.estimation.net_route import NET_COLUMNS, NetRoute
from tests.estimation.test_net_route import POSITIONS, ROBOT, _constructed_drive, net_inputs

LOG = _constructed_drive(800)


def _route(config: EstimatorConfig | None = None) -> NetRoute:
    return NetRoute(ROBOT, config or EstimatorConfig(), POSITIONS, loads_logged=True)


def _assert_same_route(a: NetRoute, b: NetRoute) -> None:
    for ra, rb in zip(a._records(), b._records(), strict=True):
        np.testing.assert_array_equal(ra, rb)


def _stream(route: NetRoute, inputs: tuple[np.ndarray, ...]) -> dict[str, np.ndarray]:
    rows = [route.update(*(x[i] for x in inputs)) for i in range(inputs[0].size)]
    return {name: np.array([row[name] for row in rows]) for name in NET_COLUMNS}


def test_the_compiled_batch_loop_computes_what_the_plain_python_loop_does(monkeypatch):
    inputs = net_inputs(LOG)
    fast = _route()
    fast_out = fast.update_many(*inputs)
    monkeypatch.setattr(net_step, "run_kernel", lambda: net_step.net_run)
    plain = _route()
    plain_out = plain.update_many(*inputs)
    assert plain.blocks > 0
    for name in NET_COLUMNS:
        np.testing.assert_array_equal(fast_out[name], plain_out[name])
    _assert_same_route(fast, plain)


def test_the_compiled_step_computes_what_the_plain_python_step_does(monkeypatch):
    inputs = tuple(x[:400] for x in net_inputs(LOG))
    fast = _route()
    fast_rows = _stream(fast, inputs)
    monkeypatch.setattr(net_step, "step_kernel", lambda: net_step.net_step)
    plain = _route()
    plain_rows = _stream(plain, inputs)
    for name in NET_COLUMNS:
        np.testing.assert_array_equal(fast_rows[name], plain_rows[name])
    _assert_same_route(fast, plain)


def test_the_route_streamed_gives_its_batch_columns_bit_for_bit():
    inputs = net_inputs(LOG)
    whole = _route().update_many(*inputs)
    rows = _stream(_route(), inputs)
    assert whole["valid_net"].any()
    for name in NET_COLUMNS:
        np.testing.assert_array_equal(rows[name], whole[name])


@pytest.mark.parametrize("n", [1, 7, 8, 9, 40, 127, 128])
def test_the_pairwise_sum_adds_in_numpys_order(n):
    values = np.random.default_rng(n).random(n) * np.logspace(0.0, 6.0, n)  # order matters
    assert net_step.pairwise_sum(values, n) == np.sum(values)


def _due_state(bins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    state = np.zeros(net_step.STATE_SIZE)
    state[net_step.FRESH] = 1.0
    state[net_step.REFIT_T] = -math.inf
    state[net_step.BLOCKS] = 1e6
    weight = np.ones(bins)
    par = np.zeros(net_step.PAR_SIZE)
    par[net_step.P_REFIT_GROWTH] = 0.5
    return state, weight, par


def test_more_bins_than_the_pairwise_block_leave_the_growth_test_to_numpy():
    state, weight, par = _due_state(net_step.PAIRWISE_BLOCK + 1)
    assert net_step.refit_code(0.0, state, weight, par) == net_step.ASK


def test_bins_within_the_pairwise_block_decide_the_growth_test_themselves():
    state, weight, par = _due_state(net_step.PAIRWISE_BLOCK)
    assert net_step.refit_code(0.0, state, weight, par) == net_step.NOT_DUE


def test_a_route_of_more_bins_than_the_pairwise_block_still_refits_its_peak():
    config = EstimatorConfig().with_keys({"net.slip_bin": 0.005})
    route = _route(config)
    out = route.update_many(*net_inputs(LOG))
    assert route._weight.size > net_step.PAIRWISE_BLOCK
    assert out["valid_net"][-1]
