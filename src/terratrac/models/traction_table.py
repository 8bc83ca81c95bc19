r"""A tabulated ground traction law: gross traction, drawbar pull and sinkage against slip and load.

The simulator's default force law is Brixius' eq. 3-5, the very family the
estimator fits. :func:`bekker_traction_table` tabulates another truth, the
driven rigid wheel of Bekker and Wong (B1-B7 of :mod:`terratrac.models.bekker`):
for a soil and a wheel, at :data:`SLIP_KNOTS` slips and at loads spanning
:data:`LOAD_FACTORS` times the robot's static wheel load, the gross traction
ratio ``GT/W = T / (r W)``, the net one ``DP/W`` (so ``MR/W = GT/W - DP/W``) and
the sinkage z. Bekker-Wong forces are not proportional to the load, so the
table has a load axis.

Between the knots the law is

* in slip, the monotone cubic Hermite interpolant of each load's row (the
  slopes of :class:`scipy.interpolate.PchipInterpolator`, Fritsch-Carlson): C1,
  so the integrator's Jacobian entries ``dGT/dS``, ``dNT/dS`` exist and are
  continuous, and no overshoot between knots (a row's maximum is a knot's
  neighbourhood, not an artefact);
* in load, linear between the two neighbouring rows, held at the ends outside
  the tabulated range (``d/dW = 0`` there).

Direction. The table is a driven wheel travelling forwards (``S >= 0``, the
domain of B1-B7). The compiled law (:func:`table_terms_of`) extends it with the
structure of the physical form of eq. 3-5 (:func:`~terratrac.models.scalar.traction_terms_of`):
an odd shear part ``H(S) = sgn(S) (GT/W(|S|) - GT/W(0))`` and a motion
resistance weighted by the hub's travel tau,

.. math:: GT/W = H(S) + \tau\,GT_0, \qquad
          NT/W = H(S) - \tau\,(MR/W(|S|) - GT_0)

with ``GT_0 = GT/W(0)`` (Brixius' C4: the rim force of rolling at zero slip).
For ``S >= 0`` and ``tau = 1`` these are the table exactly; at rest (tau = 0)
there is no motion resistance; a braked wheel (S < 0) gets the mirrored shear
plus the resistance, so it always brakes. The braked branch is this mirror, not
Wong & Reece's braked-wheel stresses (their Part II), which B1-B7 do not hold.

The layout (:attr:`TractionTable.flat`) is one float array that numba passes
into the integrator: ``[n_s, n_w, slips (n_s), loads (n_w)]`` then, for GT/W,
DP/W and z in turn, the values (``n_w`` rows of ``n_s``) and the slopes in slip
(the same shape).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Final, TypeVar

import numpy as np

from terratrac.errors import InputError
from terratrac.models.arrays import FloatArray, as_float
from terratrac.models.bekker import WONG_REECE_1967, BekkerSoil, MaxStressCoefficients, wheel_forces

__all__ = [
    "LOAD_FACTORS",
    "PEAK_SLIPS",
    "SLIP_KNOTS",
    "TABLE_HELPERS",
    "TractionTable",
    "bekker_traction_table",
    "table_terms_of",
    "table_value_of",
]

SLIP_KNOTS: Final = np.linspace(0.0, 1.0, 41) ** 1.5
"""Slips of the table [-]: 41 knots from 0 to 1, denser at low slip (``x^1.5``, x uniform).

The first interval is 0.004, the last 0.037: Bekker-Wong's DP/W rises steeply
over the first few per cent of slip and bends slowly beyond its peak."""

LOAD_FACTORS: Final = np.linspace(0.5, 1.5, 11)
"""Loads of the table as multiples of the robot's static wheel load [-].

