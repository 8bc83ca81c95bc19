"""A random soil: ln RCI as a Gaussian random field on a grid, drawn by circulant embedding.

The field has the covariance the soil map assumes
(:func:`~terratrac.mobility.soil_field.covariance`: Matérn 3/2 of the prior's
ln-space variance and a correlation length), so a map learned from a drive over it
is scored against a truth of the very kind it models. :func:`gaussian_field` draws
it exactly on a regular grid (Dietrich and Newsam's circulant embedding: the grid's
covariance is embedded in a periodic one on a grid padded to at least twice the
size and :data:`PAD_RANGES` correlation lengths more, whose eigenvalues are one FFT;
the real and imaginary parts of the FFT of complex white noise scaled by their
square roots are two independent draws), seeded with ``numpy.random.default_rng``.
:class:`GridField` reads such a field between the cell centres (bilinear), e.g.
along a path, and on a coarser grid whose cell centres are some of its own
(:meth:`GridField.block_centres`: a fine draw read at the centres of coarse cells is the
same Matérn field there, point values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from terratrac.mobility.soil_field import covariance

__all__ = ["PAD_RANGES", "GridField", "gaussian_field"]

F64 = NDArray[np.float64]

PAD_RANGES = 4.0
"""Correlation lengths of padding beyond twice the grid in the embedding (the Matérn 3/2
correlation there is (1 + 4 sqrt(3)) exp(-4 sqrt(3)) = 7.8e-3, so the periodic
covariance is non-negative definite to round-off)."""


def _embedding_size(cells: int, cell_m: float, range_m: float) -> int:
    """Cells of the periodic grid along one axis: >= 2 cells and the padding, even."""
    size = max(2 * cells, cells + math.ceil(PAD_RANGES * range_m / cell_m))
    return size + size % 2


def gaussian_field(
    shape: tuple[int, int],
    cell_m: tuple[float, float],
    range_m: float,
    sd: float,
    rng: np.random.Generator,
) -> F64:
    """Draw a zero-mean Gaussian field with the Matérn 3/2 covariance on a regular grid.

    Parameters
    ----------
    shape
        ``(rows, cols)`` of the grid.
    cell_m
        ``(dy, dx)``: the spacing of the rows and the columns [m], > 0.
    range_m
        Correlation length l [m], > 0.
    sd
        The field's standard deviation s0 (:func:`~terratrac.mobility.soil_field.covariance`).
    rng
        The random generator (``numpy.random.default_rng(seed)``).

    Returns
    -------
    numpy.ndarray
        ``(rows, cols)``: one draw, whose covariance between cells at a distance h
        is ``s0^2 (1 + sqrt(3) h / l) exp(-sqrt(3) h / l)``.

    Raises
    ------
    ValueError
        A non-positive size, spacing or length, or a negative SD.

    Examples
    --------
    >>> z = gaussian_field((3, 4), (5.0, 5.0), 30.0, 0.5, np.random.default_rng(0))
    >>> z.shape
    (3, 4)
    """
    rows, cols = shape
    dy, dx = cell_m
    if rows < 1 or cols < 1:
        raise ValueError(f"shape must be positive, got {shape!r}")
    if not (dy > 0 and dx > 0 and range_m > 0 and sd >= 0):
        raise ValueError(
            f"cell_m and range_m must be > 0 and sd >= 0, got {cell_m!r}, {range_m!r}, {sd!r}"
        )
    ny = _embedding_size(rows, dy, range_m)
    nx = _embedding_size(cols, dx, range_m)
    iy = np.minimum(np.arange(ny), ny - np.arange(ny)) * dy
    ix = np.minimum(np.arange(nx), nx - np.arange(nx)) * dx
    first_row = covariance(np.hypot(iy[:, None], ix[None, :]), range_m, sd)
    eigen = np.maximum(np.fft.fft2(first_row).real, 0.0)
    noise = rng.standard_normal((ny, nx)) + 1j * rng.standard_normal((ny, nx))
    draw = np.fft.fft2(np.sqrt(eigen / (ny * nx)) * noise)
    return np.ascontiguousarray(draw.real[:rows, :cols], dtype=np.float64)


@dataclass(frozen=True)
class GridField:
    """A field known at the cell centres of a north-up grid, read anywhere inside (bilinear).

    Attributes
    ----------
    values
        ``(rows, cols)`` at the cell centres; row 0 is the northern (largest y) row.
    x0_m, y0_m
        The centre of cell ``(0, 0)`` [m].
    dx_m, dy_m
        The column and row spacing [m], > 0 (rows step south).
    """

    values: F64
    x0_m: float
    y0_m: float
    dx_m: float
    dy_m: float

    def at(self, x_m: ArrayLike, y_m: ArrayLike) -> F64:
        """Return the field at points, bilinear between the four nearest cell centres.

        Points beyond the outer centres take the edge's value (clamped).

        Examples
        --------
        >>> f = GridField(np.array([[0.0, 1.0], [2.0, 3.0]]), 0.0, 10.0, 10.0, 10.0)
        >>> f.at([5.0, 0.0], [5.0, 10.0]).tolist()
        [1.5, 0.0]
        """
        x = np.asarray(x_m, dtype=float)
        y = np.asarray(y_m, dtype=float)
        rows, cols = self.values.shape
        c = np.clip((x - self.x0_m) / self.dx_m, 0.0, cols - 1.0)
        r = np.clip((self.y0_m - y) / self.dy_m, 0.0, rows - 1.0)
        c0 = np.minimum(np.floor(c).astype(np.intp), max(cols - 2, 0))
        r0 = np.minimum(np.floor(r).astype(np.intp), max(rows - 2, 0))
        c1 = np.minimum(c0 + 1, cols - 1)
        r1 = np.minimum(r0 + 1, rows - 1)
        fc, fr = c - c0, r - r0
        v = self.values
        top = v[r0, c0] * (1.0 - fc) + v[r0, c1] * fc
        bottom = v[r1, c0] * (1.0 - fc) + v[r1, c1] * fc
        return np.asarray(top * (1.0 - fr) + bottom * fr, dtype=np.float64)

    def block_centres(self, step: int) -> GridField:
        """Return the field at the centres of blocks of ``step`` x ``step`` cells.

        The blocks tile the grid from cell ``(0, 0)``; ``step`` is odd, so each block's
        centre is the centre of one of its cells and the values are that cell's (point
        values, not block means): the field on a grid ``step`` times as coarse.

        Parameters
        ----------
        step
            Cells a side of a block, odd and >= 1.

        Returns
        -------
        GridField
            One value a whole block, at its centre; spacing ``step`` times the cells'.

        Raises
        ------
        ValueError
            An even or non-positive ``step``.

        Examples
        --------
        >>> f = GridField(np.arange(36.0).reshape(6, 6), 0.5, 5.5, 1.0, 1.0)
        >>> c = f.block_centres(3)
        >>> c.values.tolist(), (c.x0_m, c.y0_m, c.dx_m, c.dy_m)
        ([[7.0, 10.0], [25.0, 28.0]], (1.5, 4.5, 3.0, 3.0))
        """
        if step < 1 or step % 2 == 0:
            raise ValueError(f"step must be odd and >= 1, got {step!r}")
        half = step // 2
        return GridField(
            np.ascontiguousarray(self.values[half::step, half::step]),
            self.x0_m + half * self.dx_m,
            self.y0_m - half * self.dy_m,
            step * self.dx_m,
            step * self.dy_m,
        )
