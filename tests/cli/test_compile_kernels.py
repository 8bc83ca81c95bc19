"""End-to-end tests of ``terratrac compile-kernels``."""

from __future__ import annotations

from cli_helpers import run_cli
from terratrac.jobs import KERNEL_MODULES


def test_compile_kernels_json_lists_each_kernel_with_its_time(capsys):
    data = run_cli(capsys, "compile-kernels", "--json").json()
    assert data["kernels"] == len(data["each"]) > len(KERNEL_MODULES)
    modules = {k["name"].rsplit(".", 1)[0] for k in data["each"]}
    assert modules >= set(KERNEL_MODULES)  # and any kernel a test marked in this process
    assert data["seconds"] >= max(k["seconds"] for k in data["each"])


def test_compile_kernels_text_names_each_kernel_on_its_own_line(capsys):
    result = run_cli(capsys, "compile-kernels")
    assert result.code == 0
    for module in KERNEL_MODULES:
        assert module.removeprefix("terratrac.") + "." in result.out
