"""The streaming net-traction route on simulated four-wheel drives over sandy soils.

Run with ``PYTHONPATH=src .venv/bin/python bench/net_route_bench.py [SEEDS]`` (default 20
seeds; each seed is one drive per controller). Each drive is the ``four_wheel_sandy``
scenario with its soil's RCI drawn per seed from 150-300 kPa (Bn 7.5-15 at the static
load), the IMU logged with an accelerometer bias of ``g sin 0.3 deg`` (a unit mounted
0.3 deg pitched: its pitch reads 0.3 deg too), the logged torques 5 % high (the motor
currents dropped, so the route reads the scaled torque) and the estimator's robot 3 %
heavier than the simulated one. Two controllers:

* ``probe``: traction control with a slip probe past the peak every 10 s;
* ``traction``: traction control alone (the slip stays below the peak);
* ``velocity``: the PI speed controller (the slip stays low).

At the last row of each drive: the net route's ``mu_peak_net`` against the
simulator's ``true_mu_peak`` (|error| median and p95, in %; the fused ``mu_peak``'s
beside it, and the fusion's without the net route), ``slip_peak_net`` against
``true_slip_peak``, whether the interval ``[mu_peak_net_lo, mu_peak_net_hi]``
covers the truth, ``peak_observed``, and on the unprobed drives the count of
*confidently wrong* intervals (more than 10 % of the truth away from it). Targets:
probed median <= 3 %, p95 <= 8 %, |S_p error| <= 0.06 on 90 %, coverage >= 90 %,
peak_observed >= 95 %; unprobed coverage >= 90 %, none confidently wrong,
peak_observed false >= 95 %.
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np

from terratrac.estimation import EstimatorConfig, log_layout, make_estimator
from terratrac.robot import GRAVITY_MPS2
from terratrac.simulation import load_scenario
from terratrac.simulation.controllers import run

TORQUE_SCALE = 1.05
MASS_SCALE = 1.03
ACCEL_BIAS_MPS2 = GRAVITY_MPS2 * math.sin(math.radians(0.3))
RCI_RANGE_KPA = (150.0, 300.0)


def drive(seed: int, controller: str) -> dict[str, float]:
    """Simulate one drive and return the last row's errors and flags."""
    rci = RCI_RANGE_KPA[0] + (RCI_RANGE_KPA[1] - RCI_RANGE_KPA[0]) * ((seed * 0.618034) % 1.0)
    base = load_scenario("four_wheel_sandy").with_overrides(
        seed=seed, log_imu=True, imu_accel_bias_mps2=ACCEL_BIAS_MPS2, imu_pitch_bias_deg=0.3
    )
    segments = tuple(dataclasses.replace(s, rci_kpa=rci) for s in base.terrain.segments)
    scenario = dataclasses.replace(
        base, terrain=dataclasses.replace(base.terrain, segments=segments)
    )
    cols = run(scenario, controller).log_columns()  # type: ignore[arg-type]
    log = {k: v for k, v in cols.items() if not k.startswith("motor_current_a")}
    for k in list(log):
        if k.startswith("wheel_torque_nm"):
            log[k] = log[k] * TORQUE_SCALE
    robot = dataclasses.replace(scenario.robot, mass_kg=scenario.robot.mass_kg * MASS_SCALE)
    names = [k for k in log if not k.startswith("true_")]
    table = make_estimator(robot, None, log_layout(names)).update_many(log["time_s"], log)
    alone = EstimatorConfig().with_keys({"net.enabled": False})
    models = make_estimator(robot, alone, log_layout(names)).update_many(log["time_s"], log)
    i = -1
    true_mu = float(cols["true_mu_peak"][i])
    mu = float(table["mu_peak_net"][i])
    return {
        "rci": rci,
        "mu_err": (mu - true_mu) / true_mu,
        "sp_err": float(table["slip_peak_net"][i]) - float(cols["true_slip_peak"][i]),
        "covered": float(table["mu_peak_net_lo"][i] <= true_mu <= table["mu_peak_net_hi"][i]),
        "observed": float(table["peak_observed"][i]),
        "wrong": float(
            table["mu_peak_net_lo"][i] > 1.1 * true_mu or table["mu_peak_net_hi"][i] < 0.9 * true_mu
        ),
        "kappa": float(table["torque_scale_net"][i]),
        "fused_err": (float(table["mu_peak"][i]) - true_mu) / true_mu,
        "model_err": (float(models["mu_peak"][i]) - true_mu) / true_mu,
    }


def _share(rows: list[dict[str, float]], key: str) -> float:
    """Return the percentage of drives whose ``key`` is 1."""
    return 100.0 * float(np.mean([r[key] for r in rows]))


def main() -> None:
    """Print each drive and the targets."""
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    for controller in ("probe", "traction", "velocity"):
        rows = [drive(seed, controller) for seed in range(1, seeds + 1)]
        for seed, r in enumerate(rows, start=1):
            print(
                f"{controller:>8} seed {seed:>2} RCI {r['rci']:5.0f}: "
                f"mu err {100 * r['mu_err']:+6.2f} %  S_p err {r['sp_err']:+.3f}  "
                f"covered {r['covered']:.0f}  observed {r['observed']:.0f}  "
                f"kappa {r['kappa']:.3f}  fused mu_peak err {100 * r['fused_err']:+6.2f} %"
            )
        err = np.abs([100 * r["mu_err"] for r in rows])
        sp = np.abs([r["sp_err"] for r in rows])
        fused = np.abs([100 * r["fused_err"] for r in rows])
        model = np.abs([100 * r["model_err"] for r in rows])
        print(
            f"{controller}: {len(rows)} drives, |mu_p err| median {np.median(err):.2f} % "
            f"p95 {np.percentile(err, 95):.2f} %, |S_p err| <= 0.06 on "
            f"{100 * np.mean(sp <= 0.06):.0f} %, coverage {_share(rows, 'covered'):.0f} %, "
            f"peak_observed {_share(rows, 'observed'):.0f} %, "
            f"confidently wrong {int(sum(r['wrong'] for r in rows))}; fused mu_peak |err| "
            f"median {np.median(fused):.2f} % p95 {np.percentile(fused, 95):.2f} % "
            f"(without the net route {np.median(model):.2f} %, {np.percentile(model, 95):.2f} %)"
        )


if __name__ == "__main__":
    main()
