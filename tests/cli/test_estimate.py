"""End-to-end tests of ``terratrac estimate`` on CSV and Parquet drive logs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import (
    ESTIMATE_OUTPUT_COLUMNS,
    assert_bad_input,
    default_robot,
    ln_rci_noise_std,
    read_table,
    run_cli,
    snapshot,
    speed_slip_noise,
    willoughby_log,
    write_table,
)


@pytest.fixture
def slip_log(tmp_path) -> Path:
    path = tmp_path / "run.csv"
    willoughby_log(path)
    return path


def test_estimate_output_has_the_estimate_columns(capsys, tmp_path, slip_log):
    out = tmp_path / "est.csv"
    result = run_cli(capsys, "estimate", slip_log, "--out", out, "--json")
    assert result.code == 0
    table = read_table(out)
    for column in ESTIMATE_OUTPUT_COLUMNS:
        assert column in table, column
    assert len(table["time_s"]) == 400
    assert any(table["valid"])


def test_estimate_carries_extra_input_columns_through(capsys, tmp_path, slip_log):
    out = tmp_path / "est.csv"
    assert run_cli(capsys, "estimate", slip_log, "--out", out).code == 0
    table = read_table(out)
    assert table["true_rci_kpa"] == [200.0] * 400
    logged = read_table(slip_log)
    assert table["sinkage_m"] == logged["sinkage_m"]
    assert table["time_s"] == logged["time_s"]


@pytest.mark.parametrize("names", [("x_m", "y_m"), ("lat_deg", "lon_deg")])
def test_estimate_carries_the_position_columns_to_its_output(capsys, tmp_path, names):
    log = tmp_path / "run.csv"
    cols = willoughby_log(log)
    n = len(cols["time_s"])
    first = np.linspace(500_000.0, 500_004.0, n)
    second = np.full(n, 4_000_000.5)
    write_table(log, cols | {names[0]: first, names[1]: second})
    out = tmp_path / "est.csv"
    assert run_cli(capsys, "estimate", log, "--out", out).code == 0
    table = read_table(out)
    assert table[names[0]] == first.tolist()
    assert table[names[1]] == second.tolist()


def test_text_in_a_position_column_is_bad_input(capsys, tmp_path):
    log = tmp_path / "run.csv"
    cols = willoughby_log(log)
    lines = log.read_text().splitlines()
    body = [f"{row},{i}.0" for i, row in enumerate(lines[1:])]
    body[5] = lines[6] + ",east"
    log.write_text("\n".join([lines[0] + ",x_m", *body]) + "\n")
    result = run_cli(capsys, "estimate", log, "--out", tmp_path / "est.csv")
    assert result.code == 2
    assert "x_m" in result.err
    assert "'east'" in result.err
    assert len(cols["time_s"]) == len(body)


def test_estimate_json_summary_has_samples_valid_and_final(capsys, tmp_path, slip_log):
    result = run_cli(capsys, "estimate", slip_log, "--out", tmp_path / "est.csv", "--json")
    summary = result.json()
    assert summary["samples"] == 400
    assert 0 < summary["valid_samples"] <= 400
    assert isinstance(summary["final"], dict)
    assert math.isfinite(summary["final"]["rci_kpa"])


@pytest.mark.parametrize("form", ["physical", "paper"])
def test_estimate_traction_form_sets_the_braking_end(capsys, tmp_path, slip_log, form):
    # --traction-form reaches EstimatorConfig.traction_form: the locked wheel (physical,
    # the default) or the mirror of the driving peak (paper) in the braking columns.
    result = run_cli(
        capsys, "estimate", slip_log, "--out", tmp_path / "e.csv", "--traction-form", form, "--json"
    )
    final = result.json()["final"]
    if form == "paper":
        assert final["min_traction_kn"] == -final["max_traction_kn"]
        assert final["slip_peak_braking"] == -final["slip_peak"]
    else:
        assert final["slip_peak_braking"] == -1.0
        assert final["min_traction_kn"] < -2.0 * final["max_traction_kn"]  # Bn 10: 2.2 times


def _rci_tolerance(per_sample_std: float) -> float:
    # Tolerance on ln RCI of the final estimate, from the noise of the log. On
    # steady soil the estimator outputs an exponentially weighted mean of the
    # per-sample ln RCI (the slow filter, forgetting 0.99, or the fast one, 0.93,
    # when they disagree). In steady state such a mean of i.i.d. samples of std
    # sigma has std sigma * sqrt((1 - lam) / (1 + lam)); the fast filter is the
    # worst case (0.19 sigma). Five of those standard deviations: a correct
    # estimator fails with probability < 1e-6 (and the seed is fixed anyway).
    lam = 0.93
    return 5.0 * per_sample_std * math.sqrt((1 - lam) / (1 + lam))


def test_estimate_final_rci_within_noise_of_truth_from_slip_column(capsys, tmp_path):
    log = tmp_path / "run.csv"
    willoughby_log(log, rci_kpa=200.0, slip=0.1, slip_noise=0.002, sinkage_noise_rel=0.02, seed=1)
    summary = run_cli(capsys, "estimate", log, "--json").json()
    # Per-sample std of ln RCI from eq. 9: hypot(0.002 / (5 * 0.1), 0.6 * 0.02) = 0.0126.
    tol = _rci_tolerance(ln_rci_noise_std(0.1, 0.002, 0.02))
    assert 0.005 < tol < 0.02  # about 1 % of RCI: the check is not vacuous
    assert abs(math.log(summary["final"]["rci_kpa"] / 200.0)) < tol


def test_estimate_final_rci_within_noise_of_truth_from_speeds(capsys, tmp_path):
    log = tmp_path / "run.csv"
    cols = willoughby_log(log, speeds=True, slip=0.1, speed_noise=0.003, seed=2)
    assert "slip" not in cols
    out = tmp_path / "est.csv"
    summary = run_cli(capsys, "estimate", log, "--out", out, "--json").json()
    robot = default_robot()
    wheel = 1.0 / (robot.radius_m * 0.9)
    slip_std = speed_slip_noise(0.1, 1.0, wheel, 0.003)
    tol = _rci_tolerance(ln_rci_noise_std(0.1, slip_std, 0.02))
    assert abs(math.log(summary["final"]["rci_kpa"] / 200.0)) < tol
    # The slip column of the output is eq. 1 from the speeds.
    table = read_table(out)
    assert np.nanmean(table["slip"]) == pytest.approx(0.1, abs=5 * slip_std / math.sqrt(400))


def test_estimate_writes_parquet_output(capsys, tmp_path, slip_log):
    out = tmp_path / "est.parquet"
    assert run_cli(capsys, "estimate", slip_log, "--out", out).code == 0
    assert out.read_bytes()[:4] == b"PAR1"
    table = read_table(out)
    for column in (*ESTIMATE_OUTPUT_COLUMNS, "true_rci_kpa"):
        assert column in table, column
    csv_out = tmp_path / "est.csv"
    assert run_cli(capsys, "estimate", slip_log, "--out", csv_out).code == 0
    np.testing.assert_array_equal(
        np.asarray(table["rci_kpa"], dtype=float),
        np.asarray(read_table(csv_out)["rci_kpa"], dtype=float),
    )


def test_estimate_reads_parquet_log(capsys, tmp_path):
    log = tmp_path / "run.parquet"
    willoughby_log(log, seed=3)
    summary = run_cli(capsys, "estimate", log, "--json").json()
    assert summary["samples"] == 400
    assert summary["final"]["rci_kpa"] == pytest.approx(200.0, rel=0.02)


def test_estimate_text_output_shows_the_final_estimate(capsys, slip_log):
    result = run_cli(capsys, "estimate", slip_log)
    assert result.code == 0
    assert "valid_samples" in result.out
    assert "final:" in result.out
    assert "rci_kpa" in result.out


def test_estimate_no_informative_sample_exits_1_with_one_line(capsys, tmp_path):
    log = tmp_path / "still.csv"
    n = 50
    write_table(
        log,
        {
            "time_s": np.arange(n) * 0.01,
            "slip": np.zeros(n),
            "sinkage_m": np.full(n, 0.01),
        },
    )
    result = run_cli(capsys, "estimate", log, "--json")
    assert result.code == 1
    assert "Traceback" not in result.err
    assert len(result.err_lines) == 1
    assert str(log) in result.err
    summary = result.json()
    assert summary["valid_samples"] == 0
    assert summary["final"] is None


def _no_estimate_log(tmp_path: Path, case: str) -> Path:
    n = 60
    t = np.arange(n) * 0.01
    cols = {"time_s": t, "sinkage_m": np.full(n, 0.01), "slip": np.full(n, 0.1)}
    if case == "time_invalid":
        cols["time_s"] = np.full(n, np.nan)
    elif case == "standstill":
        del cols["slip"]
        cols["wheel_speed_radps"] = np.zeros(n)
        cols["body_speed_mps"] = np.zeros(n)
    elif case == "mixed":
        cols["sinkage_m"][: n // 2] = np.nan  # sensor faults, then a braking wheel
        cols["slip"][n // 2 :] = -0.2
    path = tmp_path / f"{case}.csv"
    write_table(path, cols)
    return path


@pytest.mark.parametrize("case", ["time_invalid", "standstill", "mixed"])
def test_exit_1_message_is_built_from_the_runs_reasons(capsys, tmp_path, case):
    # the counts in the message are the summary's own per-reason counts (computed by
    # the estimator), and the fixed "noise floor" text appears only where it is a reason
    log = _no_estimate_log(tmp_path, case)
    result = run_cli(capsys, "estimate", log, "--json")
    assert result.code == 1
    assert len(result.err_lines) == 1
    summary = result.json()
    assert summary["valid_samples"] == 0
    reasons = summary["reasons"]
    assert sum(reasons.values()) == summary["samples"] == 60
    message = result.err_lines[0]
    assert message.startswith(f"terratrac: {log}: no valid estimate: of 60 samples, ")
    for reason, count in reasons.items():
        assert f"{count} " in message
        assert f"({reason})" in message
    if "sinkage_below_noise" not in reasons:
        assert "noise floor" not in message
    expected = {"time_invalid": {"time_invalid"}, "standstill": {"standstill"}}.get(case)
    if expected is not None:
        assert set(reasons) == expected
    else:
        assert {"input_nonfinite", "braking"} <= set(reasons)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_estimate_carries_a_text_column_through(capsys, tmp_path, suffix):
    # a robot's log with a frame_id column: refused as a whole before, now carried
    log = tmp_path / "run.csv"
    cols = willoughby_log(log)
    frames = [f"wheel_{i % 3}" for i in range(len(cols["time_s"]))]
    text = log.read_text().splitlines()
    log.write_text(
        "\n".join(
            [text[0] + ",frame_id"] + [f"{r},{f}" for r, f in zip(text[1:], frames, strict=True)]
        )
        + "\n"
    )
    out = tmp_path / f"est{suffix}"
    result = run_cli(capsys, "estimate", log, "--out", out, "--json")
    assert result.code == 0, result.err
    table = read_table(out)
    assert list(table)[-2:] == ["true_rci_kpa", "frame_id"]
    assert table["frame_id"] == frames
    assert result.json()["valid_samples"] > 0


_SIGTERM_CHILD = """
import sys, time
from terratrac.cli import main
from terratrac.estimation.sinkage import OnlineEstimator

