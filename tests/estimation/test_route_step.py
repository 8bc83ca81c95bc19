"""Tests of the kernels both single-wheel routes share (estimation/route_step.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation_helpers import ROBOT, faulty_log
from terratrac.estimation import REASONS, OnlineEstimator, output_stage, route_step
from terratrac.estimation.route import RouteEstimator
from terratrac.estimation.torque import TorqueEstimator
from terratrac.models.brixius import gross_traction_ratio


def torque_log(seed: int) -> dict[str, np.ndarray]:
    """A wheel cruising and climbing in turns (eq. 3 at Bn 30), with noise and faults."""
    rng = np.random.default_rng(seed)
    n = 3000
    t = np.arange(n) / 100.0
    slip = np.where(t % 10.0 < 5.0, 0.03, 0.15)
    v = 1.5 + rng.normal(0.0, 0.005, n)
    om = v / ((1.0 - slip) * ROBOT.radius_m) + rng.normal(0.0, 0.01, n)
    gt = gross_traction_ratio(slip, 30.0)
    torque = ROBOT.radius_m * ROBOT.wheel_load_kn * 1000.0 * gt + rng.normal(0.0, 1.0, n)
    torque[rng.choice(n, 20, replace=False)] = math.nan
    torque[rng.choice(n, 10, replace=False)] = -5.0  # braking
    om[rng.choice(n, 10, replace=False)] = math.inf
    t[700] = t[699]  # a repeated time stamp
    return {"time_s": t, "signal": torque, "body_speed_mps": v, "wheel_speed_radps": om}


def sinkage_log(seed: int) -> dict[str, np.ndarray]:
    log = faulty_log(seed)
    return {"time_s": log["time_s"], "signal": log["sinkage_m"], "slip": log["slip"]}


ROUTES = {
    "sinkage": (route_step.SINKAGE, OnlineEstimator, sinkage_log),
    "torque": (route_step.TORQUE, TorqueEstimator, torque_log),
}


@pytest.mark.parametrize("name", sorted(ROUTES))
def test_compiled_step_computes_what_the_plain_python_step_does(name: str) -> None:
    # The compiled step (what update() calls) against its own source run by the
    # interpreter: numba must not change the arithmetic (no fast-math, no
    # contraction, the same libm), for either route.
    code_of, cls, make_log = ROUTES[name]
    log = make_log(4)
    compiled_est: RouteEstimator = cls(ROBOT)
    plain_est: RouteEstimator = cls(ROBOT)
    mode = output_stage.SLIP_GIVEN if "slip" in log else output_stage.SPEED_GIVEN
    out = np.empty(output_stage.N_OUTPUTS)
    nan = math.nan
    with np.errstate(all="ignore"):  # NumPy scalars warn on NaN arithmetic, floats do not
        for i in range(log["time_s"].size):
            readings = {k: float(v[i]) for k, v in log.items() if k not in ("time_s", "signal")}
            row = compiled_est._update(
                float(log["time_s"][i]),
                float(log["signal"][i]),
                readings.get("body_speed_mps"),
                readings.get("wheel_speed_radps"),
                readings.get("slip"),
                None,
            )
            code, valid, used, mismatch = route_step.step(
                code_of,
                float(log["time_s"][i]),
                float(log["signal"][i]),
                readings.get("body_speed_mps", nan),
                readings.get("wheel_speed_radps", nan),
                readings.get("slip", nan),
                nan,
                mode,
                plain_est._state,
                plain_est._settings,
                out,
            )
            assert (REASONS[code], bool(valid), bool(used), bool(mismatch)) == (
                row.reason,
                row.valid,
                row.used,
                row.model_mismatch,
            )
            np.testing.assert_array_equal(out, row[: output_stage.N_OUTPUTS])


def test_the_torque_route_has_no_slip_band_gap_and_the_sinkage_route_has_one() -> None:
    sink = OnlineEstimator(ROBOT)
    log = sinkage_log(2)
    table = sink.update_many(log["time_s"], log["signal"], slip=log["slip"])
    assert np.isfinite(table["slip_band_gap"]).any()
    log = torque_log(2)
    table = TorqueEstimator(ROBOT).update_many(
        log["time_s"],
        log["signal"],
        body_speed_mps=log["body_speed_mps"],
        wheel_speed_radps=log["wheel_speed_radps"],
    )
    assert table["valid"].any()
    assert np.isnan(table["slip_band_gap"]).all()
