"""The net-traction route scored on four-wheel drives over Bekker-Wong soils.

:mod:`terratrac.reproduce.net_route` scores the route on the simulator's default
soil, Brixius' eq. 3-5, a family the estimator's peak models contain. Here the
simulator's wheels pull with the Bekker-Wong driven wheel instead
(:class:`~terratrac.simulation.ground.BekkerGround`: B1-B7 of
:mod:`terratrac.models.bekker` tabulated against slip and load,
:mod:`terratrac.models.traction_table`), a truth outside those families.

The soils (:func:`bekker_net_soils`) are the rig's calibrations on the measured
single-wheel tests (:data:`~terratrac.simulation.rig_calibration.RIG_CALIBRATIONS`,
each on its own test wheel) and the published Ding 2011 soil on Ding's smooth test
wheel. The table's wheel is the calibrated test wheel scaled to the robot
(:class:`~terratrac.simulation.ground.BekkerGround`): it keeps the DP/W-slip shape
that the calibration fits to the measured points (DP/W RMSE 0.007-0.016), where the
robot's own wheel (twice the radius, thirty times the load) would extrapolate the
fitted phi, K and slip sinkage far outside the data they were fitted on. A grousered
wheel enters as its effective radius (:func:`~terratrac.models.bekker.effective_radius_m`).

Each drive is :func:`~terratrac.reproduce.net_route.net_scenario` (the
``four_wheel_sandy`` speed profile, sensor errors and estimator as the net route's
bench) on a level track: the calibrated soils pull 0.04-0.4 of the weight, and
the scenario's 12 deg climb needs 0.21. Per seed the test wheel's load at the
robot's static load is drawn from :data:`LOAD_RANGE` times the measured one
(golden-ratio steps), which moves the soil's peak as the RCI draw does on eq. 3-5;
the truth is the log's ``true_mu_peak`` and ``true_slip_peak``, the table's DP/W
peak at the static wheel load (a numerical maximum over slip).

Two soils do not give the route a drive to read. On KLS-1's smooth wheel the
calibrated DP/W peaks at 0.04, below the rut's rolling resistance (DP/W -0.062 at zero
slip): the robot digs in (immobilised after 4 s on seed 1's speed-controlled drive).
On FJS-1 (Hurrell 2025's grousered wheel) DP/W is +0.10 at zero slip (a deeply sunk
wheel, B5), so the robot cruises at a small negative slip (about -0.017), where the
estimator reads nothing.
Both stay in the set, scored as drives without an estimate (not covered).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from pathlib import Path

from terratrac.errors import InputError
from terratrac.io.single_wheel import (
    EXPERIMENTS_FILE,
    WheelTest,
    read_single_wheel_tests,
    single_wheel_dir,
)
from terratrac.io.soils import SOIL_FILE, load_bekker_soil
from terratrac.models.bekker import BekkerSoil, effective_radius_m
from terratrac.parallel import parallel_map
from terratrac.reproduce.net_route import (
    NET_CONTROLLERS,
    NetDrive,
    NetRouteRow,
    golden_draw,
    net_route_row,
    net_scenario,
    score_net_drive,
)
from terratrac.simulation import Scenario
from terratrac.simulation.controllers import ControllerKind
from terratrac.simulation.ground import BekkerGround, GroundModel
from terratrac.simulation.rig_calibration import RIG_CALIBRATIONS

__all__ = [
    "LOAD_RANGE",
    "NET_BEKKER_FILE",
    "PUBLISHED_CASE",
    "REPORT_SEEDS",
    "BekkerNetReport",
    "BekkerNetSoil",
    "bekker_drive",
    "bekker_net_for_report",
    "bekker_net_rows",
    "bekker_net_soils",
    "bekker_scenario",
]

LOAD_RANGE = (0.85, 1.1)
"""Range of the test wheel's load, as multiples of the measured one, drawn per seed [-]."""

PUBLISHED_CASE = "ding2011_smooth_w80"
"""The wheel test whose wheel carries the published Ding 2011 soil."""


@dataclasses.dataclass(frozen=True, slots=True)
class BekkerNetSoil:
    """One soil of the Bekker-Wong drives, on the wheel it is tabulated for.

    Attributes
    ----------
    label
        Name for reports (``<case> calibrated`` or ``<case> published``).
    soil
        The soil.
    radius_m, width_m
        The test wheel (the effective radius of a grousered one) [m].
    load_kn
        The test's measured load [kN].
    """

    label: str
    soil: BekkerSoil
    radius_m: float
    width_m: float
    load_kn: float

    def ground(self, load_factor: float = 1.0) -> GroundModel:
        """Return the ground law with the test wheel at ``load_factor`` times its load."""
        law = BekkerGround(self.soil, self.radius_m, self.width_m, load_factor * self.load_kn)
        return GroundModel(traction=law)


