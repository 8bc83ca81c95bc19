"""Tests of ``terratrac node``'s flags that are checked before ROS starts (the costmap's)."""

from __future__ import annotations

import numpy as np

from cli_helpers import assert_bad_input, run_cli, snapshot
from raster_helpers import UTM, write_tif

MAP = ("--map", "sinkage=/sinkage_in", "--map", "slip=/slip_in")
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
