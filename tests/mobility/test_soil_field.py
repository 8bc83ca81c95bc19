"""Tests of the soil learned from a drive: simple kriging of ln RCI about a log-normal prior."""

from __future__ import annotations

import numpy as np
import pytest

from terratrac.mobility.cells import log_normal_parameters
from terratrac.mobility.soil_field import (
    DEFAULT_RANGE_M,
    MISMATCH_NOISE_FACTOR,
    MODEL_DISCREPANCY_LN,
    NOISE_FLOOR_LN,
    Z95,
    Measurements,
    SoilField,
    SoilPrior,
    covariance,
    fit_range_m,
    learn_soil,
    length_weights,
    log_marginal_likelihood,
    measurements,
    thin,
)

PRIOR = SoilPrior(300.0, 150.0)


def _points(x, y, rci, sd):
    x = np.asarray(x, float)
    return Measurements(x, np.asarray(y, float), np.log(np.asarray(rci, float)), np.asarray(sd))


def _matern32(h, length, variance):
    # written out here, independently of soil_field.covariance
    r = np.sqrt(3.0) * h / length
    return variance * (1.0 + r) * np.exp(-r)


def test_simple_kriging_equals_the_kriging_system_solved_by_hand():
    x = np.array([0.0, 7.0, 3.0, 12.0])
    y = np.array([0.0, 2.0, 9.0, 5.0])
    rci = np.array([150.0, 420.0, 260.0, 90.0])
    noise = np.array([0.05, 0.2, 0.1, 0.3])
    length = 8.0
    field = SoilField(_points(x, y, rci, noise), PRIOR, length)
    qx, qy = np.array([1.0, 5.0, 20.0]), np.array([1.0, 4.0, -3.0])
    mean, sd = field.predict_ln(qx, qy)

    mu0, s0 = log_normal_parameters(PRIOR.rci_kpa, PRIOR.rci_sd_kpa)
    pts = np.column_stack([x, y])
    big_k = _matern32(np.linalg.norm(pts[:, None] - pts[None], axis=2), length, s0**2)
    big_k += np.diag(noise**2)
    q = np.column_stack([qx, qy])
    k = _matern32(np.linalg.norm(q[:, None] - pts[None], axis=2), length, s0**2)
    weights = np.linalg.solve(big_k, k.T)  # simple kriging weights, one column per target
    want_mean = mu0 + weights.T @ (np.log(rci) - mu0)
    want_sd = np.sqrt(s0**2 - np.sum(k * weights.T, axis=1))
    # both are Cholesky / LU solves of a 4 x 4 system of condition ~1e2: 1e-10 is generous
    np.testing.assert_allclose(mean, want_mean, rtol=0, atol=1e-10)
    np.testing.assert_allclose(sd, want_sd, rtol=0, atol=1e-10)


def test_the_covariance_is_the_matern_three_halves():
    h = np.array([0.0, 1.0, 5.0, 30.0])
    np.testing.assert_allclose(covariance(h, 5.0, 0.4), _matern32(h, 5.0, 0.16), rtol=1e-14)


def test_far_from_the_drive_the_map_is_the_prior():
    points = _points([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], [80.0, 90.0, 85.0], [0.05] * 3)
    field = SoilField(points, PRIOR, 10.0)
    # 6 lengths away the Matern 3/2 correlation is 11.4 exp(-10.4) = 3.5e-4, times a data
    # deviation of ~1.3 in ln: within 1e-3 of the prior; 20 lengths away exactly the prior
    mean, sd = field.predict_kpa(np.array([62.0, 200.0]), np.array([0.0, 0.0]))
    np.testing.assert_allclose(mean, PRIOR.rci_kpa, rtol=1e-3)
    np.testing.assert_allclose(sd, PRIOR.rci_sd_kpa, rtol=1e-3)
    assert mean[1] == pytest.approx(PRIOR.rci_kpa, rel=1e-12)
    assert sd[1] == pytest.approx(PRIOR.rci_sd_kpa, rel=1e-12)


