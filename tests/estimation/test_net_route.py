"""Tests of the streaming net-traction route (:mod:`terratrac.estimation.net_route`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from net_fit_helpers import assert_no_worse, assert_same_fit, scipy_fit
from terratrac.estimation import EstimatorConfig, log_layout, make_estimator, net_step
from terratrac.estimation.net_route import (
    NET_COLUMNS,
    NetRoute,
    apex_bins,
    fill_gap,
    fuse_net,
    turned_over,
)
from terratrac.estimation.net_traction import FAMILIES, bin_points, fit_binned, observed_peak
from terratrac.models.brixius import friction_coefficient
from terratrac.robot import GRAVITY_MPS2, load_robot
from terratrac.simulation import load_scenario
from terratrac.simulation.controllers import run

ROBOT = load_robot("default")
POSITIONS = ("fl", "fr", "rl", "rr")
TORQUE_SCALE = 1.05  # the logged torque over the true one
C0, C1 = 0.12, 0.16  # the constructed drive's MR/W = C0 + C1 |S|
BN = 10.0


def _constructed_drive(n: int = 6000) -> dict[str, np.ndarray]:
    """A four-wheel drive whose accelerometer is written from its forces by hand.

    The slips and the body speed are chosen; each wheel's net traction is eq. 5
    at Bn 10, its motion resistance ``W (C0 + C1 |S|)``, its gross traction their
    sum; its torque, held until the next sample, spins it up to the next sample's
    speed against the mean gross traction between them (``J dw = (T - r GT) dt``)
    and is logged 5 % high; the body's specific force is the forces' sum over the mass
    (``m f = sum DP + F_d``).
    """
    r = ROBOT.radius_m
    dt = 0.01
    t = np.arange(n + 1) * dt
    v = 1.2 + 0.4 * np.sin(2 * math.pi * t / 7.0)
    slip = {
        "fl": 0.05 + 0.04 * (1 + np.sin(2 * math.pi * t / 11.0)),
        "fr": 0.05 + 0.04 * (1 + np.sin(2 * math.pi * t / 11.0)),
        "rl": 0.03 + 0.05 * (1 + np.cos(2 * math.pi * t / 5.0)),
        "rr": 0.03 + 0.05 * (1 + np.cos(2 * math.pi * t / 5.0)),
    }
    load_n = ROBOT.wheel_load_kn * 1000.0
    drag = 0.5 * ROBOT.drag_coefficient * ROBOT.air_density_kgpm3 * ROBOT.frontal_area_m2
    log: dict[str, np.ndarray] = {"time_s": t[:n], "body_speed_mps": v[:n]}
    net_force = np.zeros(n)
    for p in POSITIONS:
        s = slip[p]
        dp = np.asarray(friction_coefficient(s, BN)) * load_n
        mr = load_n * (C0 + C1 * np.abs(s))
        gt = dp + mr
        omega = v / (r * (1.0 - s))
        between = 0.5 * (gt[1:] + gt[:-1])
        torque = r * between + ROBOT.wheel_inertia_kgm2 * np.diff(omega) / dt
        log[f"wheel_speed_radps_{p}"] = omega[:n]
        log[f"wheel_torque_nm_{p}"] = TORQUE_SCALE * torque
        log[f"slip_{p}"] = s[:n]
        log[f"wheel_load_kn_{p}"] = np.full(n, load_n / 1000.0)
        net_force += dp[:n]
    log["imu_accel_x_mps2"] = (net_force - drag * v[:n] * np.abs(v[:n])) / ROBOT.mass_kg
    return log


def net_inputs(log: dict[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """The arguments of :meth:`NetRoute.update_many` from a four-wheel log (level ground)."""

    def each(quantity: str) -> np.ndarray:
        return np.column_stack([log[f"{quantity}_{p}"] for p in POSITIONS])

    return (
        log["time_s"],
        log["body_speed_mps"],
        log["imu_accel_x_mps2"],
        np.zeros(log["time_s"].size),
        each("wheel_speed_radps"),
        each("wheel_torque_nm"),
        each("slip"),
        each("wheel_load_kn"),
    )


def _route_on(log: dict[str, np.ndarray]) -> NetRoute:
    route = NetRoute(ROBOT, EstimatorConfig(), POSITIONS, loads_logged=True)
    route.update_many(*net_inputs(log))
    return route


@pytest.fixture(scope="module")
def constructed() -> NetRoute:
    return _route_on(_constructed_drive())


def test_the_balance_learns_the_torque_scale_of_a_constructed_drive(constructed):
    assert constructed.theta[0] == pytest.approx(1.0 / TORQUE_SCALE, rel=2e-3)


def test_the_balance_learns_the_motion_resistance_of_a_constructed_drive(constructed):
    assert constructed.theta[1] == pytest.approx(C0, abs=2e-3)
    assert constructed.theta[2] == pytest.approx(C1, abs=1e-2)


def test_the_binned_net_traction_follows_the_constructed_curve(constructed):
    slip, ratio, _ = constructed.points()
    expected = np.asarray(friction_coefficient(slip, BN))
    np.testing.assert_allclose(ratio, expected, atol=0.01)


@pytest.mark.parametrize("family", FAMILIES)
def test_the_constructed_drives_bins_fit_as_under_scipy(constructed, family):
    bins = bin_points(*constructed.points())
    fit, reference = fit_binned(family, bins), scipy_fit(family, bins)
    assert_no_worse(fit, reference)
    assert_same_fit(fit, reference)


def test_a_drive_below_the_peak_does_not_observe_it(constructed):
    assert constructed.peak is not None
    assert not constructed.peak.peak_observed


def _sandy(controller: str) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """A four-wheel sandy drive with the IMU 0.3 deg tilted, torques 5 % high, mass 3 % off."""
    bias = GRAVITY_MPS2 * math.sin(math.radians(0.3))
    scenario = load_scenario("four_wheel_sandy", seed=3).with_overrides(
        log_imu=True, imu_accel_bias_mps2=bias, imu_pitch_bias_deg=0.3
    )
    cols = run(scenario, controller).log_columns()
    log = {
        k: TORQUE_SCALE * v if k.startswith("wheel_torque_nm") else v
        for k, v in cols.items()
        if not k.startswith(("motor_current_a", "true_"))
    }
    robot = dataclasses.replace(ROBOT, mass_kg=1.03 * ROBOT.mass_kg)
    table = make_estimator(robot, None, log_layout(list(log))).update_many(log["time_s"], log)
    return table.columns, cols


@pytest.fixture(scope="module")
def probed() -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    return _sandy("probe")


@pytest.fixture(scope="module")
def unprobed() -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    return _sandy("traction")


def test_a_probed_drive_observes_the_peak(probed):
    table, _ = probed
    assert bool(table["peak_observed"][-1])


def test_a_probed_drive_brackets_the_true_peak(probed):
    table, truth = probed
    true_mu = truth["true_mu_peak"][-1]
    assert table["mu_peak_net_lo"][-1] <= true_mu <= table["mu_peak_net_hi"][-1]


def test_a_probed_drive_learns_the_torque_scale(probed):
    table, _ = probed
    assert table["torque_scale_net"][-1] == pytest.approx(1.0 / TORQUE_SCALE, rel=0.01)


def test_a_drive_that_never_passes_the_peak_does_not_observe_it(unprobed):
    table, _ = unprobed
    assert not table["peak_observed"].any()


def test_a_drive_that_never_passes_the_peak_brackets_the_true_peak(unprobed):
    table, truth = unprobed
    true_mu = truth["true_mu_peak"][-1]
    assert table["mu_peak_net_lo"][-1] <= true_mu <= table["mu_peak_net_hi"][-1]


# -- the bins' standard errors on a correlated stream -----------------------------------
def _ar1_bins(rho: float, blocks: int, seed: int) -> tuple[float, float]:
    """Fold an AR(1) stream of one wheel's DP/W (sd 0.05) into a route's bins by hand.

    Returns the bin's mean DP/W and its standard error (the route's theta is its
    prior, kappa = 1, c0 0.1, c1 0.15; the slip is held at 0.2, the inertia at 0).
    """
    config = EstimatorConfig().with_keys({"net.slip_bin": 0.5})
    route = NetRoute(ROBOT, config, ("fl",))
    kappa, c0, c1 = route.theta
    rng = np.random.default_rng(seed)
    x = rng.normal()
    load, slip = np.array([1000.0]), np.array([0.2])
    zero, steady = np.zeros(1), np.ones(1)
    for _ in range(blocks):
        ratio = 0.3 + 0.05 * x  # DP/W
        drive = (ratio + c0 + c1 * slip) * load / kappa
        net_step.add_to_bins(
            drive, zero, load, slip, steady, route._state, route._weight,
            route._sums, route._moments, route._par,
        )  # fmt: skip
        x = rho * x + math.sqrt(1.0 - rho * rho) * rng.normal()
    _, ratio, se = route.points()
    return float(ratio[0]), float(se[0])


@pytest.mark.parametrize("rho", [0.0, 0.9])
def test_a_bins_standard_error_is_the_scatter_of_its_mean_over_correlated_streams(rho):
    runs = [_ar1_bins(rho, 300, seed) for seed in range(200)]
    means, se = np.array(runs).T
    # the scatter of 200 means is known to about sqrt(1/400) = 5 % (four of that: 20 %)
    assert float(np.sqrt(np.mean(se**2))) == pytest.approx(float(np.std(means)), rel=0.2)


def test_a_bins_slope_in_a_slowly_moving_slip_is_not_counted_as_its_noise():
    # DP/W on a line of slope 2 in the slip, the slip drifting slowly over the bin
    # (0.15-0.25), white noise 0.005 (below net.point_sd, 0.01): the bin's mean at its
    # mean slip is known to point_sd / sqrt(n), not to the slip-driven spread of 0.07
    config = EstimatorConfig().with_keys({"net.slip_bin": 0.5})
    route = NetRoute(ROBOT, config, ("fl",))
    kappa, c0, c1 = route.theta
    rng = np.random.default_rng(5)
    load, zero, steady = np.array([1000.0]), np.zeros(1), np.ones(1)
    blocks = 300
    for k in range(blocks):
        slip = np.array([0.2 + 0.05 * math.sin(2.0 * math.pi * k / blocks)])
        ratio = 0.3 + 2.0 * (slip - 0.2) + 0.005 * rng.normal()
        drive = (ratio + c0 + c1 * slip) * load / kappa
        net_step.add_to_bins(
            drive, zero, load, slip, steady, route._state, route._weight,
            route._sums, route._moments, route._par,
        )  # fmt: skip
    _, _, se = route.points()
    assert float(se[0]) == pytest.approx(0.01 / math.sqrt(blocks), rel=0.2)


def test_a_correlated_streams_bins_are_wider_than_independent_samples_would_be():
    se = np.median([_ar1_bins(0.9, 300, seed)[1] for seed in range(20)])
    assert se > 3.0 * 0.05 / math.sqrt(300)  # n_eff = n (1 - rho) / (1 + rho): sqrt(19) wider


# -- the local turnover test and the gap around an observed maximum -------------------
def test_bins_that_still_rise_at_their_maximum_have_not_turned_over():
    slip = np.array([0.05, 0.1, 0.15, 0.2])
    assert not turned_over(slip, 2.0 * slip, np.full(4, 0.002), 2.0, 0.05)


def test_a_flat_hold_after_a_rise_has_turned_over():
    slip = np.array([0.05, 0.1, 0.57, 0.59])
    ratio = np.array([0.1, 0.2, 0.445, 0.44])  # the last bin within the noise of the top
    assert turned_over(slip, ratio, np.full(4, 0.004), 2.0, 0.05)


def test_a_maximum_on_the_deepest_slip_has_not_turned_over():
    slip = np.array([0.05, 0.1, 0.57, 0.59])
    ratio = np.array([0.1, 0.2, 0.44, 0.445])  # flat within the noise, but nothing past it
    assert not turned_over(slip, ratio, np.full(4, 0.004), 2.0, 0.05)


def test_the_gap_below_an_observed_maximum_widens_its_slip_interval():
    slip = np.array([0.02, 0.05, 0.08, 0.1, 0.57, 0.59, 0.61])
    ratio = np.asarray(friction_coefficient(slip, BN))
    se = np.full(slip.size, 0.003)
    peak = fill_gap(observed_peak(slip, ratio, se), bin_points(slip, ratio, se), 2.0)
    assert peak.slip_peak_lo == pytest.approx(0.1)


def test_an_observed_peak_beside_a_gap_is_the_apex_of_the_parabola_through_its_neighbours():
    slip = np.array([0.1, 0.2, 0.4, 0.45, 0.7, 0.8])
    ratio = 0.3 - 2.0 * (slip - 0.42) ** 2  # a parabola, outside eq. 5's family, peak 0.3
    se = np.full(slip.size, 0.003)
    peak = fill_gap(observed_peak(slip, ratio, se), bin_points(slip, ratio, se), 2.0)
    assert peak.mu_peak == pytest.approx(0.3, abs=1e-12)


def test_an_observed_peak_beside_a_gap_reaches_down_to_its_parabolas_lower_bound():
    rng = np.random.default_rng(6)  # noise that puts the apex's bound below the bins'
    slip = np.array([0.1, 0.2, 0.4, 0.45, 0.7, 0.8])
    se = np.full(slip.size, 0.01)
    ratio = 0.3 - 2.0 * (slip - 0.42) ** 2 + rng.normal(0.0, 0.01, slip.size)
    near = apex_bins(slip, float(slip[np.argmax(ratio)]))
    (c2, c1, c0), cov = np.polyfit(slip[near], ratio[near], 2, w=1.0 / se[near], cov="unscaled")
    grad = np.array([c1**2 / (4 * c2**2), -c1 / (2 * c2), 1.0])
    apex, apex_se = c0 - c1**2 / (4 * c2), math.sqrt(grad @ cov @ grad)
    bins = observed_peak(slip, ratio, se)
    peak = fill_gap(bins, bin_points(slip, ratio, se), 2.0)
    assert apex - 2.0 * apex_se < bins.mu_peak_lo
    assert peak.mu_peak_lo == pytest.approx(apex - 2.0 * apex_se, rel=1e-9)


def test_the_apex_bins_are_the_top_and_its_neighbours_within_the_half_width():
    slip = np.array([0.05, 0.1, 0.2, 0.25, 0.3, 0.32, 0.38, 0.6])
    near = apex_bins(slip, 0.25)  # within 0.1: 0.2 to 0.32 (0.38 is 0.13 away)
    np.testing.assert_array_equal(near, [False, False, True, True, True, True, False, False])


def test_the_apex_bins_reach_across_a_gap_to_the_nearest_bin_on_each_side():
    slip = np.array([0.1, 0.2, 0.4, 0.45, 0.7, 0.8])
    np.testing.assert_array_equal(apex_bins(slip, 0.4), [False, True, True, True, False, False])
    np.testing.assert_array_equal(apex_bins(slip, 0.45), [False, False, True, True, True, False])


def test_an_observed_peak_on_a_skewed_curve_is_at_its_slip_of_maximum():
    # a curve outside eq. 5's family that rises fast and falls slowly:
    # DP/W = 0.5 (1 - exp(-S / 0.1)) - 0.3 S, maximum at S* = 0.1 ln(50 / 3) = 0.281
    slip = np.arange(0.0125, 0.6, 0.025)
    ratio = 0.5 * (1.0 - np.exp(-slip / 0.1)) - 0.3 * slip
    se = np.full(slip.size, 0.002)
    peak = fill_gap(observed_peak(slip, ratio, se), bin_points(slip, ratio, se), 2.0)
    # a least-squares parabola over a window of half-width h about the top picks up
    # the cubic term: its apex moves by about f3 h^2 / (10 |f2|) = 30 * 0.01 / 30
    # = 0.01 towards the slow side (f2, f3 the curve's 2nd and 3rd derivatives at
    # S*), plus up to half a bin (0.0125) for the window centred on the top bin
    assert peak.slip_peak == pytest.approx(0.1 * math.log(50.0 / 3.0), abs=0.01 + 0.0125)
    assert peak.slip_peak_lo <= peak.slip_peak <= peak.slip_peak_hi


# -- fusion ---------------------------------------------------------------------------
def _model(lo: float, mu: float, hi: float) -> dict[str, np.ndarray]:
    cols = {
        "mu_peak": mu,
        "mu_peak_lo": lo,
        "mu_peak_hi": hi,
        "slip_peak": 0.4,
        "slip_peak_lo": 0.35,
        "slip_peak_hi": 0.45,
        "max_traction_kn": mu * 2.0,
        "max_traction_kn_lo": lo * 2.0,
        "max_traction_kn_hi": hi * 2.0,
        "valid": True,
        "model_mismatch": False,
    }
    return {k: np.array([v]) for k, v in cols.items()}


def _net(lo: float, mu: float, hi: float, *, observed: bool) -> dict[str, np.ndarray]:
    cols = {
        "mu_peak_net": mu,
        "mu_peak_net_lo": lo,
        "mu_peak_net_hi": hi,
        "slip_peak_net": 0.42,
        "slip_peak_net_lo": 0.3,
        "slip_peak_net_hi": 0.6,
        "peak_observed": observed,
        "valid_net": True,
    }
    return {k: np.array([v]) for k, v in cols.items()}


def test_an_observed_net_peak_is_the_fused_peak():
    fused = fuse_net(_model(0.3, 0.33, 0.36), _net(0.34, 0.35, 0.36, observed=True), 2.0)
    assert (fused["mu_peak_lo"][0], fused["mu_peak"][0]) == (0.34, 0.35)


def test_agreeing_routes_fuse_to_the_intersection_of_their_intervals():
    fused = fuse_net(_model(0.3, 0.33, 0.36), _net(0.32, 0.5, 0.9, observed=False), 2.0)
    assert (fused["mu_peak_lo"][0], fused["mu_peak"][0], fused["mu_peak_hi"][0]) == (
        0.32,
        0.33,
        0.36,
    )


def test_routes_apart_beyond_their_intervals_raise_model_mismatch():
    fused = fuse_net(_model(0.2, 0.22, 0.24), _net(0.3, 0.5, 0.9, observed=False), 2.0)
    assert bool(fused["model_mismatch"][0])


def test_the_fused_envelope_follows_the_fused_peak_at_the_load():
    fused = fuse_net(_model(0.3, 0.33, 0.36), _net(0.34, 0.35, 0.36, observed=True), 2.0)
    assert fused["max_traction_kn"][0] == pytest.approx(0.7)


# -- the front door ---------------------------------------------------------------------
def test_a_log_with_the_accelerometer_and_torques_gets_the_net_columns():
    names = list(_constructed_drive(10))
    assert make_estimator(ROBOT, None, log_layout(names)).columns[-len(NET_COLUMNS) :] == (
        NET_COLUMNS
    )


def test_the_net_route_can_be_switched_off():
    names = list(_constructed_drive(10))
    config = EstimatorConfig().with_keys({"net.enabled": False})
    assert not set(NET_COLUMNS) & set(make_estimator(ROBOT, config, log_layout(names)).columns)


def test_a_log_without_the_accelerometer_keeps_its_columns():
    names = [n for n in _constructed_drive(10) if n != "imu_accel_x_mps2"]
    assert make_estimator(ROBOT, None, log_layout(names)).net is None


def test_the_stream_and_the_chunk_give_the_same_net_columns():
    log = _constructed_drive(1500)
    names = list(log)
    chunk = make_estimator(ROBOT, None, log_layout(names)).update_many(log["time_s"], log)
    stream = make_estimator(ROBOT, None, log_layout(names))
    rows = [
        stream.update(t, {k: float(v[i]) for k, v in log.items()})
        for i, t in enumerate(log["time_s"])
    ]
    for name in NET_COLUMNS:  # the net route's recursion is the same kernel code
        np.testing.assert_array_equal([row[name] for row in rows], chunk[name])
    # the fused peak also takes the model routes', whose stream and batch agree to round-off
    np.testing.assert_allclose([row["mu_peak"] for row in rows], chunk["mu_peak"], rtol=1e-9)


def test_chunks_one_after_another_give_the_one_calls_net_columns():
    log = _constructed_drive(1500)
    names = list(log)
    whole = make_estimator(ROBOT, None, log_layout(names)).update_many(log["time_s"], log)
    est = make_estimator(ROBOT, None, log_layout(names))
    parts = [
        est.update_many(log["time_s"][s], {k: v[s] for k, v in log.items()})
        for s in (slice(0, 700), slice(700, None))
    ]
    joined = np.concatenate([p["mu_peak_net"] for p in parts])
    np.testing.assert_array_equal(joined, whole["mu_peak_net"])


def test_paper_mode_has_no_net_route():
    names = list(_constructed_drive(10))
    assert make_estimator(ROBOT, EstimatorConfig.paper_mode(), log_layout(names)).net is None


def test_a_streamed_row_with_the_net_route_lists_the_estimators_columns_in_order():
    log = _constructed_drive(50)
    est = make_estimator(ROBOT, None, log_layout(list(log)))
    row = est.update(0.0, {k: float(v[0]) for k, v in log.items()})
    assert tuple(dict(row)) == est.columns


def test_a_one_wheel_logs_stream_fuses_its_envelope_at_the_logged_load_as_its_chunk():
    scenario = load_scenario("sandy").with_overrides(log_imu=True, log_torque=True)
    log = {
        k: v
        for k, v in run(scenario, "velocity").log_columns().items()
        if not k.startswith(("true_", "motor_current_a"))
    }
    layout = log_layout(list(log))
    chunk = make_estimator(scenario.robot, None, layout).update_many(log["time_s"], log)
    est = make_estimator(scenario.robot, None, layout)
    rows = [
        est.update(t, {k: float(v[i]) for k, v in log.items()}) for i, t in enumerate(log["time_s"])
    ]
    assert chunk["valid_net"].any()
    assert np.ptp(log["wheel_load_kn"]) > 0.1  # the logged load moves: not the static one
    np.testing.assert_allclose(
        [row["max_traction_kn"] for row in rows], chunk["max_traction_kn"], rtol=1e-9
    )
