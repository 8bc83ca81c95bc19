"""End-to-end tests of the ``terratrac`` command line.

Most tests drive ``terratrac.cli.main(argv)`` in-process (fast, output via capsys);
a few run ``python -m terratrac`` in a subprocess to prove that the exit codes are
real process exit codes and that no traceback reaches stderr.
"""

from __future__ import annotations

import math
import os
import stat
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import (
    ESTIMATE_OUTPUT_COLUMNS,
    PNG_SIGNATURE,
    assert_bad_input,
    default_robot,
    ln_rci_noise_std,
    read_table,
    run_cli,
    run_subprocess,
    snapshot,
    speed_slip_noise,
    willoughby_log,
    write_table,
)
from terratrac.cli import build_parser
from terratrac.models.brixius import (
    fit_peak_models,
    friction_coefficient,
    mobility_number,
    paper_peak_friction,
    paper_peak_slip,
    traction_peak,
)
from terratrac.models.coefficients import COEFFICIENT_SETS
from terratrac.models.willoughby import rci_from_sinkage, willoughby_sinkage

PEAK_KEYS = {
    "mobility_number",
    "mu_peak",
    "slip_peak",
    "mu_peak_braking",
    "slip_peak_braking",
    "mu_peak_paper",
    "slip_peak_paper",
}
PREDICT_KEYS = {
    "rci_kpa",
    "mobility_number",
    "mu_peak",
    "slip_peak",
    "max_traction_kn",
    "min_traction_kn",
}
FIT_KEYS = {"mu_a", "mu_b", "slip_a", "slip_b", "max_rel_error_mu", "max_rel_error_slip"}


def _default_sinkage(rci_kpa: float, slip: float) -> float:
    robot = default_robot()
    t = robot.tire
    return float(
        willoughby_sinkage(
            rci_kpa,
            slip,
            robot.wheel_load_kn,
            t.width_m,
            t.diameter_m,
            t.section_height_m,
            t.deflection_m,
        )
    )


# -- peak ------------------------------------------------------------------------
def test_peak_json_has_documented_keys(capsys):
    result = run_cli(capsys, "peak", "--bn", 10, "--json")
    assert result.code == 0
    assert result.err == ""
    assert set(result.json()) >= PEAK_KEYS


def test_peak_json_exact_peak_matches_library(capsys):
    data = run_cli(capsys, "peak", "--bn", 10, "--json").json()
    peak = traction_peak(10.0)
    assert data["mobility_number"] == 10.0
    assert data["mu_peak"] == pytest.approx(peak.mu_peak, rel=1e-12)
    assert data["slip_peak"] == pytest.approx(peak.slip_peak, rel=1e-12)
    assert data["mu_peak_braking"] == pytest.approx(-peak.mu_peak, rel=1e-12)
    assert data["slip_peak_braking"] == pytest.approx(-peak.slip_peak, rel=1e-12)


def test_peak_json_paper_regressions_match_eq6_eq7_by_hand(capsys):
    data = run_cli(capsys, "peak", "--bn", 10, "--json").json()
    assert data["mu_peak_paper"] == pytest.approx(0.932 * 10 / (9.557 + 10), rel=1e-12)
    assert data["slip_peak_paper"] == pytest.approx(0.6943 * 10 / (6.0487 + 10), rel=1e-12)
    assert data["mu_peak_paper"] == pytest.approx(paper_peak_friction(10.0), rel=1e-12)
    assert data["slip_peak_paper"] == pytest.approx(paper_peak_slip(10.0), rel=1e-12)


def test_peak_radial_ply_uses_radial_coefficients(capsys):
    data = run_cli(capsys, "peak", "--bn", 10, "--tire", "radial-ply", "--json").json()
    expected = traction_peak(10.0, COEFFICIENT_SETS["radial-ply"])
    assert data["mu_peak"] == pytest.approx(expected.mu_peak, rel=1e-12)
    assert data["mu_peak"] != pytest.approx(traction_peak(10.0).mu_peak, rel=1e-6)


