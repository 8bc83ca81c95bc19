"""The learned-soil demo on other seeds of its true field: is the reproduction's seed typical?

``terratrac reproduce`` scores the learned soil on one random field (seed
:data:`~terratrac.reproduce.learned_soil.FIELD_SEED`). This runs the same demo
(:func:`~terratrac.reproduce.learned_soil.learned_soil`: the same DEM, path, drive,
prior and targets) on that seed and on :data:`OTHER_SEEDS`, chosen before any was
scored, and prints each run's figures against their targets, the near reduction and
Brier score of the map learned from exact estimates on the same path (what the path
allows), and the soil map's correlation length with its uncertainty. About a minute
a seed on 2 cores, so it is not part of ``bench/run.py``:
``python bench/learned_soil_seeds_bench.py [OUT]`` (OUT keeps each run's folder,
``OUT/seed_<n>``; default: a temporary folder).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from terratrac.reproduce import learned_soil as ls

OTHER_SEEDS = (1, 2, 3)
"""Seeds of the side study (the first three, fixed before seeing a score)."""


def run(out: Path, seeds: tuple[int, ...]) -> None:
    """Run the demo once per seed into ``out / seed_<n>`` and print its figures."""
    for seed in seeds:
        folder = out / f"seed_{seed}"
        result = ls.learned_soil(folder, workers=1, seed=seed)
        summary = json.loads((folder / ls.FOLDER / "learned" / "soil_map.json").read_text())
        figures = result.scores.to_dict()
        met = sum(c[3] for c in result.scores.checks())
        print(
            f"seed {seed:>3}: on-path {figures['on_path_median_error']:.3f}, near "
            f"{100 * figures['near_reduction']:.1f} % (exact estimates "
            f"{100 * figures['exact_near_reduction']:.1f} %), coverage "
            f"{100 * figures['coverage']:.1f} %, Brier {100 * figures['brier_reduction']:.1f} % "
            f"below the prior's (exact estimates {100 * figures['exact_brier_reduction']:.1f} %; "
            "expected over the prior's fields: "
            f"{100 * figures['expected_brier_reduction']:.1f} % by the learned map's SD, "
            f"{100 * figures['bound_brier_reduction']:.1f} % for exact estimates with the "
            "truth's length), corrected "
            f"{100 * figures['corrected_share']:.1f} % / made wrong "
            f"{100 * figures['made_wrong_share']:.1f} %, targets met {met}/5; length "
            f"{figures['range_m']:.1f} m ({summary['range_note']}); {figures['seconds']:.0f} s",
            flush=True,
        )


def main(out: Path | None = None) -> None:
    """Run the reproduction's seed and the side study's; print one line a seed."""
    seeds = (ls.FIELD_SEED, *OTHER_SEEDS)
    print(f"learned-soil demo, seeds {seeds} (the first is the reproduction's)")
    if out is not None:
        run(out, seeds)
        return
    with tempfile.TemporaryDirectory(prefix="terratrac-seeds-") as tmp:
        run(Path(tmp), seeds)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else None)
