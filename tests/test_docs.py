"""The documentation names every module: docs/conventions.md's file map is complete."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONVENTIONS = (ROOT / "docs" / "conventions.md").read_text(encoding="utf-8")
MODULES = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "src" / "terratrac").rglob("*.py"))


@pytest.mark.parametrize("module", MODULES)
def test_file_map_lists_every_module(module: str) -> None:
    assert f"`{module}`" in CONVENTIONS, f"add {module} to the file map of docs/conventions.md"


def test_file_map_lists_no_module_that_is_gone() -> None:
    listed = {
        line.split("`")[1]
        for line in CONVENTIONS.splitlines()
        if line.startswith("| ")
        and "`src/terratrac/" in line
        and line.split("`")[1].endswith(".py")
    }
    assert listed <= set(MODULES), sorted(listed - set(MODULES))