def test_peak_text_output_lists_the_values(capsys):
    result = run_cli(capsys, "peak", "--bn", 10)
    assert result.code == 0
    assert "mu_peak" in result.out
    assert f"{traction_peak(10.0).mu_peak:.6g}" in result.out


# -- predict ---------------------------------------------------------------------
def test_predict_json_has_documented_keys(capsys):
    result = run_cli(capsys, "predict", "--slip", 0.1, "--sinkage-m", 0.015, "--json")
    assert result.code == 0
    assert set(result.json()) >= PREDICT_KEYS


def test_predict_round_trip_recovers_rci_200_for_default_robot(capsys):
    z = _default_sinkage(200.0, 0.1)
    data = run_cli(capsys, "predict", "--slip", 0.1, "--sinkage-m", repr(z), "--json").json()
    assert data["rci_kpa"] == pytest.approx(200.0, rel=1e-9)
    robot = default_robot()
    t, load = robot.tire, robot.wheel_load_kn
    bn = mobility_number(200.0, t.width_m, t.diameter_m, load, t.section_height_m, t.deflection_m)
    assert data["mobility_number"] == pytest.approx(bn, rel=1e-9)
    # The preset is built so that Bn is about 0.05 RCI (to 0.1 %) at the static load.
    assert data["mobility_number"] == pytest.approx(10.0, rel=2e-3)
    peak = traction_peak(data["mobility_number"])
    assert data["mu_peak"] == pytest.approx(peak.mu_peak, rel=1e-9)
    assert data["slip_peak"] == pytest.approx(peak.slip_peak, rel=1e-9)
    assert data["max_traction_kn"] == pytest.approx(peak.mu_peak * load, rel=1e-9)
    assert data["min_traction_kn"] == pytest.approx(-data["max_traction_kn"], rel=1e-12)


def test_predict_load_override_scales_rci_and_traction_but_not_bn(capsys):
    # RCI from eq. 9 is proportional to W and Bn (eq. 2) to RCI / W, so at the same
    # measured slip and sinkage doubling the load doubles RCI and the traction.
    args = ("predict", "--slip", 0.1, "--sinkage-m", 0.015, "--json")
    base = run_cli(capsys, *args).json()
    heavy = run_cli(capsys, *args, "--load-kn", 2 * base["load_kn"]).json()
    assert heavy["rci_kpa"] == pytest.approx(2 * base["rci_kpa"], rel=1e-12)
    assert heavy["mobility_number"] == pytest.approx(base["mobility_number"], rel=1e-12)
    assert heavy["max_traction_kn"] == pytest.approx(2 * base["max_traction_kn"], rel=1e-12)


def test_predict_width_override_matches_library(capsys):
    result = run_cli(
        capsys, "predict", "--slip", 0.1, "--sinkage-m", 0.015, "--width-m", 0.4, "--json"
    )
    data = result.json()
    t = default_robot().tire
    w = default_robot().wheel_load_kn
    rci = rci_from_sinkage(0.015, 0.1, w, 0.4, t.diameter_m, t.section_height_m, t.deflection_m)
    bn = mobility_number(rci, 0.4, t.diameter_m, w, t.section_height_m, t.deflection_m)
    assert data["rci_kpa"] == pytest.approx(rci, rel=1e-12)
    assert data["mobility_number"] == pytest.approx(bn, rel=1e-12)
    base = run_cli(capsys, "predict", "--slip", 0.1, "--sinkage-m", 0.015, "--json").json()
    assert data["rci_kpa"] < base["rci_kpa"]  # a wider tire sinks less on the same soil


