"""Tests of the Bekker–Wong rig calibrated on the measured single-wheel tests."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from single_wheel_helpers import SHARED, needs_shared_soils
from terratrac.errors import InputError
from terratrac.io.single_wheel import (
    EXPERIMENTS_FILE,
    WheelTest,
    read_single_wheel_tests,
)
from terratrac.io.soils import SOIL_FILE, load_bekker_soil
from terratrac.models.bekker import BekkerSoil, effective_radius_m, wheel_forces
from terratrac.simulation.rig_calibration import (
    FIT_LOWER,
    FIT_UPPER,
    PUBLISHED_PARAMETERS,
    RIG_CALIBRATIONS,
    SINKAGE_WEIGHT,
    calibrated_soil,
    calibration_of,
    calibration_residuals,
    fit_rig_soil,
    rig_errors,
    rig_points,
)

# The published Ding et al. (2011) simulant, typed in (test_rig.py checks it against the file).
DING = BekkerSoil(1.10, 15.6, 2407.4, 0.25, 31.9, 0.011, "Ding2011_planetary_simulant")

# The figures measured with the stored parameters (python bench/rig_calibration_bench.py):
# DP/W RMSE [-] and worst sinkage ratio max(z_rig / z_meas, z_meas / z_rig) [-], calibrated
# and, for the record, on the published soil with the grousers ignored.
RECORDED = {
    "ding2011_smooth_w80": (0.01592, 1.1372),
    "ding2011_lug10_w80": (0.024218, 1.3166),
    "kls1_smooth_w59": (0.0066662, 1.7144),
    "kls1_lug10_w59": (0.029982, 1.1906),
    "rashid1_fjs1_w24": (0.011422, 1.1034),
}
RECORDED_PUBLISHED = {
    "ding2011_smooth_w80": (0.067316, 2.3224),
    "ding2011_lug10_w80": (0.10976, 2.5804),
    "kls1_smooth_w59": (0.082265, 24.991),
    "kls1_lug10_w59": (0.10072, 11.359),
    "rashid1_fjs1_w24": (0.20763, 2.4807),
}
# Recorded to 5 significant digits (rounding: 5e-5 relative) from the stored parameters;
# the rig's sinkage and forces are solved to 1e-8 relative (QUADRATURE_NODES, brentq at
# 1e-13 rad). FIGURE_REL is the rounding with a margin of 2; an improvement fails too:
# record the new figures with the new parameters.
FIGURE_REL = 1e-4
# The fit stops at relative steps of FIT_TOLERANCE = 1e-10; the stored values are rounded
# to 5 significant digits (5e-5 relative at most, 3.5e-5 measured).
PARAMETER_REL = 1e-4

DP_RMSE_TARGET = 0.035
SINKAGE_FACTOR_TARGET = 2.0


@pytest.fixture(scope="module")
def measured() -> list[tuple[WheelTest, BekkerSoil]]:
    """Every measured test with its published soil (the test's shear-box K)."""
    tests = read_single_wheel_tests(SHARED / EXPERIMENTS_FILE)
    return [
        (
            t,
            load_bekker_soil(
                SHARED / SOIL_FILE, t.soil_simulant, shear_modulus_m=t.shear_modulus_m
            ),
        )
        for t in tests
    ]


def _stored(case: str):
    return next(c for c in RIG_CALIBRATIONS if c.case == case)


# ------------------------------------------------------------- the recorded figures


@needs_shared_soils
def test_every_measured_test_has_a_calibration_and_a_recorded_figure(measured):
    cases = [t.case for t, _ in measured]
    assert [c.case for c in RIG_CALIBRATIONS] == cases
    assert list(RECORDED) == cases


@needs_shared_soils
def test_the_calibrated_rig_reproduces_its_recorded_dp_rmse_and_sinkage_error(measured):
    for test, published in measured:
        errors = rig_errors(test, _stored(test.case).soil(published))
        rmse, worst = RECORDED[test.case]
        print(
            f"{test.case}: DP/W RMSE {errors.dp_ratio_rmse:.5g} (recorded {rmse}), worst "
            f"sinkage ratio {errors.worst_sinkage_ratio:.5g} (recorded {worst})"
        )
        assert errors.dp_ratio_rmse == pytest.approx(rmse, rel=FIGURE_REL), test.case
        assert errors.worst_sinkage_ratio == pytest.approx(worst, rel=FIGURE_REL), test.case


@needs_shared_soils
def test_the_published_rig_keeps_its_recorded_misses(measured):
    # the rig as it was: published soil, the test's shear-box K, grousers ignored
    for test, published in measured:
        errors = rig_errors(test, published, grousers=False)
        rmse, worst = RECORDED_PUBLISHED[test.case]
        assert errors.dp_ratio_rmse == pytest.approx(rmse, rel=FIGURE_REL), test.case
        assert errors.worst_sinkage_ratio == pytest.approx(worst, rel=FIGURE_REL), test.case


@needs_shared_soils
def test_the_calibrated_rig_meets_the_dp_rmse_target_on_every_test(measured):
    for test, published in measured:
        errors = rig_errors(test, _stored(test.case).soil(published))
        assert errors.dp_ratio_rmse <= DP_RMSE_TARGET, test.case


@needs_shared_soils
def test_the_calibrated_sinkage_is_within_a_factor_of_two_at_every_point(measured):
    for test, published in measured:
        ratio = rig_errors(test, _stored(test.case).soil(published)).sinkage_ratio
        assert np.all((ratio >= 1 / SINKAGE_FACTOR_TARGET) & (ratio <= SINKAGE_FACTOR_TARGET)), (
            test.case,
            ratio,
        )


@needs_shared_soils
def test_the_calibrated_sinkage_grows_with_slip_as_measured(measured):
    # over each test's slips the published rig's sinkage grows x1.09-1.2, the measured one
    # x3.3-8 and the calibrated rig's x2.9-6.6
    for test, published in measured:
        z = np.asarray(rig_points(test, _stored(test.case).soil(published)).sinkage_m)
        growth = z[-1] / z[0]
        measured_growth = test.sinkage_m[-1] / test.sinkage_m[0]
        assert growth > 0.5 * measured_growth, test.case
        assert np.all(np.diff(z) > 0), test.case


# ------------------------------------------------------------------- the fit


@needs_shared_soils
def test_refitting_gives_the_stored_parameters(measured):
    for test, published in measured:
        fit = fit_rig_soil(test, published)
        assert fit.converged, test.case
        got, stored = fit.calibration, _stored(test.case)
        for name in ("friction_angle_deg", "shear_modulus_m", "n", "sinkage_exponent_slip"):
            assert getattr(got, name) == pytest.approx(getattr(stored, name), rel=PARAMETER_REL), (
                test.case,
                name,
            )
        assert (got.case, got.simulant, got.grouser_height_m) == (
            stored.case,
            stored.simulant,
            stored.grouser_height_m,
        )


@needs_shared_soils
def test_only_the_smallest_wheel_reaches_a_bound_of_the_fit(measured):
    # Rashid-1 (20 mm grousers, DP/W flat from S = 0.1) wants K below 0.5 mm
    bounded = {t.case: fit_rig_soil(t, soil).at_bound for t, soil in measured}
    assert bounded == {
        "ding2011_smooth_w80": (),
        "ding2011_lug10_w80": (),
        "kls1_smooth_w59": (),
        "kls1_lug10_w59": (),
        "rashid1_fjs1_w24": ("shear_modulus_m",),
    }


def _synthetic(soil: BekkerSoil, grouser_height_m: float = 0.01) -> WheelTest:
    """A wheel test made by the rig itself on a known soil (Ding's wheel and load)."""
    slip = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.6])
    r, b, w = 0.15735, 0.165, 0.080
    f = wheel_forces(slip, w, effective_radius_m(r, grouser_height_m), b, soil)
    return WheelTest(
        case="synthetic",
        source="rig",
        citation="",
        radius_m=r,
        width_m=b,
        grouser_height_m=grouser_height_m,
        grouser_count=30 if grouser_height_m else 0,
        soil_simulant=soil.name,
        shear_modulus_m=soil.shear_modulus_m,
        load_n=1000.0 * w,
        slip=slip,
        drawbar_pull_n=np.asarray(f.drawbar_pull_n),
        sinkage_m=np.asarray(f.sinkage_m),
        torque_nm=np.asarray(f.torque_nm),
    )


