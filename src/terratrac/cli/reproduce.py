"""``terratrac reproduce``: the paper's Table II and figures, with a Markdown report."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from terratrac.cli._common import (
    EXIT_OK,
    Parser,
    Subparsers,
    add_command,
    add_parameter_option,
    count,
    parameter_default,
    print_result,
    seed,
)
from terratrac.cli._options import add_progress_option

if TYPE_CHECKING:  # pragma: no cover - typing only
    from terratrac.reproduce import ReproductionResult, Table2Row

NAME = "reproduce"
SUMMARY = "reproduce the paper's Table II and Fig. 3, 4, 9-13 with a Markdown report"
EXAMPLE = (
    "terratrac reproduce --out results/ --seeds 20\n"
    "  terratrac reproduce --out results_calibrated/ --bekker-soils calibrated"
)


def _job() -> Callable[..., ReproductionResult]:
    """Return the reproduction job (imported on use: building the parser stays light)."""
    from terratrac.reproduce import reproduce

    return reproduce


def register(subparsers: Subparsers[Parser]) -> None:
    """Add the ``reproduce`` command (defaults: the reproduction job's)."""
    from terratrac.io.soils import SOIL_SETS

    reproduce = _job()
    parser = add_command(subparsers, NAME, SUMMARY, EXAMPLE, run)
    parser.add_argument(
        "--out", type=Path, required=True, help="output directory (created; parent must exist)"
    )
    for flag, help_text in (
        ("--seeds", "noise seeds per terrain"),
        ("--coverage-runs", "runs per terrain for the coverage of the 95 %% intervals"),
        ("--validation-cases", "random cases of the traversability check against the simulator"),
        (
            "--mismatch-seeds",
            "seeds per condition and terrain of the mismatch suite (bench/mismatch_bench.py: 30)",
        ),
        (
            "--net-seeds",
            "drives per controller of the net-traction route's suite (bench/net_route_bench.py: "
            "20)",
        ),
    ):
        add_parameter_option(parser, reproduce, flag, int, help_text, type=count)
    add_parameter_option(
        parser,
        reproduce,
        "--bekker-net-seeds",
        int,
        "drives per soil and controller of the net-traction route on Bekker-Wong soils, 0 "
        "skips them (bench/net_route_bekker_bench.py: 5)",
        type=seed,
    )
    parser.add_argument(
        "--bekker-soils",
        choices=SOIL_SETS,
        default=parameter_default(reproduce, "bekker_soils", str),
        help="the Bekker-Wong truth's soils: the published parameters, or those calibrated "
        "on the measured single-wheel tests (docs/simulator.md)",
    )
    add_progress_option(parser, "the runs", default=parameter_default(reproduce, "progress", bool))


def run(args: argparse.Namespace) -> int:
    """Run the job into ``--out``; print Table II, both forms (text), or the result (``--json``)."""
    result = _job()(
        args.out,
        seeds=args.seeds,
        progress=args.progress,
        coverage_runs=args.coverage_runs,
        validation_cases=args.validation_cases,
        mismatch_seeds=args.mismatch_seeds,
        bekker_soils=args.bekker_soils,
        net_seeds=args.net_seeds,
        bekker_net_seeds=args.bekker_net_seeds,
    )
    if args.json:
        print_result(result.to_dict(), True)
        return EXIT_OK

    def table(rows: Sequence[Table2Row]) -> dict[str, str]:
        return {
            f"{r.terrain} {r.method}": (
                f"mu_p {r.mu_peak_error_pct:.2f} +/- {r.mu_peak_ci95_pct:.2f} %, "
                f"S_p {r.slip_peak_error_pct:.2f} +/- {r.slip_peak_ci95_pct:.2f} % "
                f"(paper {r.paper_mu_peak_error_pct:g} / {r.paper_slip_peak_error_pct:g} %)"
            )
            for r in rows
        }

    print_result(
        {
            "out_dir": str(result.out_dir),
            "seeds": result.seeds,
            "table2": table(result.table2),
            "table2_paper_form": table(result.table2_paper),
            "transition_time_s": result.transition_time_s,
            "runtime_s": result.runtime_s,
            "report": str(result.out_dir / "report.md"),
            "files": len(result.files),
        },
        False,
    )
    return EXIT_OK