def test_predict_robot_toml_file_equals_the_load_override(capsys, tmp_path):
    robot_file = tmp_path / "heavy.toml"
    robot_file.write_text(
        'name = "heavy"\nmass_kg = 2000.0\nwheels = 4\n\n'
        "[tire]\nwidth_m = 0.25\ndiameter_m = 0.70\nsection_height_m = 0.20\n"
        "deflection_m = 0.018\n",
        encoding="utf-8",
    )
    args = ("predict", "--slip", 0.1, "--sinkage-m", 0.015, "--json")
    from_file = run_cli(capsys, *args, "--robot", robot_file).json()
    load = 2000.0 * 9.81 / 4 / 1000.0
    assert from_file["load_kn"] == pytest.approx(load, rel=1e-12)
    by_flag = run_cli(capsys, *args, "--load-kn", repr(load)).json()
    for key in PREDICT_KEYS:
        assert from_file[key] == pytest.approx(by_flag[key], rel=1e-12), key


def test_predict_radial_ply_changes_the_peak_not_the_soil(capsys):
    args = ("predict", "--slip", 0.1, "--sinkage-m", 0.015, "--json")
    bias = run_cli(capsys, *args).json()
    radial = run_cli(capsys, *args, "--tire", "radial-ply").json()
    assert radial["rci_kpa"] == pytest.approx(bias["rci_kpa"], rel=1e-12)
    assert radial["mobility_number"] == pytest.approx(bias["mobility_number"], rel=1e-12)
    expected = traction_peak(radial["mobility_number"], COEFFICIENT_SETS["radial-ply"])
    assert radial["mu_peak"] == pytest.approx(expected.mu_peak, rel=1e-12)
    assert radial["mu_peak"] != pytest.approx(bias["mu_peak"], rel=1e-6)


# -- fit-peak-models -------------------------------------------------------------
def test_fit_peak_models_json_has_documented_keys(capsys):
    result = run_cli(capsys, "fit-peak-models", "--bn-min", 10, "--bn-max", 100, "--json")
    assert result.code == 0
    assert set(result.json()) >= FIT_KEYS


def test_fit_peak_models_json_matches_library_fit(capsys):
    data = run_cli(capsys, "fit-peak-models", "--bn-min", 10, "--bn-max", 100, "--json").json()
    fit = fit_peak_models(10.0, 100.0).to_dict()
    for key in FIT_KEYS:
        assert data[key] == pytest.approx(fit[key], rel=1e-9), key
    assert 0 <= data["max_rel_error_slip"] < 0.1


def test_fit_peak_models_inverted_range_is_bad_input(capsys, tmp_path):
    before = snapshot(tmp_path)
    result = run_cli(capsys, "fit-peak-models", "--bn-min", 100, "--bn-max", 10)
    assert_bad_input(result, mentions=["--bn-min"], directory=tmp_path, before=before)


# -- curves ----------------------------------------------------------------------
def test_curves_writes_a_png_figure(capsys, tmp_path):
    fig = tmp_path / "fig.png"
    result = run_cli(capsys, "curves", "--bn", 15, 50, "--out", fig)
    assert result.code == 0
    data = fig.read_bytes()
    assert len(data) > 1000
    assert data.startswith(PNG_SIGNATURE)


def test_curves_csv_has_slip_and_one_column_per_bn(capsys, tmp_path):
    pts = tmp_path / "pts.csv"
    result = run_cli(capsys, "curves", "--bn", 15, 50, "--out", tmp_path / "f.png", "--csv", pts)
    assert result.code == 0
    table = read_table(pts)
    assert next(iter(table)) == "slip"
    mu_columns = [c for c in table if c != "slip"]
    assert len(mu_columns) == 2
    slip = np.asarray(table["slip"])
    assert slip[0] == 0.0
    assert slip[-1] == 1.0
    for column, bn in zip(mu_columns, (15.0, 50.0), strict=True):
        assert f"{bn:g}" in column
        np.testing.assert_allclose(table[column], friction_coefficient(slip, bn), rtol=1e-12)


def test_curves_without_any_output_is_bad_input(capsys, tmp_path):
    before = snapshot(tmp_path)
    result = run_cli(capsys, "curves", "--bn", 15)
    assert_bad_input(result, mentions=["--out"], directory=tmp_path, before=before)


