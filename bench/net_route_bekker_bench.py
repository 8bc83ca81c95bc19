"""The streaming net-traction route on simulated four-wheel drives over Bekker-Wong soils.

Run with ``PYTHONPATH=src .venv/bin/python bench/net_route_bekker_bench.py [SEEDS [WORKERS]]``
(default 5 seeds, 1 worker; each seed is one drive per soil and controller). The soils,
the drives and their truth are those of :mod:`terratrac.reproduce.net_route_bekker`: the
rig's calibrations on the measured single-wheel tests and the published Ding 2011 soil,
each tabulated on its test wheel scaled to the robot; the sensor errors, controllers,
scores and targets are the net route bench's (:mod:`terratrac.reproduce.net_route`). It
prints each drive, each controller's pooled row and soil by soil, then the targets on
the pooled rows. Without the shared single-wheel data it says so and exits.
"""

from __future__ import annotations

import sys

from terratrac.errors import InputError
from terratrac.reproduce.net_route import NET_CONTROLLERS, net_route_row, net_route_target_checks
from terratrac.reproduce.net_route_bekker import bekker_net_rows, bekker_net_soils


def main() -> None:
    """Print each drive, each controller's row (pooled and per soil) and the targets."""
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    workers = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    try:
        soils = bekker_net_soils()
    except InputError as error:
        print(f"skipped: the single-wheel data are not readable ({error})")
        return
    rows, drives = bekker_net_rows(range(1, seeds + 1), soils, workers=workers)
    per = seeds
    for i, d in enumerate(drives):
        soil = soils[(i // per) % len(soils)]
        print(
            f"{d.controller:>8} {soil.label:<34} seed {d.seed:>2}: "
            f"mu err {100 * d.mu_peak_error:+7.2f} %  S_p err {d.slip_peak_error:+.3f}  "
            f"covered {d.covered:d}  observed {d.peak_observed:d}  "
            f"wrong {d.confidently_wrong:d}  kappa {d.torque_scale:.3f}  "
            f"fused err {100 * d.fused_error:+7.2f} %"
        )
    for c, r in zip(NET_CONTROLLERS, rows, strict=True):
        first = NET_CONTROLLERS.index(c) * len(soils) * per
        for j, soil in enumerate(soils):
            start = first + j * per
            s = net_route_row(c, drives[start : start + per])
            print(
                f"{c:>8} {soil.label:<34}: |mu_p err| median {s.mu_peak_error_median_pct:7.2f} % "
                f"p95 {s.mu_peak_error_p95_pct:7.2f} %, |S_p err| <= 0.06 on "
                f"{s.slip_peak_close_pct:3.0f} %, coverage {s.coverage_pct:3.0f} %, "
                f"peak_observed {s.peak_observed_pct:3.0f} %, wrong {s.confidently_wrong}"
            )
        print(
            f"{c}: {r.seeds} drives, |mu_p err| median {r.mu_peak_error_median_pct:.2f} % "
            f"p95 {r.mu_peak_error_p95_pct:.2f} %, |S_p err| <= 0.06 on "
            f"{r.slip_peak_close_pct:.0f} %, coverage {r.coverage_pct:.0f} %, "
            f"peak_observed {r.peak_observed_pct:.0f} %, "
            f"confidently wrong {r.confidently_wrong}; fused mu_peak |err| "
            f"median {r.fused_error_median_pct:.2f} % p95 {r.fused_error_p95_pct:.2f} % "
            f"(without the net route {r.without_net_error_median_pct:.2f} %, "
            f"{r.without_net_error_p95_pct:.2f} %)"
        )
    for check in net_route_target_checks(rows):
        verdict = "PASS" if check.passed else "MISS"
        print(f"  {check.condition:>8} {check.target}: {check.measured}: {verdict}")


if __name__ == "__main__":
    main()
