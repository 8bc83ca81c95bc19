"""scikit-learn kernels of a soil map whose measurements share an error within each drive.

A soil map's measurement ``i`` (:class:`~terratrac.mobility.soil_field.Measurements`) is
the field at its position plus two errors: a white one of its own (variance
``ln_sd_i^2``, the regressor's ``alpha``) and one shared by all the measurements of its
drive (``shared_sd_i``: the estimator's model discrepancy, which no number of samples
removes, so that every row of a drive carries the same draw of it). The covariance of
two measurements is then

``k(x_i, x_j) + shared_sd_i shared_sd_j [drive_i = drive_j] + ln_sd_i^2 [i = j]``

with ``k`` the field's Matérn 3/2. The kernels here read the regressor's inputs as rows
``(x, y, drive, shared_sd)``: :class:`OnPlane` gives the field's kernel of the first two
columns, :class:`SharedError` the second term. A point to predict at has
``shared_sd = 0`` (:func:`query_inputs`): its covariance with the measurements is the
field's alone, so that the kriged mean and variance are the field's with the shared
error accounted for (the data's common offset is the drive's error as much as the
soil's, and the kriging weighs both).

Imported where a soil map is fitted (scikit-learn loads with it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.gaussian_process.kernels import Exponentiation, Kernel

__all__ = ["OnPlane", "SharedError", "query_inputs"]

F64 = NDArray[np.float64]

DRIVE_COLUMN = 2
"""Column of the inputs with the measurement's drive (an integer as a float)."""

SHARED_COLUMN = 3
"""Column of the inputs with the SD of the drive's shared error [-]."""


class OnPlane(Exponentiation):  # type: ignore[misc]  # scikit-learn is untyped
    """A kernel of the positions alone: the wrapped kernel of the inputs' first two columns.

    Built on scikit-learn's :class:`~sklearn.gaussian_process.kernels.Exponentiation`
    for its handling of the wrapped kernel's hyperparameters (the length to fit, as
    ``kernel__...``), with the power one: the kernel and its gradient are the wrapped
    kernel's of the positions, unchanged (not raised to the power: no pass over them).

    Parameters
    ----------
    kernel
        The field's kernel of ``(x, y)``.
    exponent
        1 (scikit-learn's ``clone`` passes it back).
    """

    def __init__(self, kernel: Kernel, exponent: float = 1.0) -> None:
        super().__init__(kernel, exponent)

    def __call__(
        self, x: F64, y: F64 | None = None, eval_gradient: bool = False
    ) -> Any:  # an array, or an array and its gradient
        """Return the wrapped kernel of the positions (and its gradient)."""
        return self.kernel(x[:, :2], None if y is None else y[:, :2], eval_gradient=eval_gradient)

    def diag(self, x: F64) -> F64:
        """Return the wrapped kernel's diagonal at the positions."""
        return np.asarray(self.kernel.diag(x[:, :2]), dtype=np.float64)


class SharedError(Kernel):  # type: ignore[misc]  # scikit-learn is untyped
    """Covariance of the drives' shared errors: ``s_i s_j`` within a drive, 0 across.

    No hyperparameter: the SDs are the inputs' :data:`SHARED_COLUMN`, the drives their
    :data:`DRIVE_COLUMN`.
    """

    def __init__(self) -> None:
        """Take no parameter (scikit-learn's ``get_params`` reads this signature)."""

    def __call__(
        self, x: F64, y: F64 | None = None, eval_gradient: bool = False
    ) -> Any:  # an array, or an array and its (empty) gradient
        """Return ``s_i s_j [drive_i = drive_j]`` (and an empty gradient: nothing to fit)."""
        other = x if y is None else y
        same = x[:, DRIVE_COLUMN][:, np.newaxis] == other[:, DRIVE_COLUMN][np.newaxis, :]
        k = np.outer(x[:, SHARED_COLUMN], other[:, SHARED_COLUMN]) * same
        if eval_gradient:
            if y is not None:
                raise ValueError("the gradient is only of the inputs with themselves")
            return k, np.empty((x.shape[0], x.shape[0], 0))
        return k

    def diag(self, x: F64) -> F64:
        """Return ``s_i^2``."""
        return np.asarray(x[:, SHARED_COLUMN] ** 2, dtype=np.float64)

    def is_stationary(self) -> bool:
        """Return False: the covariance depends on the inputs, not their difference."""
        return False


def query_inputs(points_xy: F64) -> F64:
    """Return the inputs of points to predict at: ``(x, y, -1, 0)`` (no shared error)."""
    n = points_xy.shape[0]
    return np.column_stack([points_xy, np.full(n, -1.0), np.zeros(n)])