def test_on_a_well_measured_point_the_map_is_the_measurement():
    points = _points([0.0, 30.0], [0.0, 0.0], [120.0, 500.0], [0.01, 0.01])
    mean, sd = SoilField(points, PRIOR, 5.0).predict_ln(np.array([0.0]), np.array([0.0]))
    # noise variance 1e-4 against a prior variance 0.22: the posterior is the measurement
    # within 1e-4 / 0.22 of the prior's pull (~0.9 in ln)
    assert mean[0] == pytest.approx(np.log(120.0), abs=1e-3)
    assert sd[0] == pytest.approx(0.01, rel=0.01)


def test_an_estimate_noise_is_its_interval_in_ln():
    m = measurements([0.0], [0.0], [100.0], [80.0], [125.0], [True], [False])
    assert m.ln_sd[0] == pytest.approx(np.log(125.0 / 80.0) / (2.0 * Z95))


def test_a_mismatch_row_has_its_noise_inflated():
    clean = measurements([0.0], [0.0], [100.0], [80.0], [125.0], [True], [False])
    flagged = measurements([0.0], [0.0], [100.0], [80.0], [125.0], [True], [True])
    assert flagged.ln_sd[0] == pytest.approx(MISMATCH_NOISE_FACTOR * clean.ln_sd[0])


def test_invalid_rows_and_rows_without_a_position_are_left_out():
    m = measurements(
        [0.0, 1.0, np.nan, 3.0],
        [0.0, 0.0, 0.0, 0.0],
        [100.0, 110.0, 120.0, np.nan],
        [80.0, 90.0, 100.0, 90.0],
        [125.0, 130.0, 140.0, 130.0],
        [True, False, True, True],
        [False] * 4,
    )
    assert m.x_m.tolist() == [0.0]


def test_thinning_does_not_shrink_the_noise_of_repeated_estimates():
    n = 100
    points = _points(np.linspace(0.0, 0.99, n), np.zeros(n), np.full(n, 200.0), np.full(n, 0.2))
    thinned = thin(points, 1.0)
    assert len(thinned) == 1
    assert thinned.ln_sd[0] == pytest.approx(0.2)  # not 0.2 / sqrt(100)
    assert thinned.x_m[0] == pytest.approx(0.495)


def test_thinning_makes_one_point_per_step_of_path():
    n = 1001
    points = _points(np.linspace(0.0, 10.0, n), np.zeros(n), np.full(n, 200.0), np.full(n, 0.1))
    assert len(thin(points, 1.0)) == 11  # steps [0, 1), ..., [9, 10) and the end point


def test_too_few_points_give_the_default_range():
    points = _points([0.0, 1.0, 2.0], [0.0, 0.0, 0.0], [80.0, 90.0, 85.0], [0.05] * 3)
    fit = fit_range_m(points, PRIOR)
    assert (fit.range_m, fit.source) == (DEFAULT_RANGE_M, "default")


def _drive_and_field(seed, length_m, s0):
    """A seeded Matern 3/2 field in ln RCI on a 4 m grid and at 400 positions of a drive."""
    rng = np.random.default_rng(seed)
    xs = np.arange(2.0, 160.0, 4.0)
    gx, gy = np.meshgrid(xs, xs)
    t = np.linspace(0.0, 1.0, 400)
    px, py = 20.0 + 120.0 * t, 80.0 + 30.0 * np.sin(2 * np.pi * t)
    allx = np.concatenate([gx.ravel(), px])
    ally = np.concatenate([gy.ravel(), py])
    h = np.hypot(allx[:, None] - allx[None], ally[:, None] - ally[None])
    big_l = np.linalg.cholesky(_matern32(h, length_m, s0**2) + 1e-9 * np.eye(h.shape[0]))
    ln = PRIOR.ln_mean + big_l @ rng.standard_normal(h.shape[0])
    return gx, gy, ln[: gx.size].reshape(gx.shape), px, py, ln[gx.size :], rng


def test_the_interval_covers_a_known_random_field_near_the_drive():
    s0 = PRIOR.ln_sd
    noise = 0.15
    covered = cells = 0
    for seed in range(6):
        gx, gy, truth, px, py, at_path, rng = _drive_and_field(seed, 15.0, s0)
        rci = np.exp(at_path + noise * rng.standard_normal(at_path.size))
        half = np.exp(Z95 * noise)
        points = thin(
            measurements(px, py, rci, rci / half, rci * half, np.ones(400, bool), np.zeros(400)),
            1.0,
        )
        fit = fit_range_m(points, PRIOR)
        mean, sd = SoilField(points, PRIOR, fit.range_m, fit.mixture).predict_ln(gx, gy)
        near = np.min(np.hypot(gx[..., None] - px, gy[..., None] - py), axis=-1) <= 40.0
        inside = np.abs(truth - mean) <= Z95 * sd
        covered += int(np.sum(inside & near))
        cells += int(np.sum(near))
    coverage = covered / cells
    print(f"coverage of the 95 % interval within 40 m of the drive: {coverage:.3f} ({cells})")
    assert 0.90 <= coverage <= 0.99


