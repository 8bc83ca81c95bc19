"""Pluggable model interfaces used by the estimator.

The estimator needs two things from the model layer: a sinkage model it can
invert for the soil strength, and a traction model that turns the mobility
number into the traction peak. Each is a small protocol with a vectorized
method (batch) and a scalar one (streaming hot path); another empirical model
(Wismer-Luth, the WES/VTI cone-index family) plugs in by implementing them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from terratrac.models._array import as_float
from terratrac.models.brixius import traction_peak, traction_peak_scalar
from terratrac.models.coefficients import BIAS_PLY, BrixiusCoefficients
from terratrac.models.willoughby import rci_from_sinkage


class TractionModel(Protocol):
    """Maps the mobility number to the driving traction peak."""

    def peak(self, bn: ArrayLike) -> tuple[Any, Any]:
        """Return ``(mu_peak, slip_peak)`` arrays for an array of Bn."""
        ...

    def peak_scalar(self, bn: float) -> tuple[float, float]:
        """Return ``(mu_peak, slip_peak)`` for one float Bn."""
        ...


class SinkageInversion(Protocol):
    """Infers ln RCI [ln kPa] from one wheel's slip, sinkage and load."""

    def log_rci(self, slip: ArrayLike, sinkage_m: ArrayLike, load_kn: ArrayLike) -> Any:
        """Return ln RCI for arrays (NaN where the sample carries no information)."""
        ...

    def log_rci_scalar(self, slip: float, sinkage_m: float, load_kn: float) -> float:
        """Return ln RCI for one sample (slip > 0, sinkage > 0, load > 0)."""
        ...

    def sensitivities(self) -> tuple[float, float]:
        """Return (d ln RCI / d ln S, d ln RCI / d ln z), for noise propagation."""
        ...


@dataclass(frozen=True, slots=True)
class BrixiusTraction:
    """Exact peak of the Brixius friction-slip curve (eq. 5)."""

    coefficients: BrixiusCoefficients = BIAS_PLY

    def peak(self, bn: ArrayLike) -> tuple[Any, Any]:
        """Return ``(mu_peak, slip_peak)`` of :func:`traction_peak`."""
        p = traction_peak(bn, self.coefficients)
        return p.mu_peak, p.slip_peak

    def peak_scalar(self, bn: float) -> tuple[float, float]:
        """Return ``(mu_peak, slip_peak)`` of :func:`traction_peak_scalar`."""
        return traction_peak_scalar(bn, self.coefficients)


@dataclass(frozen=True, slots=True)
class WilloughbyInversion:
    """RCI from slip and sinkage by the Willoughby model (eq. 8 solved for RCI).

    ``ln RCI = ln c + ln W + ln|S| / 5 - 3/5 ln z`` with
    ``c = (5 sqrt(N))^(3/5) (1 - delta/h)^(3/2) / (b d^(2/5))``.
    """

    width_m: float
    diameter_m: float
    section_height_m: float
    deflection_m: float
    passes: float = 1.0
    _log_c: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        q = 1.0 - self.deflection_m / self.section_height_m
        c = (5.0 * math.sqrt(self.passes)) ** 0.6 * q**1.5 / (self.width_m * self.diameter_m**0.4)
        object.__setattr__(self, "_log_c", math.log(c))

    def log_rci(self, slip: ArrayLike, sinkage_m: ArrayLike, load_kn: ArrayLike) -> Any:
        """Return ln of :func:`rci_from_sinkage` (NaN outside its domain)."""
        rci = as_float(
            rci_from_sinkage(
                sinkage_m,
                slip,
                load_kn,
                self.width_m,
                self.diameter_m,
                self.section_height_m,
                self.deflection_m,
                self.passes,
            )
        )
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.log(rci)

    def log_rci_scalar(self, slip: float, sinkage_m: float, load_kn: float) -> float:
        """Return ln RCI for one informative sample (inputs already checked)."""
        return self._log_c + math.log(load_kn * abs(slip) ** 0.2 / sinkage_m**0.6)

    def sensitivities(self) -> tuple[float, float]:
        """Return (1/5, -3/5): the exponents of S and z in eq. 9."""
        return 0.2, -0.6
