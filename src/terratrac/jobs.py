"""Layer 4: whole jobs that tie readers, the estimator and writers together.

The CLI calls these; they are also the library entry points for scripts.
"""

from __future__ import annotations

import contextlib
import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from terratrac.errors import InputError
from terratrac.estimation import make_estimator
from terratrac.estimation.fusion import ROUTE_LABELS
from terratrac.estimation.layout import Mounting, log_layout
from terratrac.estimation.results import EMPTY_SUMMARY, REASONS, EstimateSummary, summarize
from terratrac.estimation.settings import EstimatorConfig
from terratrac.io import Categorical, open_log, open_writer
from terratrac.io.bag import BagLogReader
from terratrac.io.bag_positions import OdomOrigin
from terratrac.io.bag_sinkage import SinkageOffset
from terratrac.io.plausibility import PlausibilityCheck
from terratrac.jit import CompiledKernel, compile_all
from terratrac.parallel import progress_bar
from terratrac.robot import Robot


@dataclass(frozen=True, slots=True)
class LogEstimateSummary(EstimateSummary):
    """Summary of :func:`estimate_log`: the estimate's summary and the files.

    Attributes
    ----------
    input
        The log that was read.
    output
        The estimate file written, or None.
    sinkage_offset_m
        ROS 2 bags with a Range sinkage topic: the offset [m] of
        ``sinkage = offset - range`` (None: the sinkage was used as read).
    sinkage_offset_samples
        The number of reference samples the offset was learned from (None
        when it was given or not used).
    warnings
        Lines about the log that did not stop the estimate (see
        :mod:`terratrac.io.plausibility`).
    """

    input: str = ""
    output: str | None = None
    sinkage_offset_m: float | None = None
    sinkage_offset_samples: int | None = None
    warnings: tuple[str, ...] = ()


#: What each ``reason`` of the estimate means, in the words of the exit-1 message.
REASON_TEXT: Mapping[str, str] = {
    "ok": "gave an estimate",
    "warming_up": "came before the filter had enough informative samples",
    "gap_reset": "followed a time gap that restarts the filter",
    "time_invalid": "had a time_s that is NaN or infinite",
    "time_not_increasing": "had a time_s not after the previous one",
    "input_nonfinite": "had a NaN or infinite slip, sinkage or load (sensor faults)",
    "standstill": "were at standstill (slip undefined, eq. 1)",
    "slip_out_of_range": "had a slip outside [-1, 1]",
    "braking": "were braking (eq. 9 needs a driving slip)",
    "sinkage_below_noise": "had slip or sinkage below their noise floor",
    "load_invalid": "had a wheel load that is not positive",
    "stuck_sensor": "repeated a stuck sensor's value",
    "outlier": "were rejected as outliers",
    "slip_below_noise": "had a slip whose noise swamps the traction curve (torque route)",
    "slip_changing": "came while the slip changed, the contact lagging (torque route)",
}


def no_estimate_message(summary: EstimateSummary, source: str) -> str:
    """Build the exit-1 message of a log without a valid estimate from the run's reasons.

    Parameters
    ----------
    summary
        The run's summary (its ``reasons`` count the rows per reason).
    source
        The log's name, which starts the message.

    Returns
    -------
    str
        One line: ``"run.csv: no valid estimate: of 1200 samples, 900 were
        rejected as outliers (outlier), 300 ..."``, the reasons by decreasing
        count.
    """
    parts = [
        f"{count} {REASON_TEXT.get(reason, 'had reason')} ({reason})"
        for reason, count in sorted(summary.reasons.items(), key=lambda item: -item[1])
        if count
    ]
    return f"{source}: no valid estimate: of {summary.samples} samples, " + "; ".join(parts)


