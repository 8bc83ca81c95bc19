"""The streaming net-traction route scored on simulated four-wheel drives, probed and unprobed.

Each drive is the ``four_wheel_sandy`` scenario with its soil's RCI drawn per seed
from :data:`RCI_RANGE_KPA` (Bn 7.5-15 at the static load), the IMU logged with an
accelerometer bias of ``g sin 0.3 deg`` (:data:`ACCEL_BIAS_MPS2`: a unit mounted
0.3 deg pitched, its pitch reading 0.3 deg too), the logged torques
:data:`TORQUE_SCALE` times the true ones (the motor currents dropped, so the route
reads the scaled torque) and the estimator's robot :data:`MASS_SCALE` times as heavy
as the simulated one. One drive per seed and controller (:data:`NET_CONTROLLERS`):

* ``probe``: traction control with a slip probe past the peak every 10 s;
* ``traction``: traction control alone (the slip stays below the peak);
* ``velocity``: the PI speed controller (the slip stays low).

:func:`net_drive` scores the last row of one drive (:class:`NetDrive`): the net
route's ``mu_peak_net`` against the simulator's ``true_mu_peak``, its
``slip_peak_net`` against ``true_slip_peak``, whether its interval covers the truth,
``peak_observed``, whether the interval is *confidently wrong* (more than
:data:`WRONG_MARGIN` of the truth away from it), and the fused ``mu_peak`` with
the net route and without it. :func:`net_route_row` pools one controller's drives
(:class:`NetRouteRow`), :func:`net_route_rows` runs them all and
:func:`net_route_target_checks` checks the targets. ``terratrac reproduce`` runs
:data:`REPORT_SEEDS` seeds per controller; ``bench/net_route_bench.py`` runs 20.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Final

import numpy as np

from terratrac.estimation import EstimatorConfig
from terratrac.parallel import parallel_map
from terratrac.reproduce.mismatch import TargetCheck
from terratrac.reproduce.routes import drive_table
from terratrac.results import Result
from terratrac.robot import GRAVITY_MPS2
from terratrac.simulation import Scenario, load_scenario
from terratrac.simulation.controllers import ControllerKind, run

__all__ = [
    "ACCEL_BIAS_MPS2",
    "MASS_SCALE",
    "NET_CONTROLLERS",
    "NET_ROUTE_COLUMNS",
    "NET_ROUTE_FILE",
    "PROBED",
    "RCI_RANGE_KPA",
    "REPORT_SEEDS",
    "TORQUE_SCALE",
    "NetDrive",
    "NetRouteRow",
    "golden_draw",
    "net_drive",
    "net_route_row",
    "net_route_rows",
    "net_route_target_checks",
    "net_scenario",
    "score_net_drive",
]

SCENARIO: Final = "four_wheel_sandy"
"""The simulated drive (four wheels, sand, IMU logged)."""
TORQUE_SCALE = 1.05
"""Logged over true wheel torque [-] (the torque sensor reads 5 % high)."""
MASS_SCALE = 1.03
"""The estimator's robot mass over the simulated one [-]."""
PITCH_BIAS_DEG = 0.3
"""The IMU's mounting pitch [deg]: its pitch reads this, its accelerometer ``g sin`` of it."""
ACCEL_BIAS_MPS2 = GRAVITY_MPS2 * math.sin(math.radians(PITCH_BIAS_DEG))
"""The forward accelerometer's bias [m/s^2]."""
RCI_RANGE_KPA = (150.0, 300.0)
"""Range the soil's RCI is drawn from, per seed (golden-ratio steps) [kPa]."""
NET_CONTROLLERS: tuple[ControllerKind, ...] = ("probe", "traction", "velocity")
"""The controllers, each driving once per seed."""
PROBED: ControllerKind = "probe"
"""The controller whose drives pass the peak (the others' slip stays below it)."""
REPORT_SEEDS = 3
"""Seeds per controller in ``terratrac reproduce`` (kept short for ``make demo``)."""
NET_ROUTE_FILE = "net_route.csv"
"""The rows' table in the reproduction."""

WRONG_MARGIN = 0.10
"""An interval more than this fraction of the truth away from it is confidently wrong [-]."""
SLIP_TOLERANCE = 0.06
"""|S_p error| counted as close [-]."""
PROBED_MEDIAN_PCT = 3.0
"""Target: median |mu_p error| of the probed drives [%]."""
PROBED_P95_PCT = 8.0
"""Target: 95th percentile |mu_p error| of the probed drives [%]."""
PROBED_SLIP_PCT = 90.0
"""Target: share of probed drives with |S_p error| <= :data:`SLIP_TOLERANCE` [%]."""
COVERAGE_PCT = 90.0
"""Target: share of drives whose interval covers the truth, every controller [%]."""
PROBED_OBSERVED_PCT = 95.0
"""Target: share of probed drives with ``peak_observed`` [%]."""
UNPROBED_OBSERVED_PCT = 5.0
"""Target: largest share of unprobed drives with ``peak_observed`` [%]."""


