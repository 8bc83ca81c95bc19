"""Tests of the measured single-wheel tests against the route (reproduce/single_wheel.py)."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from single_wheel_helpers import SHARED, needs_shared_data
from terratrac.estimation.net_traction import FAMILIES, fit_family
from terratrac.io.single_wheel import EXPERIMENTS_FILE, WheelTest, read_single_wheel_tests
from terratrac.models.brixius import (
    friction_coefficient,
    gross_traction_ratio,
    motion_resistance_ratio,
    traction_peak,
    traction_terms_scalar,
)
from terratrac.models.coefficients import BIAS_PLY
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.reproduce.single_wheel import (
    DIGITISED_TORQUE_REL,
    NET_READING_SD,
    SINGLE_WHEEL_COLUMNS,
    SINGLE_WHEEL_FILE,
    TORQUE_SLIP_MAX,
    compare_wheel_test,
    meets_target,
    net_traction_peaks,
    torque_route_table,
    wheel_robot,
)
from terratrac.reproduce.tables import write_rows

SLIPS = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])


def _synthetic(rci_kpa, section_height_m=0.15735):
    """Ding's smooth wheel on a soil that follows eq. 8 exactly (noise-free sinkage)."""
    z = willoughby_sinkage(rci_kpa, SLIPS, 0.080, 0.165, 0.3147, section_height_m, 0.0)
    return WheelTest(
        "synthetic", "none", "none", 0.15735, 0.165, 0.0, 0, "soil", 0.011, 80.0,
        SLIPS, np.full(6, 12.0), np.asarray(z), np.full(6, math.nan),
    )  # fmt: skip


def _eq5_peak(bn, coefficients):
    """mu_p, S_p of eq. 5 by a numerical optimizer (independent of the closed-form peak)."""
    found = minimize_scalar(
        lambda s: -traction_terms_scalar(s, bn, 1.0, coefficients)[1],
        bounds=(1e-6, 1.0),
        method="bounded",
        options={"xatol": 1e-10},
    )
    return -found.fun, found.x


def test_the_rigid_wheel_robot_takes_the_test_wheel_and_load():
    t = _synthetic(50.0)
    robot = wheel_robot(t)
    assert robot.tire.deflection_m == 0.0
    assert robot.tire.width_m == 0.165
    assert robot.tire.diameter_m == pytest.approx(2 * 0.15735, rel=1e-15)
    assert robot.radius_m == 0.15735
    assert robot.wheel_load_kn == pytest.approx(0.080, rel=1e-15)


@pytest.mark.parametrize("rci_kpa", [20.0, 50.0, 200.0])
def test_sinkage_made_by_eq8_gives_its_rci_back(rci_kpa):
    # Round trip: eq. 8 makes the sinkage, the route inverts it (eq. 9).
    c = compare_wheel_test(_synthetic(rci_kpa))
    # per point, eq. 9 inverts eq. 8 exactly: every point gives the same mu_p
    assert c.point_mu_peak_max - c.point_mu_peak_min <= 1e-12
    assert c.valid
    # The filter's bias compensation for the 5 % sinkage noise it assumes moves the RCI of
    # noise-free data by +0.6 % (measured at 20, 50, 200 kPa); bound 1 %, and the 95 %
    # interval (+/- 2.2 % here) must hold the truth.
    assert c.rci_kpa == pytest.approx(rci_kpa, rel=0.01)
    assert c.rci_kpa_lo <= rci_kpa <= c.rci_kpa_hi
    mu, sp = _eq5_peak(c.mobility_number, wheel_robot(_synthetic(rci_kpa)).tire.coefficients)
    # the exact peak of eq. 5: the optimizer's xatol 1e-10 gives mu_p to ~1e-12
    assert c.mu_peak == pytest.approx(mu, abs=1e-9)
    assert c.slip_peak == pytest.approx(sp, abs=1e-5)