def test_a_lower_bound_near_zero_gives_an_infinite_noise_without_a_warning():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # hi / lo overflows: the row carries no information
        m = measurements([0.0], [0.0], [200.0], [1e-310], [5e5], [True], [False])
    assert m.ln_sd.tolist() == [np.inf]


# a tiny case for the mixture of lengths, solved by hand
TINY_X, TINY_Y = np.array([0.0, 6.0, 2.0]), np.array([0.0, 1.0, 7.0])
TINY_RCI, TINY_NOISE = np.array([140.0, 520.0, 300.0]), np.array([0.1, 0.2, 0.15])
TINY_LENGTHS = (4.0, 12.0)


def _tiny_kriging(length, qx, qy):
    """Simple kriging of the tiny case with one length: K, y, and the mean and SD at (qx, qy)."""
    mu0, s0 = log_normal_parameters(PRIOR.rci_kpa, PRIOR.rci_sd_kpa)
    pts = np.column_stack([TINY_X, TINY_Y])
    big_k = _matern32(np.linalg.norm(pts[:, None] - pts[None], axis=2), length, s0**2)
    big_k += np.diag(TINY_NOISE**2)
    y = np.log(TINY_RCI) - mu0
    q = np.column_stack([qx, qy])
    k = _matern32(np.linalg.norm(q[:, None] - pts[None], axis=2), length, s0**2)
    weights = np.linalg.solve(big_k, k.T)
    return big_k, y, mu0 + weights.T @ y, np.sqrt(s0**2 - np.sum(k * weights.T, axis=1))


def _tiny_lml(length):
    big_k, y, _, _ = _tiny_kriging(length, np.zeros(1), np.zeros(1))
    _, logdet = np.linalg.slogdet(big_k)
    return -0.5 * (y @ np.linalg.solve(big_k, y) + logdet + y.size * np.log(2.0 * np.pi))


def test_the_log_marginal_likelihood_is_the_gaussian_densitys_of_the_data():
    points = _points(TINY_X, TINY_Y, TINY_RCI, TINY_NOISE)
    for length in TINY_LENGTHS:
        assert log_marginal_likelihood(points, PRIOR, length) == pytest.approx(
            _tiny_lml(length), rel=1e-12
        )


def test_the_length_weights_are_the_normalised_likelihoods():
    points = _points(TINY_X, TINY_Y, TINY_RCI, TINY_NOISE)
    lml = np.array([_tiny_lml(length) for length in TINY_LENGTHS])
    want = np.exp(lml) / np.sum(np.exp(lml))
    np.testing.assert_allclose(length_weights(points, PRIOR, TINY_LENGTHS), want, rtol=1e-12)
    assert 0.01 < want[0] < 0.99  # both lengths count: a real mixture


def test_a_mixture_of_lengths_predicts_the_weighted_mean_and_the_spread_of_means():
    points = _points(TINY_X, TINY_Y, TINY_RCI, TINY_NOISE)
    lml = np.array([_tiny_lml(length) for length in TINY_LENGTHS])
    w = np.exp(lml - lml.max()) / np.sum(np.exp(lml - lml.max()))
    qx, qy = np.array([1.0, 4.0, 15.0]), np.array([1.0, 3.0, -6.0])
    parts = [_tiny_kriging(length, qx, qy)[2:] for length in TINY_LENGTHS]
    want_mean = w[0] * parts[0][0] + w[1] * parts[1][0]
    want_var = sum(wk * (s**2 + (m - want_mean) ** 2) for wk, (m, s) in zip(w, parts, strict=True))
    field = SoilField(points, PRIOR, TINY_LENGTHS[1], list(zip(TINY_LENGTHS, w, strict=True)))
    mean, sd = field.predict_ln(qx, qy)
    # 3 x 3 solves of condition ~1e2: 1e-10 is generous
    np.testing.assert_allclose(mean, want_mean, rtol=0, atol=1e-10)
    np.testing.assert_allclose(sd, np.sqrt(want_var), rtol=0, atol=1e-10)
    assert np.all(sd > np.minimum(parts[0][1], parts[1][1]))  # wider than the narrower length's


