"""``terratrac compile-kernels``: compile every numba kernel into its disk cache, ahead of use."""

from __future__ import annotations

import argparse

from terratrac.cli._common import EXIT_OK, Parser, Subparsers, add_command, print_result

NAME = "compile-kernels"
SUMMARY = "compile the estimator's, simulator's and map's kernels ahead of their first use"
EXAMPLE = "terratrac compile-kernels"
NOTES = (
    "A kernel's first use in a process without numba's disk cache compiles it (40-50 s for "
    "all of them); afterwards every process loads it from the cache beside the installed "
    "source. Run this once after installing, on a robot before its first drive."
)


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``compile-kernels`` command."""
    add_command(subparsers, NAME, SUMMARY, EXAMPLE, run, NOTES)


def run(args: argparse.Namespace) -> int:
    """Compile (or load) every kernel and print the time each took."""
    from terratrac.jobs import compile_kernels

    kernels = compile_kernels()
    result: dict[str, object] = {
        "kernels": len(kernels),
        "from_cache": sum(k.from_cache for k in kernels),
        "seconds": sum(k.seconds for k in kernels),
    }
    if args.json:
        result["each"] = [
            {"name": k.name, "seconds": k.seconds, "from_cache": k.from_cache} for k in kernels
        ]
    else:
        result["each"] = {
            k.name.removeprefix("terratrac."): f"{k.seconds:.1f} s"
            + (" (cache)" if k.from_cache else "")
            for k in kernels
        }
    print_result(result, args.json)
    return EXIT_OK
