"""End-to-end tests of ``terratrac fit-peak-models`` (the refit of eq. 6-7)."""

from __future__ import annotations

import pytest

from cli_helpers import assert_bad_input, run_cli, snapshot
from terratrac.models.brixius import fit_peak_models

FIT_KEYS = {"mu_a", "mu_b", "slip_a", "slip_b", "max_rel_error_mu", "max_rel_error_slip"}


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
