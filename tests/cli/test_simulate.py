"""End-to-end tests of ``terratrac simulate`` (the simulator of eq. 10-16 writing a drive log)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cli_helpers import (
    ESTIMATE_OUTPUT_COLUMNS,
    PNG_SIGNATURE,
    assert_bad_input,
    read_table,
    run_cli,
    snapshot,
)
from terratrac.simulation import load_scenario, simulate


def test_simulate_then_estimate(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    run = tmp_path / "run.csv"
    plot = tmp_path / "run.png"
    res = run_cli(
        capsys,
        "simulate",
        "--terrain",
        "sandy",
        "--duration-s",
        "6",
        "--seed",
        "3",
        "--out",
        run,
        "--plot",
        plot,
        "--json",
    )
    assert res.code == 0, res
    summary = res.json()
    assert summary["samples"] == 601
    assert summary["duration_s"] == pytest.approx(6.0)
    assert summary["output"] == str(run)
    assert summary["plot"] == str(plot)
    assert 0 < summary["mean_true_slip"] < 0.2
    assert plot.read_bytes().startswith(PNG_SIGNATURE)

    log = read_table(run)
    assert list(log)[:6] == [
        "time_s",
        "body_speed_mps",
        "wheel_speed_radps",
        "slip",
        "sinkage_m",
        "wheel_load_kn",
    ]
    # the same numbers as the library's simulation with that seed
    direct = simulate(load_scenario("sandy", duration_s=6.0, seed=3))
    assert np.array_equal(np.asarray(log["slip"]), direct.slip)

    est = tmp_path / "est.csv"
    res = run_cli(capsys, "estimate", run, "--out", est, "--json")
    assert res.code == 0, res
    out = read_table(est)
    assert set(ESTIMATE_OUTPUT_COLUMNS) <= set(out)
    assert "true_mu_peak" in out  # the truth is carried through
    valid = np.asarray(out["valid"], dtype=bool)
    assert valid.mean() > 0.8
    mu = np.asarray(out["mu_peak"], dtype=float)[valid]
    truth = np.asarray(out["true_mu_peak"], dtype=float)[valid]
    assert np.median(np.abs(mu - truth) / truth) < 0.05


def test_simulate_sensor_mode_parquet(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    run = tmp_path / "run.parquet"
    res = run_cli(
        capsys,
        "simulate",
        "--terrain",
        "firm",
        "--duration-s",
        "4",
        "--noise",
        "sensor",
        "--out",
        run,
    )
    assert res.code == 0, res
    assert "slip" not in read_table(run)
    est = tmp_path / "est.parquet"
    assert run_cli(capsys, "estimate", run, "--out", est).code in (0, 1)


def test_simulate_scenario_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from terratrac.simulation import scenario_to_toml

    path = tmp_path / "mine.toml"
    path.write_text(scenario_to_toml(load_scenario("grass", duration_s=2.0)), encoding="utf-8")
    res = run_cli(capsys, "simulate", "--terrain", path, "--out", tmp_path / "g.csv", "--json")
    assert res.code == 0, res
    assert res.json()["samples"] == 201


@pytest.mark.parametrize(
    ("args", "mentions"),
    [
        (["--terrain", "moon"], ["moon"]),
        (["--terrain", "missing.toml"], ["missing.toml"]),
        (["--terrain", "bad.toml"], ["bad.toml", "TOML"]),
        (["--terrain", "sandy", "--duration-s", "-1"], ["--duration-s"]),
        (["--terrain", "sandy", "--duration-s", "abc"], ["--duration-s"]),
        (["--terrain", "sandy", "--seed", "-2"], ["--seed"]),
        (["--terrain", "sandy", "--noise", "loud"], ["--noise"]),
        (["--terrain", "sandy", "--log-wheels", "three"], ["--log-wheels"]),
    ],
)
def test_simulate_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, args: list[str], mentions: list[str]
) -> None:
    (tmp_path / "bad.toml").write_text("name = [\n", encoding="utf-8")
    before = snapshot(tmp_path)
    res = run_cli(
        capsys,
        "simulate",
        *[str(tmp_path / a) if a.endswith(".toml") else a for a in args],
        "--duration-s" if "--duration-s" not in args else "--seed",
        "1",
        "--out",
        tmp_path / "run.csv",
        "--plot",
        tmp_path / "run.png",
    )
    assert_bad_input(res, mentions=mentions, directory=tmp_path, before=before)


@pytest.mark.parametrize(
    ("out", "plot", "mentions"),
    [
        ("run.txt", None, ["run.txt"]),
        ("nodir/run.csv", None, ["nodir"]),
        ("run.csv", "run.gif", ["run.gif"]),
        ("run.csv", "nodir/run.png", ["nodir"]),
    ],
)
def test_simulate_bad_outputs(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    out: str,
    plot: str | None,
    mentions: list[str],
) -> None:
    before = snapshot(tmp_path)
    extra = [] if plot is None else ["--plot", tmp_path / plot]
    res = run_cli(
        capsys,
        "simulate",
        "--terrain",
        "sandy",
        "--duration-s",
        "1",
        "--out",
        tmp_path / out,
        *extra,
    )
    assert_bad_input(res, mentions=mentions, directory=tmp_path, before=before)


@pytest.mark.parametrize("name", ["simulate", "reproduce"])
def test_help_has_an_example(capsys: pytest.CaptureFixture[str], name: str) -> None:
    res = run_cli(capsys, name, "--help")
    assert res.code == 0
    assert "example:" in res.out
    assert f"terratrac {name} " in res.out


COAST_DOWN = """
name = "coast"
duration_s = 1.0
initial_speed_mps = 2.0
[torque_profile]
time_s = [0.0]
torque_nm = [0.0]
[terrain]
segments = [{ start_m = 0.0, rci_kpa = 200.0 }]
"""


def test_simulate_open_loop_coast_down_from_a_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    # anyone can check the physics from the command line; on sand a coast-down
    # from 2 m/s loses ~g * 0.14 = 1.35 m/s per second (tests/simulation check the 5 %)
    path = tmp_path / "coast.toml"
    path.write_text(COAST_DOWN, encoding="utf-8")
    out = tmp_path / "coast.csv"
    res = run_cli(capsys, "simulate", "--terrain", path, "--out", out, "--json")
    assert res.code == 0, res
    summary = res.json()
    assert summary["traction_form"] == "physical"
    assert summary["immobilised_s"] is None
    assert summary["motor_work_j"] == 0.0  # no torque, no work
    assert summary["energy_residual"] < 1e-3
    log = read_table(out)
    speed = np.asarray(log["true_body_speed_mps"])
    assert speed[0] == pytest.approx(2.0)
    assert 0.5 < speed[-1] < 0.8


def test_simulate_refuses_a_scenario_with_both_profiles(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "both.toml"
    path.write_text(
        COAST_DOWN + "[speed_profile]\ntime_s = [0.0]\nspeed_mps = [1.0]\n", encoding="utf-8"
    )
    before = snapshot(tmp_path)
    assert_bad_input(
        run_cli(capsys, "simulate", "--terrain", path, "--out", tmp_path / "x.csv"),
        mentions=["both.toml", "speed_profile"],
        directory=tmp_path,
        before=before,
    )


MUD_TRACTION = """
[ground.traction]
radius_m = 0.35
width_m = 0.25
load_kn = 2.45
[ground.traction.soil]
n = 1.0
k_c_kn_per_m_n_plus_1 = 0.0
k_phi_kn_per_m_n_plus_2 = 1.0
cohesion_kpa = 0.0
friction_angle_deg = 20.0
shear_modulus_m = 0.01
name = "mud"
"""
"""A Bekker-Wong soil that cannot carry the wheel's load (the rim would sink past the axle)."""


