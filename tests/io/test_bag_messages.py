"""Opening a ROS 2 bag and reading its messages: stamps, joints, supported types, bad bags."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from io_bag_helpers import (
    DRIVE_MAP,
    BagMessage,
    drive_messages,
    float64,
    header,
    imu,
    joint_state_efforts,
    nav_sat_fix,
    odometry,
    write_bag,
)
from terratrac.errors import InputError
from terratrac.io import open_log, read_log
from terratrac.io.bag_messages import (
    JointValue,
    imu_pitch_deg,
    message_stamp_ns,
    pitch_up_deg,
    value_extractor,
)
from terratrac.io.bag_positions import OdomOrigin
from terratrac.io.bag_topics import IMU, NAV_SAT_FIX, ODOMETRY, RANGE, Channel, TopicSpec

T0 = 1_700_000_000_000_000_000
MS = 1_000_000


def test_message_without_header_uses_receive_time(tmp_path: Path) -> None:
    messages: list[BagMessage] = [
        ("/sink", "std_msgs/msg/Float64", T0 + k * 10 * MS, float64(k)) for k in (0, 1, 2)
    ] + [("/slip", "std_msgs/msg/Float64", T0 + k * 10 * MS, float64(0.2)) for k in (0, 1, 2)]
    log = read_log(
        write_bag(tmp_path / "bag", messages), topics={"sinkage": "/sink", "slip": "/slip"}
    )
    np.testing.assert_allclose(log["time_s"], [0.0, 0.01, 0.02], atol=1e-12)


def test_missing_joint_lists_the_joints(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages())
    with pytest.raises(
        InputError, match=r"no joint 'rear_right_wheel'.*front_wheel, rear_left_wheel"
    ):
        open_log(bag, topics={**DRIVE_MAP, "wheel_speed": "/joint_states:rear_right_wheel"})


def test_ambiguous_joint_asks_for_a_name(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages())
    with pytest.raises(InputError, match="name one as '/joint_states:<joint>'"):
        open_log(bag, topics={**DRIVE_MAP, "wheel_speed": "/joint_states"})


def test_unsupported_message_type_names_the_supported_ones(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages())
    with pytest.raises(
        InputError, match=r"sensor_msgs/msg/JointState, not supported for body_speed"
    ):
        open_log(bag, topics={**DRIVE_MAP, "body_speed": "/joint_states"})
    with pytest.raises(
        InputError, match=r"supported: nav_msgs/msg/Odometry, geometry_msgs/msg/TwistStamped"
    ):
        open_log(bag, topics={**DRIVE_MAP, "body_speed": "/wheel_load"})


def test_bag_that_does_not_exist(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"nope\.mcap: bag not found"):
        open_log(tmp_path / "nope.mcap")


def test_directory_that_is_not_a_bag(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not a ROS 2 bag"):
        open_log(tmp_path)


def test_corrupt_db3_file(tmp_path: Path) -> None:
    path = tmp_path / "run.db3"
    path.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(InputError, match=r"run\.db3: cannot read ROS 2 bag"):
        open_log(path)


def test_the_header_stamp_is_the_stamp_unless_it_is_zero() -> None:
    stamped = SimpleNamespace(header=header(T0 + 7))
    assert message_stamp_ns(stamped, receive_ns=T0 + 99) == T0 + 7
    assert message_stamp_ns(SimpleNamespace(header=header(0)), receive_ns=T0 + 99) == T0 + 99
    assert message_stamp_ns(float64(1.0), receive_ns=T0 + 99) == T0 + 99  # no header


def test_joint_value_is_nan_where_the_effort_array_is_shorter() -> None:
    effort = JointValue(TopicSpec("/js", "b"), effort=True, source="bag")
    assert np.isnan(effort(joint_state_efforts(T0, ["a", "b"], [1.0, 2.0], [5.0])))
    assert not effort.seen
    assert effort(joint_state_efforts(T0, ["b", "a"], [2.0, 1.0], [6.0, 5.0])) == 6.0
    assert effort.seen


def test_value_extractor_refuses_a_type_the_key_does_not_take() -> None:
    channel = Channel("load", "wheel_load_kn", TopicSpec("/laser"))
    with pytest.raises(InputError, match=r"bag: topic '/laser' has type sensor_msgs/msg/Range"):
        value_extractor(channel, RANGE, "bag")


def _nose_up(pitch_deg: float, yaw_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """REP-103 quaternion (x, y, z, w) of the nose ``pitch_deg`` above the horizontal.

    Built with scipy's roll-pitch-yaw (ZYX) convention, in which a positive pitch about
    y tilts the x axis down: the nose-up attitude is a negative ROS pitch.
    """
    from scipy.spatial.transform import Rotation

    rotation = Rotation.from_euler("ZYX", [yaw_deg, -pitch_deg, roll_deg], degrees=True)
    forward = rotation.apply([1.0, 0.0, 0.0])
    assert forward[2] == pytest.approx(np.sin(np.radians(pitch_deg)))  # the nose is up
    return np.asarray(rotation.as_quat())


@pytest.mark.parametrize(("yaw_deg", "roll_deg"), [(0.0, 0.0), (90.0, 0.0), (-135.0, 20.0)])
def test_pitch_of_a_nose_up_quaternion_is_positive(yaw_deg: float, roll_deg: float) -> None:
    x, y, z, w = _nose_up(10.0, yaw_deg, roll_deg)
    assert pitch_up_deg(x, y, z, w) == pytest.approx(10.0, abs=1e-9)


def test_pitch_of_a_positive_rotation_about_y_is_nose_down() -> None:
    half = np.radians(15.0) / 2
    assert pitch_up_deg(0.0, np.sin(half), 0.0, np.cos(half)) == pytest.approx(-15.0)


def test_pitch_does_not_depend_on_the_quaternion_norm() -> None:
    x, y, z, w = 3.0 * _nose_up(7.0)
    assert pitch_up_deg(x, y, z, w) == pytest.approx(7.0)


def test_imu_without_orientation_or_with_a_zero_quaternion_has_no_pitch() -> None:
    unknown = imu(T0, 0.0, (0.0, 0.0, 0.0, 1.0), orientation_covariance0=-1.0)
    assert np.isnan(imu_pitch_deg(unknown))
    assert np.isnan(imu_pitch_deg(imu(T0, 0.0, (0.0, 0.0, 0.0, 0.0))))


def test_imu_extractors_read_the_specific_force_and_the_pitch() -> None:
    force = 9.81 * np.sin(np.radians(12.0))  # at rest on a 12 deg slope, nose up
    msg = imu(T0, force, tuple(_nose_up(12.0)))
    spec = TopicSpec("/imu")
    accel = value_extractor(Channel("imu", "imu_accel_x_mps2", spec), IMU, "bag")
    pitch = value_extractor(Channel("imu", "pitch_deg", spec), IMU, "bag")
    assert accel(msg) == force
    assert pitch(msg) == pytest.approx(12.0)


def test_a_gps_key_refuses_an_odometry_naming_navsatfix() -> None:
    channel = Channel("gps", "lat_deg", TopicSpec("/odom"))
    with pytest.raises(InputError, match=r"not supported for gps \(supported: sensor_msgs/msg/Nav"):
        value_extractor(channel, ODOMETRY, "bag")


def test_position_and_gps_extractors_read_the_pose_and_the_fix() -> None:
    origin = OdomOrigin(100.0, 200.0, 0.0)
    x = value_extractor(Channel("position", "x_m", TopicSpec("/odom")), ODOMETRY, "bag", origin)
    lon = value_extractor(Channel("gps", "lon_deg", TopicSpec("/fix")), NAV_SAT_FIX, "bag")
    assert x(odometry(0, 1.0, x=2.5)) == 102.5
    assert lon(nav_sat_fix(0, 36.0, -97.5)) == -97.5