def test_the_section_height_cancels_for_a_rigid_wheel():
    # delta = 0: (1 - delta/h) = 1 whatever h; the wheel's h is set to r, any other gives the same
    a = compare_wheel_test(_synthetic(50.0))
    test = _synthetic(50.0)
    robot = wheel_robot(test)
    other = willoughby_sinkage(50.0, SLIPS, 0.080, 0.165, 0.3147, 0.02, 0.0)
    np.testing.assert_allclose(other, test.sinkage_m, rtol=1e-15)
    assert robot.tire.section_height_m == test.radius_m
    assert a.measured_dp_ratio_max == pytest.approx(12.0 / 80.0, rel=1e-15)


# ---------------------------------------------------------------- the torque route

TORQUE_SLIPS = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.6])
RADIUS_M, LOAD_N = 0.15735, 80.0


def _rig(bn):
    """Ding's smooth wheel on a rig whose soil follows eq. 3-5 exactly at mobility number bn.

    The torque is ``r W GT/W`` with GT/W of eq. 3 (``r W (A g(S) + C4)``), the drawbar
    pull ``W NT/W`` with NT/W of eq. 5; the sinkage is a placeholder (this is the torque
    route's test).
    """
    torque = np.asarray(gross_traction_ratio(TORQUE_SLIPS, bn)) * RADIUS_M * LOAD_N
    pull = np.asarray(friction_coefficient(TORQUE_SLIPS, bn)) * LOAD_N
    return WheelTest(
        "rig", "none", "none", RADIUS_M, 0.165, 0.0, 0, "soil", 0.011, LOAD_N,
        TORQUE_SLIPS, pull, np.full(6, 0.01), torque,
    )  # fmt: skip


# Tolerance of the torque route on noise-free torques: the route corrects g(S) for a slip
# noise of sigma = 0.005 (the configured slip_noise) that these exact slips do not have,
# which moves g by at most (C3 sigma)^2 / 2 = 7e-4 of exp(-C3 S) <= 7e-4 of g at S >= 0.1,
# so A by < 7e-4 relative; Bn = -ln(1 - A/C1)/C2 amplifies that by
# d ln Bn / d ln A = A / (C2 Bn (C1 - A)) <= 1.4 for Bn in [3, 20]: 1e-3 on Bn. mu_p moves
# by d mu_p / d Bn * dBn <= 0.03 * 1e-3 * 20 < 1e-3 absolute (measured: 5e-5 on Bn, 3e-5
# on mu_p), S_p likewise by < 1e-3.
BN_RTOL, PEAK_ATOL = 1e-3, 1e-3


@pytest.mark.parametrize("bn", [3.0, 5.6, 10.0, 20.0])
def test_the_torque_route_gives_the_rigs_mobility_number_and_exact_peak_back(bn):
    c = compare_wheel_test(_rig(bn))
    assert c.has_torque
    assert c.torque_points == 4  # S = 0, 0.1, 0.2, 0.3: slip <= TORQUE_SLIP_MAX
    assert c.torque_valid
    assert c.torque_mobility_number == pytest.approx(bn, rel=BN_RTOL)
    # the closed-form peak of eq. 5 at the true Bn, and a numerical optimizer's
    exact = traction_peak(bn, BIAS_PLY)
    mu, sp = _eq5_peak(bn, BIAS_PLY)
    for peak, slip in ((float(exact.mu_peak), float(exact.slip_peak)), (mu, sp)):
        assert c.torque_mu_peak == pytest.approx(peak, abs=PEAK_ATOL)
        assert c.torque_slip_peak == pytest.approx(slip, abs=PEAK_ATOL)
    assert c.torque_mu_peak_lo <= mu <= c.torque_mu_peak_hi
    assert c.torque_slip_peak_lo <= sp <= c.torque_slip_peak_hi
    assert not c.torque_model_mismatch  # the points lie on eq. 3 exactly


