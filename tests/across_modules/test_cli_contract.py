"""The command line's contract, for every command: help shows every default, presets are
listed, ``--json`` values have their natural JSON types, an error from a flag names the flag,
and the defaults are the library's (not typed again)."""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from cli_helpers import assert_bad_input, run_cli, snapshot, willoughby_log
from terratrac.cli import COMMANDS, build_parser
from terratrac.cli._options import (
    ESTIMATOR_FLAGS,
    ROBOT_FLAGS,
    estimator_config_from_args,
    mounting_from_args,
    robot_from_args,
)
from terratrac.config import describe
from terratrac.errors import ConfigError, InputError
from terratrac.estimation import EstimatorConfig, Mounting
from terratrac.mobility import DEFAULT_SPEED_MPS, UNIFORM_TERRAINS
from terratrac.robot import load_robot, preset_names
from terratrac.simulation import scenario_names

COMMAND_NAMES = [c.NAME for c in COMMANDS]


def _subparser(name: str) -> argparse.ArgumentParser:
    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            sub: argparse.ArgumentParser = action.choices[name]
            return sub
    raise AssertionError("no subcommands")


def _help_block(help_text: str, option: str) -> str:
    """The lines of ``--help`` that describe ``option`` (its line and the indented ones after)."""
    lines = help_text.splitlines()
    start = re.compile(rf"^\s+{re.escape(option)}([\s,]|$)")
    for i, line in enumerate(lines):
        if start.match(line):
            block = [line]
            for nxt in lines[i + 1 :]:
                # an entry starts at indent 2; its wrapped help lines are indented further
                if not nxt.strip() or not nxt.startswith("   "):
                    break
                block.append(nxt)
            return "\n".join(block)
    raise AssertionError(f"{option} not in the help")


def _no_space(text: str) -> str:
    # argparse wraps help lines at spaces and after hyphens ("bias-" / "ply")
    return "".join(text.split())


# -- help ----------------------------------------------------------------------
@pytest.mark.parametrize("command", COMMAND_NAMES)
def test_help_shows_the_default_of_every_option(capsys, command):
    result = run_cli(capsys, command, "--help")
    assert result.code == 0
    checked = 0
    for action in _subparser(command)._actions:
        if action.default is None or action.default is argparse.SUPPRESS:
            continue
        if action.help is argparse.SUPPRESS:  # a calibration: shown by --help-all
            continue
        block = _no_space(_help_block(result.out, action.option_strings[0]))
        if isinstance(action.default, list):
            shown = "".join(str(v) for v in action.default) or "none"
        else:
            shown = str(action.default)
        assert f"(default:{_no_space(shown)})" in block, (action.option_strings, block)
        checked += 1
    assert checked >= 1  # at least --json


@pytest.mark.parametrize("command", ["estimate", "node"])
def test_help_all_shows_every_estimator_calibration_with_its_default(capsys, command):
    short = run_cli(capsys, command, "--help").out
    result = run_cli(capsys, command, "--help-all")
    assert result.code == 0
    hidden = [a for a in _subparser(command)._actions if a.help is argparse.SUPPRESS]
    assert hidden  # the sections' settings are not in --help
    for action in hidden:
        assert action.option_strings[0] not in short
        block = _no_space(_help_block(result.out, action.option_strings[0]))
        assert f"(default:{_no_space(str(action.default))})" in block, action.option_strings


@pytest.mark.parametrize("command", COMMAND_NAMES)
def test_help_states_each_options_default_once(capsys, command):
    # every option, the calibrations that only --help-all lists among them
    has_all = any("--help-all" in a.option_strings for a in _subparser(command)._actions)
    out = run_cli(capsys, command, "--help-all" if has_all else "--help").out
    for action in _subparser(command)._actions:
        if action.option_strings and action.option_strings[0] not in ("-h", "--help-all"):
            block = _no_space(_help_block(out, action.option_strings[0]))
            assert block.count("default:") <= 1, (action.option_strings, block)


def test_node_help_says_the_topic_map_is_required(capsys):
    out = run_cli(capsys, "node", "--help").out
    assert "ROS 2 topic map (required:" in out
    assert "suggested mapping" not in out  # what a bag gets, a live node does not
    assert "ROS 2 bags (default: the suggested mapping)" in run_cli(capsys, "estimate", "-h").out