@dataclasses.dataclass(frozen=True, slots=True)
class NetDrive(Result):
    """The last row of one simulated drive, scored against the simulator's truth.

    Attributes
    ----------
    controller, seed
        The drive.
    rci_kpa
        The soil's RCI [kPa].
    mu_peak_error
        ``(mu_peak_net - true_mu_peak) / true_mu_peak`` [-].
    slip_peak_error
        ``slip_peak_net - true_slip_peak`` [-].
    true_slip_peak
        The truth's S_p at the last row [-] (whether a probe's depth passes it).
    covered
        Whether ``[mu_peak_net_lo, mu_peak_net_hi]`` holds the truth.
    peak_observed
        The route's ``peak_observed``.
    confidently_wrong
        Whether the interval lies more than :data:`WRONG_MARGIN` of the truth away from it.
    torque_scale
        The route's ``torque_scale_net`` (true over logged torque, 1 / 1.05 = 0.952) [-].
    fused_error
        The fused ``mu_peak``'s relative error [-].
    without_net_error
        The fused ``mu_peak``'s relative error with the net route disabled [-].
    """

    controller: str
    seed: int
    rci_kpa: float
    mu_peak_error: float
    slip_peak_error: float
    true_slip_peak: float
    covered: bool
    peak_observed: bool
    confidently_wrong: bool
    torque_scale: float
    fused_error: float
    without_net_error: float


def net_drive(seed: int, controller: ControllerKind) -> NetDrive:
    """Simulate one drive with the sensor errors and score its last row.

    Parameters
    ----------
    seed
        Noise seed; it also draws the soil's RCI from :data:`RCI_RANGE_KPA`.
    controller
        One of :data:`NET_CONTROLLERS`.

    Returns
    -------
    NetDrive
        The net route's and the fused estimate's errors at the last row.
    """
    rci = golden_draw(seed, RCI_RANGE_KPA)
    base = net_scenario(seed)
    segments = tuple(dataclasses.replace(s, rci_kpa=rci) for s in base.terrain.segments)
    scenario = dataclasses.replace(
        base, terrain=dataclasses.replace(base.terrain, segments=segments)
    )
    return score_net_drive(scenario, controller)


def golden_draw(seed: int, bounds: tuple[float, float]) -> float:
    """Return seed's value in ``bounds`` by golden-ratio steps (evenly spread over the seeds)."""
    lo, hi = bounds
    return lo + (hi - lo) * ((seed * 0.618034) % 1.0)


def net_scenario(seed: int) -> Scenario:
    """Return :data:`SCENARIO` with the seed and the IMU logged with its bias.

    Parameters
    ----------
    seed
        Noise seed.

    Returns
    -------
    Scenario
        The scenario of the net route's drives before its soil is set.
    """
    return load_scenario(SCENARIO).with_overrides(
        seed=seed,
        log_imu=True,
        imu_accel_bias_mps2=ACCEL_BIAS_MPS2,
        imu_pitch_bias_deg=PITCH_BIAS_DEG,
    )


def score_net_drive(scenario: Scenario, controller: ControllerKind) -> NetDrive:
    """Simulate one drive with the sensor errors and score its last row against the log's truth.

    The logged torques are :data:`TORQUE_SCALE` times the true ones (the motor
    currents dropped), the estimator's robot :data:`MASS_SCALE` times as heavy;
    the truth is the log's ``true_mu_peak`` and ``true_slip_peak`` (the soil's
    peak at the static wheel load: eq. 5's, or a tabulated ground law's).

    Parameters
    ----------
    scenario
        The drive (with the IMU logged, :func:`net_scenario`).
    controller
        One of :data:`NET_CONTROLLERS`.

    Returns
    -------
    NetDrive
        The net route's and the fused estimate's errors at the last row.
    """
    seed = scenario.seed
    rci = float(scenario.terrain.segments[0].rci_kpa)
    cols = run(scenario, controller).log_columns()
    log = {k: v * TORQUE_SCALE if k.startswith("wheel_torque_nm") else v for k, v in cols.items()}
    robot = dataclasses.replace(scenario.robot, mass_kg=scenario.robot.mass_kg * MASS_SCALE)
    drop = ("motor_current_a",)
    table = drive_table(robot, log, drop=drop)
    alone = EstimatorConfig().with_keys({"net.enabled": False})
    without = drive_table(robot, log, alone, drop=drop)
    true_mu = float(cols["true_mu_peak"][-1])
    mu_lo, mu_hi = float(table["mu_peak_net_lo"][-1]), float(table["mu_peak_net_hi"][-1])
    return NetDrive(
        controller=controller,
        seed=seed,
        rci_kpa=rci,
        mu_peak_error=(float(table["mu_peak_net"][-1]) - true_mu) / true_mu,
        slip_peak_error=float(table["slip_peak_net"][-1]) - float(cols["true_slip_peak"][-1]),
        true_slip_peak=float(cols["true_slip_peak"][-1]),
        covered=bool(mu_lo <= true_mu <= mu_hi),
        peak_observed=bool(table["peak_observed"][-1]),
        confidently_wrong=bool(
            mu_lo > (1.0 + WRONG_MARGIN) * true_mu or mu_hi < (1.0 - WRONG_MARGIN) * true_mu
        ),
        torque_scale=float(table["torque_scale_net"][-1]),
        fused_error=(float(table["mu_peak"][-1]) - true_mu) / true_mu,
        without_net_error=(float(without["mu_peak"][-1]) - true_mu) / true_mu,
    )