The load transfer of eq. 12-13 moves a wheel's load by ``L_h F_x / (n L)``; at a
pull of 0.4 of the weight the default robot's axles carry 0.73 and 1.27 of the
static load. Outside 0.5-1.5 the law is held at the end row."""

PEAK_SLIPS: Final = 4001
"""Slips of the uniform grid over [0, 1] on which :meth:`TractionTable.peak` maximizes DP/W."""

GROSS, NET, SINKAGE = 0, 1, 2
"""Quantity indices of the table: GT/W, DP/W, z."""

_HEAD: Final = 2
"""Entries before the slips in the flat layout (n_s, n_w)."""

_T = TypeVar("_T", float, FloatArray)


def _hermite(u: _T, h: _T, y0: _T, y1: _T, m0: _T, m1: _T) -> tuple[_T, _T]:
    """Cubic Hermite value and slope on one interval, at ``u = (x - x0) / h`` in [0, 1].

    Plain arithmetic, so the same body runs on floats (compiled, in the
    integrator) and on arrays (the peak search).
    """
    v = 1.0 - u
    value = (1.0 + 2.0 * u) * v * v * y0 + u * v * v * h * m0 + u * u * (3.0 - 2.0 * u) * y1
    value = value + u * u * (u - 1.0) * h * m1
    slope = (6.0 * u * (u - 1.0) / h) * (y0 - y1) + (3.0 * u - 1.0) * (u - 1.0) * m0
    slope = slope + u * (3.0 * u - 2.0) * m1
    return value, slope


def _row_value(slip: float, quantity: int, row: int, table: FloatArray) -> tuple[float, float]:
    """Return one load row's Hermite value and slope in slip at ``slip`` (clipped to [0, 1])."""
    ns = int(table[0])
    nw = int(table[1])
    k = int(np.searchsorted(table[_HEAD : _HEAD + ns], slip, side="right")) - 1
    k = 0 if k < 0 else (ns - 2 if k > ns - 2 else k)
    x0 = table[_HEAD + k]
    h = table[_HEAD + k + 1] - x0
    u = (slip - x0) / h
    u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
    base = _HEAD + ns + nw + quantity * 2 * nw * ns + row * ns + k
    slopes = base + nw * ns
    return _hermite(u, h, table[base], table[base + 1], table[slopes], table[slopes + 1])


def table_value_of(
    slip: float, load_n: float, quantity: int, table: FloatArray
) -> tuple[float, float, float]:
    """Return a tabulated quantity at a driving slip and a load, with its partials.

    Parameters
    ----------
    slip
        Slip S [-], in [0, 1] (clipped).
    load_n
        Wheel load W [N]; held at the table's end rows outside its range.
    quantity
        :data:`GROSS` (GT/W), :data:`NET` (DP/W) or :data:`SINKAGE` (z [m]).
    table
        The flat table (:attr:`TractionTable.flat`).

    Returns
    -------
    tuple of float
        ``(value, d value / dS, d value / dW [1/N])``.
    """
    ns = int(table[0])
    nw = int(table[1])
    loads = table[_HEAD + ns : _HEAD + ns + nw]
    j = int(np.searchsorted(loads, load_n, side="right")) - 1
    j = 0 if j < 0 else (nw - 2 if j > nw - 2 else j)
    span = loads[j + 1] - loads[j]
    lam = (load_n - loads[j]) / span
    inside = 1.0
    if lam < 0.0:
        lam, inside = 0.0, 0.0
    elif lam > 1.0:
        lam, inside = 1.0, 0.0
    f0, d0 = _row_value(slip, quantity, j, table)
    f1, d1 = _row_value(slip, quantity, j + 1, table)
    return (1.0 - lam) * f0 + lam * f1, (1.0 - lam) * d0 + lam * d1, inside * (f1 - f0) / span


def table_terms_of(
    slip: float, load_n: float, bn: float, travel: float, table: FloatArray
) -> tuple[float, float, float, float, float, float]:
    """Gross and net traction ratios of the tabulated law and their partials (module docstring).

    The counterpart of :func:`~terratrac.models.scalar.traction_terms_of` for
    the simulator's integrator: the same six returns, so that the load-transfer
    solve and the Jacobian use them unchanged. The table's load partials enter
    as partials in Bn at a fixed RCI (``Bn = k RCI / W``, eq. 2):
    ``d/dBn = -(W / Bn) d/dW``.

    Parameters
    ----------
    slip
        Contact slip S [-], in [-1, 1].
    load_n
        Wheel load W [N], > 0.
    bn
        Mobility number at that load (eq. 2) [-], > 0 (only converts the load partials).
    travel
        Signed weight tau of the motion resistance [-], in [-1, 1].
    table
        The flat table (:attr:`TractionTable.flat`).

    Returns
    -------
    tuple of float
        ``(GT/W, NT/W, dGT/dS, dGT/dBn, dNT/dS, dNT/dBn)``, holding tau fixed.
    """
    sg = 1.0 if slip >= 0.0 else -1.0
    a = slip * sg
    gt_a, gt_s, gt_w = table_value_of(a, load_n, GROSS, table)
    dp_a, dp_s, dp_w = table_value_of(a, load_n, NET, table)
    g0, _, g0_w = table_value_of(0.0, load_n, GROSS, table)
    shear = sg * (gt_a - g0)
    gt = shear + travel * g0
    nt = shear - travel * (gt_a - dp_a - g0)
    dgt_ds = gt_s
    dnt_ds = gt_s - travel * sg * (gt_s - dp_s)
    dgt_dw = sg * (gt_w - g0_w) + travel * g0_w
    dnt_dw = sg * (gt_w - g0_w) - travel * (gt_w - dp_w - g0_w)
    to_bn = -load_n / bn
    return gt, nt, dgt_ds, dgt_dw * to_bn, dnt_ds, dnt_dw * to_bn