def test_workers_help_says_threads_for_map_where_its_blocks_run_on_threads(
    capsys, tmp_path, monkeypatch
):
    import terratrac.scheduler
    from raster_helpers import jacksboro_subset

    pools: list[str] = []
    compute = terratrac.scheduler.compute_in_batches

    def spy(tasks, **kwargs):
        pools.append(kwargs["local"])
        return compute(tasks, **kwargs)

    monkeypatch.setattr(terratrac.scheduler, "compute_in_batches", spy)
    dem = jacksboro_subset(tmp_path)
    args = ("map", dem, "--rci-kpa", "300", "--out", tmp_path / "m", "--no-previews")
    assert run_cli(capsys, *args, "--workers", "2").code == 0
    assert pools == ["threads"]
    block = " ".join(_help_block(run_cli(capsys, "map", "--help").out, "--workers").split())
    assert block.startswith("--workers N local worker threads in this process")
    assert "processes" not in block


def test_workers_help_says_processes_for_sweep(capsys):
    block = " ".join(_help_block(run_cli(capsys, "sweep", "--help").out, "--workers").split())
    assert block.startswith("--workers N local worker processes; 1 runs in this process")


@pytest.mark.parametrize("command", ["estimate", "simulate"])
def test_a_folder_as_the_output_table_is_named_as_a_folder(capsys, tmp_path, command):
    log = tmp_path / "run.csv"
    willoughby_log(log)
    first = ("estimate", log) if command == "estimate" else ("simulate", "--terrain", "sandy")
    folder = tmp_path / "adir"
    folder.mkdir()
    for out in (f"{folder}/", str(folder)):
        result = run_cli(capsys, *first, "--out", out)
        assert result.code == 2
        (line,) = result.err_lines
        assert "is a folder: give a file name ending in .csv or .parquet" in line
        assert "cannot write ''" not in line
    assert list(folder.iterdir()) == []


@pytest.mark.parametrize("command", COMMAND_NAMES)
def test_help_options_without_a_value_say_where_it_comes_from(capsys, command):
    # an optional flag without a default (None) is required, or its help says what applies
    out = run_cli(capsys, command, "--help").out
    for action in _subparser(command)._actions:
        if action.option_strings and action.default is None and not action.required:
            assert "default" in _help_block(out, action.option_strings[0]), action.option_strings


def test_simulate_help_lists_every_scenario_preset(capsys):
    out = _no_space(run_cli(capsys, "simulate", "--help").out)
    names = scenario_names()
    assert len(names) >= 7
    for name in names:
        assert name in out, name


@pytest.mark.parametrize("command", ["predict", "estimate", "traverse"])
def test_robot_help_lists_every_robot_preset(capsys, command):
    out = _no_space(run_cli(capsys, command, "--help").out)
    for name in preset_names():
        assert name in out


def test_traverse_help_lists_the_terrain_presets_and_the_chart_speed(capsys):
    from terratrac.reproduce.traversability_validation import VALIDATION_TEST

    out = run_cli(capsys, "traverse", "--help").out
    for name in UNIFORM_TERRAINS:
        assert name in out
    speed = " ".join(_help_block(out, "--speed-mps").split())
    assert f"(default: {DEFAULT_SPEED_MPS})" in speed
    assert f"{VALIDATION_TEST.speed_mps:g} m/s" in speed
    assert VALIDATION_TEST.speed_mps == DEFAULT_SPEED_MPS  # traverse and the chart agree


# -- every command has help with an example -----------------------------------
def _subcommands() -> list[str]:
    parser = build_parser()
    choices: dict[str, object] = {}
    for action in parser._actions:
        if getattr(action, "choices", None) and hasattr(action, "_name_parser_map"):
            choices.update(action.choices)
    return sorted(choices)


def test_known_subcommands_are_registered():
    assert {"peak", "predict", "fit-peak-models", "curves", "estimate"} <= set(_subcommands())


@pytest.mark.parametrize("command", _subcommands())
def test_subcommand_help_exits_0_and_shows_an_example(capsys, command):
    result = run_cli(capsys, command, "--help")
    assert result.code == 0
    assert "example" in result.out.lower()
    assert f"terratrac {command}" in result.out


def test_top_level_help_exits_0_and_shows_an_example(capsys):
    result = run_cli(capsys, "--help")
    assert result.code == 0
    assert "example" in result.out.lower()


