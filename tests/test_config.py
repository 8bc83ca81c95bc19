"""The configuration engine: constraints, types, key paths, presets and the TOML round trip."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from typing import Annotated, ClassVar, Literal

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from terratrac.config import (
    ByName,
    Finite,
    Increasing,
    Interval,
    KeyRequired,
    MultipleOf,
    NonEmpty,
    NonNegative,
    Pattern,
    Positive,
    Unit,
    describe,
    field_specs,
    parse,
    replace_keys,
    to_document,
    to_toml,
    validate,
)
from terratrac.errors import ConfigError, InputError, RobotError
from terratrac.models.coefficients import COEFFICIENT_SETS, BrixiusCoefficients
from terratrac.presets import preset_names_in
from terratrac.robot import Robot, Tire, load_robot, preset_names, robot_from_dict
from terratrac.simulation import (
    ControllerGains,
    NoiseModel,
    Scenario,
    SpeedProfile,
    load_scenario,
    scenario_from_dict,
    scenario_names,
    scenario_to_toml,
)
from terratrac.terrain import TerrainProfile, TerrainSegment

# ------------------------------------------------------------ toy schema classes


@dataclass(frozen=True, slots=True)
class Inner:
    x: Annotated[float, Positive, Unit("m")] = 1.0
    tag: str = ""

    def __post_init__(self) -> None:
        validate(self)


INNER_PRESETS = {"big": Inner(100.0, "big"), "small": Inner(0.01, "small")}


def inner_preset(name: str) -> Inner:
    if name not in INNER_PRESETS:
        raise InputError(f"unknown inner '{name}'")
    return INNER_PRESETS[name]


def inner_name(inner: Inner) -> str | None:
    return inner.tag if INNER_PRESETS.get(inner.tag) == inner else None


@dataclass(frozen=True, slots=True)
class Outer:
    name: str
    count: Annotated[int, Interval(1, None, closed="left"), MultipleOf(2)] = 2
    low: Annotated[float, NonNegative] = 0.0
    high: Annotated[float, Interval("low", None, closed="neither")] = 1.0
    mode: Literal["a", "b"] = "a"
    flag: bool = False
    limit: Annotated[float | None, Positive] = None
    inner: Annotated[Inner, ByName(inner_preset, inner_name)] = field(default_factory=Inner)
    items: Annotated[tuple[Inner, ...], Increasing("x")] = ()
    values: Annotated[tuple[float, ...], NonEmpty(), Increasing()] = (0.0,)
    topic: Annotated[str, Pattern("/", "a topic starting with '/'")] = "/x"
    needed: Annotated[float, Finite, KeyRequired()] = 0.0

    def __post_init__(self) -> None:
        validate(self)


class OuterError(ConfigError):
    pass


@dataclass(frozen=True, slots=True)
class Strict:
    config_error: ClassVar[type[ConfigError]] = OuterError

    inner: Inner = field(default_factory=Inner)
    foreign: SpeedProfile = field(default_factory=lambda: SpeedProfile((0.0,), (1.0,)))

    def __post_init__(self) -> None:
        validate(self)


def _error(make, *args, **kwargs) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        make(*args, **kwargs)
    return info.value


# ------------------------------------------------------------------ constraints

BELOW, ABOVE = -math.inf, math.inf


@pytest.mark.parametrize(
    ("closed", "left_in", "right_in"),
    [
        ("both", True, True),
        ("left", True, False),
        ("right", False, True),
        ("neither", False, False),
    ],
)
def test_interval_accepts_its_closed_bounds_and_rejects_just_outside(closed, left_in, right_in):
    interval = Interval(1.0, 2.0, closed=closed)
    # the nearest floats beyond each bound are outside whatever the closure
    assert interval.check(math.nextafter(1.0, BELOW), None) is not None
    assert interval.check(math.nextafter(2.0, ABOVE), None) is not None
    assert interval.check(math.nextafter(1.0, ABOVE), None) is None
    assert interval.check(math.nextafter(2.0, BELOW), None) is None
    assert (interval.check(1.0, None) is None) == left_in
    assert (interval.check(2.0, None) is None) == right_in


def test_interval_messages_name_the_range():
    assert Positive.check(-1.0, None) == "must be > 0, got -1.0"
    assert NonNegative.check(-0.5, None) == "must be >= 0, got -0.5"
    assert Interval(None, 60.0).check(61.0, None) == "must be <= 60.0, got 61.0"
    assert Interval(-1, 1, closed="left").check(1.0, None) == "must be in [-1, 1), got 1.0"


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_interval_refuses_nan_and_infinity_even_unbounded(value):
    assert Finite.check(value, None) is not None
    assert Positive.check(value, None) is not None
    assert Finite.check(0.0, None) is None


def test_interval_bound_may_name_another_field():
    assert Outer("o", low=1.0, high=math.nextafter(1.0, ABOVE)).high > 1.0
    err = _error(Outer, "o", low=1.0, high=1.0)
    assert (err.key, err.message) == ("high", "must be > low=1.0, got 1.0")


def test_multiple_of_non_empty_increasing_and_pattern():
    assert Outer("o", count=4).count == 4
    assert _error(Outer, "o", count=3).message == "must be a multiple of 2, got 3"
    assert _error(Outer, "o", count=0).message == "must be >= 1, got 0"
    assert _error(Outer, "o", values=()).message == "must not be empty"
    assert Outer("o", values=(1.0, math.nextafter(1.0, ABOVE))).values[0] == 1.0
    err = _error(Outer, "o", values=(1.0, 1.0))
    assert err.key == "values"
    assert "[1] = 1.0 is not > [0] = 1.0" in err.message
    err = _error(Outer, "o", items=(Inner(2.0), Inner(1.0)))
    assert "[1].x = 1.0 is not > [0].x = 2.0" in err.message
    assert _error(Outer, "o", topic="x").message == "must be a topic starting with '/', got 'x'"


# ------------------------------------------------------------------------ types


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("low", True, "must be a number, got true"),  # bool is not a number
        ("low", "1", "must be a number, got '1'"),
        ("count", False, "must be an integer, got false"),
        ("count", 2.0, "must be an integer, got 2.0"),  # a float is not an integer
        ("flag", 1, "must be true or false, got 1"),
        ("name", 3, "must be a string, got 3"),
        ("mode", "c", "must be one of 'a', 'b', got 'c'"),
        ("values", 1.0, "must be a list of numbers, got 1.0"),
        ("values", "abc", "must be a list of numbers, got 'abc'"),
        ("inner", 3, "must be a name or a table, got 3"),
        ("limit", "x", "must be a number, got 'x'"),
    ],
)
def test_wrong_types_are_refused_with_the_key(key, value, message):
    data = {"name": "o", "needed": 0.0, key: value}
    err = _error(parse, Outer, data, source="o.toml")
    assert str(err) == f"o.toml: {key}: {message}"
    assert err.key == key


def test_ints_become_floats_and_lists_tuples():
    obj = Outer("o", low=1, high=2, values=[1, 2])  # type: ignore[arg-type]
    assert (type(obj.low), type(obj.high)) == (float, float)
    assert obj.values == (1.0, 2.0)
    assert all(type(v) is float for v in obj.values)
    parsed = parse(Outer, {"name": "o", "needed": 3, "limit": 2})
    assert (type(parsed.needed), type(parsed.limit)) == (float, float)


def test_optional_field_absent_is_none_and_not_written():
    obj = parse(Outer, {"name": "o", "needed": 0.0})
    assert obj.limit is None
    assert "limit" not in to_document(obj)
    assert parse(Outer, {"name": "o", "needed": 0.0, "limit": 0.5}).limit == 0.5


def test_direct_construction_checks_nested_types():
    err = _error(Outer, "o", inner={"x": 1.0})  # type: ignore[arg-type]
    assert err.message == "must be a Inner, got {'x': 1.0}"


# --------------------------------------------------------------------- key paths


def test_unknown_key_suggests_the_nearest_and_lists_the_keys():
    err = _error(parse, Outer, {"name": "o", "needed": 0.0, "inner": {"xx": 1.0}}, source="f")
    assert err.key == "inner.xx"
    assert str(err).startswith("f: inner.xx: unknown key (did you mean 'x'?); known keys: x, tag")


def test_missing_keys_required_by_type_or_by_declaration():
    assert str(_error(parse, Outer, {"needed": 0.0})) == "name: required key is missing"
    # needed has a default for Python callers, but a file must give it
    assert _error(parse, Outer, {"name": "o"}).key == "needed"


def test_nested_key_paths_in_messages():
    data = {"name": "o", "needed": 0.0, "items": [{"x": 1.0}, {"x": -2.0}]}
    err = _error(parse, Outer, data, source="cfg.toml", key="outer")
    assert str(err) == "cfg.toml: outer.items[1].x: must be > 0, got -2.0"
    data = {"name": "o", "needed": 0.0, "values": [1.0, "two"]}
    assert _error(parse, Outer, data).key == "values[1]"


def test_by_name_reads_a_name_and_writes_it_back():
    obj = parse(Outer, {"name": "o", "needed": 0.0, "inner": "big"})
    assert obj.inner == INNER_PRESETS["big"]
    assert to_document(obj)["inner"] == "big"
    custom = Outer("o", inner=Inner(2.0, "big"))  # named like a preset, but not equal
    assert to_document(custom)["inner"] == {"x": 2.0, "tag": "big"}
    err = _error(parse, Outer, {"name": "o", "needed": 0.0, "inner": "huge"}, source="f")
    assert str(err) == "f: inner: unknown inner 'huge'"


def test_former_key_reads_the_old_name_and_writes_the_new_one():
    # the scenario noise keys were renamed to the estimator's names (slip_sigma -> slip_noise)
    old = {"mode": "sensor", "slip_sigma": 0.01, "sinkage_sigma_m": 0.002}
    noise = parse(NoiseModel, old)
    assert noise == NoiseModel(mode="sensor", slip_noise=0.01, sinkage_noise_m=0.002)
    written = to_document(noise)
    assert "slip_sigma" not in written
    assert written["slip_noise"] == 0.01
    assert written["sinkage_noise_m"] == 0.002


def test_former_key_and_current_key_together_are_refused():
    err = _error(parse, NoiseModel, {"slip_sigma": 0.01, "slip_noise": 0.02}, source="f")
    assert err.key == "slip_sigma"
    assert "either slip_noise or its former name slip_sigma" in str(err)


def test_former_key_is_checked_like_the_current_one():
    err = _error(parse, NoiseModel, {"slip_sigma": -0.1}, source="f")
    assert err.key == "slip_noise"


def test_a_class_declares_its_error_type_and_nested_tables_inherit_it():
    with pytest.raises(OuterError) as info:
        parse(Strict, {"inner": {"x": 0.0}})
    assert info.value.key == "inner.x"
    # a class without a schema (SpeedProfile checks itself): its error names the table
    with pytest.raises(OuterError) as info:
        parse(Strict, {"foreign": {"time_s": [1.0, 0.0], "speed_mps": [1.0, 1.0]}})
    assert info.value.key == "foreign"
    assert "increase" in info.value.message


def test_replace_keys_by_path():
    obj = Outer("o", inner=Inner(2.0))
    new = replace_keys(obj, {"inner.x": 3.0, "low": 0.5})
    assert (new.inner.x, new.low, new.inner.tag) == (3.0, 0.5, "")
    assert obj.inner.x == 2.0
    err = _error(replace_keys, obj, {"inner.x": -1.0})
    assert (err.key, err.message) == ("inner.x", "must be > 0, got -1.0")
    err = _error(replace_keys, obj, {"inner.y": 1.0})
    assert err.key == "inner.y"
    assert "did you mean 'x'" not in err.message  # 'y' is not close to 'x' or 'tag'
    assert "did you mean 'count'" in _error(replace_keys, obj, {"cont": 1}).message


def test_field_specs_carry_units_and_constraints():
    by_name = {s.name: s for s in field_specs(Tire)}
    assert by_name["width_m"].unit == "m"
    assert by_name["width_m"].constraints == (Positive,)
    assert by_name["coefficients"].by_name is not None
    assert not any(s.required for s in field_specs(Tire))
    assert {s.name for s in field_specs(Scenario) if s.required} == {
        "name",
        "robot",
        "terrain",
        "duration_s",
    }


def _flat_keys(document, prefix=""):
    for key, value in document.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            yield from _flat_keys(value, f"{path}.")
        else:
            yield path


def test_describe_lists_every_key_with_its_type_unit_and_range():
    described = describe(Robot)
    assert described["tire.deflection_m"] == "a number [m], in [0, section_height_m)"
    assert described["load_kn"] == "a number [kN], > 0, optional"
    assert described["wheels"] == "an integer, >= 2, a multiple of 2"
    assert described["tire.type"] == "a name"
    assert describe(Scenario)["noise.mode"] == "one of 'paper', 'sensor'"
    assert describe(Scenario)["speed_profile.time_s"] == "a list of numbers"
    # the keys are those a written file has (a robot with every optional key set)
    custom = BrixiusCoefficients(1.0, 0.1, 7.0, 0.04, 1.0, 0.5)
    full = Robot(
        tire=Tire(coefficients=custom),
        wheel_radius_m=0.3,
        load_kn=2.0,
        motor_torque_constant_nm_per_a=0.5,
    )
    assert set(described) - {"tire.type"} == set(_flat_keys(to_document(full)))


def test_config_error_formats_source_key_and_flag():
    err = ConfigError("must be > 0, got -1", key="tire.width_m", source="robot.toml")
    assert str(err) == "robot.toml: tire.width_m: must be > 0, got -1"
    assert str(err.for_flag("--width-m")) == "--width-m: must be > 0, got -1"
    assert issubclass(RobotError, ConfigError)


# ---------------------------------------------------------------- presets on disk


@pytest.mark.parametrize("name", preset_names())
def test_each_robot_preset_loads_and_writes_back_equal(tmp_path, name):
    robot = load_robot(name)
    path = tmp_path / f"{name}.toml"
    path.write_text(to_toml(robot), encoding="utf-8")
    assert load_robot(path) == robot


@pytest.mark.parametrize("name", scenario_names())
def test_each_scenario_preset_loads_and_writes_back_equal(tmp_path, name):
    scenario = load_scenario(name)
    path = tmp_path / f"{name}.toml"
    path.write_text(scenario_to_toml(scenario), encoding="utf-8")
    assert load_scenario(path) == scenario


def test_every_shipped_preset_folder_is_covered():
    assert preset_names_in("robots") == preset_names()
    assert preset_names_in("scenarios") == scenario_names()


def test_default_preset_is_the_numbers_in_its_file():
    # independent of the engine: the file read with tomllib alone
    from importlib import resources

    raw = (resources.files("terratrac") / "data" / "robots" / "default.toml").read_text("utf-8")
    document = tomllib.loads(raw)
    robot = load_robot("default")
    tire = document.pop("tire")
    for key, value in document.items():
        assert getattr(robot, key) == value, key
    assert robot.tire.coefficients == COEFFICIENT_SETS[tire.pop("type")]
    for key, value in tire.items():
        assert getattr(robot.tire, key) == value, key


# -------------------------------------------------------------------- round trip

finite = st.floats(allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=0.0, exclude_min=True, allow_infinity=False)
non_negative = st.floats(min_value=0.0, allow_infinity=False)
text = st.text(max_size=20)


@st.composite
def coefficients(draw: st.DrawFn) -> BrixiusCoefficients:
    if draw(st.booleans()):
        return draw(st.sampled_from(list(COEFFICIENT_SETS.values())))
    return BrixiusCoefficients(
        c1=draw(positive),
        c2=draw(positive),
        c3=draw(positive),
        c4=draw(finite),
        c5=draw(non_negative),
        c6=draw(non_negative),
        name=draw(st.sampled_from(["custom", "bias-ply"]) | text),
        source=draw(text),
    )


@st.composite
def tires(draw: st.DrawFn) -> Tire:
    height = draw(positive)
    deflection = draw(st.floats(min_value=0.0, max_value=height, exclude_max=True))
    return Tire(draw(positive), draw(positive), height, deflection, draw(coefficients()))


@st.composite
def robots(draw: st.DrawFn) -> Robot:
    return Robot(
        name=draw(st.sampled_from(["default"]) | text),
        mass_kg=draw(positive),
        wheels=draw(st.integers(1, 8)) * 2,
        tire=draw(tires()),
        wheel_radius_m=draw(st.none() | positive),
        load_kn=draw(st.none() | positive),
        front_axle_m=draw(positive),
        rear_axle_m=draw(positive),
        cg_height_m=draw(non_negative),
        drag_coefficient=draw(non_negative),
        frontal_area_m2=draw(non_negative),
        air_density_kgpm3=draw(non_negative),
        wheel_inertia_kgm2=draw(positive),
        max_wheel_torque_nm=draw(positive),
    )


@st.composite
def terrains(draw: st.DrawFn) -> TerrainProfile:
    starts = sorted(draw(st.sets(finite, min_size=1, max_size=5)))
    segments = tuple(
        TerrainSegment(
            start, draw(positive), draw(st.floats(min_value=-60.0, max_value=60.0)), draw(text)
        )
        for start in starts
    )
    return TerrainProfile(segments, name=draw(text))


@st.composite
def scenarios(draw: st.DrawFn) -> Scenario:
    times = sorted(draw(st.sets(finite, min_size=1, max_size=5)))
    speeds = draw(st.lists(finite, min_size=len(times), max_size=len(times)))
    return Scenario(
        name=draw(text),
        robot=draw(st.just(load_robot("default")) | robots()),
        terrain=draw(terrains()),
        speed_profile=SpeedProfile(tuple(times), tuple(speeds)),
        noise=NoiseModel(
            draw(st.sampled_from(["paper", "sensor"])),
            *(draw(non_negative) for _ in range(5)),
        ),
        duration_s=draw(positive),
        seed=draw(st.integers(0, 2**63 - 1)),
        sample_hz=draw(positive),
        controller=ControllerGains(draw(non_negative), draw(non_negative), draw(st.booleans())),
        substeps=draw(st.integers(1, 2**63 - 1)),
        traction_form=draw(st.sampled_from(["physical", "paper"])),
        standstill_mps=draw(positive),
        description=draw(text),
        initial_speed_mps=draw(st.floats(-50.0, 50.0)),
        relaxation_length_m=draw(positive),
        contact_damping_s=draw(non_negative),
        stall_time_s=draw(non_negative),
    )


@settings(max_examples=60, deadline=None)
@given(robots())
def test_robot_round_trip_through_toml(robot):
    assert robot_from_dict(tomllib.loads(to_toml(robot))) == robot


@settings(max_examples=40, deadline=None)
@given(scenarios())
def test_scenario_round_trip_through_toml(scenario):
    text_ = scenario_to_toml(scenario)
    assert scenario_from_dict(tomllib.loads(text_)) == scenario


@settings(max_examples=40, deadline=None)
@given(terrains())
def test_terrain_round_trip_through_its_dict(terrain):
    assert parse(TerrainProfile, tomllib.loads(to_toml(terrain))) == terrain