def test_beyond_every_lengths_reach_a_mixture_is_the_prior_exactly():
    points = _points(TINY_X, TINY_Y, TINY_RCI, TINY_NOISE)
    weights = (0.2, 0.4, 0.4)
    # in floats the weighted sum of the prior's ln mean misses it (by 9e-16)
    assert sum(w * PRIOR.ln_mean for w in weights) != PRIOR.ln_mean
    field = SoilField(points, PRIOR, 6.0, list(zip((3.0, 6.0, 9.0), weights, strict=True)))
    far = 10.0 * field.reach_m
    mean, sd = field.predict_ln(np.array([far, -far]), np.array([0.0, far]))
    assert mean.tolist() == [PRIOR.ln_mean] * 2
    assert sd.tolist() == [PRIOR.ln_sd] * 2


def test_a_given_length_is_kriged_alone_exactly_as_one_gaussian_process():
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import ConstantKernel, Matern

    n = 60
    x = np.linspace(0.0, 59.0, n)
    y = 3.0 * np.sin(x / 9.0)
    rci = 300.0 * np.exp(0.4 * np.sin(x / 7.0))
    points = _points(x, y, rci, np.full(n, 0.1))
    learned = learn_soil([points], PRIOR, range_m=15.0)
    assert learned.fit.mixture == ((15.0, 1.0),)
    kernel = ConstantKernel(PRIOR.ln_sd**2, "fixed") * Matern(15.0, "fixed", nu=1.5)
    gp = GaussianProcessRegressor(kernel, alpha=learned.points.ln_sd**2, optimizer=None)
    gp.fit(learned.points.positions, learned.points.ln_rci - PRIOR.ln_mean)
    qx, qy = np.linspace(-10.0, 70.0, 41), np.linspace(-20.0, 20.0, 41)
    want_mean, want_sd = gp.predict(np.column_stack([qx, qy]), return_std=True)
    mean, sd = learned.field.predict_ln(qx, qy)
    np.testing.assert_array_equal(mean, PRIOR.ln_mean + want_mean)
    np.testing.assert_array_equal(sd, want_sd)


def test_a_fitted_length_mixes_three_lengths_about_the_best():
    *_, px, py, at_path, _ = _drive_and_field(0, 15.0, PRIOR.ln_sd)
    points = thin(_points(px, py, np.exp(at_path), np.full(px.size, 0.15)), 1.0)
    fit = fit_range_m(points, PRIOR)
    lengths, weights = fit.lengths_m, fit.weights
    assert fit.source == "fitted"
    assert lengths[0] < lengths[1] == fit.range_m < lengths[2]
    assert np.log(lengths[1] / lengths[0]) == pytest.approx(np.log(lengths[2] / lengths[1]))
    np.testing.assert_allclose(weights, length_weights(points, PRIOR, lengths), rtol=1e-9)
    assert sum(weights) == pytest.approx(1.0)


def test_a_point_of_infinite_noise_leaves_the_likelihood_unchanged():
    points = _points(TINY_X, TINY_Y, TINY_RCI, TINY_NOISE)
    more = _points(
        np.append(TINY_X, 3.0), np.append(TINY_Y, 3.0), np.append(TINY_RCI, 90.0),
        np.append(TINY_NOISE, np.inf),
    )  # fmt: skip
    assert log_marginal_likelihood(more, PRIOR, 5.0) == log_marginal_likelihood(points, PRIOR, 5.0)


def test_a_length_known_better_than_the_threshold_is_used_alone(monkeypatch):
    from terratrac.mobility import soil_field

    *_, px, py, at_path, _ = _drive_and_field(0, 15.0, PRIOR.ln_sd)
    points = thin(_points(px, py, np.exp(at_path), np.full(px.size, 0.15)), 1.0)
    monkeypatch.setattr(soil_field, "MIN_MIXED_SD_LN", 1.0)  # this drive's SD is ~0.13
    fit = fit_range_m(points, PRIOR)
    assert fit.mixture == ((fit.range_m, 1.0),)