def test_unknown_subcommand_exits_2_with_one_line(capsys):
    result = run_cli(capsys, "frobnicate")
    assert result.code == 2
    assert "Traceback" not in result.err
    assert len(result.err_lines) == 1
    assert "frobnicate" in result.err


# -- defaults are the library's ------------------------------------------------
def _parse(*argv: str) -> argparse.Namespace:
    return build_parser().parse_args(list(argv))


def test_estimator_defaults_are_the_estimator_config_defaults():
    args = _parse("estimate", "run.csv")
    assert estimator_config_from_args(args) == EstimatorConfig()
    # and every flag of the table reaches a setting of that key path
    assert {flag.key for flag in ESTIMATOR_FLAGS.flags} <= set(describe(EstimatorConfig))


def test_paper_mode_flag_is_the_paper_mode_config():
    assert estimator_config_from_args(_parse("estimate", "run.csv", "--paper-mode")) == (
        EstimatorConfig.paper_mode()
    )
    fixed = estimator_config_from_args(_parse("estimate", "run.csv", "--fixed-noise"))
    assert fixed == dataclasses.replace(EstimatorConfig(), learn_noise=False)


def test_no_net_route_flag_switches_the_net_route_off():
    config = estimator_config_from_args(_parse("estimate", "run.csv", "--no-net-route"))
    assert config == EstimatorConfig().with_keys({"net.enabled": False})


@pytest.mark.parametrize("flag", ["--gap-reset-s", "--filter.gap-reset-s"])
def test_a_sections_setting_is_set_by_its_dotted_flag_or_its_former_one(flag):
    config = estimator_config_from_args(_parse("estimate", "run.csv", flag, "0.7"))
    assert config == EstimatorConfig().with_keys({"filter.gap_reset_s": 0.7})


def test_paper_mode_keeps_a_calibration_it_does_not_set():
    args = _parse("estimate", "run.csv", "--paper-mode", "--sinkage.band-smoothing", "0.2")
    config = estimator_config_from_args(args)
    assert config.sinkage.band_smoothing == 0.2
    assert config.sinkage.mismatch_widening == 0.0  # paper mode's


def test_a_bad_calibration_names_its_flag(capsys):
    result = run_cli(capsys, "estimate", "run.csv", "--filter.warmup-samples", "1.5")
    assert result.code == 2
    assert "--filter.warmup-samples" in result.err
    assert "whole number" in result.err


def test_the_passes_make_the_mounting():
    args = _parse("estimate", "run.csv", "--passes", "2", "--rear-passes", "1.5")
    assert mounting_from_args(args) == Mounting(passes=2.0, rear_passes=1.5)


def test_robot_defaults_are_the_default_preset_unchanged():
    assert robot_from_args(_parse("predict", "--slip", "0.1", "--sinkage-m", "0.01")) == (
        load_robot("default")
    )


@pytest.mark.parametrize(
    ("argv", "function_path", "parameters"),
    [
        (["fit-peak-models"], "terratrac.models.brixius:fit_peak_models", ["bn_min", "bn_max"]),
        (
            ["traverse", "--slope-deg", "1"],
            "terratrac.mobility:traverse",
            ["payload_kg", "speed_mps"],
        ),
        (
            ["reproduce", "--out", "x"],
            "terratrac.reproduce:reproduce",
            [
                "seeds",
                "coverage_runs",
                "validation_cases",
                "mismatch_seeds",
                "net_seeds",
                "progress",
            ],
        ),
    ],
)
def test_flag_defaults_are_the_library_signature_defaults(argv, function_path, parameters):
    import importlib

    module, name = function_path.split(":")
    signature = inspect.signature(getattr(importlib.import_module(module), name))
    args = _parse(*argv)
    for parameter in parameters:
        assert getattr(args, parameter) == signature.parameters[parameter].default, parameter


def test_tire_default_is_the_library_default_coefficient_set():
    from terratrac.models.coefficients import BIAS_PLY

    for command in ("peak", "curves", "fit-peak-models"):
        argv = [command, "--bn", "10"] if command != "fit-peak-models" else [command]
        assert _parse(*argv).tire == BIAS_PLY.name


# -- --json values of their natural type ---------------------------------------
NUMBER_LIKE = re.compile(r"[\s\[(]*[-+]?(\d|\.\d|nan|inf)[\d.eE+\-,\s\[\]()]*", re.IGNORECASE)