def test_curves_unsupported_figure_suffix_is_bad_input(capsys, tmp_path):
    before = snapshot(tmp_path)
    fig = tmp_path / "fig.txt"
    result = run_cli(capsys, "curves", "--bn", 15, "--out", fig)
    assert_bad_input(result, mentions=[str(fig)], directory=tmp_path, before=before)


def test_curves_bad_figure_suffix_leaves_no_csv_behind(capsys, tmp_path):
    before = snapshot(tmp_path)
    fig = tmp_path / "fig.txt"
    result = run_cli(capsys, "curves", "--bn", 15, "--out", fig, "--csv", tmp_path / "pts.csv")
    assert_bad_input(result, mentions=[str(fig)], directory=tmp_path, before=before)


def test_curves_figure_file_mode_follows_umask_like_csv(capsys, tmp_path):
    fig, pts = tmp_path / "fig.png", tmp_path / "pts.csv"
    assert run_cli(capsys, "curves", "--bn", 15, "--out", fig, "--csv", pts).code == 0
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(pts.stat().st_mode) == 0o666 & ~mask
    assert stat.S_IMODE(fig.stat().st_mode) == 0o666 & ~mask


def test_curves_csv_keeps_one_column_per_bn_even_for_close_values(capsys, tmp_path):
    pts = tmp_path / "pts.csv"
    assert run_cli(capsys, "curves", "--bn", 10, "10.0000001", "--csv", pts).code == 0
    assert len(read_table(pts)) == 3


# -- estimate --------------------------------------------------------------------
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


def test_estimate_json_summary_has_samples_valid_and_final(capsys, tmp_path, slip_log):
    result = run_cli(capsys, "estimate", slip_log, "--out", tmp_path / "est.csv", "--json")
    summary = result.json()
    assert summary["samples"] == 400
    assert 0 < summary["valid_samples"] <= 400
    assert isinstance(summary["final"], dict)
    assert math.isfinite(summary["final"]["rci_kpa"])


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


# -- bad input -------------------------------------------------------------------
GOOD_HEADER = "time_s,slip,sinkage_m\n"
GOOD_ROWS = "".join(f"{i * 0.01:.2f},0.1,0.015\n" for i in range(20))

Case = Callable[[Path], tuple[list[object], list[str]]]


def _log(tmp: Path, text: str | bytes, name: str = "run.csv") -> Path:
    path = tmp / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def _estimate(log: Path, *extra: object) -> list[object]:
    return ["estimate", log, "--out", log.parent / "est.csv", *extra]


def _missing_file(tmp):
    log = tmp / "nope.csv"
    return _estimate(log), [str(log), "not found"]


def _input_directory_missing(tmp):
    log = tmp / "nodir" / "run.csv"
    return _estimate(log), [str(log)]