def estimate_log(
    log_path: str | Path,
    out_path: str | Path | None,
    robot: Robot,
    config: EstimatorConfig | None = None,
    *,
    topics: Mapping[str, str] | str | Path | None = None,
    mounting: Mounting | None = None,
    sinkage_offset_m: SinkageOffset = None,
    sinkage_offset_window_s: tuple[float, float] | None = None,
    chunk_rows: int = 16_384,
    progress: bool = False,
    drop_incomplete_last_row: bool = False,
    odom_origin: OdomOrigin | None = None,
) -> LogEstimateSummary:
    """Estimate the traction peak along a drive log, chunk by chunk.

    Memory stays flat: the log is read, estimated and written ``chunk_rows`` rows
    at a time, and the output file appears (atomically) only when complete.
    Columns of the log that the estimator does not produce (ground truth, other
    sensors) are carried through to the output after the estimate columns: the
    numeric ones, then the text ones (a ``frame_id``), each in file order.

    Parameters
    ----------
    log_path
        CSV, Parquet or ROS 2 bag.
    out_path
        Output ``.csv`` or ``.parquet``; None writes nothing.
    robot
        The robot.
    config
        Estimator settings.
    topics
        Topic map for ROS 2 bags.
    mounting
        How the sinkage sensors ride (the passes N of eq. 8; default: one pass).
    sinkage_offset_m, sinkage_offset_window_s
        ROS 2 bags with a ``sensor_msgs/Range`` sinkage topic: the offset [m]
        of ``sinkage = offset - range``, or ``"learn"`` (from the samples at
        standstill, or in the window ``(t0, t1)`` [s]); see :mod:`terratrac.io.bag`.
    chunk_rows
        Rows per chunk.
    progress
        Show a progress bar on stderr.
    drop_incomplete_last_row
        CSV logs: drop a cut last line (fewer values than the header) with a
        warning instead of refusing the log (:func:`~terratrac.io.open_log`).
    odom_origin
        ROS 2 bags: where the odometry frame sits on the map; an Odometry's pose
        then gives the ``x_m``, ``y_m`` carried to the output
        (:mod:`terratrac.io.bag_positions`).

    Returns
    -------
    LogEstimateSummary
        Summary (see :func:`terratrac.estimation.results.summarize`) with
        the ``input`` and ``output`` paths.

    Raises
    ------
    InputError
        Bad log, bad output path, implausible units (sinkage in mm, time in
        ms or ns, wheel speed in rpm; :mod:`terratrac.io.plausibility`); no
        output is left behind.
    """
    reader = open_log(
        log_path,
        chunk_rows=chunk_rows,
        topics=topics,
        sinkage_offset_m=sinkage_offset_m,
        sinkage_offset_window_s=sinkage_offset_window_s,
        drop_incomplete_last_row=drop_incomplete_last_row,
        odom_origin=odom_origin,
    )
    names = reader.columns
    plausible = PlausibilityCheck(
        str(log_path),
        robot.tire.section_height_m,
        robot.radius_m,
        uses_speeds="slip" not in names,
        range_sinkage=reader.range_sinkage,
    )
    layout = log_layout(names, str(log_path), mounting=mounting)
    estimator = make_estimator(robot, config, layout, source=str(log_path))
    out_columns = estimator.columns
    passthrough = [c for c in names if c not in out_columns]
    text_passthrough = [c for c in reader.text_columns if c not in out_columns]
    total = EMPTY_SUMMARY
    with contextlib.ExitStack() as stack:
        stack.enter_context(reader)
        columns = [*out_columns, *passthrough, *text_passthrough]
        writer = stack.enter_context(open_writer(out_path, columns)) if out_path else None
        bar = stack.enter_context(
            progress_bar(
                progress=progress, desc="estimate", unit=" samples", unit_scale=True, leave=False
            )
        )
        for chunk in reader:
            plausible.check(chunk)
            cols = chunk.columns
            table = estimator.update_many(cols["time_s"], cols)
            total = total.merged(summarize(table))
            if writer is not None:
                out: dict[str, Any] = dict(table.columns)
                if table.reason_code is not None:  # no per-row Python strings
                    out["reason"] = Categorical(table.reason_code, REASONS)
                if "route" in out:
                    out["route"] = Categorical(
                        np.asarray(table.columns["route_code"], dtype=np.int8), ROUTE_LABELS
                    )
                    del out["route_code"]
                carried = {c: cols[c] for c in passthrough} | {
                    c: chunk.text[c] for c in text_passthrough
                }
                writer.write(out | carried)
            bar.update(len(table))
        if total.samples == 0:
            raise InputError("log has no samples", source=str(log_path))
        plausible.finish()
    bag = reader if isinstance(reader, BagLogReader) else None
    return LogEstimateSummary(
        samples=total.samples,
        valid_samples=total.valid_samples,
        used_samples=total.used_samples,
        reasons=total.reasons,
        final=total.final,
        mismatch_samples=total.mismatch_samples,
        model_mismatch=total.model_mismatch,
        mismatch_reason=total.mismatch_reason,
        route=total.route,
        input=str(log_path),
        output=None if out_path is None else str(out_path),
        sinkage_offset_m=None if bag is None else bag.sinkage_offset_m,
        sinkage_offset_samples=None if bag is None else bag.sinkage_offset_samples,
        warnings=(*reader.warnings, *plausible.warnings),
    )


