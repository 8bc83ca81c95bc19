"""The topic map of a ROS 2 bag: parsing, the TOML file, key checks, the columns of a map."""

from __future__ import annotations

import re
from dataclasses import fields
from pathlib import Path

import pytest

from io_bag_helpers import DRIVE_MAP, drive_messages, write_bag
from terratrac.errors import ConfigError, InputError
from terratrac.io import open_log
from terratrac.io.bag_topics import (
    COLUMN_ORDER,
    NAV_SAT_FIX_COLUMNS,
    ODOMETRY_POSITION_COLUMNS,
    SUPPORTED_TYPES,
    TopicMap,
    TopicSpec,
    load_topic_map,
    map_channels,
    parse_topic_map,
    wheel_joints,
)


def test_toml_without_map_table(tmp_path: Path) -> None:
    toml = tmp_path / "map.toml"
    toml.write_text('sinkage = "/sinkage"\n')
    with pytest.raises(InputError, match=r"map\.toml: no \[map\] table"):
        load_topic_map(toml)


def test_unknown_input_name_suggests_the_nearest(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", drive_messages())
    with pytest.raises(ConfigError, match=r"map\.sinkge: unknown key \(did you mean 'sinkage'"):
        open_log(bag, topics={**DRIVE_MAP, "sinkge": "/x"})


def test_topic_map_inputs_are_the_supported_types() -> None:
    assert [f.name for f in fields(TopicMap)] == list(SUPPORTED_TYPES)


@pytest.mark.parametrize(
    ("entry", "key", "message"),
    [
        ('body_speed = "odom"', "map.body_speed", "must be a topic name starting with '/'"),
        ("load = 3", "map.load", "must be a string, got 3"),
        ('slipp = "/slip"', "map.slipp", "did you mean 'slip'"),
    ],
)
def test_bad_topic_map_entry_names_the_file_and_key(
    tmp_path: Path, entry: str, key: str, message: str
) -> None:
    toml = tmp_path / "map.toml"
    toml.write_text(f'[map]\nsinkage = "/sinkage"\nslip = "/slip"\n{entry}\n')
    with pytest.raises(ConfigError) as info:
        load_topic_map(toml)
    assert info.value.key == key
    assert str(info.value).startswith(f"{toml}: {key}: ")
    assert message in str(info.value)


@pytest.mark.parametrize(
    ("mapping", "missing"),
    [
        ({"slip": "/slip"}, "sinkage, torque or current"),
        ({"sinkage": "/s", "body_speed": "/odom"}, "wheel_speed"),
        ({"sinkage": "/s"}, "body_speed, wheel_speed"),
    ],
)
def test_topic_map_lacking_inputs_names_them(mapping: dict[str, str], missing: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_topic_map(mapping, "map.toml")
    assert str(info.value).startswith(f"map.toml: map: lacks {missing} (each wheel needs sinkage")


def test_parsed_topic_map_keeps_the_order_and_splits_the_joint() -> None:
    specs = parse_topic_map({"wheel_speed": " /js : left ", "sinkage": "/s", "slip": "/slip"})
    assert list(specs) == ["wheel_speed", "sinkage", "slip"]
    assert (specs["wheel_speed"].topic, specs["wheel_speed"].joint) == ("/js", "left")


@pytest.mark.parametrize(
    ("mapping", "key", "words"),
    [
        ({"body_speed": "/o", "wheels": "/js"}, "map.wheels", "needs the wheels' joint names"),
        ({"body_speed": "/o", "wheels": "/js:a,b,c,d,e"}, "map.wheels", "has 5 joints"),
        ({"body_speed": "/o", "wheels": "/js:fll=a"}, "map.wheels", "did you mean 'fl'"),
        (
            {"body_speed": "/o", "wheels": "/js:fl=a,b"},
            "map.wheels",
            "every joint as position=joint",
        ),
        ({"body_speed": "/o", "wheels": "/js:a,a"}, "map.wheels", "names joint 'a' for two wheels"),
        ({"body_speed": "/o", "wheels": "/js:fl=a,fl=b"}, "map.wheels", "gives wheel fl twice"),
        ({"body_speed": "/o", "wheels": "/js:a,,c"}, "map.wheels", "empty joint name"),
        ({"wheels": "/js:a,b"}, "map.wheels", "wheel fl lacks body_speed (each wheel needs"),
        (
            {"sinkage": "/s", "slip": "/p", "wheels": "/js:a"},
            "map",
            "mixes one-wheel keys (sinkage)",
        ),
        ({"sinkage": "/s", "slip": "/p", "torque_rr": "/t"}, "map", "mixes one-wheel keys"),
        ({"sinkage_fr": "/s"}, "map", "wheel fr lacks body_speed, wheel_speed_fr"),
        (
            {"slip_rl": "/s", "load_rl": "/l"},
            "map",
            "wheel rl lacks sinkage_rl, torque_rl or current_rl",
        ),
        (
            {"wheels": "/js:a", "slip_fr": "/s", "body_speed": "/o"},
            "map",
            "wheel fr lacks sinkage_fr",
        ),
        ({"torque_fl": "odom", "slip_fl": "/s"}, "map.torque_fl", "a topic name starting with '/'"),
    ],
)
def test_bad_wheel_maps_name_the_key(mapping: dict[str, str], key: str, words: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_topic_map(mapping, "map.toml")
    assert info.value.key == key
    assert str(info.value).startswith(f"map.toml: {key}: ")
    assert words in str(info.value)


@pytest.mark.parametrize(
    "mapping",
    [
        {"body_speed": "/o", "wheels": "/js:a,b,c,d"},
        {"current_fl": "/c", "slip_fl": "/s"},
        {"torque": "/js:w", "slip": "/s"},  # a one-wheel map with the torque route
        {"body_speed": "/o", "wheels": "/js:a", "slip_rr": "/s", "sinkage_rr": "/z"},
    ],
)
def test_good_wheel_maps_parse(mapping: dict[str, str]) -> None:
    assert set(parse_topic_map(mapping)) == set(mapping)


def test_wheel_joints_parses_both_forms() -> None:
    assert wheel_joints("a, b") == {"fl": "a", "fr": "b"}
    assert wheel_joints("rl=c,fr=b") == {"fr": "b", "rl": "c"}  # WHEEL_POSITIONS order


# -- the log columns of a map ------------------------------------------------------------


def test_map_channels_gives_the_wheels_columns_in_log_order() -> None:
    specs = parse_topic_map({"sinkage_fl": "/s", "wheels": "/js:a,b", "body_speed": "/o"})
    channels = map_channels(specs)
    assert [c.column for c in channels] == [
        "body_speed_mps",
        "wheel_speed_radps_fl",
        "wheel_torque_nm_fl",
        "sinkage_m_fl",
        "wheel_speed_radps_fr",
        "wheel_torque_nm_fr",
    ]
    columns = [c.column for c in channels]
    assert sorted(columns, key=COLUMN_ORDER.index) == columns  # COLUMN_ORDER is the order
    torque_fr = channels[-1]
    assert (torque_fr.key, str(torque_fr.spec), torque_fr.effort) == ("wheels", "/js:b", True)


def test_a_per_wheel_key_replaces_the_channel_wheels_gives() -> None:
    specs = parse_topic_map({"body_speed": "/o", "wheels": "/js:a", "torque_fl": "/torque"})
    (torque,) = [c for c in map_channels(specs) if c.column == "wheel_torque_nm_fl"]
    assert (torque.key, torque.spec.topic) == ("torque_fl", "/torque")


def test_imu_key_gives_the_accelerometer_and_the_pitch_after_the_body_speed() -> None:
    specs = parse_topic_map({**DRIVE_MAP, "imu": "/imu"})
    channels = map_channels(specs)
    assert [c.column for c in channels][:3] == ["body_speed_mps", "imu_accel_x_mps2", "pitch_deg"]
    assert {c.spec.topic for c in channels if c.key == "imu"} == {"/imu"}


def test_imu_alone_is_no_route_to_the_soil() -> None:
    with pytest.raises(ConfigError, match="lacks sinkage, torque or current"):
        parse_topic_map({"body_speed": "/odom", "wheel_speed": "/js:w", "imu": "/imu"})


# -- a one-wheel input placed on one wheel of several: input=TOPIC@WHEEL -------------------------
FOUR = {"body_speed": "/odom", "wheels": "/js:J_fl,J_fr,J_rl,J_rr"}


@pytest.mark.parametrize("wheel", ["fl", "front_left", "J_fl"])
def test_at_wheel_puts_a_one_wheel_input_on_that_wheel(wheel: str) -> None:
    """A laser on the front-left wheel, encoders and torques on all four: sinkage_fl."""
    specs = parse_topic_map({**FOUR, "sinkage": f"/laser@{wheel}"})
    assert list(specs) == ["body_speed", "wheels", "sinkage_fl"]
    assert specs["sinkage_fl"] == TopicSpec("/laser")
    columns = [c.column for c in map_channels(specs)]
    assert "sinkage_m_fl" in columns
    assert "sinkage_m" not in columns


def test_at_wheel_keeps_a_joint_before_it() -> None:
    specs = parse_topic_map({**FOUR, "torque": "/motor:M_rr@rr", "sinkage": "/laser@J_fr"})
    assert specs["torque_rr"] == TopicSpec("/motor", "M_rr")
    assert specs["sinkage_fr"] == TopicSpec("/laser")


@pytest.mark.parametrize(
    ("mapping", "key", "words"),
    [
        ({**FOUR, "sinkage": "/laser@fx"}, "map.sinkage", "unknown wheel 'fx'"),
        ({**FOUR, "body_speed": "/odom@fl"}, "map.body_speed", "body_speed is not one"),
        (
            {**FOUR, "sinkage": "/laser@fl", "sinkage_fl": "/other"},
            "map.sinkage",
            "which sinkage_fl maps too",
        ),
    ],
)
def test_bad_at_wheel_names_the_key(mapping: dict[str, str], key: str, words: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(words)) as err:
        parse_topic_map(mapping)
    assert err.value.key == key


def test_one_wheel_key_beside_wheels_suggests_the_wheel_form() -> None:
    with pytest.raises(ConfigError, match=re.escape("sinkage=TOPIC@fl, or sinkage_fl=TOPIC")):
        parse_topic_map({**FOUR, "sinkage": "/laser"})


def test_position_and_gps_keys_give_their_columns_after_the_imu() -> None:
    specs = parse_topic_map({**DRIVE_MAP, "gps": "/fix", "position": "/odom", "imu": "/imu"})
    columns = [(c.column, c.key, c.spec.topic) for c in map_channels(specs)]
    assert columns[:7] == [
        ("body_speed_mps", "body_speed", "/odom"),
        ("imu_accel_x_mps2", "imu", "/imu"),
        ("pitch_deg", "imu", "/imu"),
        ("x_m", "position", "/odom"),
        ("y_m", "position", "/odom"),
        ("lat_deg", "gps", "/fix"),
        ("lon_deg", "gps", "/fix"),
    ]


def test_the_position_columns_are_the_log_contracts() -> None:
    from terratrac.estimation.layout import POSITION_COLUMNS

    assert (*ODOMETRY_POSITION_COLUMNS, *NAV_SAT_FIX_COLUMNS) == POSITION_COLUMNS


def test_positions_alone_are_no_route_to_the_soil() -> None:
    with pytest.raises(ConfigError, match="lacks sinkage, torque or current"):
        parse_topic_map({"body_speed": "/odom", "wheel_speed": "/js:w", "gps": "/fix"})


def test_a_gps_cannot_be_placed_on_a_wheel() -> None:
    with pytest.raises(ConfigError, match="gps is not one"):
        parse_topic_map({**DRIVE_MAP, "gps": "/fix@fl"})