def _strings(value: object, path: str = "") -> list[tuple[str, str]]:
    if isinstance(value, dict):
        return [s for k, v in value.items() for s in _strings(v, f"{path}.{k}")]
    if isinstance(value, list):
        return [s for i, v in enumerate(value) for s in _strings(v, f"{path}[{i}]")]
    return [(path, value)] if isinstance(value, str) else []


def _assert_natural_json(text: str) -> dict[str, object]:
    data = json.loads(text)
    assert isinstance(data, dict)
    for path, value in _strings(data):
        assert not NUMBER_LIKE.fullmatch(value), f"{path} is a string of numbers: {value!r}"
    return data


def test_number_like_detects_numbers_written_as_strings():
    # the check below must be able to fail: the old ``curves --json`` wrote "15, 50"
    for bad in ("15, 50", "0.93", "[1, 2]", "-1e-3", "nan"):
        assert NUMBER_LIKE.fullmatch(bad), bad
    for good in ("/tmp/x/run.csv", "sandy", "bias-ply", "paper", "ok"):
        assert not NUMBER_LIKE.fullmatch(good), good


def test_every_json_output_has_natural_types(capsys, tmp_path):
    log = tmp_path / "run.csv"
    willoughby_log(log)
    est = tmp_path / "est.csv"
    runs = {
        "peak": ["peak", "--bn", "10"],
        "predict": ["predict", "--slip", "0.1", "--sinkage-m", "0.015"],
        "fit-peak-models": ["fit-peak-models"],
        "curves": ["curves", "--bn", "15", "50", "--csv", tmp_path / "c.csv"],
        "estimate": ["estimate", log, "--out", est],
        "simulate": [
            "simulate",
            "--terrain",
            "sandy",
            "--duration-s",
            "2",
            "--out",
            tmp_path / "s.csv",
        ],
        "traverse": ["traverse", "--from-log", est, "--slope-deg", "5"],
    }
    outputs = {}
    for name, argv in runs.items():  # estimate before traverse: it reads est.csv
        result = run_cli(capsys, *argv, "--json")
        assert result.code == 0, (name, result.err)
        outputs[name] = _assert_natural_json(result.out)
    assert outputs["curves"]["mobility_numbers"] == [15.0, 50.0]
    assert outputs["curves"]["written"] == [str(tmp_path / "c.csv")]
    assert isinstance(outputs["estimate"]["samples"], int)
    assert isinstance(outputs["estimate"]["final"], dict)
    assert isinstance(outputs["simulate"]["columns"], list)
    assert outputs["simulate"]["plot"] is None
    assert isinstance(outputs["traverse"]["go"], bool)
    assert isinstance(outputs["traverse"]["probability_go"], float)


def test_curves_text_output_lists_the_mobility_numbers(capsys, tmp_path):
    out = run_cli(capsys, "curves", "--bn", "15", "50", "--csv", tmp_path / "c.csv").out
    assert re.search(r"^mobility_numbers\s+15, 50$", out, re.MULTILINE)