def last_valid_terrain(estimate_path: str | Path) -> tuple[float, float, float]:
    """RCI and its interval [kPa] from the last valid row of an estimate file.

    Parameters
    ----------
    estimate_path
        A ``.csv`` or ``.parquet`` written by :func:`estimate_log`.

    Returns
    -------
    tuple of float
        ``(rci_kpa, rci_kpa_lo, rci_kpa_hi)``.

    Raises
    ------
    InputError
        If the file is missing, not an estimate, or has no valid row.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    path = Path(estimate_path)
    needed = ["rci_kpa", "rci_kpa_lo", "rci_kpa_hi", "valid"]
    if not path.is_file():
        raise InputError("file not found", source=str(path))
    try:
        if path.suffix.lower() in (".parquet", ".pq"):
            names = pq.read_schema(path).names
            missing = [c for c in needed if c not in names]
            table = None if missing else pq.read_table(path, columns=needed)
        else:
            with path.open("rb") as fh:
                header = fh.readline().decode("utf-8", errors="replace").strip()
            names = [n.strip().strip('"') for n in header.split(",")]
            missing = [c for c in needed if c not in names]
            table = None
            if not missing:
                types = {c: pa.float64() for c in needed[:3]} | {"valid": pa.bool_()}
                opts = pacsv.ConvertOptions(include_columns=needed, column_types=types)
                table = pacsv.read_csv(path, convert_options=opts)
    except (pa.ArrowInvalid, OSError, UnicodeDecodeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"cannot read the estimate: {first}", source=str(path)) from None
    if missing or table is None:
        raise InputError(
            f"not an estimate file (no column {', '.join(repr(c) for c in missing)}); "
            "write one with terratrac estimate --out",
            source=str(path),
        )
    valid = np.flatnonzero(table.column("valid").to_numpy(zero_copy_only=False))
    if valid.size == 0:
        raise InputError("the estimate has no valid row", source=str(path))
    i = int(valid[-1])
    rci, lo, hi = (float(table.column(c)[i].as_py()) for c in needed[:3])
    return rci, lo, hi


KERNEL_MODULES: tuple[str, ...] = (
    "terratrac.estimation.route_step",
    "terratrac.estimation.fusion_step",
    "terratrac.estimation.net_step",
    "terratrac.estimation.net_fusion",
    "terratrac.estimation.log_step",
    "terratrac.estimation.net_fit",
    "terratrac.simulation._integrator",
    "terratrac.mobility._cells",
)
"""Every module that marks a compiled kernel (:func:`terratrac.jit.kernel`)."""


def compile_kernels() -> tuple[CompiledKernel, ...]:
    """Compile every kernel of terratrac into numba's disk cache (``terratrac compile``).

    The first use of a kernel in a process without a cache compiles it
    (40-50 s for all of them on one core here); from then on each process loads it
    from the cache next to the source in well under a second. Run once after
    installing (on a robot, so that the first estimate is not late), or on an
    idle core beside other work (``make test`` does this while the linters run).

    Returns
    -------
    tuple of CompiledKernel
        One per kernel: its name, the seconds it took and whether it came from the cache.
    """
    for name in KERNEL_MODULES:
        importlib.import_module(name)
    return compile_all()
