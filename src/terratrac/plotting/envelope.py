"""The paper's Fig. 12: the allowable traction region of eq. 17 per terrain."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from terratrac.models.envelope import traction_envelope
from terratrac.plotting._figure import new_figure, save_figure
from terratrac.robot import Robot


def plot_envelopes(
    robot: Robot,
    mu_peaks: Mapping[str, tuple[float, float]],
    path: str | Path,
    *,
    labels: Mapping[str, str] | None = None,
) -> dict[str, float]:
    """Draw the paper's Fig. 12: allowable traction region (eq. 17) per terrain.

    The region of a 4WD robot in the plane of front-axle force F_T1 and rear-axle
    force F_T2 is the square ``|F_Ti| <= mu_p W_i`` with the static axle load
    ``W_i`` (``wheels / 2`` times the wheel load).

    Parameters
    ----------
    robot
        The robot.
    mu_peaks
        Terrain -> (estimated mu_p, true mu_p) [-], drawn in this order
        (colours C0, C1, ...).
    path
        Output figure.
    labels
        Terrain -> legend name (default: the terrain name).

    Returns
    -------
    dict of str to float
        Terrain -> largest axle force of the estimated region [kN].
    """
    import matplotlib.patches as mpatches

    axle = robot.wheels // 2
    load = robot.wheel_load_kn
    fig, ax = new_figure(figsize=(6.0, 6.0))
    limits: dict[str, float] = {}
    for i, (terrain, (est, true)) in enumerate(mu_peaks.items()):
        label = terrain if labels is None else labels[terrain]
        color = f"C{i}"
        env = traction_envelope(est, load, wheels=axle)
        lo, hi = float(env.min_traction_kn), float(env.max_traction_kn)
        limits[terrain] = hi
        ax.add_patch(
            mpatches.Rectangle(
                (lo, lo),
                hi - lo,
                hi - lo,
                facecolor=color,
                alpha=0.15,
                edgecolor=color,
                lw=2,
                label=f"{label}: |F_T| <= {hi:.2f} kN (est. mu_p {est:.3f})",
            )
        )
        tenv = traction_envelope(true, load, wheels=axle)
        tlo, thi = float(tenv.min_traction_kn), float(tenv.max_traction_kn)
        ax.add_patch(
            mpatches.Rectangle(
                (tlo, tlo), thi - tlo, thi - tlo, fill=False, edgecolor=color, ls="--", lw=1
            )
        )
    span = max(limits.values()) * 1.25
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.axvline(0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("front axle traction F_T1 [kN]")
    ax.set_ylabel("rear axle traction F_T2 [kN]")
    ax.set_title("allowable traction region, eq. 17 (dashed: true mu_p)")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
    return limits
