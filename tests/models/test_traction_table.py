"""Tests of the tabulated ground traction law (terratrac.models.traction_table)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from terratrac.errors import InputError
from terratrac.models.bekker import BekkerSoil, drawbar_pull_peak, wheel_forces
from terratrac.models.traction_table import (
    GROSS,
    NET,
    SINKAGE,
    TractionTable,
    bekker_traction_table,
    table_terms_of,
    table_value_of,
)

# the smooth wheel of Ding et al. (2011) on its published soil (models.bekker's example)
SOIL = BekkerSoil(1.10, 15.6, 2407.4, 0.25, 31.9, 0.011)
RADIUS_M, WIDTH_M, WHEEL_KN = 0.15735, 0.165, 0.080
ROBOT_N = 2452.5
SCALE = 0.35 / RADIUS_M


@pytest.fixture(scope="module")
def table() -> TractionTable:
    return bekker_traction_table(
        SOIL,
        radius_m=RADIUS_M,
        width_m=WIDTH_M,
        wheel_load_kn=WHEEL_KN,
        robot_load_n=ROBOT_N,
        length_scale=SCALE,
    )


def test_table_drawbar_pull_ratio_is_bekkers_between_knots(table: TractionTable) -> None:
    slips = np.array([0.013, 0.07, 0.21, 0.45, 0.83])
    loads_n = np.array([0.8, 1.0, 1.27]) * ROBOT_N
    for w in loads_n:
        exact = wheel_forces(slips, WHEEL_KN * w / ROBOT_N, RADIUS_M, WIDTH_M, SOIL)
        got = [table_value_of(s, w, NET, table.flat)[0] for s in slips]
        np.testing.assert_allclose(got, exact.drawbar_pull_ratio, atol=1e-3)


def test_table_sinkage_is_bekkers_scaled_to_the_robots_wheel(table: TractionTable) -> None:
    exact = wheel_forces(0.3, WHEEL_KN, RADIUS_M, WIDTH_M, SOIL).sinkage_m
    assert table.sinkage_of(-0.3, ROBOT_N) == pytest.approx(SCALE * exact, rel=1e-3)


def test_slip_interpolant_is_the_monotone_cubic_hermite_of_scipy(table: TractionTable) -> None:
    row = 4
    exact = PchipInterpolator(table.slips, table.gross[row])
    slips = np.linspace(0.0, 1.0, 37)
    got = [table_value_of(s, table.loads_n[row], GROSS, table.flat) for s in slips]
    np.testing.assert_allclose([g[0] for g in got], exact(slips), rtol=0, atol=1e-13)
    np.testing.assert_allclose([g[1] for g in got], exact.derivative()(slips), atol=1e-11)


def test_driving_forwards_the_law_is_the_table(table: TractionTable) -> None:
    flat = table.flat
    gt, nt, *_ = table_terms_of(0.25, 1.1 * ROBOT_N, 10.0, 1.0, flat)
    assert gt == pytest.approx(table_value_of(0.25, 1.1 * ROBOT_N, GROSS, flat)[0], abs=1e-15)
    assert nt == pytest.approx(table_value_of(0.25, 1.1 * ROBOT_N, NET, flat)[0], abs=1e-15)


def test_at_rest_there_is_no_motion_resistance(table: TractionTable) -> None:
    gt, nt, *_ = table_terms_of(0.1, ROBOT_N, 10.0, 0.0, table.flat)
    assert gt == nt


def test_a_braked_wheel_brakes_harder_than_the_driven_one_pulls(table: TractionTable) -> None:
    _, drive, *_ = table_terms_of(0.3, ROBOT_N, 10.0, 1.0, table.flat)
    _, brake, *_ = table_terms_of(-0.3, ROBOT_N, 10.0, 1.0, table.flat)
    assert brake < -drive < 0.0


@pytest.mark.parametrize("slip", [-0.4, 0.05, 0.3, 0.7])
def test_slip_partials_match_finite_differences(table: TractionTable, slip: float) -> None:
    flat, h = table.flat, 1e-6
    terms = table_terms_of(slip, ROBOT_N, 10.0, 1.0, flat)
    up = table_terms_of(slip + h, ROBOT_N, 10.0, 1.0, flat)
    down = table_terms_of(slip - h, ROBOT_N, 10.0, 1.0, flat)
    assert terms[2] == pytest.approx((up[0] - down[0]) / (2 * h), rel=1e-5)
    assert terms[4] == pytest.approx((up[1] - down[1]) / (2 * h), rel=1e-5)


def test_mobility_partials_are_load_partials_at_a_fixed_rci(table: TractionTable) -> None:
    # Bn = k / W: moving W by dW moves Bn by -Bn dW / W
    flat, k, w, dw = table.flat, 25_000.0, 1.05 * ROBOT_N, 1e-3  # inside a load cell
    terms = table_terms_of(0.2, w, k / w, 1.0, flat)
    up = table_terms_of(0.2, w + dw, k / (w + dw), 1.0, flat)
    down = table_terms_of(0.2, w - dw, k / (w - dw), 1.0, flat)
    dbn = k / (w + dw) - k / (w - dw)
    assert terms[3] == pytest.approx((up[0] - down[0]) / dbn, rel=1e-4)
    assert terms[5] == pytest.approx((up[1] - down[1]) / dbn, rel=1e-4)


def test_peak_is_bekkers_drawbar_pull_peak(table: TractionTable) -> None:
    mu, slip = table.peak(ROBOT_N)
    exact = drawbar_pull_peak(WHEEL_KN, RADIUS_M, WIDTH_M, SOIL)
    assert float(mu) == pytest.approx(exact.drawbar_pull_ratio_peak, abs=1e-3)
    assert float(slip) == pytest.approx(exact.slip_peak, abs=0.05)


def test_peak_keeps_the_shape_of_the_loads(table: TractionTable) -> None:
    mu, _ = table.peak(np.array([[ROBOT_N, 1.2 * ROBOT_N]]))
    assert mu.shape == (1, 2)


def test_loads_outside_the_table_hold_the_end_row(table: TractionTable) -> None:
    top = table.loads_n[-1]
    value, _, slope = table_value_of(0.2, 2.0 * top, SINKAGE, table.flat)
    assert value == table_value_of(0.2, top, SINKAGE, table.flat)[0]
    assert slope == 0.0


def test_a_soil_that_cannot_carry_the_load_is_an_input_error() -> None:
    loose = BekkerSoil(1.0, 0.0, 1.0, 0.0, 20.0, 0.01, name="mud")
    with pytest.raises(InputError, match="mud"):
        bekker_traction_table(
            loose, radius_m=0.35, width_m=0.25, wheel_load_kn=2.45, robot_load_n=ROBOT_N
        )
