"""The random soil field: its variance and correlation against the covariance it should have."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terratrac.mobility.random_field import GridField, gaussian_field
from terratrac.mobility.soil_field import covariance

SD = 0.4
RANGE_CELLS = 3.0  # correlation length, in cells of 1 m
DRAWS = 400
SHAPE = (24, 64)
# points 30 cells (10 lengths) apart along a row and 16 (5.3 lengths) across: correlation
# below 2e-3, so each draw gives four independent samples
POINTS = ((0, 0), (0, 30), (16, 0), (16, 30))
SIGMAS = 4.0  # tolerance in standard errors of the estimate from DRAWS x POINTS samples


@pytest.fixture(scope="module")
def draws() -> np.ndarray:
    rng = np.random.default_rng(2024)
    return np.stack([gaussian_field(SHAPE, (1.0, 1.0), RANGE_CELLS, SD, rng) for _ in range(DRAWS)])


def test_the_variance_is_the_covariance_at_zero_distance(draws: np.ndarray) -> None:
    samples = np.concatenate([draws[:, r, c] for r, c in POINTS])
    n = samples.size
    # the sample variance of n independent N(0, s^2) values has the standard error s^2 sqrt(2/n)
    assert np.mean(samples**2) == pytest.approx(SD**2, abs=SIGMAS * SD**2 * math.sqrt(2.0 / n))
    assert float(covariance(0.0, RANGE_CELLS, SD)) == pytest.approx(SD**2)


@pytest.mark.parametrize(("d_row", "d_col"), [(0, 1), (0, 3), (3, 0), (3, 4), (0, 8)])
def test_the_covariance_at_a_lag_is_the_matern_of_the_distance(
    draws: np.ndarray, d_row: int, d_col: int
) -> None:
    products = np.concatenate([draws[:, r, c] * draws[:, r + d_row, c + d_col] for r, c in POINTS])
    n = products.size
    expected = float(covariance(math.hypot(d_row, d_col), RANGE_CELLS, SD))
    rho = expected / SD**2
    # var(z_a z_b) = s^4 (1 + rho^2) for a bivariate normal pair of correlation rho
    tolerance = SIGMAS * SD**2 * math.sqrt((1.0 + rho**2) / n)
    assert np.mean(products) == pytest.approx(expected, abs=tolerance)


def test_the_same_seed_draws_the_same_field() -> None:
    a = gaussian_field((8, 9), (5.0, 5.0), 30.0, 0.3, np.random.default_rng(5))
    b = gaussian_field((8, 9), (5.0, 5.0), 30.0, 0.3, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    assert a.shape == (8, 9)


def test_a_bad_length_is_refused() -> None:
    with pytest.raises(ValueError, match="range_m"):
        gaussian_field((4, 4), (1.0, 1.0), 0.0, 0.3, np.random.default_rng(0))


def test_the_grid_field_is_the_cell_value_at_a_centre_and_bilinear_between() -> None:
    values = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]])  # row 0 north
    field = GridField(values, x0_m=100.0, y0_m=50.0, dx_m=2.0, dy_m=4.0)
    assert field.at([100.0, 104.0, 102.0], [50.0, 46.0, 46.0]).tolist() == [0.0, 5.0, 4.0]
    # halfway east between (0, 0) and (0, 1) and halfway south: the mean of four values
    assert float(field.at(101.0, 48.0)) == pytest.approx((0.0 + 1.0 + 3.0 + 4.0) / 4)


def test_the_grid_field_holds_its_edge_value_beyond_the_outer_centres() -> None:
    field = GridField(np.array([[1.0, 2.0]]), x0_m=0.0, y0_m=0.0, dx_m=1.0, dy_m=1.0)
    assert field.at([-5.0, 9.0], [3.0, -3.0]).tolist() == [1.0, 2.0]


def test_block_centres_are_the_centre_cells_values_on_a_grid_step_times_as_coarse() -> None:
    values = np.arange(30.0 * 45.0).reshape(30, 45)
    fine = GridField(values, x0_m=100.5, y0_m=49.5, dx_m=1.0, dy_m=1.0)
    coarse = fine.block_centres(5)
    assert coarse.values.shape == (6, 9)
    assert (coarse.x0_m, coarse.y0_m, coarse.dx_m, coarse.dy_m) == (102.5, 47.5, 5.0, 5.0)
    # block (1, 2) holds fine rows 5-9 and columns 10-14: its centre is fine cell (7, 12)
    assert coarse.values[1, 2] == values[7, 12]
    # each coarse centre read on the fine field is the coarse cell's value
    cx = coarse.x0_m + coarse.dx_m * np.arange(9)
    cy = coarse.y0_m - coarse.dy_m * np.arange(6)
    gx, gy = np.meshgrid(cx, cy)
    np.testing.assert_array_equal(fine.at(gx, gy), coarse.values)


@pytest.mark.parametrize("step", [0, 2])
def test_an_even_or_empty_block_is_refused(step: int) -> None:
    field = GridField(np.zeros((4, 4)), x0_m=0.0, y0_m=0.0, dx_m=1.0, dy_m=1.0)
    with pytest.raises(ValueError, match="odd"):
        field.block_centres(step)