TABLE_HELPERS: Final = (_hermite, _row_value, table_value_of, table_terms_of)
"""The plain functions of the compiled law, for a kernel that calls :func:`table_terms_of`."""


@dataclass(frozen=True, slots=True, eq=False)
class TractionTable:
    """A tabulated driving-wheel law (module docstring): GT/W, DP/W and z on slips x loads.

    Attributes
    ----------
    slips
        Slip knots [-], increasing from 0 to 1.
    loads_n
        Load knots [N], increasing (at least two).
    gross
        GT/W [-], shape (loads, slips).
    net
        DP/W [-], shape (loads, slips).
    sinkage_m
        Sinkage z [m], shape (loads, slips).
    source
        What the table was computed from, for reports.
    flat
        The table in the integrator's layout (module docstring), with the
        slopes in slip of :class:`scipy.interpolate.PchipInterpolator`.
    """

    slips: FloatArray
    loads_n: FloatArray
    gross: FloatArray
    net: FloatArray
    sinkage_m: FloatArray
    source: str = ""
    flat: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        shape = (self.loads_n.size, self.slips.size)
        grids = {"gross": self.gross, "net": self.net, "sinkage_m": self.sinkage_m}
        where = f"traction table ({self.source or '?'})"
        for name, grid in grids.items():
            if grid.shape != shape:
                raise InputError(f"{where}: {name} has shape {grid.shape}, not {shape}")
            if not np.all(np.isfinite(grid)):
                msg = f"{where}: {name} is not finite everywhere (the soil does not carry a load)"
                raise InputError(msg)
        if self.slips.size < 2 or self.slips[0] != 0.0 or self.slips[-1] != 1.0:
            raise InputError("traction table: the slips must run from 0 to 1")
        if self.loads_n.size < 2 or not np.all(np.diff(self.loads_n) > 0):
            raise InputError("traction table: needs two or more increasing loads")
        from scipy.interpolate import PchipInterpolator

        parts = [np.array([self.slips.size, self.loads_n.size], dtype=np.float64)]
        parts += [self.slips, self.loads_n]
        for grid in (self.gross, self.net, self.sinkage_m):
            slopes = PchipInterpolator(self.slips, grid, axis=1).derivative()(self.slips)
            parts += [grid.ravel(), np.asarray(slopes, dtype=np.float64).ravel()]
        flat = np.ascontiguousarray(np.concatenate(parts), dtype=np.float64)
        object.__setattr__(self, "flat", flat)

    def sinkage_of(self, slip: float, load_n: float) -> float:
        """Return the tabulated sinkage [m] at one slip (its magnitude) and load [N]."""
        return float(table_value_of(abs(slip), load_n, SINKAGE, self.flat)[0])

    def sinkage_at(self, slip: FloatArray, load_n: FloatArray) -> FloatArray:
        """Return the tabulated sinkage [m] at each sample's slip (its magnitude) and load [N]."""
        s = as_float(slip).ravel().tolist()
        w = as_float(load_n).ravel().tolist()
        out = [self.sinkage_of(a, x) for a, x in zip(s, w, strict=True)]
        return np.asarray(out, dtype=np.float64).reshape(np.shape(slip))

    def peak(self, load_n: FloatArray | float) -> tuple[FloatArray, FloatArray]:
        """Return the largest DP/W over the slip at each load, and its slip.

        The numerical maximum of the tabulated law (Hermite in slip, linear in
        load, as the integrator sees it) over :data:`PEAK_SLIPS` uniform slips in [0, 1].

        Parameters
        ----------
        load_n
            Wheel loads [N].

        Returns
        -------
        tuple of numpy.ndarray
            ``(mu_p, S_p)`` [-], the shape of ``load_n``.
        """
        flat = self.flat
        ns, nw = self.slips.size, self.loads_n.size
        fine = np.linspace(0.0, 1.0, PEAK_SLIPS)
        k = np.clip(np.searchsorted(self.slips, fine, side="right") - 1, 0, ns - 2)
        h = np.diff(self.slips)[k]
        u = np.clip((fine - self.slips[k]) / h, 0.0, 1.0)
        base = _HEAD + ns + nw + NET * 2 * nw * ns
        rows = []
        for row in range(nw):
            at = base + row * ns + k
            slope = at + nw * ns
            value, _ = _hermite(u, h, flat[at], flat[at + 1], flat[slope], flat[slope + 1])
            rows.append(value)
        curves = np.asarray(rows)
        w = np.atleast_1d(as_float(load_n)).ravel()
        j = np.clip(np.searchsorted(self.loads_n, w, side="right") - 1, 0, nw - 2)
        lam = np.clip((w - self.loads_n[j]) / (self.loads_n[j + 1] - self.loads_n[j]), 0.0, 1.0)
        blend = (1.0 - lam)[:, None] * curves[j] + lam[:, None] * curves[j + 1]
        best = np.argmax(blend, axis=1)
        shape = np.shape(load_n)
        mu = blend[np.arange(w.size), best].reshape(shape)
        slip = fine[best].reshape(shape)
        return np.asarray(mu, dtype=np.float64), np.asarray(slip, dtype=np.float64)