def bekker_net_soils(folder: str | Path | None = None) -> tuple[BekkerNetSoil, ...]:
    """Read the soils: every calibrated test, then the published Ding 2011 soil.

    Parameters
    ----------
    folder
        The single-wheel data folder (default: the shared one), read, never copied.

    Returns
    -------
    tuple of BekkerNetSoil
        In the order of ``RIG_CALIBRATIONS``, the published soil last.

    Raises
    ------
    InputError
        The data are absent or a soil or test is not in them.
    """
    root = single_wheel_dir(folder)
    tests = {t.case: t for t in read_single_wheel_tests(root / EXPERIMENTS_FILE)}

    def published(test: WheelTest) -> BekkerSoil:
        simulant, k = test.soil_simulant, test.shear_modulus_m
        return load_bekker_soil(root / SOIL_FILE, simulant, shear_modulus_m=k)

    def entry(label: str, soil: BekkerSoil, test: WheelTest) -> BekkerNetSoil:
        radius = effective_radius_m(test.radius_m, test.grouser_height_m)
        return BekkerNetSoil(label, soil, radius, test.width_m, test.load_kn)

    out = [
        entry(f"{c.case} calibrated", c.soil(published(tests[c.case])), tests[c.case])
        for c in RIG_CALIBRATIONS
    ]
    ding = tests[PUBLISHED_CASE]
    out.append(entry(f"{PUBLISHED_CASE} published", published(ding), ding))
    return tuple(out)


def bekker_scenario(seed: int, soil: BekkerNetSoil) -> Scenario:
    """Return the net route's drive of a seed on a soil, level, the wheel's load drawn.

    Parameters
    ----------
    seed
        Noise seed; it also draws the test wheel's load from :data:`LOAD_RANGE`.
    soil
        The soil.

    Returns
    -------
    Scenario
        :func:`~terratrac.reproduce.net_route.net_scenario` on a level track with
        the soil's ground law.
    """
    base = net_scenario(seed)
    level = tuple(dataclasses.replace(s, slope_deg=0.0) for s in base.terrain.segments)
    terrain = dataclasses.replace(base.terrain, segments=level)
    ground = soil.ground(golden_draw(seed, LOAD_RANGE))
    return dataclasses.replace(base, terrain=terrain, ground=ground)


def bekker_drive(seed: int, controller: ControllerKind, soil: BekkerNetSoil) -> NetDrive:
    """Simulate and score one drive on a Bekker-Wong soil (:func:`bekker_scenario`).

    Parameters
    ----------
    seed
        Noise seed (and load draw).
    controller
        One of :data:`~terratrac.reproduce.net_route.NET_CONTROLLERS`.
    soil
        The soil.

    Returns
    -------
    NetDrive
        The net route's errors at the last row against the table's peak.
    """
    return score_net_drive(bekker_scenario(seed, soil), controller)


def _drive(task: tuple[int, ControllerKind, BekkerNetSoil]) -> NetDrive:
    return bekker_drive(*task)


def bekker_net_rows(
    seeds: Sequence[int],
    soils: Sequence[BekkerNetSoil],
    *,
    controllers: Sequence[ControllerKind] = NET_CONTROLLERS,
    workers: int = 1,
) -> tuple[tuple[NetRouteRow, ...], tuple[NetDrive, ...]]:
    """Drive every controller over the seeds on every soil, and pool per controller.

    Parameters
    ----------
    seeds
        The seeds.
    soils
        The soils.
    controllers
        The controllers.
    workers
        Worker processes; the results do not depend on them.

    Returns
    -------
    tuple
        One row per controller (all soils pooled), and every drive in the order
        controller, soil, seed.
    """
    tasks = [(seed, c, s) for c in controllers for s in soils for seed in seeds]
    drives = parallel_map(_drive, tasks, workers=workers, desc="bekker net route", unit="drive")
    per = len(soils) * len(seeds)
    rows = tuple(
        net_route_row(c, drives[i * per : (i + 1) * per]) for i, c in enumerate(controllers)
    )
    return rows, tuple(drives)


