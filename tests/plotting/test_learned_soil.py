"""The learned-soil figures: the soils side by side and the reliability plot are drawn."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cli_helpers import is_png
from terratrac.plotting.learned_soil import plot_reliability, plot_soil_panels


def test_the_soils_are_drawn_side_by_side_with_the_path(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    rci = {name: np.exp(5.5 + 0.3 * rng.standard_normal((20, 30))) for name in ("a", "b", "c")}
    go = {name: values > 250.0 for name, values in rci.items()}
    out = tmp_path / "soils.png"
    plot_soil_panels(
        rci, go, (np.array([10.0, 80.0]), np.array([5.0, 60.0])), (0, 150, 0, 100), out
    )
    assert is_png(out)


def test_the_reliability_plot_skips_empty_bins(tmp_path: Path) -> None:
    mean = np.array([0.1, np.nan, 0.8])
    share = np.array([0.2, np.nan, 0.7])
    out = tmp_path / "reliability.png"
    plot_reliability({"prior": (mean, share, np.array([5, 0, 4]))}, out, "P(go)")
    assert is_png(out)
