"""The noise sweep (not in the paper): Table II error of mu_p against the slip noise."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

from terratrac.plotting._figure import new_figure, save_figure


class NoiseSweepPoint(Protocol):
    """One point of the sweep (e.g. :class:`terratrac.reproduce.results.NoiseSweepRow`)."""

    @property
    def terrain(self) -> str:
        """Scenario preset."""

    @property
    def method(self) -> str:
        """Scored method."""

    @property
    def slip_noise(self) -> float:
        """Slip-noise standard deviation [-]."""

    @property
    def mu_peak_error_pct(self) -> float:
        """Mean over seeds of the MAPE of mu_p [%]."""

    @property
    def mu_peak_ci95_pct(self) -> float:
        """95 % half-width of that mean [%] (NaN: no error bar)."""


_METHOD_STYLES = ("-o", "--s")


def plot_noise_sweep(rows: Sequence[NoiseSweepPoint], path: str | Path) -> None:
    """Draw the Table II error of mu_p against the slip-noise level, per terrain and method.

    Terrains get the colours C0, C1, ... and methods the line styles solid and
    dashed, both in the order they first appear in ``rows``.

    Parameters
    ----------
    rows
        Noise-sweep points.
    path
        Output figure.
    """
    terrains = list(dict.fromkeys(r.terrain for r in rows))
    methods = list(dict.fromkeys(r.method for r in rows))
    fig, ax = new_figure(figsize=(6.4, 4.4))
    for i, terrain in enumerate(terrains):
        for method, style in zip(methods, _METHOD_STYLES, strict=False):
            sel = [r for r in rows if r.terrain == terrain and r.method == method]
            sel.sort(key=lambda r: r.slip_noise)
            ax.errorbar(
                [r.slip_noise for r in sel],
                [r.mu_peak_error_pct for r in sel],
                yerr=[0.0 if math.isnan(r.mu_peak_ci95_pct) else r.mu_peak_ci95_pct for r in sel],
                fmt=style,
                color=f"C{i}",
                capsize=3,
                label=f"{terrain}, {method}",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("slip noise standard deviation [-]")
    ax.set_ylabel("mu_p error (MAPE after 1 s) [%]")
    ax.set_title("Table II error of mu_p against slip noise")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)
