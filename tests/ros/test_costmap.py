"""Tests of the live costmap and soil map: costs, the window, the soil of soil-map, a real graph."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import rasterio

from cli_helpers import write_table
from raster_helpers import drive_estimates, write_tif
from ros_helpers import STARTUP_TIMEOUT_S
from terratrac.errors import InputError
from terratrac.io.raster import raster_grid
from terratrac.mobility.cells import MobilityModel
from terratrac.mobility.soil_field import SoilPrior, measurements
from terratrac.robot import load_robot
from terratrac.ros.costmap import (
    COST_UNKNOWN,
    CostmapSettings,
    LiveCostmap,
    costs_of,
    soil_lattice_for,
    window_at,
)
from terratrac.soil_map import SoilMapRequest, soil_map

PRIOR = SoilPrior(300.0, 150.0)
UTM_DEM = (5.0, 0.0, 500_000.0, 0.0, -5.0, 4_000_200.0)  # 40 x 40 cells of 5 m
LEFT, TOP = 500_000.0, 4_000_200.0
BOTTOM = TOP - 200.0


def _dem(tmp_path: Path, elevation: np.ndarray | None = None, **kw) -> Path:
    z = np.full((40, 40), 100.0) if elevation is None else elevation
    return write_tif(tmp_path / "dem.tif", z, crs="EPSG:32633", transform=UTM_DEM, **kw)


def _costmap(dem: Path, **kw) -> LiveCostmap:
    kw.setdefault("cells", 10)
    settings = CostmapSettings(dem=dem, prior=PRIOR, pose_topic="/pose", **kw)
    return LiveCostmap(settings, load_robot("default"))


def _drive(n: int = 600) -> dict[str, np.ndarray]:
    drive = drive_estimates(n)
    drive["valid"] = np.arange(n) % 7 != 0  # some invalid rows, some flagged
    drive["model_mismatch"] = np.arange(n) % 11 == 0
    return drive


def test_cost_is_100_times_the_probability_of_no_go_rounded():
    p_go = np.array([1.0, 0.75, 0.255, 0.0])
    assert costs_of(p_go).tolist() == [0, 25, 74, 100]


def test_an_unknown_probability_costs_minus_one():
    assert costs_of(np.array([np.nan, 0.5])).tolist() == [COST_UNKNOWN, 50]


def test_a_window_at_the_dem_corner_has_the_robot_cell_in_its_middle(tmp_path):
    grid = raster_grid(_dem(tmp_path), what="DEM")
    window = window_at(grid, LEFT + 2.0, BOTTOM + 3.0, 10, 5.0)
    assert (window.origin_x, window.origin_y) == (LEFT - 25.0, BOTTOM - 25.0)
    assert window.dem_cols.tolist() == [-1] * 5 + [0, 1, 2, 3, 4]
    # row 0 is the south: the DEM's last rows, northwards
    assert window.dem_rows.tolist() == [-1] * 5 + [39, 38, 37, 36, 35]


def test_a_window_on_a_coarser_lattice_takes_the_dem_cell_of_each_centre(tmp_path):
    grid = raster_grid(_dem(tmp_path), what="DEM")
    window = window_at(grid, LEFT + 100.0, TOP - 100.0, 4, 10.0)
    assert window.origin_x == LEFT + 80.0
    assert window.dem_cols.tolist() == [17, 19, 21, 23]


def test_costmap_of_a_flat_dem_is_the_priors_probability_and_minus_one_off_it(tmp_path):
    costmap = _costmap(_dem(tmp_path))
    window = costmap.window_at(LEFT + 2.0, BOTTOM + 3.0)
    maps = costmap.compute(window)
    model = MobilityModel(load_robot("default"), 0.0, costmap.settings.speed_mps)
    expected = model.probability_go(0.0, PRIOR.rci_kpa, PRIOR.rci_sd_kpa, both_ways=True)
    assert 0 < int(costs_of(np.array([expected]))[0]) < 100  # a field that tells costs apart
    inside = window.inside
    assert (maps.cost[inside] == costs_of(np.array([expected]))[0]).all()
    assert (maps.cost[~inside] == COST_UNKNOWN).all()
    assert np.isnan(maps.rci_kpa[~inside]).all()


def test_a_steeper_cell_costs_more(tmp_path):
    z = np.full((40, 40), 100.0)
    z[:, 20:] += 1.5 * 5.0 * np.arange(20)  # a 56 deg ramp east of column 20
    costmap = _costmap(_dem(tmp_path, z))
    window = costmap.window_at(LEFT + 100.0, TOP - 100.0)
    maps = costmap.compute(window)
    assert maps.cost[5, 0] < maps.cost[5, 9]


def test_a_nodata_cell_of_the_dem_costs_minus_one(tmp_path):
    z = np.full((40, 40), 100.0)
    z[39, 0] = -9999.0
    costmap = _costmap(_dem(tmp_path, z, nodata=-9999.0))
    window = costmap.window_at(LEFT + 2.0, BOTTOM + 3.0)
    maps = costmap.compute(window)
    assert maps.cost[5, 5] == COST_UNKNOWN
    assert maps.cost[6, 6] != COST_UNKNOWN


def test_a_geographic_dem_is_refused(tmp_path):
    dem = write_tif(tmp_path / "geo.tif", np.full((10, 10), 1.0))
    with pytest.raises(InputError, match="geographic"):
        _costmap(dem)


def test_the_live_soil_map_equals_soil_map_on_the_same_rows(tmp_path):
    dem = _dem(tmp_path)
    drive = _drive()
    write_table(tmp_path / "est.csv", drive)
    request = SoilMapRequest(
        estimates=(tmp_path / "est.csv",), dem=dem, out_dir=tmp_path / "soil", prior=PRIOR
    )
    offline = soil_map(request)
    costmap = _costmap(dem, cells=40, soil_lattice=1)
    for i in range(drive["x_m"].size):
        row = {k: v[i] for k, v in drive.items()}
        costmap.soil.add(float(drive["x_m"][i]), float(drive["y_m"][i]), row)
    maps = costmap.compute(costmap.window_at(LEFT + 100.0, TOP - 100.0))
    assert costmap.soil.learned is not None
    # the same optimum; the node's one BLAS thread rounds otherwise than soil-map's several
    assert costmap.soil.learned.fit.range_m == pytest.approx(offline.range_m, rel=1e-6)
    with rasterio.open(tmp_path / "soil" / "rci_kpa.tif") as src:
        mean = src.read(1)
    with rasterio.open(tmp_path / "soil" / "rci_sd_kpa.tif") as src:
        sd = src.read(1)
    # the window covers the DEM; its row 0 is the DEM's last; float32 in the message
    np.testing.assert_allclose(maps.rci_kpa, mean[::-1], rtol=1e-6)
    np.testing.assert_allclose(maps.rci_sd_kpa, sd[::-1], rtol=1e-6)
    assert np.ptp(mean) > 10.0  # the drive moved the map off the prior


def test_the_live_soil_takes_the_shared_error_and_the_lag_it_is_given(tmp_path):
    drive = _drive()
    costmap = _costmap(_dem(tmp_path), model_discrepancy=0.03, lag_rows=5.0)
    for i in range(drive["x_m"].size):
        costmap.soil.add(
            float(drive["x_m"][i]), float(drive["y_m"][i]), {k: v[i] for k, v in drive.items()}
        )
    points = costmap.soil.measurements()
    np.testing.assert_array_equal(points.shared_sd, 0.03)
    lagged = measurements(
        *(drive[k] for k in ("x_m", "y_m", "rci_kpa", "rci_kpa_lo", "rci_kpa_hi")),
        drive["valid"],
        drive["model_mismatch"],
        shared_sd=0.03,
        lag_rows=5.0,
    )
    np.testing.assert_allclose(points.x_m, lagged.x_m, rtol=1e-12)


def test_maps_moved_one_cell_keep_the_overlap_and_are_unknown_where_new(tmp_path):
    costmap = _costmap(_dem(tmp_path))
    first = costmap.window_at(LEFT + 100.0, TOP - 100.0)
    maps = costmap.compute(first)
    moved = maps.moved_to(costmap.window_at(LEFT + 105.0, TOP - 100.0))
    assert (moved.cost[:, :-1] == maps.cost[:, 1:]).all()
    assert (moved.cost[:, -1] == COST_UNKNOWN).all()


_GRAPH_CLIENT = textwrap.dedent(
    """
    import json, sys, time
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import OccupancyGrid
    from std_msgs.msg import Float32MultiArray, Float64
    rclpy.init()
    node = rclpy.create_node("costmap_client")
    pose_pub = node.create_publisher(PoseStamped, "/pose", 10)
    node.create_publisher(Float64, "/sinkage_in", 10)
    node.create_publisher(Float64, "/slip_in", 10)
    got = {}
    def keep(name):
        return lambda msg: got.setdefault(name, msg)
    node.create_subscription(OccupancyGrid, "/terratrac/costmap", keep("costmap"), 10)
    node.create_subscription(Float32MultiArray, "/terratrac/soil_map", keep("soil"), 10)
    pose = PoseStamped()
    pose.header.frame_id = "map"
    pose.pose.position.x, pose.pose.position.y = float(sys.argv[2]), float(sys.argv[3])
    deadline = time.monotonic() + 90.0
    while len(got) < 2 and time.monotonic() < deadline:
        pose_pub.publish(pose)
        rclpy.spin_once(node, timeout_sec=0.1)
    grid, soil = got["costmap"], got["soil"]
    out = {
        "frame": grid.header.frame_id,
        "width": grid.info.width,
        "height": grid.info.height,
        "resolution": grid.info.resolution,
        "origin": [grid.info.origin.position.x, grid.info.origin.position.y],
        "data": list(grid.data),
        "dims": [[d.label, d.size, d.stride] for d in soil.layout.dim],
        "soil": [float(v) for v in soil.data],
    }
    open(sys.argv[1], "w").write(json.dumps(out))
    """
)


def test_the_costmap_reaches_a_subscriber_in_a_graph(tmp_path, ros_env):
    dem = _dem(tmp_path)
    node = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "terratrac",
            "node",
            "--map",
            "sinkage=/sinkage_in",
            "--map",
            "slip=/slip_in",
            "--dem",
            str(dem),
            "--prior-rci-kpa",
            "300",
            "--prior-rci-sd-kpa",
            "150",
            "--pose-topic",
            "/pose",
            "--costmap-cells",
            "10",
            "--costmap-rate-hz",
            "5",
        ],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    out = tmp_path / "got.json"
    try:
        subprocess.run(
            [sys.executable, "-c", _GRAPH_CLIENT, str(out), str(LEFT + 2.0), str(BOTTOM + 3.0)],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=90 + STARTUP_TIMEOUT_S,
            check=True,
        )
    finally:
        node.send_signal(signal.SIGINT)
        node.communicate(timeout=30)
    got = json.loads(out.read_text())
    expected = _costmap(dem).compute(_costmap(dem).window_at(LEFT + 2.0, BOTTOM + 3.0))
    assert got["frame"] == "map"
    assert (got["width"], got["height"], got["resolution"]) == (10, 10, 5.0)
    assert got["origin"] == [LEFT - 25.0, BOTTOM - 25.0]
    assert got["data"] == expected.cost.ravel().tolist()
    assert got["dims"] == [
        ["layer:rci_kpa,rci_sd_kpa", 2, 200],
        ["row", 10, 100],
        ["column", 10, 10],
    ]
    soil = np.array(got["soil"]).reshape(2, 10, 10)
    np.testing.assert_array_equal(soil[0], expected.rci_kpa)


def _learned_costmap(tmp_path: Path, **kw) -> LiveCostmap:
    costmap = _costmap(_dem(tmp_path), cells=40, **kw)
    drive = _drive()
    for i in range(drive["x_m"].size):
        row = {k: v[i] for k, v in drive.items()}
        costmap.soil.add(float(drive["x_m"][i]), float(drive["y_m"][i]), row)
    return costmap


def test_a_soil_lattice_krige_its_nodes_as_every_cell(tmp_path):
    exact = _learned_costmap(tmp_path, soil_lattice=1)
    window = exact.window_at(LEFT + 100.0, TOP - 100.0)
    coarse = _learned_costmap(tmp_path, soil_lattice=4).compute(window)
    every = exact.compute(window)
    nodes = np.r_[0:40:4, 39]
    sub = np.ix_(nodes, nodes)
    np.testing.assert_allclose(coarse.rci_kpa[sub], every.rci_kpa[sub], rtol=1e-6)


def test_a_soil_lattice_of_4_cells_moves_no_cost_by_more_than_1(tmp_path):
    exact = _learned_costmap(tmp_path, soil_lattice=1)
    window = exact.window_at(LEFT + 100.0, TOP - 100.0)
    coarse = _learned_costmap(tmp_path, soil_lattice=4).compute(window)
    every = exact.compute(window)
    diff = np.abs(coarse.cost.astype(int) - every.cost.astype(int))
    assert diff.max() <= 1


def _row_at(rci: float) -> dict[str, float | bool]:
    return {
        "rci_kpa": rci,
        "rci_kpa_lo": 0.8 * rci,
        "rci_kpa_hi": rci / 0.8,
        "valid": True,
        "model_mismatch": False,
    }


def test_a_row_within_the_last_step_of_path_leaves_the_maps_as_they_were(tmp_path):
    costmap = _costmap(_dem(tmp_path))
    window = costmap.window_at(LEFT + 100.0, TOP - 100.0)
    costmap.soil.add(LEFT + 100.0, TOP - 100.0, _row_at(100.0))
    first = costmap.compute(window)
    costmap.soil.add(LEFT + 100.3, TOP - 100.0, _row_at(900.0))  # the same 1 m step
    assert costmap.compute(window) is first


def test_a_new_thinned_point_krige_the_window_again(tmp_path):
    costmap = _costmap(_dem(tmp_path))
    window = costmap.window_at(LEFT + 100.0, TOP - 100.0)
    costmap.soil.add(LEFT + 100.0, TOP - 100.0, _row_at(100.0))
    first = costmap.compute(window)
    costmap.soil.add(LEFT + 102.0, TOP - 100.0, _row_at(900.0))  # two steps on
    second = costmap.compute(window)
    assert second.rci_kpa[5, 5] != first.rci_kpa[5, 5]


def test_the_default_lattice_keeps_its_nodes_within_0_4_lengths():
    assert soil_lattice_for(20.0, 1.0) == 8  # 8 m <= 0.4 x 20 m < 9 m
    assert soil_lattice_for(20.0, 5.0) == 1  # a coarse DEM: every cell


def test_without_a_lattice_the_fields_length_sets_it(tmp_path):
    auto = _learned_costmap(tmp_path)
    window = auto.window_at(LEFT + 100.0, TOP - 100.0)
    maps = auto.compute(window)
    assert auto.soil.learned is not None
    k = soil_lattice_for(auto.soil.learned.field.shortest_m, 5.0)
    assert k > 1  # the test drive's shortest mixed length spans several cells
    given = _learned_costmap(tmp_path, soil_lattice=k).compute(window)
    np.testing.assert_array_equal(maps.rci_kpa, given.rci_kpa)


def test_between_fits_the_live_soil_keeps_the_fitted_lengths_and_weights(tmp_path):
    costmap = _learned_costmap(tmp_path)
    first = costmap.soil.learn(rows=500)
    fitted = costmap.soil.learned
    assert fitted is not None
    assert fitted.fit.source == "fitted"
    assert len(first.mixture) == 3
    second = costmap.soil.learn(rows=600)  # fewer than twice the thinned points: no new fit
    assert costmap.soil.learned is not None
    assert costmap.soil.learned.fit is fitted.fit
    assert second.mixture == first.mixture
