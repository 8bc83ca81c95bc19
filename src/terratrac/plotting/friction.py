"""The paper's Fig. 3: friction-slip curves of eq. 5, as columns and as a figure."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from terratrac.errors import InputError
from terratrac.models._array import FloatArray, as_float
from terratrac.models.brixius import friction_coefficient, traction_peak
from terratrac.models.coefficients import BIAS_PLY, BrixiusCoefficients
from terratrac.plotting._figure import new_figure, save_figure


def curve_column(bn: float) -> str:
    """Column name of the friction curve at ``bn``: ``mu_bn_<shortest repr>``."""
    return f"mu_bn_{float(bn)!r}".removesuffix(".0")


def friction_curves(
    bns: Sequence[float], coefficients: BrixiusCoefficients = BIAS_PLY, points: int = 201
) -> dict[str, FloatArray]:
    """Friction-slip curves of eq. 5 for S in [0, 1] (the paper's Fig. 3), as columns.

    Parameters
    ----------
    bns
        Mobility numbers Bn [-].
    coefficients
        Brixius coefficient set.
    points
        Slip points.

    Returns
    -------
    dict of str to numpy.ndarray
        ``slip`` [-] and one ``mu_bn_<Bn>`` column [-] per Bn (:func:`curve_column`).

    Raises
    ------
    InputError
        A Bn given twice.
    """
    slip = np.linspace(0.0, 1.0, points)
    cols: dict[str, FloatArray] = {"slip": slip}
    for bn in bns:
        name = curve_column(bn)
        if name in cols:
            raise InputError(f"Bn {bn!r} given twice (column '{name}')")
        cols[name] = as_float(friction_coefficient(slip, bn, coefficients))
    return cols


def plot_friction_curves(
    bns: Sequence[float], path: str | Path, coefficients: BrixiusCoefficients = BIAS_PLY
) -> None:
    """Draw the paper's Fig. 3: mu against S (eq. 5) for each Bn, exact peaks marked.

    Parameters
    ----------
    bns
        Mobility numbers Bn [-].
    path
        Output figure (format by suffix).
    coefficients
        Brixius coefficient set.
    """
    cols = friction_curves(bns, coefficients)
    fig, ax = new_figure(figsize=(6.4, 4.2))
    for bn in bns:
        (line,) = ax.plot(cols["slip"], cols[curve_column(bn)], label=f"Bn = {bn:g}")
        peak = traction_peak(bn, coefficients)
        ax.plot(peak.slip_peak, peak.mu_peak, "o", color=line.get_color())
    ax.set_xlabel("slip ratio S [-]")
    ax.set_ylabel("friction coefficient mu [-]")
    ax.set_title(f"Brixius friction-slip curves (eq. 5, {coefficients.name}); dots: exact peak")
    ax.grid(alpha=0.3)
    ax.legend()
    save_figure(fig, path)