def test_a_traction_table_soil_that_cannot_carry_the_load_is_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "mud.toml"
    path.write_text(COAST_DOWN + MUD_TRACTION, encoding="utf-8")
    before = snapshot(tmp_path)
    assert_bad_input(
        run_cli(capsys, "simulate", "--terrain", path, "--out", tmp_path / "x.csv"),
        mentions=["traction table", "mud", "does not carry"],
        directory=tmp_path,
        before=before,
    )


def test_traction_control_of_an_open_loop_scenario_is_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "coast.toml"
    path.write_text(COAST_DOWN, encoding="utf-8")
    before = snapshot(tmp_path)
    argv = ["simulate", "--terrain", path, "--controller", "traction", "--out", tmp_path / "x.csv"]
    assert_bad_input(
        run_cli(capsys, *argv),
        mentions=["coast.toml", "--controller traction", "torque profile"],
        directory=tmp_path,
        before=before,
    )


def test_simulate_four_wheels_with_torque(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    run = tmp_path / "four.csv"
    args = ["--terrain", "sandy", "--duration-s", "3", "--seed", "2", "--noise", "sensor"]
    res = run_cli(capsys, "simulate", *args, "--log-torque", "--log-wheels", "all", "--out", run)
    assert res.code == 0, res
    log = read_table(run)
    scenario = load_scenario("sandy", duration_s=3.0, seed=2, noise_mode="sensor")
    direct = simulate(scenario.with_overrides(log_torque=True, log_wheels="all")).log_columns()
    assert list(log) == list(direct)
    for pos in ("fl", "fr", "rl", "rr"):
        for name in ("wheel_speed_radps", "wheel_torque_nm", "motor_current_a", "sinkage_m"):
            key = f"{name}_{pos}"
            # the CSV writes floats with repr's round trip: the same floats back
            assert np.array_equal(np.asarray(log[key], dtype=float), direct[key]), key


def test_simulate_log_torque_on_one_wheel(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    run = tmp_path / "one.csv"
    res = run_cli(
        capsys, "simulate", "--terrain", "firm", "--duration-s", "2", "--log-torque", "--out", run
    )
    assert res.code == 0, res
    log = read_table(run)
    assert {"wheel_torque_nm", "motor_current_a", "true_torque_nm"} <= set(log)
    assert not any(c.endswith("_fl") for c in log)
    # without the switch the preset's layout: no torque
    plain = tmp_path / "plain.csv"
    res = run_cli(capsys, "simulate", "--terrain", "firm", "--duration-s", "2", "--out", plain)
    assert res.code == 0, res
    assert "wheel_torque_nm" not in read_table(plain)


def test_simulate_log_imu_with_a_bias_from_the_command_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "imu.csv"
    imu = ["--log-imu", "--imu-accel-bias-mps2", "0.5", "--imu-accel-noise-mps2", "0"]
    res = run_cli(capsys, "simulate", "--terrain", "sandy", "--duration-s", "1", *imu, "--out", out)
    assert res.code == 0, res
    log = read_table(out)
    bias = np.subtract(log["imu_accel_x_mps2"], log["true_imu_accel_x_mps2"])
    np.testing.assert_allclose(bias, 0.5, atol=1e-12)
    assert "pitch_deg" in log


def test_simulate_negative_imu_noise_names_the_flag(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "x.csv"
    res = run_cli(
        capsys, "simulate", "--terrain", "sandy", "--imu-pitch-noise-deg", "-1", "--out", out
    )
    assert res.code == 2
    assert "--imu-pitch-noise-deg" in res.err
    assert not out.exists()


def _probed_slip(capsys: pytest.CaptureFixture[str], out: Path, *probe: str) -> np.ndarray:
    """Simulate 7 s of ``sandy`` under the probe with the flags; the front-left true slip."""
    res = run_cli(
        capsys, "simulate", "--terrain", "sandy", "--duration-s", "7", "--controller", "probe",
        *probe, "--out", out,
    )  # fmt: skip
    assert res.code == 0, res
    return np.asarray(read_table(out)["true_slip"])  # the front-left wheel, probed first


def test_simulate_with_the_slip_probe(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    probe = ("--probe-depth", "0.55", "--probe-duration-s", "1.2")
    slip = _probed_slip(capsys, tmp_path / "probe.csv", *probe)
    # a 0.7 s ramp from 5 s (the default 0.5 s hold kept), then 5.8-6.2 s held at the depth
    assert slip[580:620].mean() == pytest.approx(0.55, abs=0.01)
    assert slip[650:].max() < 0.5  # back under traction control


def test_simulate_sets_the_probes_ramp(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    probe = ("--probe-duration-s", "1.5", "--probe-ramp-s", "0.5")
    slip = _probed_slip(capsys, tmp_path / "probe.csv", *probe)
    assert slip[560:640].mean() == pytest.approx(0.6, abs=0.01)  # held from 5.5 s, to 6.5 s


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--probe-depth", "0.5"], "--probe-depth: only with --controller probe"),
        (
            ["--controller", "probe", "--probe-ramp-s", "3"],
            "--probe-ramp-s: probe ramp_s must be in",
        ),
        (["--controller", "probe", "--probe-depth", "1.5"], "--probe-depth: probe depth must be"),
        (["--controller", "probe", "--probe-period-s", "1"], "--probe-period-s: probe period_s"),
    ],
)
def test_simulate_bad_probe_flags(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, flags: list[str], words: str
) -> None:
    out = tmp_path / "x.csv"
    res = run_cli(capsys, "simulate", "--terrain", "sandy", *flags, "--out", out)
    assert res.code == 2
    assert words in res.err
    assert not out.exists()
