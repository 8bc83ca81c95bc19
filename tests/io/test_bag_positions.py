"""Positions from bags: an odometry's pose placed on the map by its origin, a NavSatFix's fix."""

from __future__ import annotations

import math

import pytest

from io_bag_helpers import nav_sat_fix, odometry
from terratrac.errors import ConfigError, InputError
from terratrac.io.bag_positions import (
    FixCoordinate,
    OdometryPosition,
    OdomOrigin,
    place_odometry,
)
from terratrac.io.bag_topics import NAV_SAT_FIX, ODOMETRY, TWIST_STAMPED, TopicSpec

E0, N0 = 500_000.0, 4_100_000.0


def test_an_origin_rotates_by_its_heading_then_offsets() -> None:
    # heading 30 deg counter-clockwise from east; (x, y) = (10, 2) in the odometry frame:
    # E = E0 + 10 cos 30 - 2 sin 30 = E0 + 8.660254 - 1
    # N = N0 + 10 sin 30 + 2 cos 30 = N0 + 5 + 1.732051
    east, north = OdomOrigin(E0, N0, 30.0).place(10.0, 2.0)
    assert east == pytest.approx(E0 + 7.660254037844386, abs=1e-9)
    assert north == pytest.approx(N0 + 6.732050807568877, abs=1e-9)


def test_a_heading_of_90_points_the_x_axis_north() -> None:
    # x axis north, so y (left of it) west: 3 m ahead and 4 m left is 3 m north, 4 m west
    east, north = OdomOrigin(E0, N0, 90.0).place(3.0, 4.0)
    assert east == pytest.approx(E0 - 4.0, abs=1e-9)
    assert north == pytest.approx(N0 + 3.0, abs=1e-9)


def test_without_an_origin_the_pose_is_the_frames_own_coordinates() -> None:
    msg = odometry(0, 1.0, x=12.5, y=-3.25)
    assert (OdometryPosition("x_m", None)(msg), OdometryPosition("y_m", None)(msg)) == (12.5, -3.25)


def test_an_odometry_position_is_its_pose_placed_by_the_origin() -> None:
    origin = OdomOrigin(E0, N0, 90.0)
    msg = odometry(0, 1.0, x=3.0, y=4.0)
    got = (OdometryPosition("x_m", origin)(msg), OdometryPosition("y_m", origin)(msg))
    assert got == origin.place(3.0, 4.0)


def test_an_origin_reads_its_own_text_back() -> None:
    origin = OdomOrigin(E0 + 0.1, -N0 / 3, -12.345)
    assert OdomOrigin.parse(str(origin)) == origin


@pytest.mark.parametrize("text", ["500000,4100000", "1,2,3,4", "1,north,90", "1,2,nan", "", "1,2,"])
def test_a_malformed_origin_is_refused_naming_the_form(text: str) -> None:
    with pytest.raises(ConfigError, match="expects E,N,HEADING_DEG") as err:
        OdomOrigin.parse(text)
    assert err.value.key == "odom_origin"


def test_a_fix_gives_its_latitude_and_longitude() -> None:
    msg = nav_sat_fix(0, 36.125, -97.25)
    assert (FixCoordinate("lat_deg")(msg), FixCoordinate("lon_deg")(msg)) == (36.125, -97.25)


def test_a_message_without_a_fix_is_nan_and_counted() -> None:
    latitude = FixCoordinate("lat_deg")
    values = [latitude(nav_sat_fix(0, 36.0, -97.0, status)) for status in (0, -1, 2, -1)]
    assert values[0] == values[2] == 36.0
    assert math.isnan(values[1])
    assert math.isnan(values[3])
    assert (latitude.messages, latitude.no_fix) == (4, 2)


_ODOM = {"body_speed": TopicSpec("/odom"), "sinkage": TopicSpec("/sinkage")}


def test_an_origin_places_the_body_speed_odometry() -> None:
    specs = place_odometry(_ODOM, {"/odom": ODOMETRY}, OdomOrigin(), "bag")
    assert specs["position"] == TopicSpec("/odom")


def test_without_an_origin_the_body_speed_gives_no_position() -> None:
    assert "position" not in place_odometry(_ODOM, {"/odom": ODOMETRY}, None, "bag")


def test_a_position_key_is_kept_over_the_body_speed() -> None:
    specs = {**_ODOM, "position": TopicSpec("/odometry/filtered")}
    types = {"/odom": ODOMETRY, "/odometry/filtered": ODOMETRY}
    assert place_odometry(specs, types, OdomOrigin(), "bag") == specs


def test_an_origin_with_a_twist_body_speed_and_no_position_is_refused() -> None:
    with pytest.raises(InputError, match=f"body_speed '/odom' is {TWIST_STAMPED}"):
        place_odometry(_ODOM, {"/odom": TWIST_STAMPED}, OdomOrigin(), "bag")


def test_an_origin_without_any_odometry_is_refused() -> None:
    specs = {"sinkage": TopicSpec("/sinkage"), "gps": TopicSpec("/fix")}
    with pytest.raises(InputError, match="no body_speed"):
        place_odometry(specs, {"/fix": NAV_SAT_FIX}, OdomOrigin(), "bag")


def test_before_the_types_are_known_only_the_map_is_checked() -> None:
    assert place_odometry(_ODOM, None, OdomOrigin(), "--map") == _ODOM
    with pytest.raises(InputError, match="no body_speed"):
        place_odometry({"sinkage": TopicSpec("/s")}, None, OdomOrigin(), "--map")