@pytest.mark.parametrize("bn", [5.6, 10.0])
def test_the_rigs_motion_resistance_is_eq4_and_the_target_is_met(bn):
    c = compare_wheel_test(_rig(bn))
    # measured MR/W = T/(r W) - DP/W = GT/W - NT/W, which eq. 4 is at the true Bn
    best = int(np.argmax(friction_coefficient(TORQUE_SLIPS, bn)))
    truth = float(motion_resistance_ratio(TORQUE_SLIPS[best], bn))
    assert c.measured_mr_ratio_at_max == pytest.approx(truth, rel=1e-12)
    # eq. 4 at the route's Bn: dMR/dBn = -C5/Bn^2 - C6 S / (2 Bn^1.5), times 1e-3 Bn
    assert c.predicted_mr_ratio_at_max == pytest.approx(truth, abs=1e-3 * (1.0 / bn + 0.2))
    # the measured maximum is the largest of six points on the curve, at or below mu_p;
    # the route's mu_p is the curve's peak: within 20 % of it, so the target holds
    assert c.torque_mu_peak >= c.measured_dp_ratio_max - PEAK_ATOL
    assert abs(c.torque_relative_error) <= 0.2
    assert c.torque_target_met


def test_the_torque_route_takes_only_the_points_with_slip_and_torque():
    test = _rig(10.0)
    torque = test.torque_nm.copy()
    torque[2] = math.nan  # S = 0.2: not reported
    table = torque_route_table(dataclasses.replace(test, torque_nm=torque))
    assert len(table["valid"]) == 3  # S = 0, 0.1, 0.3
    assert len(torque_route_table(test)["valid"]) == int(np.sum(TORQUE_SLIPS <= TORQUE_SLIP_MAX))


def test_a_test_without_torque_leaves_the_torque_route_empty():
    c = compare_wheel_test(_synthetic(50.0))  # torque all NaN
    assert not c.has_torque
    assert not c.torque_valid
    assert c.torque_points == 0
    assert math.isnan(c.torque_mu_peak)
    assert math.isnan(c.torque_noise_nm)
    assert not c.torque_target_met
    assert c.torque_reasons == ""


@pytest.mark.parametrize(
    ("error", "covers", "mismatch", "met"),
    [
        (0.19, False, False, True),
        (-0.2, False, False, True),
        (-0.21, False, False, False),
        (-0.5, True, False, False),  # covered but not flagged
        (-0.5, False, True, False),  # flagged but not covered
        (-0.5, True, True, True),
        (math.nan, False, False, False),
    ],
)
def test_the_target_is_within_20_percent_or_flagged_and_covered(error, covers, mismatch, met):
    assert meets_target(error, covers, mismatch) is met


# ---------------------------------------------------------------- the measured wheels

# Measured maximum DP/W and its slip, read off the file by hand (DP_max / W).
MEASURED = {
    "ding2011_smooth_w80": (15.0 / 80.0, 0.3),
    "ding2011_lug10_w80": (24.5 / 80.0, 0.6),
    "kls1_smooth_w59": (2.5 / 58.86, 0.4),
    "kls1_lug10_w59": (12.7 / 58.86, 0.4),
    "rashid1_fjs1_w24": (10.5 / 24.5, 0.5),
}
# Predicted / measured mu_p, as measured on the shared data (NaN: no valid estimate).
RATIO = {
    "ding2011_smooth_w80": 0.432,
    "ding2011_lug10_w80": 0.347,
    "kls1_smooth_w59": math.nan,
    "kls1_lug10_w59": math.nan,
    "rashid1_fjs1_w24": 0.189,
}
# The median of the per-point route (``terratrac predict`` on each point) over the measured peak.
POINT_RATIO = {
    "ding2011_smooth_w80": 0.839,
    "ding2011_lug10_w80": 0.469,
    "kls1_smooth_w59": 5.03,
    "kls1_lug10_w59": 0.387,
    "rashid1_fjs1_w24": 0.176,
}
# Reading-error band of the ratio: the points are digitised with a few % error. 5 % on a
# sinkage is 3 % on RCI (z^-3/5, eq. 9) and on Bn (eq. 2); at Bn 5.4, where these wheels
# land, d ln mu_p / d ln Bn = 5.9 (from the estimator's own mu_p interval against its Bn
# interval), so 18 % on mu_p, plus 3 % on DP: +/- 25 % relative. A change of the route
# larger than that fails the test.
RATIO_BAND = 0.25


@needs_shared_data
def test_the_table_has_the_five_wheels(comparison):
    frame = comparison.to_pandas()
    assert list(frame["case"]) == list(MEASURED)
    assert len(frame) == 5
    json.dumps(comparison.to_dict())  # JSON-ready (NaN as the JSON module writes it)