def test_the_fit_recovers_the_soil_that_made_the_points():
    truth = replace(
        DING, friction_angle_deg=26.0, shear_modulus_m=0.004, n=0.9, sinkage_exponent_slip=0.6
    )
    fit = fit_rig_soil(_synthetic(truth), DING)
    assert fit.converged
    assert fit.cost < 1e-20
    got = fit.calibration
    assert got.friction_angle_deg == pytest.approx(26.0, rel=1e-6)
    assert got.shear_modulus_m == pytest.approx(0.004, rel=1e-6)
    assert got.n == pytest.approx(0.9, rel=1e-6)
    assert got.sinkage_exponent_slip == pytest.approx(0.6, rel=1e-6)


def test_the_fit_keeps_the_published_pressure_sinkage_moduli_and_cohesion():
    truth = replace(DING, friction_angle_deg=26.0, shear_modulus_m=0.004, n=0.9)
    soil = fit_rig_soil(_synthetic(truth), DING).calibration.soil(DING)
    for name in PUBLISHED_PARAMETERS:
        assert getattr(soil, name) == getattr(DING, name), name


def test_the_residuals_are_the_dp_ratio_and_the_weighted_log_sinkage_errors():
    wheel = _synthetic(DING)
    other = replace(DING, friction_angle_deg=20.0)
    forces = rig_points(wheel, other)
    residuals = calibration_residuals(wheel, other)
    k = wheel.slip.size
    np.testing.assert_allclose(
        residuals[:k], np.asarray(forces.drawbar_pull_ratio) - wheel.drawbar_pull_ratio
    )
    np.testing.assert_allclose(
        residuals[k:], SINKAGE_WEIGHT * np.log(np.asarray(forces.sinkage_m) / wheel.sinkage_m)
    )


