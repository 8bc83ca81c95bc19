"""What the estimator tests share: the sinkage route streamed and in one batch, one-wheel
sinkage logs (with every kind of fault too) and how close stream and batch must be.

Used by ``tests/estimation`` and by the estimator contract, fuzzing and honesty tests of
``tests/across_modules``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from terratrac.estimation import (
    ESTIMATE_COLUMNS,
    EstimateTable,
    EstimatorConfig,
    OnlineEstimator,
    estimate_batch,
)
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.robot import Robot, load_robot

ROBOT = load_robot("default")
T = ROBOT.tire


def sinkage(rci: float | np.ndarray, slip: np.ndarray, load: float | np.ndarray | None = None):
    w = ROBOT.wheel_load_kn if load is None else load
    return willoughby_sinkage(
        rci, slip, w, T.width_m, T.diameter_m, T.section_height_m, T.deflection_m
    )


def assert_same(table: EstimateTable, rows: list) -> None:
    """Assert that a batch table holds the streamed estimates (:func:`assert_stream_is_batch`)."""
    rows_by_column = {col: np.array([getattr(r, col) for r in rows]) for col in ESTIMATE_COLUMNS}
    assert_stream_is_batch(table.columns, rows_by_column)


def stream(robot: Robot, log: dict[str, np.ndarray], config: EstimatorConfig | None = None):
    est = OnlineEstimator(robot, config)
    rows = []
    keys = [k for k in ("body_speed_mps", "wheel_speed_radps", "slip", "wheel_load_kn") if k in log]
    for i in range(log["time_s"].size):
        kw = {k: float(log[k][i]) for k in keys}
        rows.append(est.update(float(log["time_s"][i]), float(log["sinkage_m"][i]), **kw))
    return rows


def batch(log: dict[str, np.ndarray], config: EstimatorConfig | None = None) -> EstimateTable:
    kw = {
        k: log[k]
        for k in ("body_speed_mps", "wheel_speed_radps", "slip", "wheel_load_kn")
        if k in log
    }
    return estimate_batch(ROBOT, log["time_s"], log["sinkage_m"], config=config, **kw)


RECURSION_COLUMNS = ("time_s", "slip", "valid", "used", "model_mismatch", "reason")
"""Columns that stream and batch take from the same compiled recursion, bit for bit."""

ROUNDING = 1e-14
"""Relative tolerance of the output stage, stream against batch (~45 ulp): output_tolerance."""

FUSED_ROUNDING = 1e-12
"""Relative tolerance of the fusion's own columns (every wheel's envelope, each route's
RCI): the output stage's rounding through the fusion's sums of exp (a few hundred ulp)."""


def output_tolerance(table: Mapping[str, np.ndarray], col: str) -> np.ndarray:
    """Largest |stream - batch| of an output column allowed by rounding alone.

    The batch output stage evaluates exp, expm1 and log with NumPy's SIMD loops,
    the stream with the math module; both are within 1 ulp (eps = 2.2e-16
    relative) of the exact value, and every other operation is the same
    IEEE operation on the same operands, so (in ulp): RCI = exp(.) <= 1,
    Bn = k RCI <= 2 (eq. 2); in eq. 5, -A = C1 expm1(-C2 Bn) <= 4, sqrt(Bn) <= 2,
    the ratio A sqrt(Bn) C3 / C6 <= 8, hence S_p = ln(ratio) / C3 is off by
    <= 9 eps / C3 absolute (clipped S_p exactly); mu_p = T1 - T2 with
    T1 = A (1 - e^{-C3 S}) <= C1 and T2 = C5 / Bn + C6 S / sqrt(Bn) is
    stationary in S at an interior peak (dmu/dS = 0), so it is off by
    <= ~10 eps (C1 + C5 / Bn + C6 / sqrt(Bn)) absolute; the traction mu_p W by
    mu_p's relative error + 1 ulp. :data:`ROUNDING` (45 eps) bounds these
    with a margin of 4 or more, while any real difference (a wrong operand, the
    wrong interval bound) moves the values by orders of magnitude more.
    """
    c = T.coefficients
    want = np.abs(table[col])
    suffix = col[-3:] if col.endswith(("_lo", "_hi")) else ""
    bn = table["mobility_number" + suffix]
    with np.errstate(invalid="ignore", divide="ignore"):
        mu_scale = c.c1 + c.c5 / bn + c.c6 / np.sqrt(bn)  # >= |T1| + |T2|
        if col.startswith("mu_peak"):
            return ROUNDING * mu_scale
        if col.startswith("slip_peak"):
            return np.full(want.shape, ROUNDING * (1.0 + 1.0 / c.c3))
        if "traction" in col:
            return want * ROUNDING * (mu_scale / np.abs(table["mu_peak" + suffix]) + 1.0)
        return ROUNDING * want  # RCI and Bn


# -- the logs ------------------------------------------------------------------------------
Log = dict[str, np.ndarray]


def sinkage_log(n: int = 3000, rci: float = 200.0, seed: int = 0) -> Log:
    """A one-wheel sinkage log of the paper's world: eq. 8 with 0.005 slip and 5 % sinkage noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    s_true = 0.12 + 0.04 * np.sin(0.7 * t)
    z_true = sinkage(rci, s_true)
    return {
        "time_s": t,
        "slip": s_true + rng.normal(0, 0.005, n),
        "sinkage_m": z_true * (1 + rng.normal(0, 0.05, n)),
    }


def faulty_log(seed: int = 1) -> Log:
    """A one-wheel sinkage log with every kind of fault: spikes, NaN, a negative sinkage,
    braking, a slip out of range and an infinite one, a stuck sensor, a repeated and a
    backward time stamp, a gap that resets the filter and a NaN time."""
    log = sinkage_log(2500, seed=seed)
    rng = np.random.default_rng(seed)
    z, s, t = log["sinkage_m"], log["slip"], log["time_s"]
    z[rng.choice(z.size, 25, replace=False)] *= 3.0  # spikes
    z[100:110] = np.nan
    z[200] = -0.01
    s[300:305] = -0.2  # braking
    s[400] = 1.5
    s[500] = np.inf
    z[600:630] = z[600]  # stuck sensor
    t[700] = t[699]  # duplicate timestamp
    t[800] = t[790]  # time going backwards
    t[1200:] += 2.0  # a gap that resets the filter
    t[1500] = np.nan
    return log


def assert_stream_is_batch(whole: Mapping[str, np.ndarray], rows: Mapping[str, np.ndarray]) -> None:
    """Assert that a batch table holds the streamed rows (up to the output's rounding).

    Both paths run the same compiled recursion, so the flags, the reasons, the
    time and the slip are equal bit for bit; the output stage (RCI, Bn, eq. 5,
    eq. 17) is the vectorised face in the batch and the scalar one in the
    stream, equal to the rounding of :func:`output_tolerance`.
    """
    for col in rows:
        got, want = np.asarray(whole[col]), rows[col]
        if col in RECURSION_COLUMNS or got.dtype.kind != "f":
            np.testing.assert_array_equal(got, want, err_msg=col)
            continue
        np.testing.assert_array_equal(np.isnan(got), np.isnan(want), err_msg=col)
        ok = ~np.isnan(want)
        err = np.abs(got - want)[ok]
        if col in ESTIMATE_COLUMNS:
            bound = output_tolerance(whole, col)[ok]
        else:  # the fusion's own columns
            bound = FUSED_ROUNDING * np.abs(want[ok])
        assert (err <= bound).all(), (col, float(np.max(err / np.maximum(bound, 1e-300))))
