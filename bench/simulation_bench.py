"""Benchmark of the simulator: realtime factor and speed against solve_ivp at equal accuracy.

Run with ``.venv/bin/python bench/simulation_bench.py``. Everything is measured in
this one run, on one core:

* realtime factor of a 60 s run of the ``sandy`` scenario (best of 5);
* the error of the fast ROS2 integrator against a tight Radau reference
  (rtol 1e-9) on the same right-hand side, after the start-up (t >= 0.5 s);
* the loosest Radau tolerance whose error is no larger than ROS2's, its run time,
  and the speed ratio at that equal accuracy.
"""

from __future__ import annotations

import time

import numpy as np

from terratrac.models.axle import FRONT, REAR
from terratrac.simulation import load_scenario, simulate

DURATION_S = 60.0
COMPARE_FROM_S = 0.5


def _errors(fast, ref):
    w = ref.time_s >= COMPARE_FROM_S
    dv = np.max(np.abs(fast.body_speed_mps[w] - ref.body_speed_mps[w]))
    ds = max(
        np.max(np.abs(fast.slip[:, FRONT][w] - ref.slip[:, FRONT][w])),
        np.max(np.abs(fast.slip[:, REAR][w] - ref.slip[:, REAR][w])),
    )
    v_scale = np.max(np.abs(ref.body_speed_mps))
    s_scale = max(np.max(np.abs(ref.slip[:, FRONT][w])), np.max(np.abs(ref.slip[:, REAR][w])))
    return dv / v_scale, ds / s_scale


def _timed(scenario, repeats, **kw):
    best = np.inf
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate(scenario, **kw)
        best = min(best, time.perf_counter() - t0)
    assert result is not None
    return result, best


def main() -> None:
    scenario = load_scenario("sandy", duration_s=DURATION_S)
    fast, t_fast = _timed(scenario, 5)
    print(f"scenario: {scenario.name}, {DURATION_S:.0f} s at {scenario.sample_hz:.0f} Hz")
    print(f"ROS2 run time: {t_fast * 1e3:.1f} ms  -> realtime factor {DURATION_S / t_fast:.0f}x")
    ref, t_ref = _timed(scenario, 1, method="radau", rtol=1e-9, atol=1e-10)
    print(f"Radau reference (rtol 1e-9) run time: {t_ref:.2f} s")
    ev, es = _errors(fast.trajectory, ref.trajectory)
    print(f"ROS2 vs reference (t >= {COMPARE_FROM_S} s): max speed error {100 * ev:.4f} %, ")
    print(f"  max slip error {100 * es:.4f} % (both relative to the run's largest value)")
    print(f"speed ratio vs the rtol 1e-9 reference: {t_ref / t_fast:.0f}x")
    chosen = None
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        loose, t_loose = _timed(scenario, 1, method="radau", rtol=rtol, atol=rtol * 1e-2)
        lv, ls = _errors(loose.trajectory, ref.trajectory)
        print(
            f"  Radau rtol {rtol:.0e}: {t_loose:.2f} s, speed error {100 * lv:.4f} %, "
            f"slip error {100 * ls:.4f} %"
        )
        if lv <= ev and ls <= es:
            chosen = (rtol, t_loose)
            break
    if chosen is None:
        print("no Radau tolerance tried reached ROS2's accuracy")
    else:
        rtol, t_loose = chosen
        print(
            f"equal accuracy: Radau rtol {rtol:.0e} takes {t_loose:.2f} s -> "
            f"ROS2 is {t_loose / t_fast:.0f}x faster"
        )


if __name__ == "__main__":
    main()
