"""Tests of what keeps the estimator honest off its model: learned noise, the slip-band
test (``model_mismatch``), the model discrepancy and the zero-slip sinkage term."""

from __future__ import annotations

import dataclasses
import math
from statistics import NormalDist

import numpy as np
import pytest

from estimation_helpers import ROBOT, T, sinkage
from terratrac.estimation import (
    EstimatorConfig,
    OnlineEstimator,
    SinkageSettings,
    estimate_batch,
    gates,
    output_stage,
    sinkage_step,
    summarize,
)
from terratrac.estimation.mismatch import mismatch_reason
from terratrac.models.willoughby import willoughby_sinkage

Z95 = NormalDist().inv_cdf(0.975)


def two_level_log(
    rci: float = 200.0,
    *,
    offset_m: float = 0.0,
    abs_noise_m: float = 0.0,
    rel_noise: float = 0.05,
    seed: int = 0,
    n: int = 4000,
) -> dict[str, np.ndarray]:
    """Cruise (S 0.03) and climb (S 0.14) in turns of 5 s, as the presets drive.

    Slip noise 0.005 absolute; sinkage noise relative and/or absolute, and a
    laser that reads ``offset_m`` too deep.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    s_true = np.where((t // 5.0) % 2 == 0, 0.03, 0.14)
    z_true = sinkage(rci, s_true)
    z = offset_m + z_true * (1 + rel_noise * rng.standard_normal(n))
    z = z + abs_noise_m * rng.standard_normal(n)
    return {"time_s": t, "slip": s_true + 0.005 * rng.standard_normal(n), "sinkage_m": z}


def run(log: dict[str, np.ndarray], config: EstimatorConfig | None = None):
    return estimate_batch(ROBOT, log["time_s"], log["sinkage_m"], slip=log["slip"], config=config)


def test_learned_variance_is_half_the_mean_squared_difference():
    # White noise of sd 0.5 mm on a constant reading: the difference-based variance is an
    # unbiased estimate of sigma^2. With forgetting 0.99 it averages ~199 half squared
    # differences of consecutive (hence correlated) pairs; its relative sd is about
    # sqrt(3 / 199) ~ 0.12 (the variance of (e_k - e_(k-1))^2 / 2 is 2 sigma^4, adjacent
    # terms correlate by 1/4): 4 sd is 0.5.
    par = np.zeros(sinkage_step.N_SETTINGS)
    par[output_stage.NOISE_FORGETTING] = 0.99
    par[output_stage.NOISE_PRIOR] = 0.0
    par[output_stage.OUTLIER2] = 25.0
    state = sinkage_step.new_state(1)
    rng = np.random.default_rng(3)
    sigma = 0.5e-3
    var = math.nan
    for x in 0.01 + sigma * rng.standard_normal(2000):
        var = gates.learned_variance(
            state, par, sinkage_step.NZ_SUM, sinkage_step.Z_PREV, float(x), sigma**2
        )
    assert var == pytest.approx(sigma**2, rel=0.5)


def test_learned_variance_starts_from_the_configured_prior():
    par = np.zeros(sinkage_step.N_SETTINGS)
    par[output_stage.NOISE_FORGETTING] = 0.99
    par[output_stage.NOISE_PRIOR] = 20.0
    par[output_stage.OUTLIER2] = 25.0
    state = sinkage_step.new_state(1)
    # the first reading has no predecessor: the prior alone
    assert gates.learned_variance(
        state, par, sinkage_step.NZ_SUM, sinkage_step.Z_PREV, 0.01, 4e-8
    ) == pytest.approx(4e-8)
    # a repeat adds a zero half-square: 20 prior samples and one of 0
    assert gates.learned_variance(
        state, par, sinkage_step.NZ_SUM, sinkage_step.Z_PREV, 0.01, 4e-8
    ) == pytest.approx(20 * 4e-8 / 21)


def test_absolute_sinkage_noise_is_learned_and_the_interval_covers():
    # Firm soil (RCI 600, sinkage ~1-2 mm) read by a laser with 0.5 mm absolute noise
    # while the estimator is configured for 5 % relative noise: with the configured noise
    # the bias compensation is far too small and the interval misses the truth; with the
    # noise learned (and nothing else changed) it holds it.
    log = two_level_log(600.0, abs_noise_m=0.5e-3, rel_noise=0.0, seed=1)
    truth = math.log(600.0)
    fixed = EstimatorConfig.paper_mode()
    learned = dataclasses.replace(fixed, learn_noise=True)
    for config, covers in ((fixed, False), (learned, True)):
        table = run(log, config)
        lo, hi = np.log(table["rci_kpa_lo"][-1]), np.log(table["rci_kpa_hi"][-1])
        assert bool(lo <= truth <= hi) == covers


def test_model_world_raises_no_mismatch():
    # Eq. 8 exactly, two slip levels, 5 % sinkage noise: the bands agree; at 4 sd a false
    # flag has a two-sided probability of 6e-5 per independent look.
    table = run(two_level_log(200.0, seed=2))
    valid = table["valid"]
    assert not table["model_mismatch"][valid].any()
    assert abs(table["slip_band_gap"][-1]) < 0.02


def test_a_laser_offset_opens_the_band_gap_and_raises_mismatch():
    # 1 mm of offset on ~10-13 mm of sinkage: the low-slip band reads the larger share of
    # it (eq. 9: ln RCI - 3/5 ln z), so its RCI is lower and the gap high - low is positive.
    table = run(two_level_log(200.0, offset_m=1e-3, seed=2))
    assert table["slip_band_gap"][-1] > 0.0
    assert table["model_mismatch"][-1]
    summary = summarize(table)
    assert summary.model_mismatch
    assert summary.mismatch_samples > 0
    assert "zero-slip sinkage" in summary.mismatch_reason


def test_mismatch_reason_names_the_band_that_reads_lower():
    assert "lower than the high-slip" in mismatch_reason(0.1)
    assert "higher than the high-slip" in mismatch_reason(-0.1)
    assert "10 %" in mismatch_reason(-math.log(0.9))


def test_discrepancy_and_offset_terms_add_in_quadrature():
    # The same filter with and without the two terms: the interval's sigma of ln RCI grows
    # from s to sqrt(s^2 + sigma_d^2 + (3/5 sigma_a / z)^2) with z the sinkage level (one
    # slip level here, so the band gap adds nothing and z is the mean sinkage).
    rng = np.random.default_rng(4)
    n = 1500
    t = np.arange(n) / 100.0
    s = 0.1 + 0.005 * rng.standard_normal(n)
    z_true = float(sinkage(200.0, np.array([0.1]))[0])
    z = z_true * (1 + 0.05 * rng.standard_normal(n))
    log = {"time_s": t, "slip": s, "sinkage_m": z}
    base = EstimatorConfig.paper_mode()
    wide = dataclasses.replace(base, model_discrepancy=0.05, zero_slip_sinkage_sd_m=0.5e-3)
    a, b = run(log, base), run(log, wide)
    sigma_a = np.log(a["rci_kpa_hi"][-1] / a["rci_kpa"][-1]) / Z95
    sigma_b = np.log(b["rci_kpa_hi"][-1] / b["rci_kpa"][-1]) / Z95
    z_level = float(np.mean(z[-400:]))  # the bands' forgotten mean (0.995), ~200 samples
    want = math.sqrt(sigma_a**2 + 0.05**2 + (0.6 * 0.5e-3 / z_level) ** 2)
    # the level is a forgotten mean over ~200 samples of 5 % noise: 0.35 % on z, ~0.1 % here
    assert sigma_b == pytest.approx(want, rel=0.01)
    assert b["rci_kpa"][-1] == a["rci_kpa"][-1]  # the terms widen, they do not move


def test_paper_mode_reproduces_the_configured_noise_filter_exactly():
    # Paper mode is the paper's estimator (the reproduction's Table II): the held
    # sigma of its slow filter is the interval's, with no term added, at the forgetting
    # Table II was measured with.
    cfg = EstimatorConfig.paper_mode()
    assert cfg.slow_forgetting == 0.995
    log = two_level_log(200.0, offset_m=1e-3, seed=6)  # a gap that would widen the default
    est = OnlineEstimator(ROBOT, cfg)
    est.update_many(log["time_s"], log["sinkage_m"], slip=log["slip"])
    state = est._state
    assert state[sinkage_step.OUT_SIGMA] == state[sinkage_step.HOLD_SIGMA]


def test_a_rear_wheel_in_the_rut_is_inverted_with_its_passes():
    # Eq. 8 with N = 2 (sqrt(2) deeper): told passes=2 the estimator recovers the RCI,
    # told nothing it reads a softer soil (RCI times 2^(-3/10), eq. 9).
    rng = np.random.default_rng(5)
    n = 1500
    t = np.arange(n) / 100.0
    s = 0.1 + 0.02 * np.sin(t)
    z = willoughby_sinkage(
        300.0,
        s,
        ROBOT.wheel_load_kn,
        T.width_m,
        T.diameter_m,
        T.section_height_m,
        T.deflection_m,
        passes=2,
    )
    log = {"time_s": t, "slip": s + 1e-4 * rng.standard_normal(n), "sinkage_m": z}
    cfg = dataclasses.replace(EstimatorConfig.paper_mode(), sinkage_noise_rel=0.0)
    told = OnlineEstimator(ROBOT, cfg, passes=2.0).update_many(
        log["time_s"], log["sinkage_m"], slip=log["slip"]
    )
    untold = run(log, cfg)
    assert told["rci_kpa"][-1] == pytest.approx(300.0, rel=0.01)
    assert untold["rci_kpa"][-1] == pytest.approx(300.0 * 2**-0.3, rel=0.01)


def rest_then_drive_log(
    offset_m: float, *, dropout: slice | None = None, seed: int = 7
) -> dict[str, np.ndarray]:
    """Stand 0.5 s, accelerate at 1 m/s^2 to 1.2 m/s, drive; slip 0.03 / 0.14 in turns.

    The speeds are read (slip by eq. 1, body speed noise 0.01 m/s while moving, both
    exactly 0 at rest as encoders read there); the laser reads ``offset_m`` too deep
    throughout (at rest it reads just that). ``dropout`` zeroes both speeds over those
    samples (an odometry that drops out while the robot drives).
    """
    rng = np.random.default_rng(seed)
    n = 3000
    t = np.arange(n) / 100.0
    v = np.clip(t - 0.5, 0.0, 1.2)
    s_true = np.where(v > 0.0, np.where((t // 5.0) % 2 == 0, 0.03, 0.14), 0.0)
    z = offset_m + sinkage(200.0, s_true) * (1 + 0.05 * rng.standard_normal(n))
    moving = v > 0.0
    body = v + np.where(moving, 0.01 * rng.standard_normal(n), 0.0)
    wheel = v / (ROBOT.radius_m * (1.0 - s_true))
    if dropout is not None:
        body[dropout] = 0.0
        wheel[dropout] = 0.0
    return {"time_s": t, "sinkage_m": z, "body_speed_mps": body, "wheel_speed_radps": wheel}


def run_with_speed(log: dict[str, np.ndarray], config: EstimatorConfig | None = None):
    est = OnlineEstimator(ROBOT, config)
    table = est.update_many(
        log["time_s"],
        log["sinkage_m"],
        body_speed_mps=log["body_speed_mps"],
        wheel_speed_radps=log["wheel_speed_radps"],
    )
    return table, est._state


NO_GUARD = EstimatorConfig(sinkage=SinkageSettings(rest_max_accel_mps2=1e9))
"""A rest detector without the jump test (what the guarded one is compared with)."""


def test_the_sinkage_at_rest_is_learned_and_subtracted():
    # A laser 1 mm too deep on 10-13 mm of sand sinkage: eq. 9 reads the soil
    # (1 + 1/11)^(3/5) - 1 ~ 5 % soft (3.6 % here, over both slip levels); the reading
    # at rest is the offset, and subtracted it gives the estimate of the same log
    # without the offset back, to the filter's noise (~0.1 % between two logs that
    # share their noise draws).
    log = rest_then_drive_log(1e-3)
    without, _ = run_with_speed(rest_then_drive_log(0.0))
    learned, state = run_with_speed(log)
    fixed, _ = run_with_speed(log, EstimatorConfig(learn_zero_slip_sinkage=False))
    assert set(learned["reason"][:50]) == {"standstill"}
    assert state[sinkage_step.ZS_SUM] == pytest.approx(1e-3, rel=1e-9)  # the mean reading at rest
    assert learned["rci_kpa"][-1] == pytest.approx(without["rci_kpa"][-1], rel=0.005)
    assert fixed["rci_kpa"][-1] < 0.98 * without["rci_kpa"][-1]


def test_an_odometry_that_drops_out_is_not_a_rest():
    # Both speeds read 0 for 1 s while the robot drives at 1.2 m/s: they fall at
    # 120 m/s^2 and rise as fast, far beyond rest_max_accel_mps2, so the moving wheel's
    # ~11 mm of sinkage there is not taken for the zero-slip sinkage (without the jump
    # test it would be, and the soil would read far too soft).
    clean, _ = run_with_speed(rest_then_drive_log(0.0))
    log = rest_then_drive_log(0.0, dropout=slice(1500, 1600))
    guarded, state = run_with_speed(log)
    unguarded, _ = run_with_speed(log, NO_GUARD)
    assert state[sinkage_step.ZS_SUM] == 0.0  # only the true rest at the start: a reading of 0
    assert guarded["rci_kpa"][-1] == pytest.approx(clean["rci_kpa"][-1], rel=0.01)
    assert unguarded["rci_kpa"][-1] != pytest.approx(clean["rci_kpa"][-1], rel=0.1)


def test_a_log_that_starts_with_a_dead_odometry_learns_no_rest():
    # Speeds 0 from the first sample while the wheel already sinks ~10 mm, then 1.2 m/s at
    # once: the rest is left by a jump, so its readings are discarded.
    log = rest_then_drive_log(0.0, dropout=slice(0, 200))
    _, state = run_with_speed(log)
    _, unguarded = run_with_speed(log, NO_GUARD)
    assert state[sinkage_step.ZS_CNT] == 0.0
    assert unguarded[sinkage_step.ZS_CNT] > 0.0
