"""Figures of the learned-soil demo: prior, learned and true soil side by side, and reliability.

:func:`plot_soil_panels` draws RCI (top row, log colour scale) and GO/NO-GO (bottom
row) of each soil with the driven path; :func:`plot_reliability` the observed share
of GO against the forecast P(go) in bins, one line per soil, the diagonal being a
reliable forecast.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from terratrac.models.arrays import FloatArray
from terratrac.plotting._figure import new_figure, save_figure


def plot_soil_panels(
    rci_kpa: Mapping[str, FloatArray],
    go: Mapping[str, NDArray[np.bool_]],
    path_xy_m: tuple[FloatArray, FloatArray],
    extent_m: tuple[float, float, float, float],
    path: str | Path,
) -> None:
    """Draw RCI and GO/NO-GO of each soil, side by side, with the driven path.

    Parameters
    ----------
    rci_kpa
        Soil name -> RCI of each cell [kPa] (row 0 north), in panel order.
    go
        The same names -> GO (True) of each cell.
    path_xy_m
        The driven path's vertices ``(x, y)`` [m].
    extent_m
        ``(left, right, bottom, top)`` of the grid [m].
    path
        The figure file.
    """
    from matplotlib.colors import ListedColormap, LogNorm

    names = list(rci_kpa)
    fig, axes = new_figure(2, len(names), figsize=(4.2 * len(names), 8.0), squeeze=False)
    left, right, bottom, top = extent_m
    shifted = (0.0, (right - left) / 1000.0, 0.0, (top - bottom) / 1000.0)
    px = (path_xy_m[0] - left) / 1000.0
    py = (path_xy_m[1] - bottom) / 1000.0
    values = np.concatenate([v.ravel() for v in rci_kpa.values()])
    norm = LogNorm(float(np.percentile(values, 1)), float(np.percentile(values, 99)))
    go_map = ListedColormap(["#c0392b", "#27ae60"])
    for k, name in enumerate(names):
        image = axes[0, k].imshow(rci_kpa[name], extent=shifted, norm=norm, cmap="YlOrBr")
        axes[0, k].set_title(f"RCI: {name}")
        axes[1, k].imshow(go[name].astype(float), extent=shifted, cmap=go_map, vmin=0, vmax=1)
        axes[1, k].set_title(f"GO (green) / NO-GO (red): {name}")
        for ax in (axes[0, k], axes[1, k]):
            ax.plot(px, py, color="black", linewidth=1.0)
            ax.set_xlabel("east [km]")
        axes[0, k].set_ylabel("north [km]")
        axes[1, k].set_ylabel("north [km]")
    fig.colorbar(image, ax=list(axes[0]), label="RCI [kPa]", shrink=0.8)
    save_figure(fig, path)


def plot_reliability(
    bins: Mapping[str, tuple[FloatArray, FloatArray, NDArray[np.int64]]],
    path: str | Path,
    title: str,
) -> None:
    """Draw the observed share of GO against the mean P(go) in each bin, one line per soil.

    Parameters
    ----------
    bins
        Soil name -> (mean P(go), share GO, cells) per bin
        (:func:`~terratrac.reproduce.scoring.reliability_bins`).
    path
        The figure file.
    title
        The axes' title.
    """
    fig, ax = new_figure(figsize=(5.5, 5.0))
    ax.plot([0, 1], [0, 1], color="grey", linestyle="--", label="reliable")
    for name, (mean, share, count) in bins.items():
        used = count > 0
        ax.plot(mean[used], share[used], marker="o", label=f"{name} ({int(count.sum())} cells)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("forecast P(go)")
    ax.set_ylabel("observed share of GO")
    ax.set_title(title)
    ax.legend()
    save_figure(fig, path)
