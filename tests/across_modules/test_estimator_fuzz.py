"""Property-based fuzzing of the streaming estimator with every kind of sensor fault.

Each example builds a clean paper-mode log of the default robot on one soil,
injects a random schedule of faults, and streams it sample by sample. Across
the examples of one run the estimator sees well over 100,000 samples.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st

from estimation_helpers import assert_same, sinkage
from terratrac.estimation import ESTIMATE_COLUMNS, OnlineEstimator, estimate_batch
from terratrac.robot import load_robot

ROBOT = load_robot("default")
T = ROBOT.tire
N_SAMPLES = 2500  # per example; 50 examples -> 125,000 samples per run
CLEAN_TAIL = 600  # fault-free samples at the end of every log (6 s at 100 Hz)
EXAMPLES = 50

FAULTS = (
    "nan",
    "inf",
    "sinkage_nonpositive",
    "speed_zero",
    "speed_negative",
    "slip_out_of_range",
    "dropout",
    "time_gap",
    "spike",
    "stuck",
    "time_backwards",
    "duplicate_time",
)

fault = st.tuples(
    st.sampled_from(FAULTS),
    st.integers(0, N_SAMPLES - CLEAN_TAIL - 1),  # start
    st.integers(1, 80),  # length
)


def clean_log(seed: int, rci: float) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(N_SAMPLES) / 100.0
    s_true = 0.08 + 0.04 * np.sin(0.5 * t + seed)
    v = 1.0 + 0.3 * np.sin(0.2 * t)
    z_true = sinkage(rci, s_true)
    return {
        "time_s": t,
        "body_speed_mps": v + rng.normal(0, 0.01, N_SAMPLES),
        "wheel_speed_radps": v / (1 - s_true) / ROBOT.radius_m + rng.normal(0, 0.01, N_SAMPLES),
        "sinkage_m": z_true * (1 + rng.normal(0, 0.05, N_SAMPLES)),
    }


def inject(log: dict[str, np.ndarray], faults: list[tuple[str, int, int]], seed: int) -> None:
    """Apply the faults in place; 'dropout' rows are removed at the end."""
    rng = np.random.default_rng(seed)
    keep = np.ones(N_SAMPLES, dtype=bool)
    t, v, om, z = (log[k] for k in ("time_s", "body_speed_mps", "wheel_speed_radps", "sinkage_m"))
    limit = N_SAMPLES - CLEAN_TAIL
    for kind, start, length in faults:
        sl = slice(start, min(start + length, limit))
        col = (v, om, z)[start % 3]
        if kind == "nan":
            col[sl] = np.nan
        elif kind == "inf":
            col[sl] = np.inf if start % 2 else -np.inf
        elif kind == "sinkage_nonpositive":
            z[sl] = -np.abs(z[sl]) * (start % 2)
        elif kind == "speed_zero":
            v[sl] = 0.0
            om[sl] = 0.0
        elif kind == "speed_negative":
            v[sl] = -np.abs(v[sl])
        elif kind == "slip_out_of_range":
            om[sl] = -np.abs(om[sl])  # wheel against travel
        elif kind == "dropout":
            keep[sl] = False
        elif kind == "time_gap":
            t[sl.start :] += 0.3 + 2.0 * (start % 2)  # below and above the reset threshold
        elif kind == "spike":
            idx = rng.integers(sl.start, sl.stop, size=max(1, length // 10))
            z[idx] *= rng.choice([0.2, 3.0], size=idx.size)
        elif kind == "stuck":
            z[sl] = z[sl.start]
        elif kind == "time_backwards":
            t[sl] -= 0.5
        elif kind == "duplicate_time":
            t[sl] = t[sl.start]
    for key in log:
        log[key] = log[key][keep]


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, database=None)
# two streams hypothesis found: zero speeds after a run of NaN speeds
# looked like a plausible rest, whose rolling sinkage became the zero-slip sinkage (2.7x
# off on grass, and an unbounded interval marked valid)
@example(faults=[("nan", 202, 80), ("nan", 349, 36), ("speed_zero", 279, 80)], seed=321, rci=2000.0)
@example(
    faults=[
        ("time_gap", 167, 11),
        ("speed_zero", 400, 63),
        ("nan", 463, 61),
        ("sinkage_nonpositive", 1288, 17),
        ("dropout", 360, 57),
    ],
    seed=1528,
    rci=2000.0,
)
@given(
    faults=st.lists(fault, min_size=1, max_size=12),
    seed=st.integers(0, 2**16),
    rci=st.sampled_from([200.0, 600.0, 2000.0]),
)
def test_faulty_stream_stays_finite_or_flagged_and_recovers(faults, seed, rci):
    log = clean_log(seed, rci)
    inject(log, faults, seed)
    est = OnlineEstimator(ROBOT)
    rows = [
        est.update(
            float(log["time_s"][i]),
            float(log["sinkage_m"][i]),
            body_speed_mps=float(log["body_speed_mps"][i]),
            wheel_speed_radps=float(log["wheel_speed_radps"][i]),
        )
        for i in range(log["time_s"].size)
    ]
    numeric = [
        c
        for c in ESTIMATE_COLUMNS
        if c not in ("time_s", "slip", "slip_band_gap", "rci_raw_kpa", "valid", "used", "reason")
    ]
    for row in rows:
        if row.valid:
            assert all(math.isfinite(getattr(row, c)) for c in numeric), row
        else:
            assert row.reason != "ok", row
    # Recovery: the last CLEAN_TAIL samples are fault-free (6 s). Sensor-mode slip noise
    # ~0.01/v relative to S ~ 0.08 and 5 % sinkage noise give ~3 % per-sample ln RCI noise;
    # the filter averages >= 27 samples, so 3 % is ~5 sigma of the fast filter.
    tail = rows[-100:]
    assert all(r.valid for r in tail)
    err = max(abs(r.rci_kpa / rci - 1) for r in tail)
    assert err < 0.03, err
    # The batch path gives the same numbers on the same faulty log.
    table = estimate_batch(
        ROBOT,
        log["time_s"],
        log["sinkage_m"],
        body_speed_mps=log["body_speed_mps"],
        wheel_speed_radps=log["wheel_speed_radps"],
    )
    assert_same(table, rows)  # the recursion bit for bit, the output to its rounding
