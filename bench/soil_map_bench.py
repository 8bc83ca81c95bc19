"""The soil map's speed target: an hour of 100 Hz estimates onto a 4,000 x 4,000 DEM.

``terratrac soil-map`` of 360,000 estimate rows (an hour at 100 Hz, driven at 1 m/s
over 3.6 km of a meandering path) onto a 4,000 x 4,000 DEM (16 M cells of 10 m,
the synthetic hills of ``map_bench``) in a subprocess under ``/usr/bin/time -v``,
with its defaults (the correlation length fitted, the local cores): wall time and
peak RSS against the target of under a minute. Two soils along the drive
(:data:`SOILS`): one varying over tens of metres, as cone-index surveys find (the
fitted length is then some tens of metres and the kriging reaches a few hundred
metres either side of the path), and one varying over hundreds of metres (a length
of ~220 m: the kriging reaches 1.8 km either side, ~230,000 cells each kriged with
all 2,000 points, the costly case). The DEM and the estimates are written into a
temporary folder first (not timed). ``python bench/soil_map_bench.py [ROWS] [SIZE]``
runs a smaller case.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from map_bench import CELL_M, _peak_rss_mb, write_dem

ROWS = 360_000
SIZE = 4000
SAMPLE_HZ = 100.0
SPEED_MPS = 1.0
TARGET_S = 60.0
PRIOR = ("300", "150")  # --prior-rci-kpa, --prior-rci-sd-kpa
SOILS = {"tens of metres": (60.0, 45.0), "hundreds of metres": (377.0, 283.0)}
"""Soil name -> wavelengths [m] of ln RCI = ln 300 + 0.4 sin(2 pi x / a) cos(2 pi y / b)."""


def write_estimates(
    path: Path, rows: int, size: int, waves_m: tuple[float, float] = SOILS["tens of metres"]
) -> float:
    """Write ``rows`` estimates along a meander about the DEM's centre; return its length [m]."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rng = np.random.default_rng(7)
    t = np.arange(rows) / SAMPLE_HZ
    heading = 0.8 * np.sin(2 * np.pi * t / 900.0) + 1.5 * np.sin(2 * np.pi * t / 2400.0)
    step = SPEED_MPS / SAMPLE_HZ
    x = 500_000.0 + 0.5 * size * CELL_M + np.cumsum(step * np.cos(heading)) - 1500.0
    y = 4_000_000.0 - 0.5 * size * CELL_M + np.cumsum(step * np.sin(heading))
    ln_rci = np.log(300.0) + 0.4 * np.sin(2 * np.pi * x / waves_m[0]) * np.cos(
        2 * np.pi * y / waves_m[1]
    )
    rci = np.exp(ln_rci + 0.05 * rng.standard_normal(rows))
    table = pa.table(
        {
            "time_s": t,
            "rci_kpa": rci,
            "rci_kpa_lo": rci * 0.85,
            "rci_kpa_hi": rci / 0.85,
            "valid": np.ones(rows, bool),
            "model_mismatch": np.zeros(rows, bool),
            "x_m": x,
            "y_m": y,
        }
    )
    pacsv.write_csv(table, path)
    return float(np.sum(np.hypot(np.diff(x), np.diff(y))))


def main(rows: int = ROWS, size: int = SIZE) -> None:
    """Time ``terratrac soil-map`` of ``rows`` estimates onto a ``size`` x ``size`` DEM."""
    with tempfile.TemporaryDirectory(prefix="terratrac-soil-map-") as tmp:
        folder = Path(tmp)
        dem = write_dem(folder / "dem.tif", size)
        for name, waves in SOILS.items():
            estimates = folder / "estimates.csv"
            length = write_estimates(estimates, rows, size, waves)
            time_bin = shutil.which("time") or "/usr/bin/time"
            cmd = [time_bin, "-v", sys.executable, "-m", "terratrac", "soil-map", str(estimates)]
            out = folder / f"soil {name}"
            cmd += ["--dem", str(dem), "--out", str(out), "--no-progress", "--json"]
            cmd += ["--prior-rci-kpa", PRIOR[0], "--prior-rci-sd-kpa", PRIOR[1]]
            start = time.perf_counter()
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            seconds = time.perf_counter() - start
            if proc.returncode != 0:
                sys.exit(f"terratrac soil-map failed:\n{proc.stderr[-2000:]}")
            summary = json.loads(proc.stdout)
            verdict = "PASS" if seconds < TARGET_S else "MISS"
            print(
                f"terratrac soil-map of {rows:,} estimates ({rows / SAMPLE_HZ / 3600:.2f} h at "
                f"{SAMPLE_HZ:g} Hz, {length / 1000:.1f} km) onto {size:,} x {size:,} cells "
                f"({size * size / 1e6:.0f} M, {CELL_M:g} m), a soil varying over {name}"
            )
            print(
                f"  {seconds:.1f} s wall (the job's own {summary['seconds']:.1f} s), peak RSS "
                f"{_peak_rss_mb(proc.stderr):,.0f} MB   target < {TARGET_S:g} s: {verdict}"
            )
            print(
                f"  {summary['points']} points after thinning (step {summary['step_m']:.2f} m), "
                f"range {summary['range_m']:.1f} m ({summary['range_source']}), "
                f"{summary['blocks']} blocks"
            )


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
