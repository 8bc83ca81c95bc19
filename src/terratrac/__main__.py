"""``python -m terratrac`` and the ``terratrac`` program: the command line."""

from __future__ import annotations

import os
import signal
import sys
from typing import NoReturn


def launch() -> NoReturn:
    """Load the command line and run it (:func:`terratrac.cli.entry`).

    A SIGINT that lands while the command line's modules are imported (before its
    own handling of Ctrl-C is in place) ends the program as one line and exit
    128 + SIGINT (130, the command line's own code for Ctrl-C), not a traceback.
    """
    try:
        from terratrac.cli import entry
    except KeyboardInterrupt:
        sys.stderr.write("terratrac: interrupted\n")
        sys.stderr.flush()
        os._exit(128 + signal.SIGINT)
    entry()


if __name__ == "__main__":
    launch()