@needs_shared_data
def test_the_measured_peak_is_read_from_the_file(comparison):
    for w in comparison.wheels:
        ratio, slip = MEASURED[w.case]
        assert w.measured_dp_ratio_max == pytest.approx(ratio, rel=1e-12)
        assert w.measured_slip_at_max == slip


@needs_shared_data
def test_the_route_gives_a_finite_mu_p_per_point_for_every_wheel(comparison):
    for w in comparison.wheels:
        assert math.isfinite(w.point_mu_peak_median), w.case
        assert w.point_mu_peak_min <= w.point_mu_peak_median <= w.point_mu_peak_max


@needs_shared_data
def test_predicted_over_measured_is_what_was_measured(comparison):
    # An honest record, not agreement: the paper's route predicts a fifth to a half of the
    # measured DP/W peak where the estimator gives an estimate.
    for w in comparison.wheels:
        expected = RATIO[w.case]
        if math.isnan(expected):
            assert not w.valid
            assert math.isnan(w.ratio)
            continue
        assert w.valid
        assert math.isfinite(w.mu_peak)
        assert w.ratio == pytest.approx(expected, rel=RATIO_BAND), w.case
        assert w.ratio < 0.6  # well below the measurement beyond any reading error


@needs_shared_data
def test_the_per_point_route_is_off_by_what_was_measured(comparison):
    # one wheel within 16 %, the others off by a factor of 2 to 6 either way
    for w in comparison.wheels:
        assert w.point_ratio == pytest.approx(POINT_RATIO[w.case], rel=RATIO_BAND), w.case


@needs_shared_data
def test_the_intervals_do_not_cover_and_no_flag_says_so(comparison):
    # No interval holds the measured peak, even with the model discrepancy, and the
    # model_mismatch flag is never raised (5 or 6 points are far too few for the slip-band
    # test): on KLS-1 the estimator rejects every point after warm-up as an outlier (fewer
    # than the 8 rejections in a row that restart it), elsewhere it reports "ok".
    for w in comparison.wheels:
        assert not w.covers_mu, w.case
        assert not w.model_mismatch, w.case
        if w.valid:
            assert "outlier" not in w.reasons
            assert w.mu_peak_lo <= w.mu_peak <= w.mu_peak_hi
        else:
            assert w.reasons == "outlier:4 warming_up:1"


def _torque_cases_in_file():
    """Cases (``case_id`` without ``_s<slip>``) with a torque at 0 < S <= 0.3, by csv alone."""
    cases = []
    with (SHARED / EXPERIMENTS_FILE).open(newline="", encoding="utf-8") as stream:
        for row in csv.DictReader(stream):
            case = row["case_id"].rsplit("_s", 1)[0]
            with_torque = row["meas_torque_nm"].strip() != ""
            if with_torque and 0.0 < float(row["slip"]) <= TORQUE_SLIP_MAX and case not in cases:
                cases.append(case)
    return cases


# Torque route's mu_p over the measured DP/W maximum, as measured on the shared data (NaN:
# no valid estimate). Band: a torque digitised to 2 % is 2 % on GT/W, ~3 % on the amplitude
# A (GT/W - C4 = A g), 4 % on Bn (d ln Bn / d ln A = 1.4 at Bn 5.6), and at Bn 5.6
# d ln mu_p / d ln Bn ~ 6: ~24 % on mu_p, so the sinkage route's band of 25 % fits too.
TORQUE_RATIO = {
    "ding2011_smooth_w80": 0.543,
    "ding2011_lug10_w80": 0.771,
    "kls1_smooth_w59": 1.976,
    "kls1_lug10_w59": 2.512,
}


@needs_shared_data
def test_the_torque_route_runs_on_every_wheel_with_a_torque(comparison):
    expected = _torque_cases_in_file()
    assert list(comparison.torque_wheels) == expected
    assert set(expected) == set(TORQUE_RATIO)
    frame = comparison.to_pandas()
    assert list(frame.loc[frame["has_torque"], "case"]) == expected
    json.dumps(comparison.to_dict())