def _out_directory_missing(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    out = tmp / "nodir" / "est.csv"
    return ["estimate", log, "--out", out], [str(out), "does not exist"]


def _empty_file(tmp):
    log = _log(tmp, "")
    return _estimate(log), [str(log), "empty"]


def _header_only(tmp):
    log = _log(tmp, GOOD_HEADER)
    return _estimate(log), [str(log), "no data rows"]


def _semicolon_delimiter(tmp):
    log = _log(tmp, GOOD_HEADER.replace(",", ";") + GOOD_ROWS.replace(",", ";"))
    return _estimate(log), [str(log), "line 1", "delimiter"]


def _missing_column(tmp):
    log = _log(tmp, "time_s,slip\n0,0.1\n0.01,0.1\n")
    return _estimate(log), [str(log), "missing column 'sinkage_m'"]


def _misspelled_column(tmp):
    log = _log(tmp, GOOD_HEADER.replace("sinkage_m", "sinkge_m") + GOOD_ROWS)
    return _estimate(log), [str(log), "'sinkage_m'", "did you mean 'sinkge_m'"]


def _misspelled_speed_column(tmp):
    text = "time_s,body_speed_mps,wheel_speed_rads,sinkage_m\n0,1,3.2,0.015\n0.01,1,3.2,0.015\n"
    log = _log(tmp, text)
    return _estimate(log), [str(log), "'wheel_speed_radps'", "did you mean 'wheel_speed_rads'"]


def _non_numeric_cell(tmp):
    rows = GOOD_ROWS.splitlines(keepends=True)
    rows[2] = "0.02,abc,0.015\n"  # file line 4: the header is line 1
    log = _log(tmp, GOOD_HEADER + "".join(rows))
    return _estimate(log), [str(log), "line 4", "column 'slip'", "'abc'"]


def _non_numeric_cell_after_first_block(tmp):
    # ~1.3 MB: the bad cell is beyond pyarrow's first 1 MB block.
    rows = [f"{i * 0.01:.2f},0.1,0.015\n" for i in range(80_000)]
    rows[70_000] = "700.00,0.1,1.2.3\n"
    log = _log(tmp, GOOD_HEADER + "".join(rows))
    return _estimate(log), [str(log), "line 70002", "column 'sinkage_m'", "'1.2.3'"]


def _ragged_row(tmp):
    rows = GOOD_ROWS.splitlines(keepends=True)
    rows[5] = "0.05,0.1\n"  # file line 7
    log = _log(tmp, GOOD_HEADER + "".join(rows))
    return _estimate(log), [str(log), "line 7"]


def _binary_file(tmp):
    log = _log(tmp, PNG_SIGNATURE + bytes(range(256)) * 4)
    return _estimate(log), [str(log), "binary"]


def _not_utf8_file(tmp):
    log = _log(tmp, b"time_s,slip,sinkage_m\n" + b"\xff\xfe\xe9\xe8" * 10 + b"\n")
    return _estimate(log), [str(log), "UTF-8"]


def _text_not_a_log(tmp):
    log = _log(tmp, "# My robot\n\nSome notes, not data.\n")
    return _estimate(log), [str(log)]


def _parquet_named_csv(tmp):
    import pyarrow as pa
    import pyarrow.parquet as pq

    log = tmp / "run.csv"
    pq.write_table(pa.table({"time_s": [0.0], "slip": [0.1], "sinkage_m": [0.01]}), log)
    return _estimate(log), [str(log), "Parquet"]


def _negative_width(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    return _estimate(log, "--width-m", "-1"), ["--width-m", "-1"]


def _unknown_robot_preset(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    return _estimate(log, "--robot", "nosuchbot"), ["nosuchbot"]


def _robot_toml_bad_value(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    robot = _log(tmp, 'mass_kg = "heavy"\n', name="robot.toml")
    return _estimate(log, "--robot", robot), [str(robot), "heavy"]


def _robot_toml_negative_tire_width(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    robot = _log(tmp, "[tire]\nwidth_m = -0.25\n", name="robot.toml")
    return _estimate(log, "--robot", robot), [str(robot), "width_m"]


def _robot_toml_syntax_error(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    robot = _log(tmp, "mass_kg = \n", name="robot.toml")
    return _estimate(log, "--robot", robot), [str(robot), "line 1"]


def _robot_toml_missing(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    robot = tmp / "nodir" / "robot.toml"
    return _estimate(log, "--robot", robot), [str(robot), "not found"]


def _forgetting_above_one(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    return _estimate(log, "--forgetting", "1.5"), ["--forgetting", "1.5"]


def _out_unsupported_suffix(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    out = tmp / "est.txt"
    return ["estimate", log, "--out", out], [str(out), ".txt"]


def _out_equals_input(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    return ["estimate", log, "--out", log], [str(log), "overwrite"]


def _out_equals_input_other_spelling(tmp):
    log = _log(tmp, GOOD_HEADER + GOOD_ROWS)
    (tmp / "sub").mkdir()
    out = tmp / "sub" / ".." / "run.csv"
    return ["estimate", log, "--out", out], [str(out), "overwrite"]


def _predict_deflection_above_section_height(tmp):
    return ["predict", "--slip", "0.1", "--sinkage-m", "0.01", "--deflection-m", "0.3"], [
        "deflection_m"
    ]


def _predict_slip_above_one(tmp):
    return ["predict", "--slip", "1.5", "--sinkage-m", "0.01"], ["--slip", "1.5"]


def _peak_non_numeric_bn(tmp):
    return ["peak", "--bn", "ten"], ["--bn", "ten"]


BAD_INPUT_CASES: dict[str, Case] = {
    "missing_file": _missing_file,
    "input_directory_missing": _input_directory_missing,
    "out_directory_missing": _out_directory_missing,
    "empty_file": _empty_file,
    "header_only": _header_only,
    "semicolon_delimiter": _semicolon_delimiter,
    "missing_column": _missing_column,
    "misspelled_column": _misspelled_column,
    "misspelled_speed_column": _misspelled_speed_column,
    "non_numeric_cell": _non_numeric_cell,
    "non_numeric_cell_after_first_block": _non_numeric_cell_after_first_block,
    "ragged_row": _ragged_row,
    "binary_file": _binary_file,
    "not_utf8_file": _not_utf8_file,
    "text_not_a_log": _text_not_a_log,
    "parquet_named_csv": _parquet_named_csv,
    "negative_width": _negative_width,
    "unknown_robot_preset": _unknown_robot_preset,
    "robot_toml_bad_value": _robot_toml_bad_value,
    "robot_toml_negative_tire_width": _robot_toml_negative_tire_width,
    "robot_toml_syntax_error": _robot_toml_syntax_error,
    "robot_toml_missing": _robot_toml_missing,
    "forgetting_above_one": _forgetting_above_one,
    "out_unsupported_suffix": _out_unsupported_suffix,
    "out_equals_input": _out_equals_input,
    "out_equals_input_other_spelling": _out_equals_input_other_spelling,
    "predict_deflection_above_section_height": _predict_deflection_above_section_height,
    "predict_slip_above_one": _predict_slip_above_one,
    "peak_non_numeric_bn": _peak_non_numeric_bn,
}


@pytest.mark.parametrize("case", list(BAD_INPUT_CASES))
def test_bad_input_exits_2_with_one_line_and_no_output(capsys, tmp_path, case):
    args, mentions = BAD_INPUT_CASES[case](tmp_path)
    before = snapshot(tmp_path)
    result = run_cli(capsys, *args)
    assert_bad_input(result, mentions=mentions, directory=tmp_path, before=before)
    assert not (tmp_path / "est.csv").exists()


# -- help ------------------------------------------------------------------------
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


# -- real processes --------------------------------------------------------------
def test_python_m_terratrac_peak_json_exits_0(tmp_path):
    result = run_subprocess("peak", "--bn", "10", "--json", cwd=tmp_path)
    assert result.code == 0, result.err
    assert result.err == ""
    assert result.json()["mu_peak"] == pytest.approx(traction_peak(10.0).mu_peak, rel=1e-12)


def test_python_m_terratrac_bad_cell_exits_2_without_traceback(tmp_path):
    args, mentions = _non_numeric_cell(tmp_path)
    before = snapshot(tmp_path)
    result = run_subprocess(*args, cwd=tmp_path)
    assert_bad_input(result, mentions=mentions, directory=tmp_path, before=before)


def test_python_m_terratrac_bad_flag_exits_2_without_traceback(tmp_path):
    before = snapshot(tmp_path)
    result = run_subprocess("predict", "--slip", "0.1", "--sinkage-m", "-0.01", cwd=tmp_path)
    assert_bad_input(result, mentions=["--sinkage-m"], directory=tmp_path, before=before)


def test_python_m_terratrac_no_informative_sample_exits_1(tmp_path):
    log = _log(tmp_path, GOOD_HEADER + GOOD_ROWS.replace(",0.1,", ",0,"))
    result = run_subprocess("estimate", log, "--json", cwd=tmp_path)
    assert result.code == 1
    assert "Traceback" not in result.err
    assert len(result.err_lines) == 1
    assert result.json()["valid_samples"] == 0
