"""The jobs' helpers no command test covers: the kernel modules of ``compile-kernels``."""

from __future__ import annotations

import re
from pathlib import Path

from terratrac import jit
from terratrac.jobs import KERNEL_MODULES, compile_kernels

SOURCE = Path(__file__).resolve().parents[1] / "src" / "terratrac"
MARKS_A_KERNEL = re.compile(r"^@kernel\(", re.MULTILINE)


def _modules_marking_kernels() -> set[str]:
    found = set()
    for path in SOURCE.rglob("*.py"):
        if path.name != "jit.py" and MARKS_A_KERNEL.search(path.read_text(encoding="utf-8")):
            found.add(".".join(("terratrac", *path.relative_to(SOURCE).with_suffix("").parts)))
    return found


def test_kernel_modules_lists_every_module_that_marks_a_kernel() -> None:
    assert set(KERNEL_MODULES) == _modules_marking_kernels()


def test_compile_kernels_readies_every_kernel_of_those_modules() -> None:
    ready = {k.name for k in compile_kernels()}
    marked = {f"{fn.__module__}.{fn.__name__}" for fn in jit._SPECS}
    assert ready == marked
    assert any(name.startswith("terratrac.estimation.net_step.") for name in ready)