def bekker_traction_table(
    soil: BekkerSoil,
    *,
    radius_m: float,
    width_m: float,
    wheel_load_kn: float,
    robot_load_n: float,
    length_scale: float = 1.0,
    coefficients: MaxStressCoefficients = WONG_REECE_1967,
) -> TractionTable:
    """Tabulate the Bekker-Wong driven wheel (B1-B7) for a robot's wheel.

    The Bekker wheel (radius, width) carries ``wheel_load_kn`` when the robot's
    wheel carries its static load ``robot_load_n``; the table's loads are
    :data:`LOAD_FACTORS` times the robot's, the Bekker wheel's the same
    multiples of its own. GT/W and DP/W are ratios, so they carry over; the
    sinkage is scaled by ``length_scale`` (the robot's wheel radius over the
    Bekker wheel's, geometric similarity). With the robot's own wheel
    (``wheel_load_kn = robot_load_n / 1000``, ``length_scale = 1``) it is B1-B7
    as they stand.

    Parameters
    ----------
    soil
        The soil.
    radius_m, width_m
        The rigid wheel of B1-B7 [m].
    wheel_load_kn
        Its load at the robot's static wheel load [kN].
    robot_load_n
        The robot's static wheel load [N].
    length_scale
        Robot wheel over Bekker wheel, for the sinkage [-].
    coefficients
        a_1, a_2 of B4.

    Returns
    -------
    TractionTable
        The table.

    Raises
    ------
    InputError
        The soil cannot carry a tabulated load (B1-B7 give NaN).
    """
    slips = np.asarray(SLIP_KNOTS, dtype=np.float64).copy()
    slips[-1] = 1.0
    factors = np.asarray(LOAD_FACTORS, dtype=np.float64)
    s, f = np.meshgrid(slips, factors)
    forces = wheel_forces(s, f * wheel_load_kn, radius_m, width_m, soil, coefficients=coefficients)
    name = soil.name or "soil"
    return TractionTable(
        slips=slips,
        loads_n=factors * robot_load_n,
        gross=as_float(forces.gross_traction_ratio).reshape(s.shape),
        net=as_float(forces.drawbar_pull_ratio).reshape(s.shape),
        sinkage_m=length_scale * as_float(forces.sinkage_m).reshape(s.shape),
        source=f"Bekker-Wong {name}, wheel r {radius_m:g} m, b {width_m:g} m, {wheel_load_kn:g} kN",
    )
