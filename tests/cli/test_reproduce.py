"""End-to-end tests of ``terratrac reproduce`` (Table II, figures and report into a directory)."""

from __future__ import annotations

import functools
from pathlib import Path
from types import SimpleNamespace

import pytest

from cli_helpers import assert_bad_input, read_table, run_cli, run_subprocess, snapshot
from terratrac.errors import InputError
from terratrac.reproduce.net_route import NET_CONTROLLERS
from terratrac.reproduce.net_route_bekker import NET_BEKKER_FILE, bekker_net_soils


def bekker_net_soils_readable() -> bool:
    """Whether the Bekker-Wong soils of the net route's drives can be read here."""
    try:
        bekker_net_soils()
    except InputError:
        return False
    return True


def test_reproduce_missing_parent(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    before = snapshot(tmp_path)
    res = run_cli(capsys, "reproduce", "--out", tmp_path / "no" / "such" / "dir", "--seeds", "2")
    assert_bad_input(res, mentions=["does not exist"], directory=tmp_path, before=before)
    assert not (tmp_path / "no").exists()


@pytest.mark.parametrize("seeds", ["0", "-1", "two"])
def test_reproduce_bad_seeds(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, seeds: str
) -> None:
    before = snapshot(tmp_path)
    res = run_cli(capsys, "reproduce", "--out", tmp_path / "out", "--seeds", seeds)
    assert_bad_input(res, mentions=["--seeds"], directory=tmp_path, before=before)


def test_reproduce_negative_bekker_net_seeds_is_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    before = snapshot(tmp_path)
    res = run_cli(capsys, "reproduce", "--out", tmp_path / "out", "--bekker-net-seeds", "-1")
    assert_bad_input(res, mentions=["--bekker-net-seeds"], directory=tmp_path, before=before)


def test_reproduce_bad_net_seeds(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    before = snapshot(tmp_path)
    res = run_cli(capsys, "reproduce", "--out", tmp_path / "out", "--net-seeds", "0")
    assert_bad_input(res, mentions=["--net-seeds"], directory=tmp_path, before=before)


def test_reproduce_unknown_bekker_soil_set(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    before = snapshot(tmp_path)
    res = run_cli(capsys, "reproduce", "--out", tmp_path / "out", "--bekker-soils", "fitted")
    assert_bad_input(
        res, mentions=["--bekker-soils", "calibrated"], directory=tmp_path, before=before
    )


def test_reproduce_missing_parent_in_a_process(tmp_path: Path) -> None:
    res = run_subprocess("reproduce", "--out", tmp_path / "x" / "y", cwd=tmp_path)
    assert res.code == 2
    assert len(res.err_lines) == 1
    assert "Traceback" not in res.err


@pytest.mark.slow
def test_reproduce_through_the_cli(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "results"
    res = run_cli(
        capsys,
        "reproduce",
        "--out",
        out,
        "--seeds",
        "2",
        "--coverage-runs",
        "3",
        "--validation-cases",
        "4",
        "--mismatch-seeds",
        "1",
        "--net-seeds",
        "1",
        "--bekker-net-seeds",
        "1",
        "--json",
        "--no-progress",
    )
    assert res.code == 0, res
    data = res.json()
    assert data["seeds"] == 2
    assert len(data["table2"]) == 6
    assert len(data["table2_paper"]) == 6
    assert {row["traction_form"] for row in data["table2"]} == {"physical"}
    assert {row["traction_form"] for row in data["table2_paper"]} == {"paper"}
    # natural JSON types (not strings of numbers)
    assert isinstance(data["runtime_s"], float)
    assert all(isinstance(row["mu_peak_error_pct"], float) for row in data["table2"])
    assert (out / "report.md").is_file()
    assert (out / "table2.csv").is_file()
    assert res.err == ""  # no progress bar when asked not to
    # the net route on Bekker-Wong soils: a row per controller, or skipped for want of the data
    bekker = read_table(out / NET_BEKKER_FILE)
    report = (out / "report.md").read_text(encoding="utf-8")
    if bekker_net_soils_readable():
        assert list(bekker["controller"]) == list(NET_CONTROLLERS)
        assert set(bekker["seeds"]) == {len(bekker_net_soils())}  # one seed on each soil
        assert "### The net-traction route on Bekker-Wong soils" in report
    else:
        assert all(len(column) == 0 for column in bekker.values())
        assert "The net-traction route on Bekker-Wong soils was skipped: " in report


def test_the_text_output_gives_both_forms_of_table_ii_and_the_transition(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the job itself is the slow test above; here its result is printed as text
    import terratrac.cli.reproduce as cli

    row = SimpleNamespace(
        terrain="sandy",
        method="exact",
        mu_peak_error_pct=0.2,
        mu_peak_ci95_pct=0.02,
        slip_peak_error_pct=0.05,
        slip_peak_ci95_pct=0.01,
        paper_mu_peak_error_pct=11.43,
        paper_slip_peak_error_pct=8.92,
    )
    result = SimpleNamespace(
        out_dir=tmp_path,
        seeds=2,
        table2=[row],
        table2_paper=[row],
        transition_time_s=0.23,
        runtime_s=1.0,
        files=[tmp_path / "report.md"],
    )
    real = cli._job()

    @functools.wraps(real)  # the parser reads the job's defaults from its signature
    def job(*args: object, **kwargs: object) -> SimpleNamespace:
        del args, kwargs
        return result

    monkeypatch.setattr(cli, "_job", lambda: job)
    res = run_cli(capsys, "reproduce", "--out", tmp_path, "--no-progress")
    assert res.code == 0, res  # an existing directory is taken
    assert "transition_time_s" in res.out
    assert "table2_paper_form" in res.out
    assert "sandy exact" in res.out
    assert "mu_p 0.20 +/- 0.02 %" in res.out