real = OnlineEstimator.update_many

def slow(self, *args, **kwargs):
    table = real(self, *args, **kwargs)
    print("ready", flush=True)  # the output's temporary file exists and holds rows
    time.sleep(60)
    return table

OnlineEstimator.update_many = slow
sys.exit(main(["estimate", sys.argv[1], "--out", sys.argv[2], "--no-progress"]))
"""


def test_sigterm_during_estimate_leaves_no_output_and_no_temporary(tmp_path):
    # systemd and `ros2 launch` stop with SIGTERM: like Ctrl-C, nothing is left behind
    import signal
    import subprocess
    import sys

    log = tmp_path / "run.csv"
    willoughby_log(log)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "est.csv"
    proc = subprocess.Popen(
        [sys.executable, "-c", _SIGTERM_CHILD, str(log), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None
    assert proc.stdout.readline().decode().strip() == "ready"
    assert len(list(out_dir.iterdir())) == 1  # the hidden temporary file
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM
    assert list(out_dir.iterdir()) == []
    assert proc.stderr is not None
    assert "Traceback" not in proc.stderr.read().decode()


def test_estimate_reads_a_csv_gz_log_like_the_plain_one(capsys, tmp_path, slip_log):
    import gzip

    packed = tmp_path / "run.csv.gz"
    packed.write_bytes(gzip.compress(slip_log.read_bytes()))
    plain = run_cli(capsys, "estimate", slip_log, "--json").json()
    from_gz = run_cli(capsys, "estimate", packed, "--json").json()
    assert from_gz.pop("input") == str(packed)
    assert plain.pop("input") == str(slip_log)
    assert from_gz == plain  # same rows, same estimator: bit for bit


def _cut_short(slip_log: Path) -> tuple[Path, Path]:
    """The log with its last line cut (a power loss), and the log of its complete rows."""
    lines = slip_log.read_text(encoding="utf-8").splitlines(keepends=True)
    complete = slip_log.with_name("complete.csv")
    complete.write_text("".join(lines[:-1]), encoding="utf-8")
    cut = slip_log.with_name("cut.csv")
    last = ",".join(lines[-1].split(",")[:2])  # time_s and slip written, then the power went
    cut.write_text("".join(lines[:-1]) + last, encoding="utf-8")
    return cut, complete


def test_a_log_with_a_cut_last_line_is_refused_naming_the_option(capsys, tmp_path, slip_log):
    cut, _ = _cut_short(slip_log)
    out = tmp_path / "est.csv"
    result = run_cli(capsys, "estimate", cut, "--out", out)
    assert result.code == 2
    (line,) = result.err_lines
    assert f"{cut}, line 401: expected 4 values, found" in line
    assert "it is the last line, cut short" in line
    assert "--drop-incomplete-last-row" in line
    assert not out.exists()


def test_drop_incomplete_last_row_estimates_the_complete_rows_and_says_so(
    capsys, tmp_path, slip_log
):
    cut, complete = _cut_short(slip_log)
    want = run_cli(capsys, "estimate", complete, "--out", tmp_path / "want.csv", "--json")
    got = run_cli(
        capsys, "estimate", cut, "--out", tmp_path / "got.csv", "--drop-incomplete-last-row"
    )
    assert got.code == 0, got.err
    assert (tmp_path / "got.csv").read_bytes() == (tmp_path / "want.csv").read_bytes()
    assert want.json()["samples"] == 399
    (line,) = got.err_lines
    assert line == (
        f"terratrac: warning: {cut}: line 401, the last, has 2 of 4 values (the log was cut "
        "short): dropped, the complete rows before it are read"
    )


def test_estimate_help_documents_drop_incomplete_last_row(capsys):
    result = run_cli(capsys, "estimate", "--help")
    assert result.code == 0
    assert "--drop-incomplete-last-row" in result.out
    assert "cut line elsewhere is still refused" in " ".join(result.out.split())


@pytest.mark.parametrize("wheels", ["one", "all"])
def test_estimate_carries_the_imu_columns_and_its_estimate_is_unchanged(capsys, tmp_path, wheels):
    """The IMU's specific force and pitch ride through; the estimate is that of the same log
    without them (the four-wheel log's loads are logged, so its pitch is not used)."""
    from terratrac.io.simulation_log import write_simulation_log
    from terratrac.simulation import load_scenario, simulate

    scenario = load_scenario("sandy", duration_s=4.0).with_overrides(
        log_torque=True, log_wheels=wheels
    )
    write_simulation_log(simulate(scenario), tmp_path / "plain.csv")
    write_simulation_log(simulate(scenario.with_overrides(log_imu=True)), tmp_path / "imu.csv")
    for name in ("plain", "imu"):
        code = run_cli(
            capsys, "estimate", tmp_path / f"{name}.csv", "--out", tmp_path / f"e_{name}.csv"
        )
        assert code.code == 0, code
    plain, imu = read_table(tmp_path / "e_plain.csv"), read_table(tmp_path / "e_imu.csv")
    logged = read_table(tmp_path / "imu.csv")
    assert imu["imu_accel_x_mps2"] == logged["imu_accel_x_mps2"]
    assert imu["pitch_deg"] == logged["pitch_deg"]
    for column, values in plain.items():
        if column != "pitch_deg":
            assert imu[column] == values, column


# -- positions from ROS 2 bags: an odometry's pose on the map, a NavSatFix ------------------------
def _position_bag(tmp_path: Path, store: str) -> Path:
    from io_bag_helpers import user_drive_messages, write_store_bag

    messages = user_drive_messages(store, seconds=4.0, positions=True)
    return write_store_bag(tmp_path / f"{store}_bag", messages, store)


def _map_flags(mapping: dict[str, str]) -> list[str]:
    return [arg for key, topic in mapping.items() for arg in ("--map", f"{key}={topic}")]


def _numbers(column: list[float | None]) -> np.ndarray:
    """A CSV column as floats, its empty cells NaN."""
    return np.array([math.nan if v is None else v for v in column], dtype=float)


@pytest.mark.parametrize("store", ["humble", "jazzy"])
def test_estimate_of_a_bag_carries_the_odometry_and_gps_positions(capsys, tmp_path, store):
    """x_m, y_m: the odometry's pose with its x axis north; lat_deg, lon_deg: the fixes."""
    from io_bag_helpers import (
        USER_FOUR_WHEEL_MAP,
        USER_NO_FIX,
        USER_OFFSET_M,
        user_fix,
        user_pose,
    )

    bag = _position_bag(tmp_path, store)
    out = tmp_path / "est.csv"
    flags = _map_flags({**USER_FOUR_WHEEL_MAP, "gps": "/fix"})
    origin = ("--odom-origin", "500000,4100000,90", "--sinkage-offset-m", str(USER_OFFSET_M))
    result = run_cli(capsys, "estimate", bag, *flags, *origin, "--out", out)
    assert result.code == 0, result
    assert "'/fix' has 1 of 21 messages without a fix" in result.err
    table = {
        k: _numbers(read_table(out)[k]) for k in ("time_s", "x_m", "y_m", "lat_deg", "lon_deg")
    }
    t_s = table["time_s"] + 0.004  # since the drive's start: the first sinkage stamp
    # the last row (4.004 s) is after the last odometry (4.000 s) and the last fix (3.803 s)
    assert np.isnan(table["x_m"][-1])
    assert np.isnan(table["lat_deg"][-1])
    x, y = user_pose(t_s[:-1])
    # heading 90: the frame's x axis is north and its y axis west
    np.testing.assert_allclose(table["x_m"][:-1], 500_000.0 - y, rtol=0, atol=1e-5)
    np.testing.assert_allclose(table["y_m"][:-1], 4_100_000.0 + x, rtol=0, atol=1e-5)
    # the fix without one (0.2 s apart, 3 ms after the drive's stamps) makes NaN the rows
    # it brackets; the others are the fixes interpolated
    lat, lon = user_fix(t_s)
    near = np.abs(t_s - (USER_NO_FIX * 0.2 + 0.003)) < 0.2
    fixed = ~near & (t_s <= 3.803)
    assert np.isnan(table["lat_deg"][near]).all()
    assert np.isnan(table["lon_deg"][near]).all()
    np.testing.assert_allclose(table["lat_deg"][fixed], lat[fixed], rtol=0, atol=1e-9)
    np.testing.assert_allclose(table["lon_deg"][fixed], lon[fixed], rtol=0, atol=1e-9)


def test_estimate_with_an_origin_and_no_position_key_places_the_body_speed_odometry(
    capsys, tmp_path
):
    from io_bag_helpers import USER_OFFSET_M, USER_ONE_WHEEL_MAP

    bag = _position_bag(tmp_path, "jazzy")
    tables = []
    for extra in ({}, {"position": "/odom"}):
        out = tmp_path / f"est{len(tables)}.csv"
        flags = [*_map_flags({**USER_ONE_WHEEL_MAP, **extra}), "--odom-origin", "10,20,0"]
        flags += ["--sinkage-offset-m", str(USER_OFFSET_M), "--out", str(out)]
        result = run_cli(capsys, "estimate", bag, *flags)
        assert result.code == 0, result
        tables.append(read_table(out))
    assert tables[0]["x_m"] == tables[1]["x_m"]
    assert tables[0]["y_m"] == tables[1]["y_m"]
    assert np.nanmin(_numbers(tables[0]["x_m"])) >= 10.0  # the drive goes east from x = 10 m


def test_estimate_of_a_bag_without_an_origin_writes_no_odometry_position(capsys, tmp_path):
    from io_bag_helpers import USER_OFFSET_M, USER_ONE_WHEEL_MAP

    out = tmp_path / "est.csv"
    flags = _map_flags(USER_ONE_WHEEL_MAP)
    bag = _position_bag(tmp_path, "humble")
    flags += ["--sinkage-offset-m", str(USER_OFFSET_M), "--out", str(out)]
    result = run_cli(capsys, "estimate", bag, *flags)
    assert result.code == 0, result
    assert not {"x_m", "y_m", "lat_deg", "lon_deg"} & set(read_table(out))


def test_a_gps_key_on_an_odometry_topic_is_one_line_and_exit_2(capsys, tmp_path):
    from io_bag_helpers import USER_ONE_WHEEL_MAP

    bag = _position_bag(tmp_path, "jazzy")
    before = snapshot(tmp_path)
    flags = _map_flags({**USER_ONE_WHEEL_MAP, "gps": "/odom"})
    result = run_cli(capsys, "estimate", bag, *flags, "--out", tmp_path / "est.csv")
    assert_bad_input(
        result,
        mentions=["'/odom'", "not supported for gps", "sensor_msgs/msg/NavSatFix"],
        directory=tmp_path,
        before=before,
    )


@pytest.mark.parametrize("text", ["500000,4100000", "1,2,east", "1,2,inf"])
def test_a_malformed_odom_origin_is_one_line_and_exit_2(capsys, tmp_path, text):
    from io_bag_helpers import USER_ONE_WHEEL_MAP

    bag = _position_bag(tmp_path, "jazzy")
    before = snapshot(tmp_path)
    flags = _map_flags(USER_ONE_WHEEL_MAP)
    result = run_cli(
        capsys, "estimate", bag, *flags, f"--odom-origin={text}", "--out", tmp_path / "est.csv"
    )
    assert_bad_input(
        result, mentions=["--odom-origin", "E,N,HEADING_DEG"], directory=tmp_path, before=before
    )


def test_an_odom_origin_without_an_odometry_is_one_line_and_exit_2(capsys, tmp_path):
    from io_bag_helpers import DRIVE_MAP, twist_drive_messages, write_bag

    bag = write_bag(tmp_path / "bag", twist_drive_messages())
    before = snapshot(tmp_path)
    result = run_cli(
        capsys,
        "estimate",
        bag,
        *_map_flags(DRIVE_MAP),
        "--odom-origin",
        "1,2,3",
        "--out",
        tmp_path / "est.csv",
    )
    assert_bad_input(
        result,
        mentions=["odometry origin", "body_speed '/odom' is geometry_msgs/msg/TwistStamped"],
        directory=tmp_path,
        before=before,
    )


def test_an_odom_origin_on_a_csv_log_is_one_line_and_exit_2(capsys, tmp_path, slip_log):
    before = snapshot(tmp_path)
    result = run_cli(
        capsys, "estimate", slip_log, "--odom-origin", "1,2,3", "--out", tmp_path / "est.csv"
    )
    assert_bad_input(
        result, mentions=[str(slip_log), "applies to ROS 2 bags"], directory=tmp_path, before=before
    )


def test_estimate_help_states_the_heading_convention(capsys):
    result = run_cli(capsys, "estimate", "--help")
    text = " ".join(result.out.split())
    assert "counter-clockwise from east (0 east, 90 north)" in text
    assert "--map gps=/fix" in text
