"""How the ground really sinks and pulls under the wheels: truths beyond the estimator's model.

The estimator inverts the Willoughby model (paper eq. 8): ``z = k(RCI, W) S^(1/3)``,
zero at zero slip. Real soil is not that model. A scenario's ``[ground]`` table
(:class:`GroundModel`) chooses how the simulated ground behaves, independently of
what the estimator assumes, so that it can be scored against truths it does
not contain (the mismatch suite, :mod:`terratrac.reproduce.mismatch`):

* ``static_sinkage_m``: a sinkage the wheel has at zero slip (its weight alone
  presses it in), added to the slip sinkage;
* ``sinkage_exponent``: the slip exponent e of ``z = z_W(S_ref) (|S| / S_ref)^e``
  with ``S_ref`` = :data:`REFERENCE_SLIP`, so the sinkage equals eq. 8 at
  ``S_ref`` whatever e is, and is eq. 8 exactly for e = 1/3 (the default);
* ``rear_passes``: the rear wheels run in the front wheels' ruts, so their
  sinkage is eq. 8 with N passes (``sqrt(N)`` deeper; the estimator assumes
  N = 1). It matters when the log is of a rear wheel (``measured_axle =
  "rear"`` in the scenario).

A ``[ground.traction]`` table (:class:`BekkerGround`) replaces the traction law
too: the simulator's wheels then pull with the Bekker-Wong driven wheel of
:mod:`terratrac.models.bekker` (B1-B7) on the table's soil, tabulated against slip
and load (:mod:`terratrac.models.traction_table`) instead of Brixius' eq. 3-5, and
sink by the same table (the three sinkage keys above then keep their defaults).

The defaults are the paper's world (eq. 8 exactly, eq. 3-5). Laser offset, scale error
and noise are the sensor's (:class:`~terratrac.simulation.sensors.NoiseModel`);
RCI fields and drifts are the terrain's (:func:`terratrac.terrain.random_field`,
:func:`terratrac.terrain.drift`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Annotated

import numpy as np
from numpy.typing import ArrayLike

from terratrac.config import Interval, NonNegative, Positive, Unit, validate
from terratrac.errors import ConfigError
from terratrac.models.arrays import FloatArray, as_float
from terratrac.models.bekker import BekkerSoil
from terratrac.models.traction_table import TractionTable, bekker_traction_table
from terratrac.models.willoughby import willoughby_sinkage
from terratrac.robot import Robot, Tire

REFERENCE_SLIP = 0.1
"""Slip at which the sinkage of every exponent equals eq. 8 [-]."""

WILLOUGHBY_EXPONENT = 1.0 / 3.0
"""Slip exponent of eq. 8 (S^(1/5) inside a power 5/3)."""


@dataclass(frozen=True, slots=True)
class BekkerGround:
    """A Bekker-Wong ground traction law: a soil and the rigid wheel it is tabulated for.

    The table (:func:`~terratrac.models.traction_table.bekker_traction_table`)
    maps the robot's wheel onto this wheel: when the robot's wheel carries its
    static load, this one carries ``load_kn``, and the same multiples of it
    over the table's loads; GT/W and DP/W carry over as ratios, the sinkage is
    scaled by the robot's wheel radius over ``radius_m``. A calibrated
    single-wheel test's wheel (:mod:`terratrac.simulation.rig_calibration`)
    keeps the DP/W-slip shape the calibration reproduces; the robot's own wheel
    (rigid, d/2 and b of its tire, at its static load) is B1-B7 as they stand.

    Attributes
    ----------
    soil
        The soil (B1, B2).
    radius_m
        Radius of the rigid wheel of B1-B7 [m] (a grousered wheel's effective radius).
    width_m
        Its width [m].
    load_kn
        Its load when the robot's wheel carries its static load [kN].
    """

    soil: BekkerSoil
    radius_m: Annotated[float, Positive, Unit("m")]
    width_m: Annotated[float, Positive, Unit("m")]
    load_kn: Annotated[float, Positive, Unit("kN")]

    def __post_init__(self) -> None:
        validate(self)

    @classmethod
    def robot_wheel(cls, soil: BekkerSoil, robot: Robot) -> BekkerGround:
        """Return the law of the robot's own wheel (rigid, d/2 and b) at its static load."""
        tire = robot.tire
        return cls(soil, 0.5 * tire.diameter_m, tire.width_m, robot.wheel_load_kn)

    def table(self, robot: Robot) -> TractionTable:
        """Return the table for a robot's wheel (cached: the same object for the same inputs).

        Parameters
        ----------
        robot
            The simulated robot (its static wheel load and rolling radius).

        Returns
        -------
        TractionTable
            GT/W, DP/W and z against slip and the robot's wheel load.
        """
        return _bekker_table(self, robot.wheel_load_kn, robot.radius_m)


@lru_cache(maxsize=16)
def _bekker_table(
    ground: BekkerGround, robot_load_kn: float, robot_radius_m: float
) -> TractionTable:
    """Tabulate a ground law for a robot's static wheel load and rolling radius."""
    return bekker_traction_table(
        ground.soil,
        radius_m=ground.radius_m,
        width_m=ground.width_m,
        wheel_load_kn=ground.load_kn,
        robot_load_n=1000.0 * robot_load_kn,
        length_scale=robot_radius_m / ground.radius_m,
    )


@dataclass(frozen=True, slots=True)
class GroundModel:
    """The true sinkage law of the simulated ground (see the module docstring).

    Attributes
    ----------
    static_sinkage_m
        Sinkage at zero slip, added to the slip sinkage [m].
    sinkage_exponent
        Slip exponent e of the slip sinkage [-]; 1/3 is eq. 8.
    rear_passes
        Passes N of eq. 8 seen by a rear wheel (1: fresh soil, the paper's world).
    traction
        A Bekker-Wong traction and sinkage law replacing eq. 3-5 and eq. 8
        (:class:`BekkerGround`), or None (the paper's laws).
    """

    static_sinkage_m: Annotated[float, NonNegative, Unit("m")] = 0.0
    sinkage_exponent: Annotated[float, Interval(0, 1, closed="right"), Unit("-")] = (
        WILLOUGHBY_EXPONENT
    )
    rear_passes: Annotated[float, Interval(1, None, closed="left"), Unit("-")] = 1.0
    traction: BekkerGround | None = None

    def __post_init__(self) -> None:
        validate(self)
        if self.traction is not None and not self._sinks_by_willoughby:
            msg = "a traction table sets the sinkage too: leave the sinkage keys at their defaults"
            raise ConfigError(msg, key="traction")

    def table_for(self, robot: Robot) -> TractionTable | None:
        """Return the tabulated traction law for a robot's wheel, or None for eq. 3-5."""
        return None if self.traction is None else self.traction.table(robot)

    @property
    def is_willoughby(self) -> bool:
        """True when this is eq. 8 exactly (the estimator's own model)."""
        return self.traction is None and self._sinks_by_willoughby

    @property
    def _sinks_by_willoughby(self) -> bool:
        """True when the three sinkage keys are at their defaults."""
        return (
            self.static_sinkage_m == 0.0
            and self.sinkage_exponent == WILLOUGHBY_EXPONENT
            and self.rear_passes == 1.0
        )

    def sinkage_m(
        self,
        rci_kpa: ArrayLike,
        slip: ArrayLike,
        load_kn: ArrayLike,
        tire: Tire,
        *,
        rear: bool = False,
    ) -> FloatArray:
        """Return the true sinkage [m]: static part plus the slip sinkage of exponent e.

        Parameters
        ----------
        rci_kpa
            RCI under the wheel [kPa].
        slip
            Slip [-] (its magnitude is used, as in eq. 8).
        load_kn
            Wheel load [kN].
        tire
            The tire (eq. 8's geometry).
        rear
            A rear wheel (in the front wheels' ruts: ``rear_passes`` passes).

        Returns
        -------
        numpy.ndarray
            Sinkage [m]; eq. 8 bit for bit with the defaults.
        """
        geometry = (tire.width_m, tire.diameter_m, tire.section_height_m, tire.deflection_m)
        z_w = as_float(willoughby_sinkage(rci_kpa, np.abs(as_float(slip)), load_kn, *geometry))
        return self.from_willoughby(z_w, slip, rear=rear)

    def from_willoughby(
        self, willoughby_sinkage_m: ArrayLike, slip: ArrayLike, *, rear: bool = False
    ) -> FloatArray:
        """Return the true sinkage [m] from eq. 8's sinkage at the same slip (N = 1).

        ``z = static + sqrt(N) z_W(|S|) (|S| / S_ref)^(e - 1/3)``: eq. 8 scales as
        ``sqrt(N) |S|^(1/3)``, so this is :meth:`sinkage_m` for any caller that has
        eq. 8's value already (the traction controller's simulated sensors).

        Parameters
        ----------
        willoughby_sinkage_m
            Eq. 8's sinkage at ``|slip]`` with N = 1 [m].
        slip
            Slip [-].
        rear
            A rear wheel (``rear_passes`` passes).

        Returns
        -------
        numpy.ndarray
            Sinkage [m]; the input unchanged (plus 0.0) with the defaults.
        """
        z = as_float(willoughby_sinkage_m)
        if rear and self.rear_passes != 1.0:
            z = z * np.sqrt(self.rear_passes)
        if self.sinkage_exponent != WILLOUGHBY_EXPONENT:
            s = np.abs(as_float(slip))
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = (s / REFERENCE_SLIP) ** (self.sinkage_exponent - WILLOUGHBY_EXPONENT)
            z = np.where(s > 0.0, z * ratio, 0.0)
        return np.asarray(z + self.static_sinkage_m, dtype=np.float64)