# -- an error from a flag names the flag ---------------------------------------
def _bad_flag_cases(tmp: Path) -> dict[str, tuple[list[object], str]]:
    log = tmp / "run.csv"  # written by the test
    predict = ["predict", "--slip", "0.1", "--sinkage-m", "0.01"]
    simulate = ["simulate", "--terrain", "sandy", "--duration-s", "1"]
    return {
        # h = 0.2 in the default preset: the library's check, named by the flag
        "deflection_above_h": ([*predict, "--deflection-m", "0.5"], "--deflection-m"),
        # the preset's deflection 0.018 above a new h: the flag given is named
        "section_height_below_deflection": (
            [*predict, "--section-height-m", "0.01"],
            "--section-height-m",
        ),
        "negative_load": ([*predict, "--load-kn", "-2"], "--load-kn"),
        "unknown_tire": ([*predict, "--tire", "slick"], "--tire"),
        "unknown_robot": ([*predict, "--robot", "nosuchbot"], "--robot"),
        "robot_file_missing": ([*predict, "--robot", tmp / "none.toml"], "--robot"),
        "forgetting": (["estimate", log, "--forgetting", "1.5"], "--forgetting"),
        "slow_forgetting": (["estimate", log, "--slow-forgetting", "2"], "--slow-forgetting"),
        "estimate_out_suffix": (["estimate", log, "--out", tmp / "est.txt"], "--out"),
        "estimate_out_is_log": (["estimate", log, "--out", log], "--out"),
        "slope_beyond_60": (["traverse", "--terrain", "firm", "--slope-deg", "75"], "--slope-deg"),
        "unknown_terrain": (["traverse", "--terrain", "mud", "--slope-deg", "5"], "--terrain"),
        "from_log_missing": (
            ["traverse", "--from-log", tmp / "no.csv", "--slope-deg", "5"],
            "--from-log",
        ),
        "unknown_scenario": (
            ["simulate", "--terrain", "moon", "--out", tmp / "r.csv"],
            "--terrain",
        ),
        "scenario_missing": (
            ["simulate", "--terrain", tmp / "no.toml", "--out", tmp / "r.csv"],
            "--terrain",
        ),
        "simulate_out_dir": ([*simulate, "--out", tmp / "nodir" / "r.csv"], "--out"),
        "simulate_plot_suffix": (
            [*simulate, "--out", tmp / "r.csv", "--plot", tmp / "r.gif"],
            "--plot",
        ),
        "curves_figure_suffix": (["curves", "--out", tmp / "f.gif"], "--out"),
        "reproduce_out_parent": (["reproduce", "--out", tmp / "no" / "such"], "--out"),
        "reproduce_seeds": (["reproduce", "--out", tmp / "r", "--seeds", "0"], "--seeds"),
    }


BAD_FLAG_CASES = list(_bad_flag_cases(Path("/nonexistent")))


@pytest.mark.parametrize("case", BAD_FLAG_CASES)
def test_a_bad_flag_value_is_named_in_the_one_line_error(capsys, tmp_path, case):
    (tmp_path / "run.csv").write_text("time_s,slip,sinkage_m\n0,0.1,0.015\n", encoding="utf-8")
    argv, flag = _bad_flag_cases(tmp_path)[case]
    before = snapshot(tmp_path)
    result = run_cli(capsys, *argv)
    line = assert_bad_input(result, mentions=[flag], directory=tmp_path, before=before)
    # the flag is named as the subject of the error, not merely quoted in a hint
    assert re.search(rf"(error: |argument ){re.escape(flag)}[ :]", line), line


def test_bad_override_message_keeps_the_library_reason(capsys, tmp_path):
    result = run_cli(
        capsys, "predict", "--slip", "0.1", "--sinkage-m", "0.01", "--deflection-m", "0.5"
    )
    assert result.err.strip() == (
        "terratrac: error: --deflection-m: must be in [0, section_height_m=0.2), got 0.5"
    )


# -- the flag <-> field table, for every kind of library error -----------------
def _args(**values: object) -> argparse.Namespace:
    base: dict[str, object] = {f.dest: None for f in ROBOT_FLAGS.flags}
    return argparse.Namespace(**(base | values))


@pytest.mark.parametrize(
    "error",
    [
        ConfigError("must be below the section height", key="tire.deflection_m"),  # schema
        InputError("must be below the section height", column="deflection_m"),  # a column
        ValueError("deflection_m must be below the section height"),  # a plain check
    ],
    ids=["config_key_path", "input_column", "value_error_message"],
)
def test_flag_table_names_the_flag_of_every_error_kind(error):
    mapped = ROBOT_FLAGS.error(error, _args(deflection_m=0.5))
    assert isinstance(mapped, ConfigError)
    assert mapped.key == "--deflection-m"
    assert str(mapped).startswith("--deflection-m: ")
    assert "must be below the section height" in str(mapped)


def test_flag_table_leaves_an_error_about_no_flag_alone():
    error = InputError("wheels must be an even number >= 2, got 3")
    assert ROBOT_FLAGS.error(error, _args(width_m=0.3)) is error
    plain = ROBOT_FLAGS.error(ValueError("something else"), _args())
    assert type(plain) is InputError
    assert str(plain) == "something else"


# -- start-up ------------------------------------------------------------------
def test_top_level_help_does_not_import_the_library(tmp_path):
    # reading the defaults imports the library; listing the commands must not
    code = (
        "import sys\n"
        "from terratrac.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('numpy', 'scipy', 'matplotlib', 'pyarrow') if m in sys.modules]\n"
        "print('heavy:' + ','.join(heavy))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[-1] == "heavy:"
