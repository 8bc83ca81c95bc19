"""Benchmark of the chunked log reader and writer on a 10-million-row CSV.

Run ``python bench/io_bench.py`` (optionally ``--rows N``). The CSV is generated
in chunks in a temporary directory; reading (and reading + writing) then runs
in a fresh subprocess under ``/usr/bin/time -v`` (falling back to
``getrusage(RUSAGE_CHILDREN)``), so the peak RSS printed is that of the reader
alone, not of the generator.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROWS = 10_000_000
GEN_CHUNK = 500_000
COLUMNS = ["time_s", "wheel_speed_radps", "body_speed_mps", "sinkage_m", "wheel_load_kn"]


def generate(path: Path, rows: int) -> float:
    """Write a synthetic drive log of ``rows`` rows; return the seconds taken."""
    from terratrac.io import open_writer

    rng = np.random.default_rng(0)
    start = time.perf_counter()
    with open_writer(path, COLUMNS) as out:
        for first in range(0, rows, GEN_CHUNK):
            n = min(GEN_CHUNK, rows - first)
            t = (first + np.arange(n)) * 0.01
            out.write(
                {
                    "time_s": t,
                    "wheel_speed_radps": 2.0 + 0.1 * rng.standard_normal(n),
                    "body_speed_mps": 0.65 + 0.01 * rng.standard_normal(n),
                    "sinkage_m": 0.01 + 1e-4 * rng.standard_normal(n),
                    "wheel_load_kn": np.full(n, 2.45),
                }
            )
    return time.perf_counter() - start


def child(mode: str, source: str, target: str) -> None:
    """Read ``source`` chunk by chunk (and in mode "copy" write it to ``target``)."""
    from terratrac.io import open_log, open_writer

    start = time.perf_counter()
    rows = 0
    checksum = 0.0
    reader = open_log(source)
    if mode == "copy":
        with open_writer(target, reader.columns) as out:
            for chunk in reader:
                out.write(chunk.columns)
                rows += len(chunk)
    else:
        for chunk in reader:
            rows += len(chunk)
            checksum += float(np.nansum(chunk.columns["sinkage_m"]))
    seconds = time.perf_counter() - start
    print(json.dumps({"rows": rows, "seconds": seconds, "checksum": checksum}))


def run_child(mode: str, source: Path, target: Path) -> tuple[dict[str, float], float]:
    """Run :func:`child` in a subprocess; return its result and peak RSS [MB]."""
    command = [sys.executable, __file__, "--child", mode, str(source), str(target)]
    time_bin = shutil.which("time") or "/usr/bin/time"
    use_time = Path(time_bin).exists() and os.access(time_bin, os.X_OK)
    if use_time:
        command = [time_bin, "-v", *command]
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    proc = subprocess.run(command, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"{mode} child failed:\n{proc.stderr}")
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    match = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    if match:
        peak_kb = int(match.group(1))
    else:  # RUSAGE_CHILDREN is the max over all children so far; ours is the largest
        peak_kb = max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
    return result, peak_kb / 1024


def main() -> None:
    """Generate, read and copy a large CSV log; print peak RSS [MB] and rows/s."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=ROWS)
    parser.add_argument("--child", nargs=3, metavar=("MODE", "SOURCE", "TARGET"))
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    with tempfile.TemporaryDirectory(prefix="terratrac-io-bench-") as tmp:
        source = Path(tmp) / "drive.csv"
        gen_s = generate(source, args.rows)
        size_mb = source.stat().st_size / 2**20
        print(
            f"generate: {args.rows:,} rows, {size_mb:,.0f} MB CSV in {gen_s:.1f} s "
            f"({args.rows / gen_s:,.0f} rows/s, writer in the parent process)"
        )
        for mode, target in (("read", ""), ("copy", str(Path(tmp) / "copy.csv"))):
            result, peak_mb = run_child(mode, source, Path(target))
            label = "read" if mode == "read" else "read+write"
            print(
                f"{label:10s}: {result['rows']:,.0f} rows in {result['seconds']:.1f} s, "
                f"{result['rows'] / result['seconds']:,.0f} rows/s, peak RSS {peak_mb:.0f} MB"
            )


if __name__ == "__main__":
    main()
