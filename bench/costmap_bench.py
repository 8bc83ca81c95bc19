"""The live node's costmap update: a 200 x 200 window's soil and P(go) as the robot drives.

Run with ``.venv/bin/python bench/costmap_bench.py [UPDATES]`` (default 20); ``make bench``
runs it too. A 600 x 600 DEM of 1 m cells (EPSG:32633, gentle slopes and ripples) and a
drive of 500 m at 10 estimates a metre (5,000 rows, about 500 thinned points within the
kriging's reach of the window) are fed to :class:`~terratrac.ros.costmap.LiveCostmap`
(the node's computation without rclpy). Each update then drives 1.1-1.2 m more (twelve
rows, so a new thinned point: the kriging is learned again), moves the window with
the robot and computes it on the worker's path (:meth:`LiveCostmap.compute`: learn,
krige the window's 40,000 cells, P(go)); the timer's own share (the newest window moved
onto the robot's, :meth:`~terratrac.ros.costmap.WindowMaps.moved_to`) is timed apart.
Printed: median and 99th percentile of each, against the target p99 < 50 ms for the
update, and the split of one update into learning, kriging and P(go); for every cell
kriged (``--soil-lattice 1``, as ``terratrac soil-map``) and for lattices of 4 and 8
cells (8: the default for these 1 m cells and a length of 20 m), with the largest
differences of their RCI and costs from every cell kriged.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TARGET_MS = 50.0
CELLS = 200
ROWS_PER_M = 10
STEP_ROWS = 12
DRIVE_M = 500


def _percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[max(0, math.ceil(q * len(ordered)) - 1)]


def _dem(path: Path) -> Path:
    import rasterio
    from rasterio.transform import Affine

    yy, xx = np.mgrid[0:600, 0:600].astype(float)
    z = 100.0 + 0.05 * xx + 0.02 * yy + np.sin(xx / 7.0) + np.cos(yy / 11.0)
    with rasterio.open(
        path, "w", driver="GTiff", width=600, height=600, count=1, dtype="float64",
        crs="EPSG:32633", transform=Affine(1.0, 0.0, 500_000.0, 0.0, -1.0, 4_000_600.0),
    ) as out:  # fmt: skip
        out.write(z[np.newaxis])
    return path


def _row(x: float) -> dict[str, float | bool]:
    rci = math.exp(math.log(250.0) + 0.3 * math.sin(x / 15.0))
    return {
        "rci_kpa": rci,
        "rci_kpa_lo": 0.8 * rci,
        "rci_kpa_hi": rci / 0.8,
        "valid": True,
        "model_mismatch": False,
    }


def _run(updates: int, lattice: int) -> None:
    from terratrac.io.grid_frames import predict_cells
    from terratrac.mobility.soil_field import SoilPrior
    from terratrac.robot import load_robot
    from terratrac.ros.costmap import CostmapSettings, LiveCostmap, costs_of, soil_lattice_for

    with tempfile.TemporaryDirectory(prefix="terratrac-costmap-") as tmp:
        dem = _dem(Path(tmp) / "dem.tif")
        settings = CostmapSettings(
            dem, SoilPrior(300.0, 150.0), "/pose", range_m=20.0, soil_lattice=lattice
        )
        costmap = LiveCostmap(settings, load_robot("default"))

        def position(s: float) -> tuple[float, float]:
            return 500_050.0 + 0.9 * s, 4_000_300.0 + 40.0 * math.sin(s / 60.0)

        for k in range(DRIVE_M * ROWS_PER_M):
            x, y = position(k / ROWS_PER_M)
            costmap.soil.add(x, y, _row(x))
        x, y = position(DRIVE_M)
        maps = costmap.compute(costmap.window_at(x, y))  # warm-up: numba, the first kriging
        update_ms: list[float] = []
        tick_ms: list[float] = []
        for i in range(updates):
            for k in range(STEP_ROWS):  # 1.2 s of path, >= 1.08 m: a new thinned point
                x, y = position(DRIVE_M + 1.2 * i + k / ROWS_PER_M)
                costmap.soil.add(x, y, _row(x))
            window = costmap.window_at(x, y)
            start = time.perf_counter()
            maps.moved_to(window)
            tick_ms.append((time.perf_counter() - start) * 1e3)
            start = time.perf_counter()
            maps = costmap.compute(window)
            update_ms.append((time.perf_counter() - start) * 1e3)
        learned = costmap.soil.learned
        assert learned is not None
        start = time.perf_counter()
        costmap.soil.learn()
        learn_ms = (time.perf_counter() - start) * 1e3
        start = time.perf_counter()
        field = costmap.field()
        with costmap.one_blas_thread():  # as LiveCostmap.compute
            mean, sd = costmap.soil_of(window, field)
        krige_ms = (time.perf_counter() - start) * 1e3
        start = time.perf_counter()
        costmap.p_go(window, mean, sd)
        p_go_ms = (time.perf_counter() - start) * 1e3
        if lattice > 1:
            with costmap.one_blas_thread():
                exact, exact_sd = predict_cells(
                    field, costmap.soil.frame, window.centres_x, window.centres_y
                )
            error = float(np.max(np.abs(mean / exact - 1.0)))
            costs = costs_of(costmap.p_go(window, mean, sd)).astype(int)
            exact_costs = costs_of(costmap.p_go(window, exact, exact_sd)).astype(int)
            cost_error = int(np.max(np.abs(costs - exact_costs)))
    p99 = _percentile(update_ms, 0.99)
    verdict = "met" if p99 < TARGET_MS else "MISSED"
    what = "every cell kriged" if lattice == 1 else f"kriged every {lattice} cells"
    if lattice == soil_lattice_for(settings.range_m or 0.0, 1.0):
        what += " (the default here)"
    print(
        f"costmap {CELLS} x {CELLS}, {what}: {len(costmap.soil):,} rows, "
        f"{len(learned.points)} thinned points, {updates} updates (each a new point)"
    )
    print(
        f"  update (worker: learn, krige, P(go))  median {np.median(update_ms):8.1f} ms   "
        f"p99 {p99:8.1f} ms   target p99 < {TARGET_MS:.0f} ms: {verdict}"
    )
    print(
        f"    of one update: learn {learn_ms:.1f} ms, krige {krige_ms:.1f} ms, "
        f"P(go) {p_go_ms:.1f} ms"
    )
    if lattice > 1:
        print(
            f"    from every cell kriged: RCI up to {error:.2%} off, costs up to {cost_error} off"
        )
    print(
        f"  tick (timer: newest window moved)      median {np.median(tick_ms):8.2f} ms   "
        f"p99 {_percentile(tick_ms, 0.99):8.2f} ms"
    )


def main(updates: int = 20) -> None:
    """Time the updates with every cell kriged (as soil-map) and on lattices of 4 and 8 cells."""
    for lattice in (1, 4, 8):
        _run(updates, lattice)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
