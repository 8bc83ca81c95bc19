"""Rows of the paper's world for the report's suite sections (Table II and the coverage), and
the learned-soil demo's figures."""

from __future__ import annotations

import dataclasses

from terratrac.reproduce.learned_soil import LearnedSoilScores
from terratrac.reproduce.results import CoverageRow, Table2Row
from terratrac.reproduce.tasks import TERRAINS


def paper_world(seeds: int) -> tuple[list[Table2Row], list[CoverageRow]]:
    """Table II rows (mu_p error 0.2 %) and coverage rows (95 %) of every terrain."""
    table2 = [
        Table2Row(t, m, 0.2, 0.02, 0.05, 0.01, 11.0, 9.0, "physical", 1.0, 1.0, seeds)
        for t in TERRAINS
        for m in ("exact", "paper-regression")
    ]
    coverage = [
        CoverageRow(t, seeds, 0.95, 0.95, 0.8, 1.0, 0.93, 0.97, seeds, 1000, 0.9, 0.1, 0.2)
        for t in TERRAINS
    ]
    return table2, coverage


def learned_soil_scores(**changes: object) -> LearnedSoilScores:
    """Figures of the learned-soil demo inside every target, with ``changes`` replaced."""
    base = LearnedSoilScores(
        path_m=70.0,
        rows=7000,
        valid_rows=6990,
        mismatch_rows=10,
        range_m=35.0,
        range_source="fitted",
        on_path_cells=14,
        on_path_median_error=0.05,
        near_cells=100,
        near_error_learned=0.1,
        near_error_prior=0.2,
        near_reduction=0.5,
        coverage_cells=200,
        coverage=0.95,
        far_cells=50,
        far_max_difference=0.0,
        brier_cells=300,
        brier_prior=0.2,
        brier_learned=0.1,
        brier_reduction=0.5,
        corrected_share=0.1,
        made_wrong_share=0.02,
        exact_near_reduction=0.6,
        exact_brier_reduction=0.55,
        expected_brier_reduction=0.48,
        bound_brier_reduction=0.53,
        seconds=12.0,
    )
    return dataclasses.replace(base, **changes)  # type: ignore[arg-type]