def _rows(ln_sds, flagged, **kwargs):
    # valid rows of 100 kPa a metre apart whose 95 % intervals have the given ln-SDs
    n = len(ln_sds)
    half = np.exp(Z95 * np.asarray(ln_sds))
    return measurements(
        np.arange(n, dtype=float), np.zeros(n), np.full(n, 100.0), 100.0 / half, 100.0 * half,
        np.ones(n, bool), flagged, **kwargs,
    )  # fmt: skip


def test_a_mismatch_row_takes_the_drives_clean_median_when_its_own_interval_is_wider():
    # two clean rows (ln-SD 0.1 and 0.3: median 0.2) and a flagged row of ln-SD 3
    m = _rows([0.1, 0.3, 3.0], [False, False, True])
    np.testing.assert_allclose(m.ln_sd, [0.1, 0.3, MISMATCH_NOISE_FACTOR * 0.2], rtol=1e-12)


def test_a_mismatch_row_narrower_than_the_clean_median_keeps_its_own_interval():
    m = _rows([0.4, 0.4, 0.05], [False, False, True])
    assert m.ln_sd[2] == pytest.approx(MISMATCH_NOISE_FACTOR * 0.05, rel=1e-12)


def test_the_shared_part_of_an_interval_is_taken_out_of_each_rows_own_noise():
    m = _rows([0.13, 0.02], [False, False], shared_sd=0.05)
    # sqrt(0.13^2 - 0.05^2) = 0.12; an interval narrower than the shared part: the floor
    np.testing.assert_allclose(m.ln_sd, [0.12, NOISE_FLOOR_LN], rtol=1e-12)
    np.testing.assert_array_equal(m.shared_sd, [0.05, 0.05])


def test_a_negative_shared_sd_is_refused():
    with pytest.raises(ValueError, match="shared_sd must be >= 0"):
        measurements([0.0], [0.0], [100.0], [50.0], [200.0], [True], [False], shared_sd=-0.1)


def test_the_default_shared_sd_is_the_estimators_model_discrepancy():
    from terratrac.estimation import EstimatorConfig

    assert EstimatorConfig().model_discrepancy == MODEL_DISCREPANCY_LN


def _two_drives():
    # two short drives with an error shared within each (SDs 0.1 and 0.2) and their own noise
    x = np.array([0.0, 6.0, 11.0, 2.0, 9.0])
    y = np.array([0.0, 1.0, 3.0, 8.0, 10.0])
    rci = np.array([150.0, 420.0, 260.0, 90.0, 200.0])
    own = np.array([0.05, 0.2, 0.1, 0.3, 0.15])
    shared = np.array([0.1, 0.1, 0.1, 0.2, 0.2])
    drive = np.array([0.0, 0.0, 0.0, 1.0, 1.0])
    points = Measurements(x, y, np.log(rci), own, shared, drive)
    mu0, s0 = log_normal_parameters(PRIOR.rci_kpa, PRIOR.rci_sd_kpa)
    pts = np.column_stack([x, y])
    return points, pts, rci, own, shared, drive, mu0, s0


def _shared_system(length):
    # written out here: K = field + s_i s_j [same drive] + own^2 on the diagonal
    points, pts, rci, own, shared, drive, mu0, s0 = _two_drives()
    big_k = _matern32(np.linalg.norm(pts[:, None] - pts[None], axis=2), length, s0**2)
    big_k += np.outer(shared, shared) * (drive[:, None] == drive[None, :]) + np.diag(own**2)
    return points, pts, big_k, np.log(rci) - mu0, mu0, s0


def test_kriging_with_errors_shared_within_drives_equals_the_system_solved_by_hand():
    length = 8.0
    points, pts, big_k, y, mu0, s0 = _shared_system(length)
    qx, qy = np.array([1.0, 5.0, 7.0]), np.array([1.0, 4.0, 9.0])
    mean, sd = SoilField(points, PRIOR, length).predict_ln(qx, qy)

    q = np.column_stack([qx, qy])
    k = _matern32(np.linalg.norm(q[:, None] - pts[None], axis=2), length, s0**2)  # field only
    weights = np.linalg.solve(big_k, k.T)
    np.testing.assert_allclose(mean, mu0 + weights.T @ y, rtol=0, atol=1e-10)
    np.testing.assert_allclose(sd, np.sqrt(s0**2 - np.sum(k * weights.T, axis=1)), atol=1e-10)