@needs_shared_data
def test_the_torque_route_numbers_are_finite_and_what_was_measured(comparison):
    for w in comparison.wheels:
        if not w.has_torque:
            assert math.isnan(w.torque_mu_peak)
            continue
        slips, torques = w_points(w)
        assert w.torque_points == int(np.sum(slips <= TORQUE_SLIP_MAX))
        # told the digitising noise: 2 % of the test's largest torque
        assert w.torque_noise_nm == pytest.approx(DIGITISED_TORQUE_REL * torques.max(), rel=1e-15)
        expected = TORQUE_RATIO[w.case]
        if math.isnan(expected):
            assert not w.torque_valid
            continue
        assert w.torque_valid, w.case
        for name in ("rci_kpa", "mobility_number", "mu_peak", "slip_peak"):
            mid = getattr(w, f"torque_{name}")
            assert math.isfinite(mid), (w.case, name)
            if name != "mobility_number":
                lo, hi = getattr(w, f"torque_{name}_lo"), getattr(w, f"torque_{name}_hi")
                assert lo <= mid <= hi, (w.case, name)
        assert w.torque_ratio == pytest.approx(expected, rel=RATIO_BAND), w.case
        assert w.torque_relative_error == pytest.approx(w.torque_ratio - 1.0, abs=1e-15)


def w_points(w):
    """The slips and torques of a wheel test's points with a torque, read with csv alone."""
    with (SHARED / EXPERIMENTS_FILE).open(newline="", encoding="utf-8") as stream:
        points = np.array(
            [
                (float(r["slip"]), float(r["meas_torque_nm"]))
                for r in csv.DictReader(stream)
                if r["case_id"].rsplit("_s", 1)[0] == w.case and r["meas_torque_nm"].strip()
            ]
        )
    return points[:, 0], points[:, 1]


@needs_shared_data
def test_the_rigs_motion_resistance_is_read_from_the_file(comparison):
    # T/(r W) - DP/W at the measured maximum, by hand from the file's columns
    with (SHARED / EXPERIMENTS_FILE).open(newline="", encoding="utf-8") as stream:
        rows = list(csv.DictReader(stream))
    for w in comparison.wheels:
        if not w.has_torque:
            continue
        (row,) = [
            r
            for r in rows
            if r["case_id"].rsplit("_s", 1)[0] == w.case
            and float(r["slip"]) == w.measured_slip_at_max
        ]
        load, radius = float(row["vertical_load_n"]), float(row["wheel_radius_m"])
        by_hand = (float(row["meas_torque_nm"]) / radius - float(row["meas_drawbar_pull_n"])) / load
        assert w.measured_mr_ratio_at_max == pytest.approx(by_hand, rel=1e-12), w.case
        gt_by_hand = float(row["meas_torque_nm"]) / radius / load
        assert w.measured_gt_ratio_at_max == pytest.approx(gt_by_hand, rel=1e-12), w.case
        if w.torque_valid:
            s, bn = w.measured_slip_at_max, w.torque_mobility_number
            eq4 = motion_resistance_ratio(s, bn)
            assert w.predicted_mr_ratio_at_max == pytest.approx(float(eq4), rel=1e-12)
            # the balance NT = GT - MR: the two parts of the error add up to eq. 5's NT/W at
            # that slip and Bn minus the measured DP/W (round-off of ratios near 0.3: 1e-12)
            parts = (w.predicted_gt_ratio_at_max - w.measured_gt_ratio_at_max) - (
                w.predicted_mr_ratio_at_max - w.measured_mr_ratio_at_max
            )
            net = float(friction_coefficient(s, bn)) - w.measured_dp_ratio_max
            assert parts == pytest.approx(net, abs=1e-12), w.case


