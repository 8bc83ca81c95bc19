"""Tests of the maneuverability helpers of the report (figures, tables, go/no-go boundary)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import PNG_SIGNATURE
from terratrac.report import (
    CONTROLLER_COLUMNS,
    controller_table,
    go_no_go_boundary,
    plot_go_no_go,
    plot_maneuver,
)
from terratrac.robot import load_robot
from terratrac.simulation import SimulationResult, load_scenario
from terratrac.simulation.comparison import (
    CONTROLLERS,
    ClimbLimits,
    ControllerComparison,
    run,
    run_metrics,
)
from terratrac.traversability import traverse


@pytest.fixture(scope="module")
def launch_runs() -> dict[str, SimulationResult]:
    scenario = load_scenario("sandy_launch", duration_s=3.0)
    return {kind: run(scenario, kind) for kind in CONTROLLERS}


def test_plot_maneuver_writes_a_png(
    launch_runs: dict[str, SimulationResult], tmp_path: Path
) -> None:
    path = tmp_path / "maneuver.png"
    plot_maneuver(launch_runs, path, "sandy_launch")
    data = path.read_bytes()
    assert data.startswith(PNG_SIGNATURE)
    assert len(data) > 5000


def test_controller_table_columns_and_slopes(launch_runs: dict[str, SimulationResult]) -> None:
    metrics = tuple(run_metrics(r, k) for k, r in launch_runs.items())
    climb = ClimbLimits(200.0, 20.7, 17.7, 20.6, 0.05)
    cols = controller_table(ControllerComparison(metrics, climb))
    assert tuple(cols) == CONTROLLER_COLUMNS
    assert cols["controller"] == ["velocity", "traction"]
    assert cols["steepest_sandy_slope_deg"] == [17.7, 20.6]
    assert cols["physical_limit_deg"] == [20.7, 20.7]
    assert cols["time_to_target_s"] == [m.time_to_target_s for m in metrics]
    no_climb = controller_table(ControllerComparison(metrics, None))
    assert all(math.isnan(x) for x in no_climb["steepest_sandy_slope_deg"])


def test_go_no_go_boundary_is_traverse() -> None:
    robot = load_robot("default")
    rci = np.array([150.0, 200.0, 600.0, 2000.0, 2500.0])
    limit = go_no_go_boundary(robot, rci, speed_mps=1.0)
    expected = [traverse(robot, r, 0.0, speed_mps=1.0).max_slope_deg for r in rci]
    np.testing.assert_allclose(limit, expected, rtol=0, atol=0)
    assert np.all(np.diff(limit) > 0)  # firmer ground, steeper climb
    # just below the boundary is go, just above is no-go
    for r, s in zip(rci, limit, strict=True):
        assert traverse(robot, r, s - 0.01, speed_mps=1.0).go
        assert not traverse(robot, r, s + 0.01, speed_mps=1.0).go


def test_plot_go_no_go_marks_the_terrains(tmp_path: Path) -> None:
    robot = load_robot("default")
    path = tmp_path / "go.png"
    marks = plot_go_no_go(robot, path)
    assert path.read_bytes().startswith(PNG_SIGNATURE)
    for terrain in ("sandy", "firm", "grass"):
        assert marks[terrain] == traverse(robot, terrain, 0.0, speed_mps=1.0).max_slope_deg
    assert marks["rci_min_kpa"] < marks["sandy"] < marks["firm"] < marks["grass"]
    assert marks["grass"] < marks["rci_max_kpa"]
