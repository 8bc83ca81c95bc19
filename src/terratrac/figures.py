"""Layer 4: figures (matplotlib, headless) and atomic file output for them."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from terratrac.errors import InputError
from terratrac.models.brixius import friction_coefficient, traction_peak
from terratrac.models.coefficients import BIAS_PLY, BrixiusCoefficients


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is untouched.

    Parameters
    ----------
    path
        The destination file.

    Yields
    ------
    pathlib.Path
        Where to write (same directory and suffix as ``path``).

    Raises
    ------
    InputError
        If the destination directory does not exist or is not writable.
    """
    dest = Path(path)
    if not dest.parent.is_dir():
        raise InputError(f"output directory '{dest.parent}' does not exist", source=str(dest))
    if dest.is_dir():
        raise InputError("is a directory", source=str(dest))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=dest.suffix, dir=dest.parent)
    except OSError as err:
        raise InputError(f"cannot write here: {err.strerror}", source=str(dest)) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        umask = os.umask(0)
        os.umask(umask)
        tmp_path.chmod(0o666 & ~umask)
        tmp_path.replace(dest)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()


def new_figure(*args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """Return ``(figure, axes)`` from a non-interactive (Agg) matplotlib figure."""
    import matplotlib as mpl

    mpl.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_figure(fig: Any, path: str | Path) -> None:
    """Save ``fig`` atomically to ``path`` (PNG by suffix) and close it."""
    import matplotlib.pyplot as plt

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120, format=Path(path).suffix.lstrip(".") or "png")
    finally:
        plt.close(fig)


def friction_curves(
    bns: Sequence[float], coefficients: BrixiusCoefficients = BIAS_PLY, points: int = 201
) -> dict[str, np.ndarray]:
    """Friction-slip curves of eq. 5 for S in [0, 1] (the paper's Fig. 3), as columns.

    Parameters
    ----------
    bns
        Mobility numbers Bn.
    coefficients
        Brixius coefficient set.
    points
        Slip points.

    Returns
    -------
    dict
        ``slip`` and one ``mu_bn_<Bn>`` column per Bn.
    """
    slip = np.linspace(0.0, 1.0, points)
    cols: dict[str, np.ndarray] = {"slip": slip}
    for bn in bns:
        name = curve_column(bn)
        if name in cols:
            raise InputError(f"Bn {bn!r} given twice (column '{name}')")
        cols[name] = np.asarray(friction_coefficient(slip, bn, coefficients))
    return cols


def curve_column(bn: float) -> str:
    """Column name of the friction curve at ``bn``: ``mu_bn_<shortest repr>``."""
    return f"mu_bn_{float(bn)!r}".removesuffix(".0")


def plot_friction_curves(
    bns: Sequence[float], path: str | Path, coefficients: BrixiusCoefficients = BIAS_PLY
) -> None:
    """Draw the paper's Fig. 3: mu against S for each Bn, peaks marked.

    Parameters
    ----------
    bns
        Mobility numbers Bn.
    path
        Output PNG.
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
