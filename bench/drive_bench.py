"""The four-wheel estimator's speed, both routes: batch throughput and streaming cost.

Run with ``.venv/bin/python bench/drive_bench.py``; ``make bench`` runs it too. A
four-wheel drive of ``four_wheel_sandy`` (sensor noise, torque logged) is tiled to
400,000 time steps and estimated:

* batch (:meth:`~terratrac.estimation.fusion.DriveEstimator.update_many`, one chunk of
  65,536 steps at a time, as ``terratrac estimate`` reads) with the torque route alone
  on four wheels and with both routes on four wheels, against the baseline measured in
  the same run: the one-wheel sinkage estimator (``OnlineEstimator.update_many``) on
  the front-left wheel's columns;
* streaming (:meth:`~terratrac.estimation.fusion.DriveEstimator.update`, one time step
  of four wheels and both routes per call), median of 5 repeats of 3,000 steps,
  against the one-wheel ``OnlineEstimator.update`` timed after each repeat;
* every route on four wheels: the same drive with its inertial measurement unit logged
  (``log_imu``), so that :func:`~terratrac.estimation.front.make_estimator` runs the
  sinkage and torque routes with the net-traction route beside them
  (:class:`~terratrac.estimation.front.LogEstimator`, as ``terratrac estimate`` does):
  batch over the first 40,000 time steps and streaming as above, as ratios to the
  one-wheel baseline (streaming: the median of the five repeats' ratios, each to the
  one-wheel update timed right after it; batch: to the baseline timed again right after
  it; so that the machine's speed, which drifts by a third over a minute here, moves
  both sides of a ratio alike); then the same with the
  peak never refitted (``net.min_blocks`` out of reach: the net route's compiled
  recursion alone, without the curve fits of its refits, about one a second of log time);
  between the two, one refit's time on the drive's bins after 30 s (the least of 7
  repeats of 100).

Targets: batch >= 2 M time steps/s over four wheels, streaming <= 20 us a time step; with
every route, streaming <= 4 x the one-wheel update and batch >= 0.5 x the one-wheel rate.
"""

from __future__ import annotations

import statistics
import time
import timeit

import numpy as np

from terratrac.estimation import OnlineEstimator, net_step
from terratrac.estimation.front import LogEstimator, make_estimator
from terratrac.estimation.fusion import DriveEstimator, WheelSignals
from terratrac.estimation.layout import log_layout
from terratrac.estimation.settings import EstimatorConfig
from terratrac.models.axle import WHEEL_POSITIONS
from terratrac.simulation.scenario import load_scenario, simulate

STEPS = 400_000
NET_STEPS = 40_000
CHUNK = 65_536
BATCH_TARGET = 2.0e6
STREAM_TARGET_US = 20.0


