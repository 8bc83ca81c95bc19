"""Tests of the kernels of a soil map whose measurements share an error within each drive."""

from __future__ import annotations

import numpy as np
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

from terratrac.mobility.shared_error import OnPlane, SharedError, query_inputs

INPUTS = np.array(
    [[0.0, 0.0, 0.0, 0.1], [3.0, 4.0, 0.0, 0.1], [1.0, 7.0, 1.0, 0.3], [6.0, 2.0, 1.0, 0.2]]
)


def _field():
    return ConstantKernel(0.25, constant_value_bounds="fixed") * Matern(
        length_scale=5.0, length_scale_bounds=(1.0, 50.0), nu=1.5
    )


def test_on_the_plane_the_kernel_and_its_gradient_are_the_positions_kernel_exactly():
    k, grad = OnPlane(_field())(INPUTS, eval_gradient=True)
    want_k, want_grad = _field()(INPUTS[:, :2], eval_gradient=True)
    np.testing.assert_array_equal(k, want_k)
    np.testing.assert_array_equal(grad, want_grad)
    np.testing.assert_array_equal(OnPlane(_field()).diag(INPUTS), _field().diag(INPUTS[:, :2]))


def test_the_shared_error_is_the_product_of_sds_within_a_drive_and_zero_across():
    k = SharedError()(INPUTS)
    want = np.array(
        [[0.01, 0.01, 0, 0], [0.01, 0.01, 0, 0], [0, 0, 0.09, 0.06], [0, 0, 0.06, 0.04]]
    )
    np.testing.assert_allclose(k, want, rtol=1e-15)
    np.testing.assert_allclose(SharedError().diag(INPUTS), np.diag(want), rtol=1e-15)


def test_a_point_to_predict_at_shares_no_error_with_any_drive():
    at = query_inputs(np.array([[0.0, 0.0], [6.0, 2.0]]))
    np.testing.assert_array_equal(SharedError()(at, INPUTS), 0.0)
    np.testing.assert_array_equal(SharedError().diag(at), 0.0)


def test_the_sum_kernel_has_only_the_fields_length_to_fit():
    kernel = OnPlane(_field()) + SharedError()
    np.testing.assert_allclose(np.exp(kernel.theta), [5.0])
