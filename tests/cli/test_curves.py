"""End-to-end tests of ``terratrac curves`` (the friction-slip curves of eq. 5, Fig. 3)."""

from __future__ import annotations

import os
import stat

import numpy as np

from cli_helpers import PNG_SIGNATURE, assert_bad_input, read_table, run_cli, snapshot
from terratrac.models.brixius import friction_coefficient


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