def _log(*, imu: bool = False) -> tuple[object, dict[str, np.ndarray]]:
    scenario = load_scenario("four_wheel_sandy").with_overrides(log_imu=imu)
    cols = simulate(scenario).log_columns()
    n = cols["time_s"].size
    reps = -(-STEPS // n)
    big = {k: np.tile(v, reps)[:STEPS] for k, v in cols.items()}
    big["time_s"] = np.arange(STEPS) * 0.01
    return scenario.robot, big


def _signals(cols: dict[str, np.ndarray], a: int, b: int, routes: tuple[str, ...]):
    out = {}
    for p in WHEEL_POSITIONS:
        out[p] = WheelSignals(
            wheel_speed_radps=cols[f"wheel_speed_radps_{p}"][a:b],
            wheel_torque_nm=cols[f"wheel_torque_nm_{p}"][a:b] if "torque" in routes else None,
            sinkage_m=cols[f"sinkage_m_{p}"][a:b] if "sinkage" in routes else None,
            wheel_load_kn=cols[f"wheel_load_kn_{p}"][a:b],
        )
    return out


def batch_rate(robot, cols, routes: tuple[str, ...]) -> float:
    est = DriveEstimator(robot, wheels=dict.fromkeys(WHEEL_POSITIONS, routes))
    est.update_many(
        cols["time_s"][:100],
        _signals(cols, 0, 100, routes),
        body_speed_mps=cols["body_speed_mps"][:100],
    )  # compile
    est = DriveEstimator(robot, wheels=dict.fromkeys(WHEEL_POSITIONS, routes))
    t0 = time.perf_counter()
    for a in range(0, STEPS, CHUNK):
        b = min(a + CHUNK, STEPS)
        est.update_many(
            cols["time_s"][a:b],
            _signals(cols, a, b, routes),
            body_speed_mps=cols["body_speed_mps"][a:b],
            body_accel_mps2=cols["body_accel_mps2"][a:b],
            pitch_deg=cols["pitch_deg"][a:b],
        )
    return STEPS / (time.perf_counter() - t0)


def baseline_rate(robot, cols) -> float:
    est = OnlineEstimator(robot)
    est.update_many(
        cols["time_s"][:100],
        cols["sinkage_m_fl"][:100],
        body_speed_mps=cols["body_speed_mps"][:100],
        wheel_speed_radps=cols["wheel_speed_radps_fl"][:100],
    )
    est = OnlineEstimator(robot)
    t0 = time.perf_counter()
    for a in range(0, STEPS, CHUNK):
        b = min(a + CHUNK, STEPS)
        est.update_many(
            cols["time_s"][a:b],
            cols["sinkage_m_fl"][a:b],
            body_speed_mps=cols["body_speed_mps"][a:b],
            wheel_speed_radps=cols["wheel_speed_radps_fl"][a:b],
            wheel_load_kn=cols["wheel_load_kn_fl"][a:b],
        )
    return STEPS / (time.perf_counter() - t0)


def one_wheel_us(robot, cols, n: int = 3000) -> float:
    """Time the one-wheel ``OnlineEstimator.update`` over ``n`` samples [us a sample]."""
    t = cols["time_s"]
    v = cols["body_speed_mps"]
    z = cols["sinkage_m_fl"]
    om = cols["wheel_speed_radps_fl"]
    one = OnlineEstimator(robot)
    one.update(0.0, 0.01, body_speed_mps=1.0, wheel_speed_radps=3.0)  # compile
    one = OnlineEstimator(robot)
    t0 = time.perf_counter()
    for i in range(n):
        one.update(
            float(t[i]), float(z[i]), body_speed_mps=float(v[i]), wheel_speed_radps=float(om[i])
        )
    return (time.perf_counter() - t0) / n * 1e6


def stream_us(robot, cols, n: int = 3000, repeats: int = 5) -> tuple[float, float]:
    fields = ("wheel_speed_radps", "wheel_torque_nm", "sinkage_m", "wheel_load_kn")
    rows = [
        {p: {f: float(cols[f"{f}_{p}"][i]) for f in fields} for p in WHEEL_POSITIONS}
        for i in range(n)
    ]
    t = cols["time_s"]
    v = cols["body_speed_mps"]
    drive, single = [], []
    for _ in range(repeats):
        est = DriveEstimator(robot, wheels=dict.fromkeys(WHEEL_POSITIONS, ("sinkage", "torque")))
        est.update(0.0, rows[0], body_speed_mps=float(v[0]))  # compile
        est = DriveEstimator(robot, wheels=dict.fromkeys(WHEEL_POSITIONS, ("sinkage", "torque")))
        t0 = time.perf_counter()
        for i in range(n):
            est.update(float(t[i]), rows[i], body_speed_mps=float(v[i]))
        drive.append((time.perf_counter() - t0) / n * 1e6)
        single.append(one_wheel_us(robot, cols, n))
    return statistics.median(drive), statistics.median(single)


NO_REFITS = EstimatorConfig().with_keys({"net.min_blocks": 10**9})
"""The settings with the net route's peak never refitted: its per-sample recursion alone."""


def _every_route(robot, cols, config: EstimatorConfig | None = None) -> LogEstimator:
    est = make_estimator(robot, config, log_layout(list(cols)))
    assert est.net is not None, "the log must carry the net route's columns"
    return est


def net_batch_rate(robot, cols, config: EstimatorConfig | None = None) -> float:
    _every_route(robot, cols, config).update_many(
        cols["time_s"][:100], {k: v[:100] for k, v in cols.items()}
    )  # compile
    est = _every_route(robot, cols, config)
    t0 = time.perf_counter()
    for a in range(0, NET_STEPS, CHUNK):
        b = min(a + CHUNK, NET_STEPS)
        est.update_many(cols["time_s"][a:b], {k: v[a:b] for k, v in cols.items()})
    return NET_STEPS / (time.perf_counter() - t0)


def net_stream_us(
    robot, cols, config: EstimatorConfig | None = None, n: int = 3000, repeats: int = 5
) -> tuple[float, float]:
    """Time every route's streamed step, each repeat beside a one-wheel update's.

    Returns the median time a step [us] and the median of the repeats' ratios to the
    one-wheel update timed right after each (so that a machine whose speed drifts
    between the two does not move the ratio).
    """
    rows = [{k: float(v[i]) for k, v in cols.items()} for i in range(n)]
    t = cols["time_s"]
    times, ratios = [], []
    for _ in range(repeats):
        _every_route(robot, cols, config).update(float(t[0]), rows[0])  # compile
        est = _every_route(robot, cols, config)
        t0 = time.perf_counter()
        for i in range(n):
            est.update(float(t[i]), rows[i])
        times.append((time.perf_counter() - t0) / n * 1e6)
        ratios.append(times[-1] / one_wheel_us(robot, cols, n))
    return statistics.median(times), statistics.median(ratios)


def refit_ms(robot, cols, n: int = 3000) -> tuple[float, int]:
    """Time one refit of the net route's peak on its bins after ``n`` streamed steps.

    The least of 7 repeats of 100 refits [ms] (``net_step.DUE``: refitted whether
    due or not; the bins do not change), and the number of bins.
    """
    est = _every_route(robot, cols)
    est.update_many(cols["time_s"][:n], {k: v[:n] for k, v in cols.items()})
    net = est.net
    t = float(cols["time_s"][n - 1])
    net.refit(t, net_step.DUE)
    best = min(timeit.repeat(lambda: net.refit(t, net_step.DUE), number=100, repeat=7))
    return best / 100 * 1e3, len(net.points()[0])


def main() -> None:
    robot, cols = _log()
    base = baseline_rate(robot, cols)
    torque = batch_rate(robot, cols, ("torque",))
    both = batch_rate(robot, cols, ("sinkage", "torque"))
    print(f"baseline: one-wheel sinkage estimator, batch {base / 1e6:.2f} M samples/s")
    for label, rate in (("torque route", torque), ("both routes", both)):
        verdict = "met" if rate >= BATCH_TARGET else "MISSED"
        print(
            f"four wheels, {label}: batch {rate / 1e6:.2f} M time steps/s "
            f"({rate / base:.2f} x the one-wheel baseline; target >= "
            f"{BATCH_TARGET / 1e6:g} M: {verdict})"
        )
    drive, single = stream_us(robot, cols)
    verdict = "met" if drive <= STREAM_TARGET_US else "MISSED"
    print(
        f"four wheels, both routes: streaming {drive:.1f} us a time step "
        f"({drive / single:.1f} x the one-wheel update's {single:.2f} us; target <= "
        f"{STREAM_TARGET_US:g} us: {verdict})"
    )
    robot, imu = _log(imu=True)
    # each batch ratio to the baseline measured again right after it (the machine drifts)
    rate = net_batch_rate(robot, imu)
    batch_ratio = rate / baseline_rate(robot, cols)
    every, ratio = net_stream_us(robot, imu)
    stream_ok = "met" if ratio <= 4.0 else "MISSED"
    batch_ok = "met" if batch_ratio >= 0.5 else "MISSED"
    print(
        f"four wheels with the IMU, every route (net route too): streaming {every:.1f} us a "
        f"time step ({ratio:.1f} x the one-wheel update timed beside it; target <= 4 x: "
        f"{stream_ok}), batch {rate / 1e6:.3f} M time steps/s ({batch_ratio:.3f} x the "
        f"one-wheel baseline timed after it; target >= 0.5 x: {batch_ok})"
    )
    ms, bins = refit_ms(robot, imu)
    print(f"  a refit of the net route's peak on its {bins} bins after 30 s: {ms:.3f} ms")
    rate = net_batch_rate(robot, imu, NO_REFITS)
    batch_ratio = rate / baseline_rate(robot, cols)
    every, ratio = net_stream_us(robot, imu, NO_REFITS)
    print(
        f"  the same without the net route's peak refits (its recursion alone): streaming "
        f"{every:.1f} us a time step ({ratio:.1f} x), batch {rate / 1e6:.3f} M "
        f"time steps/s ({batch_ratio:.3f} x)"
    )


if __name__ == "__main__":
    main()
