"""Tests of the net route's drives on Bekker-Wong soils (reproduce/net_route_bekker.py)."""

from __future__ import annotations

import pytest

from terratrac.io.single_wheel import EXPERIMENTS_FILE, SHARED_DATA_ENV, default_single_wheel_dir
from terratrac.io.soils import SOIL_FILE
from terratrac.reproduce.net_route import net_scenario
from terratrac.reproduce.net_route_bekker import (
    LOAD_RANGE,
    PUBLISHED_CASE,
    bekker_drive,
    bekker_net_soils,
    bekker_scenario,
)
from terratrac.simulation.rig_calibration import RIG_CALIBRATIONS

SHARED = default_single_wheel_dir()
HAVE_DATA = (SHARED / EXPERIMENTS_FILE).is_file() and (SHARED / SOIL_FILE).is_file()
needs_data = pytest.mark.skipif(
    not HAVE_DATA,
    reason=f"the measured single-wheel data are not at {SHARED} (set {SHARED_DATA_ENV})",
)


@pytest.fixture(scope="module")
def soils():
    return bekker_net_soils()


@needs_data
def test_the_soils_are_every_calibrated_test_then_the_published_ding_soil(soils):
    labels = [s.label for s in soils]
    assert labels == [f"{c.case} calibrated" for c in RIG_CALIBRATIONS] + [
        f"{PUBLISHED_CASE} published"
    ]


@needs_data
def test_a_grousered_test_wheel_enters_with_its_effective_radius(soils):
    lugged = next(s for s in soils if s.label.startswith("ding2011_lug10"))
    smooth = next(s for s in soils if s.label.startswith("ding2011_smooth"))
    assert lugged.radius_m == pytest.approx(smooth.radius_m + 0.01)


@needs_data
def test_a_drive_is_the_net_routes_drive_level_on_the_soils_law(soils):
    soil = soils[0]
    sc = bekker_scenario(3, soil)
    base = net_scenario(3)
    assert all(s.slope_deg == 0.0 for s in sc.terrain.segments)
    assert sc.speed_profile == base.speed_profile
    assert sc.noise == base.noise
    law = sc.ground.traction
    assert law is not None
    assert law.soil == soil.soil
    lo, hi = LOAD_RANGE
    assert lo * soil.load_kn <= law.load_kn <= hi * soil.load_kn


@needs_data
@pytest.mark.slow
def test_the_net_routes_interval_covers_the_tables_peak_on_probed_drives(soils):
    # Ding 2011's lugged wheel, calibrated: a drawbar-pull peak at S 0.38 that the probe passes
    soil = next(s for s in soils if s.label == "ding2011_lug10_w80 calibrated")
    drives = [bekker_drive(seed, "probe", soil) for seed in (1, 2)]
    assert all(d.peak_observed for d in drives)
    assert all(d.covered for d in drives)
