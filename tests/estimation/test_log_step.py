"""Tests of the streamed step of a log with every route (:mod:`terratrac.estimation.log_step`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terratrac.estimation import log_layout, make_estimator
from terratrac.estimation.fusion_step import N_ROW, ONE_WHEEL, R_MISMATCH, R_VALID
from terratrac.estimation.layout import BODY_COLUMNS
from terratrac.estimation.log_step import MODEL_CELLS, fuse_held
from terratrac.estimation.net_fusion import (
    HELD_SIZE,
    HELD_VALID,
    MODEL_FIELDS,
    fused_peak,
)
from terratrac.models.axle import WHEEL_POSITIONS
from terratrac.simulation.controllers import run
from terratrac.simulation.scenario import load_scenario

FIELDS = ("wheel_speed_radps", "wheel_torque_nm", "sinkage_m", "wheel_load_kn")


def _same(a: object, b: object) -> bool:
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))  # type: ignore[arg-type]


def _side_by_side(robot, log, i, ref):
    """The row of sample ``i`` from the fusion's step and the net route's, fused in Python."""
    sample = {k: float(v[i]) for k, v in log.items()}
    t = sample["time_s"]
    wheels = {p: {f: sample[f"{f}_{p}"] for f in FIELDS} for p in WHEEL_POSITIONS}
    body = {n: sample.get(n) for n in BODY_COLUMNS}
    row = ref.estimator.update(t, wheels, **body)
    speed, torque = ([wheels[p][f] for p in WHEEL_POSITIONS] for f in FIELDS[:2])
    net = ref.net.update(
        t,
        sample["body_speed_mps"],
        sample["imu_accel_x_mps2"],
        sample.get("pitch_deg", math.nan),
        np.array(speed),
        np.array(torque),
        np.full(4, math.nan),
        row.wheel_loads_kn(),
    )
    out = {**row.to_dict(), **net}
    if net["valid_net"] and out["valid"]:
        m = [out[name] for name in MODEL_FIELDS]
        mu, slip, traction, disagree = fused_peak(
            True,
            True,
            bool(net["peak_observed"]),
            tuple(m[0:3]),
            tuple(m[3:6]),
            tuple(m[6:9]),
            tuple(net[n] for n in ("mu_peak_net", "mu_peak_net_lo", "mu_peak_net_hi")),
            tuple(net[n] for n in ("slip_peak_net", "slip_peak_net_lo", "slip_peak_net_hi")),
            robot.wheel_load_kn,
        )
        out.update(zip(MODEL_FIELDS, (*mu, *slip, *traction), strict=True))
        out["model_mismatch"] = out["model_mismatch"] or disagree
    return out


@pytest.fixture(scope="module")
def streamed():
    # probed: the slip passes the peak, which the net route observes and the fusion takes
    scenario = load_scenario("four_wheel_sandy").with_overrides(log_imu=True, duration_s=30.0)
    log = {
        k: v for k, v in run(scenario, "probe").log_columns().items() if not k.startswith("true_")
    }
    layout = log_layout(list(log))
    est = make_estimator(scenario.robot, None, layout)
    ref = make_estimator(scenario.robot, None, layout)
    rows = [est.update(float(t), {k: float(v[i]) for k, v in log.items()})
            for i, t in enumerate(log["time_s"])]  # fmt: skip
    refs = [_side_by_side(scenario.robot, log, i, ref) for i in range(log["time_s"].size)]
    return est, rows, refs


def test_the_one_compiled_step_gives_the_row_of_the_two_routes_steps_and_the_fused_peak(streamed):
    est, rows, refs = streamed  # every row read after the last sample: none changed since its own
    assert all(
        _same(row[name], ref[name])
        for row, ref in zip(rows, refs, strict=True)
        for name in est.columns
    )


def test_the_compared_rows_cover_refits_and_the_fused_peak(streamed):
    _, rows, _ = streamed
    peaks = {row["mu_peak_net"] for row in rows if row["valid_net"]}
    assert len(peaks) > 2  # refitted between samples, the fused peak after each refit
    assert any(row["peak_observed"] and row["valid"] for row in rows)


def test_a_net_peak_apart_from_the_models_raises_the_rows_model_mismatch():
    row = np.zeros(N_ROW)
    row[R_VALID] = 1.0
    row[list(MODEL_CELLS)] = (0.22, 0.2, 0.24, 0.4, 0.35, 0.45, 0.44, 0.4, 0.48)
    held = np.zeros(HELD_SIZE)
    held[:6] = (0.5, 0.3, 0.9, 0.42, 0.3, 0.6)  # mu_p's interval above the model's
    held[HELD_VALID] = 1.0
    dpar = np.zeros(ONE_WHEEL + 1)
    fuse_held(held, row, dpar, 2.0)
    assert row[R_MISMATCH] == 1.0
    assert row[MODEL_CELLS[0]] == 0.5  # the net route's point


def test_a_row_fused_with_the_held_peak_is_the_fused_peak_of_its_values():
    row = np.zeros(N_ROW)
    row[R_VALID] = 1.0
    model = (0.33, 0.3, 0.36, 0.4, 0.35, 0.45, 0.66, 0.6, 0.72)
    row[list(MODEL_CELLS)] = model
    held = np.zeros(HELD_SIZE)
    held[:6] = (0.5, 0.32, 0.9, 0.42, 0.3, 0.6)
    held[HELD_VALID] = 1.0
    fuse_held(held, row, np.zeros(ONE_WHEEL + 1), 2.0)
    mu, slip, traction, _ = fused_peak(
        True,
        True,
        False,
        model[0:3],
        model[3:6],
        model[6:9],
        tuple(held[:3]),
        tuple(held[3:6]),
        2.0,
    )
    assert tuple(row[list(MODEL_CELLS)]) == (*mu, *slip, *traction)
    assert row[R_MISMATCH] == 0.0