@dataclasses.dataclass(frozen=True, slots=True)
class NetRouteRow(Result):
    """One controller's drives pooled.

    Attributes
    ----------
    controller
        The controller (:data:`NET_CONTROLLERS`).
    probed
        Whether its drives pass the peak (:data:`PROBED`).
    seeds
        Drives pooled.
    mu_peak_error_median_pct, mu_peak_error_p95_pct
        Median and 95th percentile of the net route's |mu_p error| [%].
    slip_peak_close_pct
        Drives with |S_p error| <= :data:`SLIP_TOLERANCE` [%].
    coverage_pct
        Drives whose interval covers the truth [%].
    peak_observed_pct
        Drives with ``peak_observed`` [%].
    confidently_wrong
        Drives whose interval is confidently wrong.
    torque_scale_median
        Median learned torque scale [-].
    fused_error_median_pct, fused_error_p95_pct
        The fused ``mu_peak``'s |error|, median and 95th percentile [%].
    without_net_error_median_pct, without_net_error_p95_pct
        The same with the net route disabled [%].
    """

    controller: str
    probed: bool
    seeds: int
    mu_peak_error_median_pct: float
    mu_peak_error_p95_pct: float
    slip_peak_close_pct: float
    coverage_pct: float
    peak_observed_pct: float
    confidently_wrong: int
    torque_scale_median: float
    fused_error_median_pct: float
    fused_error_p95_pct: float
    without_net_error_median_pct: float
    without_net_error_p95_pct: float

    def summary(self) -> str:
        """Return the row in one line, as the net route's benches print it."""
        return (
            f"{self.controller}: {self.seeds} drives, |mu_p err| median "
            f"{self.mu_peak_error_median_pct:.2f} % p95 {self.mu_peak_error_p95_pct:.2f} %, "
            f"|S_p err| <= 0.06 on {self.slip_peak_close_pct:.0f} %, "
            f"coverage {self.coverage_pct:.0f} %, peak_observed {self.peak_observed_pct:.0f} %, "
            f"confidently wrong {self.confidently_wrong}; fused mu_peak |err| "
            f"median {self.fused_error_median_pct:.2f} % p95 {self.fused_error_p95_pct:.2f} % "
            f"(without the net route {self.without_net_error_median_pct:.2f} %, "
            f"{self.without_net_error_p95_pct:.2f} %)"
        )


NET_ROUTE_COLUMNS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(NetRouteRow))
"""The columns of :data:`NET_ROUTE_FILE`: every field of :class:`NetRouteRow`."""


def _share_pct(flags: Sequence[bool]) -> float:
    """Return the percentage of ``flags`` that are set."""
    return 100.0 * float(np.mean(flags))


def net_route_row(
    controller: str, drives: Sequence[NetDrive], *, probed: bool | None = None
) -> NetRouteRow:
    """Pool one controller's drives into a row.

    Parameters
    ----------
    controller
        The controller (or a label of the drives).
    drives
        Its drives (at least one).
    probed
        Whether the drives pass the peak, so that the probed targets apply (default:
        the controller is :data:`PROBED`).

    Returns
    -------
    NetRouteRow
        Medians, 95th percentiles and shares over the drives.
    """
    err = np.abs([100.0 * d.mu_peak_error for d in drives])
    fused = np.abs([100.0 * d.fused_error for d in drives])
    without = np.abs([100.0 * d.without_net_error for d in drives])
    return NetRouteRow(
        controller=controller,
        probed=controller == PROBED if probed is None else probed,
        seeds=len(drives),
        mu_peak_error_median_pct=float(np.median(err)),
        mu_peak_error_p95_pct=float(np.percentile(err, 95)),
        slip_peak_close_pct=_share_pct([abs(d.slip_peak_error) <= SLIP_TOLERANCE for d in drives]),
        coverage_pct=_share_pct([d.covered for d in drives]),
        peak_observed_pct=_share_pct([d.peak_observed for d in drives]),
        confidently_wrong=sum(d.confidently_wrong for d in drives),
        torque_scale_median=float(np.median([d.torque_scale for d in drives])),
        fused_error_median_pct=float(np.median(fused)),
        fused_error_p95_pct=float(np.percentile(fused, 95)),
        without_net_error_median_pct=float(np.median(without)),
        without_net_error_p95_pct=float(np.percentile(without, 95)),
    )


