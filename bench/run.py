"""Run every terratrac benchmark and print each figure next to its target.

``make bench`` runs this file. Each benchmark measures its own baseline in the
same run (so the ratios hold on any machine); absolute figures are for the
machine at hand. Nothing here is a unit test: no timing is asserted.

1. Estimator: batch throughput and streaming cost (``estimator_bench``).
2. Simulator: realtime factor and speed against ``solve_ivp``, and the physics checks
   (agreement per hard case and preset, energy balance, coast-down; ``simulation_bench``).
3. Fault recovery: samples until the estimate is back after each kind of fault.
4. The estimator against truths it does not contain (``mismatch_bench``),
   and how fast it follows a drift and a step of the soil (``tracking_bench``).
5. Four wheels and two routes (``drive_bench``): batch and streaming; every route with the IMU.
6. The live ROS 2 node (``node_bench``): processing, latency, memory; and its costmap
   (``costmap_bench``): the p99 of a 200 x 200 window's update as the robot drives.
7. Traction control against velocity control, steepest slope, traversability.
8. Design sweeps (``sweep_bench``): 10^4 traverse cases locally, and the
   speed-up of simulated cases on a LocalCluster of 1 and 2 worker processes.
9. Mobility maps (``map_bench``): cells/s on one core against traverse a
   call a cell, and the peak RSS of a 20,000 x 20,000 raster; the soil map
   (``soil_map_bench``): an hour of 100 Hz estimates onto a 4,000 x 4,000 DEM.
10. The Bekker-Wong rig against the measured single-wheel tests, published and calibrated
   soils (``rig_calibration_bench``): DP/W RMSE and the worst sinkage ratio per test.
11. The net-traction peak (``net_traction_bench``): the model-free peak and the S <= 0.3
   extrapolation with its interval on the measured single-wheel tests.
12. Response times (``response_bench``): replay's pace against its schedule, stops on a
   signal, an unreachable scheduler (what the unit tests check without timing).
13. Memory: ``terratrac estimate`` of a 10-million-row CSV to Parquet and to CSV,
   each in a subprocess under ``/usr/bin/time -v``, next to a read-only pass over
   the same file (``python bench/run.py memory [ROWS]`` runs this one alone).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import control_bench
import costmap_bench
import drive_bench
import estimator_bench
import fault_bench
import io_bench
import map_bench
import mismatch_bench
import net_traction_bench
import node_bench
import response_bench
import rig_calibration_bench
import simulation_bench
import soil_map_bench
import sweep_bench
import tracking_bench

ROWS = 10_000_000
PEAK_RSS_TARGET_MB = 300.0


def _peak_rss_mb(stderr: str) -> float:
    match = re.search(r"Maximum resident set size \(kbytes\): (\d+)", stderr)
    return int(match.group(1)) / 1024 if match else float("nan")


def memory_bench(rows: int = ROWS, outputs: tuple[str, ...] = ("parquet", "csv")) -> None:
    """Estimate a large CSV through the CLI to each output format; print peak RSS and rows/s."""
    time_bin = shutil.which("time") or "/usr/bin/time"
    terratrac = [sys.executable, "-m", "terratrac"]
    with tempfile.TemporaryDirectory(prefix="terratrac-bench-") as tmp:
        # A first run on a small log of the same columns fills numba's on-disk
        # cache for this signature (the compile costs ~3 s and ~40 MB once): the
        # measured run is the steady state a user sees from the second run on.
        small = Path(tmp) / "warmup.csv"
        io_bench.generate(small, 1000)
        subprocess.run([*terratrac, "estimate", str(small)], capture_output=True, check=False)
        source = Path(tmp) / "drive.csv"
        io_bench.generate(source, rows)
        size_mb = source.stat().st_size / 2**20
        base, base_rss = io_bench.run_child("read", source, Path())
        print(f"memory: {rows:,} rows ({size_mb:,.0f} MB CSV) -> estimates")
        print(
            f"  read only              {base['rows'] / base['seconds']:>12,.0f} rows/s"
            f"   peak RSS {base_rss:6.0f} MB   (baseline)"
        )
        for fmt in outputs:
            out = Path(tmp) / f"estimate.{fmt}"
            cmd = [time_bin, "-v", *terratrac, "estimate", str(source), "--out", str(out), "--json"]
            start = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            seconds = time.perf_counter() - start
            if proc.returncode not in (0, 1):
                sys.exit(f"terratrac estimate failed:\n{proc.stderr}")
            summary = json.loads(proc.stdout.strip().splitlines()[-1])
            rss = _peak_rss_mb(proc.stderr)
            out.unlink(missing_ok=True)
            verdict = "PASS" if rss < PEAK_RSS_TARGET_MB else "MISS"
            print(
                f"  estimate -> {fmt:<10} {summary['samples'] / seconds:>12,.0f} rows/s"
                f"   peak RSS {rss:6.0f} MB   target < {PEAK_RSS_TARGET_MB:.0f} MB: {verdict}"
            )
            print(
                f"    / read-only: time x{seconds / base['seconds']:.1f}, "
                f"memory x{rss / base_rss:.2f}; valid samples {summary['valid_samples']:,}"
            )


def main() -> None:
    """Run every benchmark in turn, or only the memory one with ``run.py memory [ROWS]``."""
    if sys.argv[1:2] == ["memory"]:
        memory_bench(int(sys.argv[2]) if len(sys.argv) > 2 else ROWS)
        return
    print("== estimator ==")
    estimator_bench.main()
    print("\n== simulator ==")
    simulation_bench.main()
    print("\n== simulator physics: agreement with Radau, energy balance, coast-down ==")
    simulation_bench.physics()
    print("\n== fault recovery ==")
    fault_bench.main()
    print("\n== the estimator against truths it does not contain ==")
    mismatch_bench.main()
    print("\n== the estimate following a changing soil: lag to a drift and a step ==")
    tracking_bench.main()
    print("\n== four wheels, two routes: torque and sinkage fused ==")
    drive_bench.main()
    print("\n== the live node in a ROS 2 graph ==")
    node_bench.main()
    print("\n== the live node's costmap: a 200 x 200 window's soil and P(go) ==")
    costmap_bench.main()
    print("\n== traction control and traversability ==")
    control_bench.main()
    print("\n== design sweeps: traverse cases locally, simulations on a LocalCluster ==")
    sweep_bench.main()
    print("\n== mobility maps: cells per second and a 20,000 x 20,000 raster ==")
    map_bench.main()
    print("\n== the soil map: an hour of 100 Hz estimates onto a 4,000 x 4,000 DEM ==")
    soil_map_bench.main()
    print("\n== the Bekker-Wong rig calibrated against the measured single-wheel tests ==")
    rig_calibration_bench.main()
    print("\n== the net-traction peak on the measured single-wheel tests (offline) ==")
    net_traction_bench.main()
    print("\n== response times: replay's pace, stops on a signal, a lost scheduler ==")
    response_bench.main()
    print("\n== memory on a 10-million-row log ==")
    memory_bench()


if __name__ == "__main__":
    main()