@needs_shared_data
def test_the_points_above_eq3_are_counted(comparison):
    # KLS-1's grousered wheel: GT/W = 2.85 N m / (0.085 m 58.86 N) = 0.570 at S = 0.1, above
    # eq. 3's ceiling C1 (1 - e^{-C3 S}) + C4 = 0.88 * 0.528 + 0.04 = 0.505 (Bn -> inf); its
    # points at 0.2 and 0.3 (0.590, 0.610) are below theirs (0.724, 0.826)
    ceiling = BIAS_PLY.c1 * -math.expm1(-BIAS_PLY.c3 * 0.1) + BIAS_PLY.c4
    assert ceiling < 2.85 / (0.085 * 58.86)
    w = {w.case: w for w in comparison.wheels}["kls1_lug10_w59"]
    assert w.torque_points_above_eq3 == 1
    assert all(
        x.torque_points_above_eq3 == 0 for x in comparison.wheels if x.case != "kls1_lug10_w59"
    )


@needs_shared_data
def test_the_targets_verdict_is_computed_per_wheel(comparison):
    for w in comparison.wheels:
        if not w.has_torque:
            assert not w.torque_target_met
            continue
        error = w.torque_mu_peak / w.measured_dp_ratio_max - 1.0
        covers = w.torque_mu_peak_lo <= w.measured_dp_ratio_max <= w.torque_mu_peak_hi
        expected = abs(error) <= 0.2 or (w.torque_model_mismatch and covers)
        assert w.torque_target_met is bool(expected), w.case
        assert w.torque_covers_mu is bool(covers), w.case
    met = tuple(w.case for w in comparison.wheels if w.torque_target_met)
    assert comparison.target_met_wheels == met
    assert comparison.target_met is (met == comparison.torque_wheels)


@needs_shared_data
def test_every_wheel_is_outside_the_models_domain(comparison):
    for w in comparison.wheels:
        assert "rigid wheel" in w.outside_domain
        assert "granular simulant" in w.outside_domain
        assert ("grousers" in w.outside_domain) == (w.grouser_count > 0)


# ---------------------------------------------------------------- in the reproduction's report


def test_the_csv_of_a_skipped_comparison_is_its_header(tmp_path):
    path = tmp_path / SINGLE_WHEEL_FILE
    write_rows(path, SINGLE_WHEEL_COLUMNS, ())
    assert path.read_text(encoding="utf-8").strip() == ",".join(SINGLE_WHEEL_COLUMNS)


# ---------------------------------------------------------------- the offline net-traction peak


def test_the_net_traction_prediction_sees_only_the_points_up_to_its_slip():
    test = dataclasses.replace(
        _synthetic(800.0), drawbar_pull_n=np.array([6.0, 10.0, 12.0, 13.0, 12.5, 11.0])
    )
    pred, full = net_traction_peaks(test)
    assert pred.n_points == int(np.count_nonzero(SLIPS <= TORQUE_SLIP_MAX))
    assert full.n_points == SLIPS.size


def test_the_observed_net_traction_peak_of_a_turning_curve_is_its_largest_point():
    dp = np.array([6.0, 10.0, 12.0, 13.0, 12.5, 11.0])
    test = dataclasses.replace(_synthetic(800.0), drawbar_pull_n=dp)
    _, full = net_traction_peaks(test)
    assert full.peak_observed
    assert full.mu_peak == pytest.approx(dp.max() / test.load_n)
    assert full.slip_peak == pytest.approx(SLIPS[np.argmax(dp)])


@needs_shared_data
def test_the_net_traction_prediction_comes_from_the_families_peaking_below_full_slip():
    for test in read_single_wheel_tests():
        early = test.slip <= TORQUE_SLIP_MAX + 1e-9
        points = (test.slip[early], test.drawbar_pull_ratio[early], NET_READING_SD)
        inside = {f for f in FAMILIES if fit_family(f, *points).slip_peak < 1.0}
        pred, _ = net_traction_peaks(test)
        if inside:
            assert pred.family in inside, test.case
            assert pred.slip_peak < 1.0, test.case


@needs_shared_data
def test_the_net_traction_interval_flag_says_whether_it_holds_the_measured_maximum(comparison):
    for w in comparison.wheels:
        inside = w.net_mu_peak_lo <= w.measured_dp_ratio_max <= w.net_mu_peak_hi
        assert w.net_covers_mu == inside, w.case
        assert w.net_relative_error == pytest.approx(w.net_mu_peak / w.measured_dp_ratio_max - 1)
