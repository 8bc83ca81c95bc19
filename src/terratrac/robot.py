"""Layer 2: tire and robot descriptions, loadable from TOML, with presets.

A robot is a frozen :class:`Robot` holding a :class:`Tire`. The preset
``default`` is the 1-ton, four-wheel robot of the paper's simulation (Table I),
chosen so that Bn = 0.05 RCI at the static wheel load: sandy RCI 200 -> Bn 10,
firm 600 -> 30, grass 2000 -> 100 (the paper's three terrains).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from terratrac.errors import RobotError
from terratrac.models.coefficients import BIAS_PLY, COEFFICIENT_SETS, BrixiusCoefficients
from terratrac.presets import preset_names_in, read_preset_or_file

GRAVITY_MPS2 = 9.81
"""Standard gravity [m/s^2] (9.81, as in the paper's MATLAB-era simulations)."""


@dataclass(frozen=True, slots=True)
class Tire:
    """Tire geometry and traction coefficients.

    Attributes
    ----------
    width_m
        Section width b [m].
    diameter_m
        Unloaded diameter d [m].
    section_height_m
        Section height h [m].
    deflection_m
        Deflection under load delta [m], 0 <= delta < h.
    coefficients
        Brixius coefficient set (eq. 3-5).
    """

    width_m: float = 0.25
    diameter_m: float = 0.70
    section_height_m: float = 0.20
    deflection_m: float = 0.018
    coefficients: BrixiusCoefficients = BIAS_PLY

    def __post_init__(self) -> None:
        for name in ("width_m", "diameter_m", "section_height_m"):
            _require_positive(name, getattr(self, name))
        if not (
            math.isfinite(self.deflection_m) and 0 <= self.deflection_m < self.section_height_m
        ):
            msg = (
                f"deflection_m must be in [0, section_height_m={self.section_height_m}), "
                f"got {self.deflection_m}"
            )
            raise RobotError(msg, column="deflection_m")


@dataclass(frozen=True, slots=True)
class Robot:
    """A four-wheel-drive robot for estimation and the longitudinal simulator.

    Attributes
    ----------
    name
        Identifier.
    mass_kg
        Total mass m [kg] (eq. 10).
    wheels
        Number of wheels (two axles of ``wheels // 2``).
    tire
        The tire on every wheel.
    wheel_radius_m
        Rolling radius r [m] used in eq. 1 and eq. 16; default d/2.
    load_kn
        Static vertical load W of one wheel [kN]; default m g / wheels.
    front_axle_m, rear_axle_m
        Distances L_f, L_r from the centre of gravity to the front and rear
        axles [m] (eq. 12-13).
    cg_height_m
        Height L_h of the centre of gravity [m] (eq. 12-13).
    drag_coefficient
        Aerodynamic drag coefficient C_d [-] (eq. 11).
    frontal_area_m2
        Frontal area A [m^2] (eq. 11).
    air_density_kgpm3
        Air density rho [kg/m^3] (eq. 11).
    wheel_inertia_kgm2
        Moment of inertia J of one wheel with its drive train [kg m^2] (eq. 16).
    max_wheel_torque_nm
        Motor torque limit per wheel [N m].
    """

    name: str = "default"
    mass_kg: float = 1000.0
    wheels: int = 4
    tire: Tire = field(default_factory=Tire)
    wheel_radius_m: float | None = None
    load_kn: float | None = None
    front_axle_m: float = 0.6
    rear_axle_m: float = 0.6
    cg_height_m: float = 0.4
    drag_coefficient: float = 0.9
    frontal_area_m2: float = 1.0
    air_density_kgpm3: float = 1.225
    wheel_inertia_kgm2: float = 1.2
    max_wheel_torque_nm: float = 900.0

    def __post_init__(self) -> None:
        for name in (
            "mass_kg",
            "front_axle_m",
            "rear_axle_m",
            "wheel_inertia_kgm2",
            "max_wheel_torque_nm",
        ):
            _require_positive(name, getattr(self, name))
        for name in ("cg_height_m", "drag_coefficient", "frontal_area_m2", "air_density_kgpm3"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise RobotError(f"{name} must be >= 0, got {value}", column=name)
        if self.wheels < 2 or self.wheels % 2:
            raise RobotError(f"wheels must be an even number >= 2, got {self.wheels}")
        if self.wheel_radius_m is not None:
            _require_positive("wheel_radius_m", self.wheel_radius_m)
        if self.load_kn is not None:
            _require_positive("load_kn", self.load_kn)

    @property
    def radius_m(self) -> float:
        """Rolling radius r [m] (``wheel_radius_m`` or d/2)."""
        return self.wheel_radius_m if self.wheel_radius_m is not None else self.tire.diameter_m / 2

    @property
    def wheel_load_kn(self) -> float:
        """Static vertical load of one wheel W [kN] (``load_kn`` or m g / wheels)."""
        if self.load_kn is not None:
            return self.load_kn
        return self.mass_kg * GRAVITY_MPS2 / self.wheels / 1000.0

    @property
    def wheelbase_m(self) -> float:
        """L_f + L_r [m]."""
        return self.front_axle_m + self.rear_axle_m

    def with_overrides(self, **overrides: Any) -> Robot:
        """Return a copy with robot fields and tire fields (by name) replaced.

        Parameters
        ----------
        **overrides
            Any :class:`Robot` field, or a :class:`Tire` field (``width_m``,
            ``diameter_m``, ``section_height_m``, ``deflection_m``,
            ``coefficients``). ``None`` values are ignored.

        Returns
        -------
        Robot
            The new robot (validated).
        """
        tire_names = {f.name for f in fields(Tire)}
        given = {k: v for k, v in overrides.items() if v is not None}
        base_tire = given.pop("tire", self.tire)
        tire_kw = {k: v for k, v in given.items() if k in tire_names}
        robot_kw = {k: v for k, v in given.items() if k not in tire_names}
        unknown = set(robot_kw) - {f.name for f in fields(Robot)}
        if unknown:
            raise RobotError(f"unknown robot field(s): {', '.join(sorted(unknown))}")
        tire = replace(base_tire, **tire_kw) if tire_kw else base_tire
        return replace(self, tire=tire, **robot_kw)


def _is_number(value: Any) -> bool:
    """Return True for an int or float that is not a bool (TOML ``true`` is no mass)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number_field(key: str, value: Any, source: str) -> float:
    if not _is_number(value):
        raise RobotError(f"must be a number, got {value!r}", source=source, column=key)
    return float(value)


def _require_positive(name: str, value: float) -> None:
    if not (_is_number(value) and math.isfinite(value) and value > 0):
        raise RobotError(f"{name} must be a positive number, got {value!r}", column=name)


def _coefficients_from(value: Any, source: str) -> BrixiusCoefficients:
    if isinstance(value, str):
        if value not in COEFFICIENT_SETS:
            known = ", ".join(sorted(COEFFICIENT_SETS))
            raise RobotError(f"unknown tire type '{value}' (known: {known})", source=source)
        return COEFFICIENT_SETS[value]
    if isinstance(value, dict):
        try:
            return BrixiusCoefficients(
                **{k: float(value[k]) for k in ("c1", "c2", "c3", "c4", "c5", "c6")},
                name=str(value.get("name", "custom")),
                source=str(value.get("source", source)),
            )
        except KeyError as exc:
            raise RobotError(
                f"tire coefficients need c1..c6, missing {exc}", source=source
            ) from None
        except (TypeError, ValueError) as exc:
            raise RobotError(f"bad tire coefficients: {exc}", source=source) from None
    raise RobotError(f"tire coefficients must be a name or a table, got {value!r}", source=source)


def robot_from_dict(data: dict[str, Any], *, source: str = "<dict>") -> Robot:
    """Build a :class:`Robot` from a TOML-like mapping.

    The mapping has robot fields at top level and a ``[tire]`` table with tire
    fields and ``type`` (a coefficient-set name) or a ``[tire.coefficients]``
    table with c1..c6.

    Parameters
    ----------
    data
        The parsed mapping.
    source
        Where it came from, for error messages.

    Returns
    -------
    Robot
        The validated robot.

    Raises
    ------
    RobotError
        On an unknown key, a wrong type or an unphysical value.
    """
    data = dict(data)
    raw_tire = data.pop("tire", {})
    if not isinstance(raw_tire, dict):
        raise RobotError(f"'tire' must be a table, got {raw_tire!r}", source=source)
    tire_data = dict(raw_tire)
    robot_names = {f.name for f in fields(Robot)} - {"tire"}
    tire_names = {f.name for f in fields(Tire)} - {"coefficients"}
    for key in data:
        if key not in robot_names:
            raise RobotError(f"unknown robot key '{key}'", source=source)
    coeff: BrixiusCoefficients = BIAS_PLY
    if "coefficients" in tire_data and "type" in tire_data:
        raise RobotError("give either tire.type or [tire.coefficients], not both", source=source)
    if "coefficients" in tire_data:
        coeff = _coefficients_from(tire_data.pop("coefficients"), source)
    if "type" in tire_data:
        coeff = _coefficients_from(tire_data.pop("type"), source)
    for key in tire_data:
        if key not in tire_names:
            raise RobotError(f"unknown tire key '{key}'", source=source)
    try:
        tire_kw = {k: _number_field(f"tire.{k}", v, source) for k, v in tire_data.items()}
        tire = Tire(**tire_kw, coefficients=coeff)
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key == "name":
                kwargs[key] = str(value)
            elif key == "wheels":
                if not isinstance(value, int) or isinstance(value, bool):
                    raise RobotError(f"wheels must be an integer, got {value!r}", source=source)
                kwargs[key] = value
            else:
                kwargs[key] = _number_field(key, value, source)
        return Robot(tire=tire, **kwargs)
    except RobotError as exc:
        exc.source = source
        raise RobotError(exc.message, source=source, column=exc.column) from None
    except (TypeError, ValueError) as exc:
        raise RobotError(f"bad value: {exc}", source=source) from None


def preset_names() -> list[str]:
    """Names of the robot presets shipped with terratrac."""
    return preset_names_in("robots")


def load_robot(name_or_path: str | Path) -> Robot:
    """Load a robot preset by name, or a robot TOML file by path.

    Parameters
    ----------
    name_or_path
        A preset name (see :func:`preset_names`) or a path to a ``.toml`` file.

    Returns
    -------
    Robot
        The validated robot.

    Raises
    ------
    RobotError
        If the preset is unknown, the file is missing or not valid TOML, or a
        value is unphysical.
    """
    data, source = read_preset_or_file(name_or_path, "robots", "robot", RobotError)
    return robot_from_dict(data, source=source)
