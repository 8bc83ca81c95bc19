"""Layer 4: the ``terratrac`` command line. Thin: parse, validate at the edge, call, exit.

One module per command, each with its parser next to its handler
(``register(subparsers)`` and ``run(args) -> int``); :mod:`._common` holds the
parser class, number types, output and error handling, :mod:`._options` the
option groups several commands share. Every default is read from the library
(a module constant, a function's signature or a dataclass field) and shown by
``--help``.

Exit codes: 0 ok; 1 ran but the result is invalid (e.g. no informative sample);
2 bad input (one line on stderr, no traceback, no partial output file).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
from collections.abc import Sequence
from typing import NoReturn, Protocol

from terratrac import __version__
from terratrac.cli import (
    compile_kernels,
    curves,
    estimate,
    fit_peak_models,
    inspect,
    map,
    node,
    peak,
    predict,
    replay,
    reproduce,
    simulate,
    soil_map,
    sweep,
    traverse,
)
from terratrac.cli._common import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_OK,
    HelpFormatter,
    Parser,
    Subparsers,
    run_command,
)

__all__ = [
    "COMMANDS",
    "EXIT_BAD_INPUT",
    "EXIT_INVALID",
    "EXIT_OK",
    "build_parser",
    "entry",
    "main",
]


class Command(Protocol):
    """What a command module defines."""

    NAME: str
    SUMMARY: str

    def register(self, subparsers: Subparsers[Parser]) -> None:
        """Add the command's parser, with its options and its handler."""


COMMANDS: tuple[Command, ...] = (
    peak,
    predict,
    fit_peak_models,
    curves,
    estimate,
    inspect,
    replay,
    node,
    simulate,
    traverse,
    map,
    soil_map,
    sweep,
    reproduce,
    compile_kernels,
)
"""The commands, in the order ``terratrac --help`` lists them."""


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Return the argument parser of the ``terratrac`` command.

    Parameters
    ----------
    command
        Build the options of this command only (the others are listed with
        their summary but take no options; a name of no command builds none):
        reading the library's defaults imports the library, and a run needs
        only its own command's. None builds every command.

    Returns
    -------
    argparse.ArgumentParser
        The parser; ``parse_args`` gives ``run`` (the handler) for a command.
    """
    parser = Parser(
        prog="terratrac",
        description="Predict and track the maximum traction of a wheeled robot on soft ground.",
        formatter_class=HelpFormatter,
        epilog="example:\n  terratrac estimate run.csv --out est.csv --json",
    )
    parser.add_argument("--version", action="version", version=f"terratrac {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for module in COMMANDS:
        if command is None or command == module.NAME:
            module.register(subparsers)
        else:
            subparsers.add_parser(module.NAME, help=module.SUMMARY)
    return parser


def _command_name(argv: Sequence[str]) -> str | None:
    """Return the command of ``argv``: its first word not a flag (the top level takes no values)."""
    return next((a for a in argv if not a.startswith("-")), None)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``terratrac`` command line.

    Parameters
    ----------
    argv
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit code: 0 ok, 1 invalid result, 2 bad input.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    try:  # building the command's parser imports the library: Ctrl-C may land there
        parser = build_parser(_command_name(argv) or "")
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print("terratrac: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    return run_command(args)


def entry() -> NoReturn:
    """Run :func:`main` as a program (``terratrac`` and ``python -m terratrac``) and exit.

    The exit skips the interpreter's teardown (``os._exit`` after flushing
    stdout and stderr): every output file is committed or removed and every
    message written by the time :func:`main` returns, and tearing down the
    native libraries' threads (pyarrow, numba/LLVM) after an error was seen to
    abort the process with "terminate called without an active exception"
    (SIGABRT instead of exit 2) in about 1 run in 30 on a loaded machine.
    """
    code = main()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed pipe or stream
            stream.flush()
    os._exit(code)
