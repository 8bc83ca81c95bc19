"""Tests of the measured single-wheel tests against the route (reproduce/single_wheel.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from terratrac.io.single_wheel import (
    EXPERIMENTS_FILE,
    SHARED_DATA_ENV,
    WheelTest,
    default_single_wheel_dir,
)
from terratrac.models.brixius import traction_terms_scalar
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.reproduce.single_wheel import (
    SINGLE_WHEEL_COLUMNS,
    SINGLE_WHEEL_FILE,
    compare_single_wheel_tests,
    compare_wheel_test,
    single_wheel_for_report,
    single_wheel_markdown,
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


# ---------------------------------------------------------------- the measured wheels

SHARED = default_single_wheel_dir()
needs_shared_data = pytest.mark.skipif(
    not (SHARED / EXPERIMENTS_FILE).is_file(),
    reason=f"the measured single-wheel data are not at {SHARED} (set {SHARED_DATA_ENV})",
)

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


@pytest.fixture(scope="module")
def comparison():
    if not (SHARED / EXPERIMENTS_FILE).is_file():
        pytest.skip(f"the measured single-wheel data are not at {SHARED} (set {SHARED_DATA_ENV})")
    return compare_single_wheel_tests()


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


@needs_shared_data
def test_every_wheel_is_outside_the_models_domain(comparison):
    for w in comparison.wheels:
        assert "rigid wheel" in w.outside_domain
        assert "granular simulant" in w.outside_domain
        assert ("grousers" in w.outside_domain) == (w.grouser_count > 0)


# ---------------------------------------------------------------- in the reproduction's report


def test_the_report_section_says_why_it_was_skipped(tmp_path):
    comparison, skipped = single_wheel_for_report(tmp_path / "absent")
    assert comparison is None
    assert str(tmp_path / "absent") in skipped
    assert SHARED_DATA_ENV in skipped
    text = single_wheel_markdown(comparison, skipped)
    assert text.startswith("Skipped: the measured single-wheel data are not at")
    assert "|" not in text  # no table


def test_the_csv_of_a_skipped_comparison_is_its_header(tmp_path):
    path = tmp_path / SINGLE_WHEEL_FILE
    write_rows(path, SINGLE_WHEEL_COLUMNS, ())
    assert path.read_text(encoding="utf-8").strip() == ",".join(SINGLE_WHEEL_COLUMNS)


@needs_shared_data
def test_the_report_section_tabulates_the_five_wheels(comparison):
    text = single_wheel_markdown(comparison, "")
    rows = [
        line for line in text.splitlines() if line.startswith("| ") and "wheel test" not in line
    ]
    assert [r.split(" | ")[0][2:] for r in rows] == list(MEASURED)
    assert "covers the measured maximum on 0 of 5 wheels" in text
    assert "`model_mismatch` is raised on 0" in text
    assert "kls1_smooth_w59, kls1_lug10_w59 it gives none" in text