def test_a_soil_that_cannot_carry_the_load_gives_large_residuals_not_nan():
    wheel = _synthetic(DING)
    mud = replace(DING, k_c_kn_per_m_n_plus_1=0.0, k_phi_kn_per_m_n_plus_2=1e-3)
    residuals = calibration_residuals(wheel, mud)
    assert np.all(np.isfinite(residuals))
    assert np.all(np.abs(residuals) >= 0.5)
    errors = rig_errors(wheel, mud)
    assert math.isinf(errors.worst_sinkage_ratio)


def test_the_rig_points_use_the_grousers_effective_radius():
    wheel = _synthetic(DING, grouser_height_m=0.02)
    with_grousers = rig_points(wheel, DING)
    direct = wheel_forces(wheel.slip, wheel.load_kn, wheel.radius_m + 0.02, wheel.width_m, DING)
    np.testing.assert_array_equal(with_grousers.sinkage_m, direct.sinkage_m)
    rim = rig_points(wheel, DING, grousers=False)
    direct = wheel_forces(wheel.slip, wheel.load_kn, wheel.radius_m, wheel.width_m, DING)
    np.testing.assert_array_equal(rim.sinkage_m, direct.sinkage_m)


def test_the_bounds_keep_the_sinkage_exponent_positive_and_growing_with_slip():
    assert FIT_LOWER[2] > 0  # n_0
    assert FIT_LOWER[3] == 0  # n_1 >= 0: the sinkage grows with slip
    assert all(lo < hi for lo, hi in zip(FIT_LOWER, FIT_UPPER, strict=True))


# --------------------------------------------------------------- the soil set


def test_the_calibrated_soil_of_a_simulant_is_its_smooth_wheels_fit():
    soil = calibrated_soil(DING)
    stored = _stored("ding2011_smooth_w80")
    assert calibration_of("Ding2011_planetary_simulant") is stored
    assert soil.name == "Ding2011_planetary_simulant calibrated"
    assert soil.friction_angle_deg == stored.friction_angle_deg
    assert soil.shear_modulus_m == stored.shear_modulus_m
    assert soil.n == stored.n
    assert soil.sinkage_exponent_slip == stored.sinkage_exponent_slip
    for name in PUBLISHED_PARAMETERS:
        assert getattr(soil, name) == getattr(DING, name), name


def test_a_soil_without_a_measured_smooth_wheel_has_no_calibration():
    with pytest.raises(InputError, match="no smooth wheel test"):
        calibration_of("Hurrell2025_FJS1")  # only a grousered wheel was measured on it
    with pytest.raises(InputError, match="GRC-1"):
        calibrated_soil(replace(DING, name="GRC-1"))
