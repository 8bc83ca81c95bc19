"""Layer 4: the reproduction of the paper's Table II and Fig. 3, 4, 9-13 (``terratrac reproduce``).

:func:`reproduce` simulates the ``sandy``, ``firm`` and ``grass`` scenario
presets for a number of noise seeds, runs the estimator on each log with its
default settings, scores it against the simulator's ground truth and writes the
paper's Table II, its figures, studies the paper does not have (a noise sweep,
a terrain transition, the coverage of the estimator's intervals, velocity
against traction control, a go/no-go chart and its validation) and a Markdown
report that embeds all of them. Every number in the report is computed in the
run that writes it.

Files, one idea each:

- :mod:`~terratrac.reproduce.tasks`: the runs to do (presets, seeds, noise
  levels, settings) and one run's work;
- :mod:`~terratrac.reproduce.scoring`: MAPE, settling and terrain-change time,
  interval coverage, Student t and Clopper-Pearson intervals, the aggregation
  over seeds;
- :mod:`~terratrac.reproduce.results`: the result types;
- :mod:`~terratrac.reproduce.tables`: the csv columns and Markdown tables;
- :mod:`~terratrac.reproduce.report`: the report, from the templates in
  ``templates/``;
- :mod:`~terratrac.reproduce.controller_study`: velocity against traction
  control (the presets' runs and metrics, the steepest climb of each);
- :mod:`~terratrac.reproduce.traversability_validation`: the go/no-go model
  against simulated climbs;
- :mod:`~terratrac.reproduce.net_route`: the net-traction route on probed and
  unprobed drives with sensor errors;
- :mod:`~terratrac.reproduce.single_wheel`, :mod:`~terratrac.reproduce.single_wheel_report`:
  the measured single-wheel tests through every route, and their report section;
- :mod:`~terratrac.reproduce.job`: :func:`reproduce` and :func:`measure_coverage`.

The figures are drawn by :mod:`terratrac.plotting`.
"""

from __future__ import annotations

from terratrac.reproduce.job import measure_coverage, reproduce
from terratrac.reproduce.results import (
    CoverageRow,
    NoiseSweepRow,
    ReproductionResult,
    Table2Row,
)

__all__ = [
    "CoverageRow",
    "NoiseSweepRow",
    "ReproductionResult",
    "Table2Row",
    "measure_coverage",
    "reproduce",
]
