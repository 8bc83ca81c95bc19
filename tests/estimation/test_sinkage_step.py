"""Tests of the estimator's one step (estimation/sinkage_step.py) and of how it is compiled."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation_helpers import ROBOT, assert_same, batch, faulty_log, output_tolerance, stream
from terratrac.estimation import (
    ESTIMATE_COLUMNS,
    REASONS,
    EstimateTable,
    EstimatorConfig,
    OnlineEstimator,
    output_stage,
    sinkage_step,
    torque_step,
)
from terratrac.estimation.rls import RecursiveLeastSquares


@pytest.mark.parametrize("form", ["physical", "paper"])
def test_vectorised_output_stage_is_the_scalar_one(form: str) -> None:
    # emit_many against emit, sample by sample, on the scratch rows that run() leaves:
    # the held ln RCI over a wide range (soft to firm soil), loads around the static
    # one, a few samples not valid; the braking end of either traction form.
    est = OnlineEstimator(ROBOT, EstimatorConfig(traction_form=form))
    n = 5000
    rng = np.random.default_rng(9)
    out = np.empty((output_stage.N_OUTPUTS, n))
    out[output_stage.O_TIME] = np.arange(n) / 100.0
    out[output_stage.O_SLIP] = rng.uniform(-0.1, 0.5, n)
    out[output_stage.O_GAP] = rng.normal(0.0, 0.05, n)  # the recursion's, passed through
    out[output_stage.O_RCI_RAW] = rng.uniform(math.log(20.0), math.log(3000.0), n)
    out[output_stage.O_BN] = rng.uniform(1.0, 5.0, n)
    out[output_stage.O_RCI] = rng.uniform(math.log(20.0), math.log(3000.0), n)
    out[output_stage.O_RCI_LO] = rng.uniform(0.0, 0.3, n)
    out[output_stage.O_MU] = rng.uniform(0.0, 0.6, n)  # the sigma above the estimate (torque route)
    valid = rng.random(n) > 0.05
    want = np.empty(output_stage.N_OUTPUTS)
    scalar = np.empty((output_stage.N_OUTPUTS, n))
    for i in range(n):
        want[output_stage.O_GAP] = out[output_stage.O_GAP, i]
        output_stage.emit(
            est._settings,
            *(
                float(out[r, i])
                for r in (
                    output_stage.O_TIME,
                    output_stage.O_SLIP,
                    output_stage.O_RCI_RAW,
                    output_stage.O_BN,
                )
            ),
            bool(valid[i]),
            float(out[output_stage.O_RCI, i]),
            float(out[output_stage.O_RCI_LO, i]),
            float(out[output_stage.O_MU, i]),
            want,
        )
        scalar[:, i] = want
    output_stage.emit_many(est._settings, est._peak, est._braking, out, valid)
    table = EstimateTable(dict(zip(ESTIMATE_COLUMNS, out, strict=False)))
    for r, col in enumerate(ESTIMATE_COLUMNS[: output_stage.N_OUTPUTS]):
        np.testing.assert_array_equal(np.isnan(out[r]), np.isnan(scalar[r]), err_msg=col)
        ok = ~np.isnan(scalar[r])
        if col in ("time_s", "slip", "slip_band_gap"):
            np.testing.assert_array_equal(out[r], scalar[r], err_msg=col)
        else:
            err = np.abs(out[r] - scalar[r])[ok]
            assert (err <= output_tolerance(table, col)[ok]).all(), col
    assert np.isnan(out[output_stage.O_MU :, ~valid]).all()


def test_table_rows_are_the_streamed_estimates() -> None:
    log = faulty_log(5)
    table = batch(log)
    rows = list(table.rows())
    # repr() of a float is exact (and NaN == NaN in it)
    for col in ESTIMATE_COLUMNS:
        assert [repr(getattr(r, col)) for r in rows] == [repr(v) for v in table[col].tolist()]
    assert all(type(v) in (float, bool, str) for v in rows[0])
    assert_same(table, stream(ROBOT, log))


def test_update_and_update_many_can_be_mixed() -> None:
    log = faulty_log(6)
    whole = batch(log)
    est = OnlineEstimator(ROBOT)
    rows = [
        est.update(float(log["time_s"][i]), float(log["sinkage_m"][i]), slip=float(log["slip"][i]))
        for i in range(700)
    ]
    rest = est.update_many(log["time_s"][700:], log["sinkage_m"][700:], slip=log["slip"][700:])
    head = EstimateTable({col: whole[col][:700] for col in ESTIMATE_COLUMNS})
    assert_same(head, rows)
    # the streamed steps leave the state the batch would have: the rest is equal, not close
    for col in ESTIMATE_COLUMNS:
        np.testing.assert_array_equal(rest[col], whole[col][700:], err_msg=col)


def test_reset_forgets_the_terrain_but_keeps_the_time_order() -> None:
    log = faulty_log(7)
    est = OnlineEstimator(ROBOT)
    est.update_many(log["time_s"][:500], log["sinkage_m"][:500], slip=log["slip"][:500])
    est.reset()
    e = est.update(float(log["time_s"][499]), 0.01, slip=0.1)
    assert e.reason == "time_not_increasing"
    e = est.update(float(log["time_s"][500]), float(log["sinkage_m"][500]), slip=0.1)
    assert e.reason == "warming_up"
    assert not e.valid


def test_filters_follow_the_object_form_rls() -> None:
    # Filter A of the step against RecursiveLeastSquares fed the same moments: on a
    # clean log with the outlier test disabled, every sample is accepted and A's
    # estimate is the textbook filter's (the step's theta_A, via the held output
    # of the paper's single filter, min_snr ~ 0).
    # The configured noise (paper mode: not learned, no discrepancy), as the object form uses.
    cfg = EstimatorConfig.paper_mode().with_keys(
        {"slow_forgetting": None, "filter.min_snr": 1e-300, "filter.outlier_sigma": 1e150}
    )
    log = faulty_log(8)
    n = 400
    t, z, s = log["time_s"][:n], log["sinkage_m"][:n], log["slip"][:n]
    est = OnlineEstimator(ROBOT, cfg)
    table = est.update_many(t, z, slip=s)
    inv = est.sinkage_model
    rls = RecursiveLeastSquares(cfg.forgetting)
    noise = cfg.slip_noise**2
    rel2 = cfg.sinkage_noise_rel**2
    assert table["used"].sum() > 350
    for i in range(n):
        if table["used"][i]:  # a sample that passed the gates brings its moments
            var_z = rel2 / (1 + rel2) * (z[i] * z[i])
            one = inv.regressor(z[i : i + 1], ROBOT.wheel_load_kn, var_z)
            phi, phi_sq = float(one[0][0]), float(one[1][0])
            rls.update_moments(phi * s[i] / noise, phi_sq / noise)
        else:  # any other only forgets
            rls.update_moments(0.0, 0.0)
        if table["valid"][i]:
            # ln RCI = ln(theta) / 5; the object and the step run the same rls_step
            want = math.log(rls.theta) / 5
            assert math.log(table["rci_kpa"][i]) == pytest.approx(want, rel=1e-13)


def test_chunk_of_zero_samples_changes_nothing() -> None:
    est = OnlineEstimator(ROBOT)
    before = est._state.copy()
    table = est.update_many(np.empty(0), np.empty(0), slip=np.empty(0))
    assert len(table) == 0
    np.testing.assert_array_equal(est._state, before)


def test_other_models_are_refused() -> None:
    class Peak:
        def peak(self, bn):  # pragma: no cover - never called
            return bn, bn

    with pytest.raises(TypeError, match="BrixiusTraction"):
        OnlineEstimator(ROBOT, traction_model=Peak())


def test_reason_code_names_are_not_shadowed() -> None:
    # The steps' modules hold reason codes, state and settings indices side by side;
    # a settings index named STANDSTILL once replaced the reason code of that name.
    for module in (output_stage, sinkage_step, torque_step):
        for code, reason in enumerate(REASONS):
            assert getattr(module, reason.upper(), code) == code, (module.__name__, reason)
