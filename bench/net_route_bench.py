"""The streaming net-traction route on simulated four-wheel drives over sandy soils.

Run with ``PYTHONPATH=src .venv/bin/python bench/net_route_bench.py [SEEDS]`` (default 20
seeds; each seed is one drive per controller). The drives, their sensor errors (torque
5 % high, accelerometer bias ``g sin 0.3 deg``, the estimator's robot 3 % heavier), the
controllers (``probe``, ``traction``, ``velocity``), the scores and the targets are those
of :mod:`terratrac.reproduce.net_route` (``terratrac reproduce`` runs a few seeds of
them): per drive the last row's errors and flags, per controller the pooled row, then
each target.
"""

from __future__ import annotations

import sys

from terratrac.reproduce.net_route import (
    NET_CONTROLLERS,
    net_drive,
    net_route_row,
    net_route_target_checks,
)


def main() -> None:
    """Print each drive, each controller's row and the targets."""
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    rows = []
    for controller in NET_CONTROLLERS:
        drives = [net_drive(seed, controller) for seed in range(1, seeds + 1)]
        for d in drives:
            print(
                f"{controller:>8} seed {d.seed:>2} RCI {d.rci_kpa:5.0f}: "
                f"mu err {100 * d.mu_peak_error:+6.2f} %  S_p err {d.slip_peak_error:+.3f}  "
                f"covered {d.covered:d}  observed {d.peak_observed:d}  "
                f"kappa {d.torque_scale:.3f}  fused mu_peak err {100 * d.fused_error:+6.2f} %"
            )
        r = net_route_row(controller, drives)
        rows.append(r)
        print(r.summary())
    for c in net_route_target_checks(rows):
        print(f"  {c.condition:>8} {c.target}: {c.measured}: {'PASS' if c.passed else 'MISS'}")


if __name__ == "__main__":
    main()
