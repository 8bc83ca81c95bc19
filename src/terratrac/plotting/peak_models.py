"""The paper's Fig. 4: exact peak of eq. 5 against Bn, the paper's eq. 6-7 and a refit."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from terratrac.models.brixius import (
    PAPER_MU_A,
    PAPER_MU_B,
    PAPER_SLIP_A,
    PAPER_SLIP_B,
    PeakModelFit,
    fit_peak_models,
    saturating_model,
    traction_peak,
)
from terratrac.plotting._figure import new_figure, save_figure


def plot_peak_models(path: str | Path, bn_min: float = 10.0, bn_max: float = 100.0) -> PeakModelFit:
    """Draw the paper's Fig. 4: exact mu_p and S_p against Bn, eq. 6-7 and the refit.

    Parameters
    ----------
    path
        Output figure.
    bn_min, bn_max
        Bn range of the refit (:func:`~terratrac.models.brixius.fit_peak_models`) [-].

    Returns
    -------
    PeakModelFit
        The refit.
    """
    fit = fit_peak_models(bn_min, bn_max)
    bn = np.linspace(5.0, 110.0, 400)
    peak = traction_peak(bn)
    fig, axes = new_figure(1, 2, figsize=(10.0, 4.2))
    curves = (
        (peak.mu_peak, (PAPER_MU_A, PAPER_MU_B), (fit.mu_a, fit.mu_b), "mu_p [-]", "6"),
        (peak.slip_peak, (PAPER_SLIP_A, PAPER_SLIP_B), (fit.slip_a, fit.slip_b), "S_p [-]", "7"),
    )
    for ax, (exact, paper, refit, label, eq) in zip(axes, curves, strict=True):
        ax.plot(bn, exact, "k", lw=2, label="exact peak of eq. 5")
        ax.plot(
            bn,
            saturating_model(bn, *paper),
            "C3--",
            label=f"paper eq. {eq}: {paper[0]:.4g} Bn/({paper[1]:.4g}+Bn)",
        )
        ax.plot(
            bn,
            saturating_model(bn, *refit),
            "C0:",
            lw=2,
            label=f"refit [{bn_min:g}, {bn_max:g}]: {refit[0]:.4g} Bn/({refit[1]:.4g}+Bn)",
        )
        ax.axvspan(bn_min, bn_max, color="0.9", zorder=0)
        ax.set_xlabel("mobility number Bn [-]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axes[0].set_title("peak friction coefficient")
    axes[1].set_title("optimal slip")
    fig.tight_layout()
    save_figure(fig, path)
    return fit