def _drive(task: tuple[int, ControllerKind]) -> NetDrive:
    return net_drive(*task)


def net_route_rows(
    seeds: int,
    *,
    controllers: Sequence[ControllerKind] = NET_CONTROLLERS,
    workers: int = 1,
    progress: bool = False,
) -> tuple[NetRouteRow, ...]:
    """Drive every controller over seeds 1 .. ``seeds`` and pool each controller's drives.

    Parameters
    ----------
    seeds
        Drives per controller (seeds 1 .. seeds).
    controllers
        The controllers.
    workers
        Worker processes; the rows do not depend on them.
    progress
        Show a progress bar on stderr (only if it is a terminal).

    Returns
    -------
    tuple of NetRouteRow
        One row per controller, in the order of ``controllers``.
    """
    tasks = [(seed, c) for c in controllers for seed in range(1, seeds + 1)]
    drives = parallel_map(
        _drive, tasks, workers=workers, progress=progress, desc="net route", unit="drive"
    )
    return tuple(
        net_route_row(c, drives[i * seeds : (i + 1) * seeds]) for i, c in enumerate(controllers)
    )


def net_route_target_checks(rows: Sequence[NetRouteRow]) -> tuple[TargetCheck, ...]:
    """Check the net route's targets on the rows.

    * the probed drives: median |mu_p error| <= :data:`PROBED_MEDIAN_PCT`, p95 <=
      :data:`PROBED_P95_PCT`, |S_p error| <= :data:`SLIP_TOLERANCE` on
      :data:`PROBED_SLIP_PCT`, coverage >= :data:`COVERAGE_PCT` and ``peak_observed``
      on :data:`PROBED_OBSERVED_PCT`;
    * the unprobed drives: coverage >= :data:`COVERAGE_PCT`, none confidently wrong and
      ``peak_observed`` on at most :data:`UNPROBED_OBSERVED_PCT`.

    Parameters
    ----------
    rows
        Rows of :func:`net_route_rows`.

    Returns
    -------
    tuple of TargetCheck
        Each target, measured (terrain: the scenario).
    """
    out: list[TargetCheck] = []

    def check(row: NetRouteRow, target: str, measured: str, passed: bool) -> None:
        out.append(TargetCheck(row.controller, SCENARIO, target, measured, passed))

    for r in rows:
        if r.probed:
            check(
                r,
                f"median |mu_p error| <= {PROBED_MEDIAN_PCT:g} %",
                f"median {r.mu_peak_error_median_pct:.2f} %",
                r.mu_peak_error_median_pct <= PROBED_MEDIAN_PCT,
            )
            check(
                r,
                f"p95 |mu_p error| <= {PROBED_P95_PCT:g} %",
                f"p95 {r.mu_peak_error_p95_pct:.2f} %",
                r.mu_peak_error_p95_pct <= PROBED_P95_PCT,
            )
            check(
                r,
                f"|S_p error| <= {SLIP_TOLERANCE:g} on >= {PROBED_SLIP_PCT:g} %",
                f"on {r.slip_peak_close_pct:.0f} %",
                r.slip_peak_close_pct >= PROBED_SLIP_PCT,
            )
            check(
                r,
                f"peak_observed on >= {PROBED_OBSERVED_PCT:g} %",
                f"on {r.peak_observed_pct:.0f} %",
                r.peak_observed_pct >= PROBED_OBSERVED_PCT,
            )
        else:
            check(
                r,
                "none confidently wrong",
                f"{r.confidently_wrong} confidently wrong",
                r.confidently_wrong == 0,
            )
            check(
                r,
                f"peak_observed on <= {UNPROBED_OBSERVED_PCT:g} %",
                f"on {r.peak_observed_pct:.0f} %",
                r.peak_observed_pct <= UNPROBED_OBSERVED_PCT,
            )
        check(
            r,
            f"coverage >= {COVERAGE_PCT:g} %",
            f"coverage {r.coverage_pct:.0f} %",
            r.coverage_pct >= COVERAGE_PCT,
        )
    return tuple(out)
