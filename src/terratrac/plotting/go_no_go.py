"""The go/no-go chart: steepest steady climb against RCI, from the traversability model."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from terratrac.models._array import FloatArray, as_float
from terratrac.plotting._figure import new_figure, save_figure
from terratrac.robot import Robot
from terratrac.traversability import UNIFORM_TERRAINS, terrain_rci_kpa, traverse


@dataclass(frozen=True, slots=True)
class GoNoGoMarks:
    """Numbers read off the go/no-go chart.

    Attributes
    ----------
    terrain_slope_deg
        Terrain preset -> steepest steady climb there [deg].
    rci_min_slope_deg, rci_max_slope_deg
        The boundary at the low and the high end of the RCI range [deg].
    """

    terrain_slope_deg: dict[str, float]
    rci_min_slope_deg: float
    rci_max_slope_deg: float


def go_no_go_boundary(
    robot: Robot,
    rci_kpa: ArrayLike,
    *,
    payload_kg: float = 0.0,
    speed_mps: float,
) -> FloatArray:
    """Steepest steady climb [deg] against RCI (:func:`~terratrac.traversability.traverse`).

    Both axles at their own peak traction of eq. 5 at their transferred loads
    (eq. 12-13), the drag of eq. 11 at ``speed_mps`` and the motor limit.

    Parameters
    ----------
    robot
        The robot.
    rci_kpa
        RCI grid [kPa].
    payload_kg
        Payload [kg].
    speed_mps
        Steady climbing speed [m/s].

    Returns
    -------
    numpy.ndarray
        ``max_slope_deg`` at each RCI [deg].
    """
    return np.asarray(
        [
            traverse(robot, float(r), 0.0, payload_kg, speed_mps=speed_mps).max_slope_deg
            for r in as_float(rci_kpa).ravel()
        ],
        dtype=np.float64,
    )


def plot_go_no_go(
    robot: Robot,
    path: str | Path,
    *,
    rci_range_kpa: tuple[float, float],
    speed_mps: float,
    terrains: Sequence[str] = UNIFORM_TERRAINS,
) -> GoNoGoMarks:
    """Draw the go/no-go chart: steepest climbable slope against RCI, go region shaded.

    Parameters
    ----------
    robot
        The robot (no payload).
    path
        Output figure.
    rci_range_kpa
        RCI range of the log x axis [kPa] (80 log-spaced points).
    speed_mps
        Steady climbing speed [m/s].
    terrains
        Terrain presets marked on the chart.

    Returns
    -------
    GoNoGoMarks
        The slopes at the marked terrains and at the range ends.
    """
    rci = np.geomspace(rci_range_kpa[0], rci_range_kpa[1], 80)
    limit = go_no_go_boundary(robot, rci, speed_mps=speed_mps)
    fig, ax = new_figure(figsize=(7.0, 4.6))
    top = max(float(np.max(limit)) * 1.15, 5.0)
    ax.fill_between(rci, 0.0, limit, color="C2", alpha=0.25, lw=0, label="go")
    ax.fill_between(rci, limit, top, color="C3", alpha=0.12, lw=0, label="no-go")
    ax.plot(rci, limit, "k", lw=2, label="steepest steady climb (traverse)")
    marks: dict[str, float] = {}
    for i, terrain in enumerate(terrains):
        r = terrain_rci_kpa(terrain)
        s = float(traverse(robot, r, 0.0, speed_mps=speed_mps).max_slope_deg)
        marks[terrain] = s
        ax.axvline(r, color=f"C{i}", lw=0.8, ls=":")
        ax.plot(r, s, "o", color=f"C{i}", ms=8, label=f"{terrain} (RCI {r:g} kPa): {s:.1f} deg")
    ax.set_xscale("log")
    ax.set_xlim(*rci_range_kpa)
    ax.set_ylim(0.0, top)
    ax.set_xlabel("rating cone index RCI [kPa] (log scale)")
    ax.set_ylabel("slope [deg]")
    ax.set_title(
        f"go/no-go of the default robot ({robot.mass_kg:g} kg, no payload, {speed_mps:g} m/s)"
    )
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    save_figure(fig, path)
    return GoNoGoMarks(marks, float(limit[0]), float(limit[-1]))
