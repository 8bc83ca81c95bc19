"""The streaming net-traction route on simulated four-wheel drives over Bekker-Wong soils.

Run with ``PYTHONPATH=src .venv/bin/python bench/net_route_bekker_bench.py [SEEDS [WORKERS]]``
(default 5 seeds, 1 worker; each seed is one drive per soil and controller). The soils,
the drives and their truth are those of :mod:`terratrac.reproduce.net_route_bekker`: the
rig's calibrations on the measured single-wheel tests and the published Ding 2011 soil,
each tabulated on its test wheel scaled to the robot; the sensor errors, controllers,
scores and targets are the net route bench's (:mod:`terratrac.reproduce.net_route`). It
prints each drive, each controller's rows soil by soil and pooled, then the targets on
every soil (a drive without an estimate counts as not covered) and on the soils where
every drive has one, and on those with the probed drives split by whether the probe's
depth passes the truth's S_p
(:meth:`~terratrac.reproduce.net_route_bekker.BekkerNetReport.rows_by_reach`).
Without the shared single-wheel data it says so and exits.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from terratrac.reproduce.net_route import NetRouteRow, net_route_row, net_route_target_checks
from terratrac.reproduce.net_route_bekker import bekker_net_for_report
from terratrac.simulation.probe import ProbeConfig


def main() -> None:
    """Print each drive, each controller's row (pooled and per soil) and the targets."""
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    workers = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    report = bekker_net_for_report(seeds, workers=workers)
    if report.skipped:
        print(f"skipped: {report.skipped}")
        return
    soils = report.soils
    for i, d in enumerate(report.drives):
        print(
            f"{d.controller:>8} {soils[(i // seeds) % len(soils)]:<34} seed {d.seed:>2}: "
            f"mu err {100 * d.mu_peak_error:+7.2f} %  S_p err {d.slip_peak_error:+.3f}  "
            f"covered {d.covered:d}  observed {d.peak_observed:d}  "
            f"wrong {d.confidently_wrong:d}  kappa {d.torque_scale:.3f}  "
            f"fused err {100 * d.fused_error:+7.2f} %"
        )
    for i, r in enumerate(report.rows):
        for j, soil in enumerate(soils):
            print(f"  {soil}: {net_route_row(r.controller, report.of(i, j)).summary()}")
        print(r.summary())
    print("targets, every soil (a drive without an estimate is not covered, its error NaN):")
    _print_checks(report.rows)
    kept = report.soils_with_estimates()
    left = ", ".join(soils[j] for j in range(len(soils)) if j not in kept)
    print(f"targets without the soils where some drive has no estimate ({left}):")
    pooled = report.rows_on(kept)
    for r in pooled:
        print(r.summary())
    _print_checks(pooled)
    depth = ProbeConfig().depth
    print(
        f"the same soils, the probed drives split by whether the probe's depth ({depth:g}) "
        "passes the truth's S_p (past it: the targets of drives that never pass the peak):"
    )
    by_reach = report.rows_by_reach(kept, depth)
    for r in by_reach:
        print(r.summary())
    _print_checks(by_reach)


def _print_checks(rows: Sequence[NetRouteRow]) -> None:
    """Print each target's verdict on the rows."""
    for check in net_route_target_checks(rows):
        verdict = "PASS" if check.passed else "MISS"
        print(f"  {check.condition:>8} {check.target}: {check.measured}: {verdict}")


if __name__ == "__main__":
    main()