REPORT_SEEDS = 2
"""Seeds per soil and controller in ``terratrac reproduce`` (the bench runs more)."""

NET_BEKKER_FILE = "net_route_bekker.csv"
"""The reproduction's table of the net route on Bekker-Wong soils (one row a controller)."""


@dataclasses.dataclass(frozen=True, slots=True)
class BekkerNetReport:
    """The net route on Bekker-Wong soils for ``terratrac reproduce``, or why it was skipped.

    Attributes
    ----------
    rows
        One row per controller, every soil pooled (empty when skipped).
    drives
        Every drive, in the order controller, soil, seed (empty when skipped).
    soils
        The soils' labels, in their order.
    seeds
        Seeds per soil and controller.
    skipped
        Why the drives were not run ("" when they were).
    """

    rows: tuple[NetRouteRow, ...]
    drives: tuple[NetDrive, ...]
    soils: tuple[str, ...]
    seeds: int
    skipped: str

    def of(self, controller: int, soil: int) -> list[NetDrive]:
        """Return the drives of the ``controller``-th row on the ``soil``-th soil."""
        start = (controller * len(self.soils) + soil) * self.seeds
        return list(self.drives[start : start + self.seeds])

    def soils_with_estimates(self) -> tuple[int, ...]:
        """Return the soils on which every controller's every drive gave an estimate."""
        return tuple(
            j
            for j in range(len(self.soils))
            if all(
                math.isfinite(d.mu_peak_error) for i in range(len(self.rows)) for d in self.of(i, j)
            )
        )

    def pooled(self, controller: int, soils: Sequence[int]) -> list[NetDrive]:
        """Return the drives of the ``controller``-th row on ``soils``, soil by soil."""
        return [d for j in soils for d in self.of(controller, j)]

    def rows_on(self, soils: Sequence[int]) -> tuple[NetRouteRow, ...]:
        """Return one row per controller, pooled over the drives on ``soils`` only."""
        return tuple(
            net_route_row(r.controller, self.pooled(i, soils)) for i, r in enumerate(self.rows)
        )

    def rows_by_reach(self, soils: Sequence[int], depth: float) -> tuple[NetRouteRow, ...]:
        """Return the rows of :meth:`rows_on` with the probed drives split by the truth's S_p.

        A probe holds its slip at ``depth``: on a soil whose S_p lies beyond it the
        probed drive never passes the peak, and the targets of the drives that never
        pass it are the ones that apply there (the targets split the drives by
        whether the peak was passed, not by the controller).

        Parameters
        ----------
        soils
            The soils pooled (indices into :attr:`soils`).
        depth
            The probe's depth [-] (:attr:`~terratrac.simulation.probe.ProbeConfig.depth`).

        Returns
        -------
        tuple of NetRouteRow
            ``probe, peak within its depth`` (probed), ``probe, peak past its depth``
            (unprobed; left out when it has no drive, as is the other), then the
            other controllers' rows.
        """
        out: list[NetRouteRow] = []
        for i, (r, row) in enumerate(zip(self.rows, self.rows_on(soils), strict=True)):
            if not r.probed:
                out.append(row)
                continue
            drives = self.pooled(i, soils)
            within = [d for d in drives if d.true_slip_peak <= depth]
            past = [d for d in drives if d.true_slip_peak > depth]
            if within:
                label = f"{r.controller}, peak within its depth"
                out.append(net_route_row(label, within, probed=True))
            if past:
                label = f"{r.controller}, peak past its depth"
                out.append(net_route_row(label, past, probed=False))
        return tuple(out)


def bekker_net_for_report(
    seeds: int, *, workers: int = 1, folder: str | Path | None = None
) -> BekkerNetReport:
    """Drive every controller on every soil of :func:`bekker_net_soils`, or say why not.

    Parameters
    ----------
    seeds
        Seeds per soil and controller (seeds 1 .. ``seeds``).
    workers
        Worker processes; the results do not depend on them.
    folder
        The single-wheel data folder (default: the shared one).

    Returns
    -------
    BekkerNetReport
        The pooled rows and the drives, or empty with the reason (the data are absent).
    """
    try:
        soils = bekker_net_soils(folder)
    except InputError as error:
        return BekkerNetReport((), (), (), seeds, f"the Bekker-Wong soils cannot be read: {error}")
    rows, drives = bekker_net_rows(range(1, seeds + 1), soils, workers=workers)
    return BekkerNetReport(rows, drives, tuple(s.label for s in soils), seeds, "")