def test_the_likelihood_with_shared_errors_is_the_gaussian_densitys_of_the_data():
    for length in (4.0, 8.0, 16.0):
        points, _, big_k, y, _, _ = _shared_system(length)
        _, logdet = np.linalg.slogdet(big_k)
        want = -0.5 * (y @ np.linalg.solve(big_k, y) + logdet + y.size * np.log(2.0 * np.pi))
        assert log_marginal_likelihood(points, PRIOR, length) == pytest.approx(want, rel=1e-12)


def test_a_shared_error_widens_the_map_on_a_well_measured_drive():
    # many precise rows on a line: their own noise averages out, the shared one does not
    x = np.linspace(0.0, 50.0, 200)
    half = np.exp(Z95 * np.full(200, 0.06))
    rows = (x, np.zeros(200), np.full(200, 250.0), 250.0 / half, 250.0 * half)
    flags = (np.ones(200, bool), np.zeros(200, bool))
    sds = []
    for shared in (0.0, 0.05):
        learned = learn_soil([measurements(*rows, *flags, shared_sd=shared)], PRIOR, range_m=20.0)
        sds.append(float(learned.field.predict_ln(np.array([25.0]), np.array([0.0]))[1][0]))
    # the rows' own noise averages down along the drive; the drive's error of 0.05 does not
    # (a little of it is told apart from the field by the prior's mean): it adds nearly all
    # of its variance
    assert 0.04 < np.sqrt(sds[1] ** 2 - sds[0] ** 2) <= 0.05


def test_each_drive_of_a_soil_map_gets_its_own_shared_error():
    half = np.exp(Z95 * np.full(20, 0.1))
    one = measurements(
        np.arange(20.0), np.zeros(20), np.full(20, 200.0), 200.0 / half, 200.0 * half,
        np.ones(20, bool), np.zeros(20, bool), shared_sd=0.05,
    )  # fmt: skip
    learned = learn_soil([one, one, one], PRIOR, range_m=10.0)
    assert sorted(set(learned.points.drive.tolist())) == [0.0, 1.0, 2.0]
    np.testing.assert_array_equal(learned.points.shared_sd, 0.05)


def test_thinning_keeps_the_shared_error_and_the_drive():
    p = Measurements(
        np.array([0.0, 0.4, 1.2]), np.zeros(3), np.zeros(3), np.full(3, 0.1), np.full(3, 0.05),
        np.full(3, 2.0),
    )  # fmt: skip
    t = thin(p, 1.0)
    np.testing.assert_allclose(t.shared_sd, [0.05, 0.05], rtol=1e-15)
    np.testing.assert_array_equal(t.drive, [2.0, 2.0])


def test_a_lagged_estimate_is_placed_where_the_wheel_was_that_many_rows_before():
    x = np.array([0.0, 1.0, 3.0, 6.0, 10.0])
    m = measurements(
        x, 2.0 * x, [100.0] * 5, [50.0] * 5, [200.0] * 5, [True] * 5, [False] * 5,
        lag_rows=1.5,
    )  # fmt: skip
    # rows 0-1.5 (clamped to row 0), -0.5, 0.5, 1.5, 2.5: between the rows' own positions
    np.testing.assert_allclose(m.x_m, [0.0, 0.0, 0.5, 2.0, 4.5], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.y_m, 2.0 * m.x_m, rtol=0, atol=1e-12)


def test_a_lag_interpolates_across_a_row_without_a_position_and_leaves_it_out():
    x = np.array([0.0, np.nan, 4.0, 6.0])
    m = measurements(
        x, np.zeros(4), [100.0] * 4, [50.0] * 4, [200.0] * 4, [True] * 4, [False] * 4,
        lag_rows=1.0,
    )  # fmt: skip
    # row 2 takes row 1's position, between rows 0 and 2's; row 1 itself has none
    np.testing.assert_allclose(m.x_m, [0.0, 2.0, 4.0], rtol=0, atol=1e-12)


def test_a_negative_lag_is_refused():
    with pytest.raises(ValueError, match="lag_rows must be >= 0"):
        measurements([0.0], [0.0], [100.0], [50.0], [200.0], [True], [False], lag_rows=-1.0)
