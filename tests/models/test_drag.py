"""Aerodynamic drag, paper eq. 11, against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from terratrac.models.drag import aerodynamic_drag_n, drag_factor_kg_per_m


def test_drag_factor_is_half_cd_rho_a() -> None:
    # 0.5 * 0.9 * 1.225 kg/m^3 * 1.0 m^2 = 0.55125 kg/m (the default robot)
    assert drag_factor_kg_per_m(0.9, 1.0, 1.225) == pytest.approx(0.55125, rel=1e-15)


def test_drag_opposes_travel_and_grows_with_the_square_of_the_speed() -> None:
    f = aerodynamic_drag_n(np.array([-2.0, -1.0, 0.0, 1.0, 2.0]), 0.9, 1.0, 1.225)
    assert f == pytest.approx([4 * 0.55125, 0.55125, 0.0, -0.55125, -4 * 0.55125], rel=1e-15)


def test_drag_keeps_nan_and_returns_a_float_for_a_scalar() -> None:
    assert math.isnan(aerodynamic_drag_n(math.nan, 0.9, 1.0, 1.225))
    assert isinstance(aerodynamic_drag_n(1.0, 0.9, 1.0, 1.225), float)
