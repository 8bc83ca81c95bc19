"""Published coefficient sets of the Brixius traction equations (paper eq. 3-5).

Each set is a :class:`BrixiusCoefficients` with the six coefficients C1..C6 of

    GT/W = C1 (1 - exp(-C2 Bn)) (1 - exp(-C3 S)) + C4
    MR/W = C5 / Bn + C4 + C6 S / sqrt(Bn)

A user may build their own set with ``BrixiusCoefficients(c1=..., ...)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class BrixiusCoefficients:
    """The six empirical coefficients of the Brixius model.

    Attributes
    ----------
    c1, c2, c3
        Gross traction shape: asymptote, mobility-number rate, slip rate [-].
    c4
        Constant term of gross traction and motion resistance [-].
    c5, c6
        Motion resistance: mobility-number term and slip term [-].
    name
        Short identifier used by the CLI (``--tire``).
    source
        Bibliographic source of the numbers.
    """

    c1: float
    c2: float
    c3: float
    c4: float
    c5: float
    c6: float
    name: str = "custom"
    source: str = "user supplied"

    def __post_init__(self) -> None:
        values = (self.c1, self.c2, self.c3, self.c4, self.c5, self.c6)
        if not all(math.isfinite(v) for v in values):
            msg = f"Brixius coefficients must be finite, got {values}"
            raise ValueError(msg)
        if self.c1 <= 0 or self.c2 <= 0 or self.c3 <= 0 or self.c6 < 0 or self.c5 < 0:
            msg = f"Brixius coefficients need c1, c2, c3 > 0 and c5, c6 >= 0, got {values}"
            raise ValueError(msg)


BIAS_PLY = BrixiusCoefficients(
    c1=0.88,
    c2=0.1,
    c3=7.5,
    c4=0.04,
    c5=1.0,
    c6=0.5,
    name="bias-ply",
    source=(
        "Brixius (1987), ASAE paper 87-1622; ASABE Standard D497; as used in the paper, section II"
    ),
)
"""Bias-ply tires: the coefficients used by the paper (section II, after eq. 5)."""

RADIAL_PLY = BrixiusCoefficients(
    c1=0.88,
    c2=0.1,
    c3=9.5,
    c4=0.032,
    c5=0.9,
    c6=0.5,
    name="radial-ply",
    source=(
        "Zoz and Grisso (2003), Traction and Tractor Performance, ASAE "
        "Distinguished Lecture 27: radial-ply C3 = 9.5, C4 = 0.032, C5 = 0.9"
    ),
)
"""Radial-ply tires after Zoz & Grisso (2003); other sources use C3 = 10.5."""

COEFFICIENT_SETS: dict[str, BrixiusCoefficients] = {
    BIAS_PLY.name: BIAS_PLY,
    RADIAL_PLY.name: RADIAL_PLY,
}
"""Published sets by their CLI name."""
