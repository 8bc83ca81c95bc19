"""Tests of the log contract (:mod:`terratrac.estimation.layout`): the layout of a log's columns
and the sensor mounting.

The contract as the readers apply it to a file (one-line errors naming the file) is tested
with the readers (``tests/io/test_reader.py``).
"""

from __future__ import annotations

import json

import pytest

from terratrac.errors import ConfigError, InputError
from terratrac.estimation.layout import (
    KNOWN_COLUMNS,
    POSITION_COLUMNS,
    LogLayout,
    Mounting,
    log_layout,
)
from terratrac.models.axle import WHEEL_COLUMNS, WHEEL_POSITIONS, wheel_column


def test_the_rear_wheels_have_the_rear_passes_and_the_others_the_passes():
    mounting = Mounting(passes=1.5, rear_passes=2.0)
    assert [mounting.passes_of(p) for p in (None, "fl", "fr", "rl", "rr")] == [
        1.5,
        1.5,
        1.5,
        2.0,
        2.0,
    ]


def test_fewer_than_one_pass_is_refused_naming_the_key():
    with pytest.raises(ConfigError, match="rear_passes"):
        Mounting(rear_passes=0.5)


def test_a_layout_carries_the_mounting_it_is_given():
    layout = log_layout(["time_s", "sinkage_m", "slip"], mounting=Mounting(passes=2.0))
    assert layout.mounting == Mounting(passes=2.0)
    assert log_layout(["time_s", "sinkage_m", "slip"]).mounting == Mounting()


def test_layout_of_a_one_wheel_log_is_the_unsuffixed_wheel() -> None:
    layout = log_layout(["time_s", "slip", "sinkage_m", "wheel_load_kn", "frame_id"])
    assert layout.one_wheel
    assert layout.wheels == (None,)
    (wheel,) = layout.per_wheel
    assert wheel.quantities == ("sinkage_m", "slip", "wheel_load_kn")  # WHEEL_COLUMNS order
    assert wheel.routes == ("sinkage",)
    assert not wheel.slip_from_speeds
    assert layout.column("sinkage_m", None) == "sinkage_m"
    assert layout.column("wheel_torque_nm", None) is None


def test_layout_names_each_wheels_columns_and_routes() -> None:
    names = [
        "time_s",
        "body_speed_mps",
        "sinkage_m_rr",
        "slip_rr",
        "wheel_speed_radps_fl",
        "motor_current_a_fl",
        "sinkage_m_fl",
    ]
    layout = log_layout(names)
    assert layout.wheels == ("fl", "rr")  # WHEEL_POSITIONS order, not the file's
    assert layout.wheel("fl").routes == ("sinkage", "torque")
    assert layout.wheel("fl").slip_from_speeds
    assert layout.wheel("rr").routes == ("sinkage",)
    assert not layout.wheel("rr").slip_from_speeds
    assert layout.column("motor_current_a", "fl") == "motor_current_a_fl"
    assert layout.column("sinkage_m", "fr") is None
    with pytest.raises(KeyError):
        layout.wheel("fr")


def test_layout_to_dict_is_json() -> None:
    layout = log_layout(["time_s", "slip_fr", "wheel_torque_nm_fr"])
    data = json.loads(json.dumps(layout.to_dict()))
    assert data == {
        "wheels": ["fr"],
        "per_wheel": [{"position": "fr", "quantities": ["wheel_torque_nm", "slip"]}],
        "body": [],
        "mounting": {"passes": 1.0, "rear_passes": 1.0},
        "imu": [],
    }
    assert isinstance(layout, LogLayout)


def test_every_per_wheel_name_is_a_known_numeric_column() -> None:
    expected = {wheel_column(q, p) for q in WHEEL_COLUMNS for p in (None, *WHEEL_POSITIONS)}
    assert expected <= set(KNOWN_COLUMNS)
    assert {"time_s", "body_speed_mps", "body_accel_mps2", "pitch_deg"} <= set(KNOWN_COLUMNS)


def test_the_position_columns_are_known_numeric_columns() -> None:
    assert set(POSITION_COLUMNS) == {"x_m", "y_m", "lat_deg", "lon_deg"}
    assert set(POSITION_COLUMNS) <= set(KNOWN_COLUMNS)


def test_a_log_with_positions_has_the_layout_of_one_without() -> None:
    names = ["time_s", "slip", "sinkage_m"]
    assert log_layout([*names, "x_m", "y_m"]) == log_layout(names)


def test_a_wheel_with_only_a_load_needs_a_route() -> None:
    with pytest.raises(InputError, match=r"wheel rr: missing column 'sinkage_m_rr'"):
        log_layout(["time_s", "slip_fl", "sinkage_m_fl", "wheel_load_kn_rr"], "run.csv")


def test_the_layout_names_the_imu_columns_present():
    layout = log_layout(["time_s", "sinkage_m", "slip", "imu_accel_x_mps2"])
    assert layout.imu == ("imu_accel_x_mps2",)
