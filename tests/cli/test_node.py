"""``terratrac node``'s flags and ROS parameters, checked before ROS starts (no graph here;
the node in a graph: ``tests/ros/test_node.py``): the odometry origin's and the costmap's."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import assert_bad_input, run_cli, snapshot
from raster_helpers import UTM, write_tif
from terratrac.cli import build_parser
from terratrac.cli.node import apply_parameters, parameters_of
from terratrac.io.bag_positions import OdomOrigin

MAP = ("--map", "sinkage=/sinkage", "--map", "slip=/slip")


@pytest.mark.parametrize(
    ("origin", "mentions"),
    [
        ("1,2,3", ["odometry origin", "no body_speed", "position=TOPIC"]),  # nothing to place
        ("1,2", ["--odom-origin", "E,N,HEADING_DEG"]),  # malformed
    ],
    ids=["without_odometry", "malformed"],
)
def test_a_bad_odom_origin_is_refused_before_ros_starts(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, origin: str, mentions: list[str]
) -> None:
    before = snapshot(tmp_path)
    result = run_cli(capsys, "node", *MAP, "--odom-origin", origin)
    assert_bad_input(result, mentions=mentions, directory=tmp_path, before=before)


def test_the_odom_origin_is_a_ros_parameter_read_back_exactly() -> None:
    args = argparse.Namespace(map=["body_speed=/odom", "sinkage=/s"], odom_origin=None)
    apply_parameters(args, {"odom_origin": "500000.5,4100000,90"})
    assert args.odom_origin == OdomOrigin(500_000.5, 4_100_000.0, 90.0)
    declared = parameters_of(args, {"body_speed": "/odom"})
    assert OdomOrigin.parse(str(declared["odom_origin"])) == args.odom_origin


def test_a_bad_odom_origin_parameter_names_it() -> None:
    from terratrac.errors import ConfigError

    args = argparse.Namespace(map=[], odom_origin=None)
    with pytest.raises(ConfigError, match="E,N,HEADING_DEG") as err:
        apply_parameters(args, {"odom_origin": "north"})
    assert err.value.key == "odom_origin"


PRIOR = ("--prior-rci-kpa", "300", "--prior-rci-sd-kpa", "150")


def test_a_dem_without_the_prior_is_refused_naming_the_flags(tmp_path, capsys):
    dem = write_tif(tmp_path / "dem.tif", np.full((5, 5), 1.0), crs="EPSG:32633", transform=UTM)
    before = snapshot(tmp_path)
    result = run_cli(capsys, "node", *MAP, "--dem", dem, "--pose-topic", "/pose")
    assert_bad_input(
        result,
        mentions=["--dem", "--prior-rci-kpa", "--prior-rci-sd-kpa"],
        directory=tmp_path,
        before=before,
    )


def test_a_dem_without_the_pose_topic_is_refused(tmp_path, capsys):
    dem = write_tif(tmp_path / "dem.tif", np.full((5, 5), 1.0), crs="EPSG:32633", transform=UTM)
    before = snapshot(tmp_path)
    result = run_cli(capsys, "node", *MAP, "--dem", dem, *PRIOR)
    assert_bad_input(result, mentions=["--pose-topic"], directory=tmp_path, before=before)


def test_a_geographic_dem_is_refused_before_ros_starts(tmp_path, capsys):
    dem = write_tif(tmp_path / "geo.tif", np.full((5, 5), 1.0))
    before = snapshot(tmp_path)
    result = run_cli(capsys, "node", *MAP, "--dem", dem, *PRIOR, "--pose-topic", "/pose")
    assert_bad_input(result, mentions=["geo.tif", "geographic"], directory=tmp_path, before=before)


def test_a_non_positive_probe_distance_is_refused_before_ros_starts(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    before = snapshot(tmp_path)
    result = run_cli(capsys, "node", *MAP, "--probe-after-m", "0")
    assert_bad_input(result, mentions=["--probe-after-m"], directory=tmp_path, before=before)


def test_the_probe_distance_is_a_ros_parameter_the_settings_take() -> None:
    from terratrac.cli.node import node_settings

    args = build_parser().parse_args(["node", *MAP])
    apply_parameters(args, {"probe_after_m": 20})
    assert node_settings(args).probe_after_m == 20.0
    assert parameters_of(args, {})["probe_after_m"] == 20.0


def test_the_costmaps_soil_map_takes_the_nodes_estimator_error_and_lag(tmp_path: Path) -> None:
    from terratrac.cli.node import node_settings

    dem = write_tif(tmp_path / "dem.tif", np.full((5, 5), 1.0), crs="EPSG:32633", transform=UTM)
    flags = ["--dem", str(dem), *PRIOR, "--pose-topic", "/pose"]
    tuned = ["--slow-forgetting", "0.98", "--model-discrepancy", "0.08"]
    costmap = node_settings(build_parser().parse_args(["node", *MAP, *flags, *tuned])).costmap
    assert costmap is not None
    assert costmap.model_discrepancy == 0.08
    # the slow filter's mean age lambda / (1 - lambda) rows
    assert costmap.lag_rows == pytest.approx(0.98 / 0.02, rel=1e-12)
