"""The program's launch: a Ctrl-C while the command line loads is one line, not a traceback."""

from __future__ import annotations

import subprocess
import sys

from terratrac import __version__
from terratrac.cli._common import EXIT_INTERRUPTED

# the command line's import interrupted as a SIGINT would: KeyboardInterrupt from its import
_INTERRUPTED_IMPORT = """
import sys
class Loading:
    def __getattr__(self, name):
        raise KeyboardInterrupt
sys.modules["terratrac.cli"] = Loading()
from terratrac.__main__ import launch
launch()
"""


def test_a_ctrl_c_while_the_command_line_loads_exits_130_with_one_line() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _INTERRUPTED_IMPORT],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == EXIT_INTERRUPTED
    assert proc.stderr == "terratrac: interrupted\n"


def test_the_module_runs_the_command_line() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "terratrac", "--version"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["terratrac", __version__]
