"""The offline net-traction peak against the measured single-wheel tests.

Run with ``PYTHONPATH=src .venv/bin/python bench/net_traction_bench.py`` (the shared data
folder, ``TERRATRAC_SHARED_DATA`` or ``../shared/data/single_wheel``, must exist). For each
measured wheel test, its points' DP/W = drawbar pull / vertical load against slip, with a
reading error of 0.01 in DP/W: the measured maximum and its slip; the peak predicted from
the points with S <= 0.3 with its interval, whether the interval covers the measured
maximum and the point error; and the model-free peak of all points with ``peak_observed``
(:func:`~terratrac.reproduce.single_wheel.net_traction_peaks`, which ``terratrac
reproduce`` tabulates too). Targets: the interval covers the measured maximum on all tests
but one, point error <= 25 % on each.
"""

from __future__ import annotations

import numpy as np

from terratrac.errors import InputError
from terratrac.io.single_wheel import read_single_wheel_tests
from terratrac.reproduce.single_wheel import (
    NET_COVER_MISSES,
    NET_ERROR_TARGET,
    net_traction_peaks,
)


def main() -> None:
    """Print the table and the targets."""
    try:
        tests = read_single_wheel_tests()
    except InputError as error:
        print(f"(skipped: {error})")
        return
    header = (
        f"{'wheel test':<22} {'max DP/W':>8} {'at S':>5} | {'S<=0.3 pred':>11} "
        f"{'interval':>17} {'family':>10} {'covered':>7} {'error':>7} | "
        f"{'all: peak':>9} {'at S':>5} {'observed':>8}"
    )
    print(header)
    print("-" * len(header))
    covered = 0
    errors = []
    for t in tests:
        ratio = t.drawbar_pull_ratio
        top = int(np.argmax(ratio))
        pred, full = net_traction_peaks(t)
        measured = float(ratio[top])
        hit = pred.covers(measured)
        covered += hit
        error = abs(pred.mu_peak - measured) / abs(measured)
        errors.append(error)
        print(
            f"{t.case:<22} {measured:8.4f} {t.slip[top]:5.2f} | {pred.mu_peak:11.4f} "
            f"[{pred.mu_peak_lo:7.4f}, {pred.mu_peak_hi:7.4f}] {pred.family:>10} "
            f"{'yes' if hit else 'no':>7} {100 * error:6.1f}% | "
            f"{full.mu_peak:9.4f} {full.slip_peak:5.2f} {full.peak_observed!s:>8}"
        )
    need = len(tests) - NET_COVER_MISSES
    ok = "PASS" if covered >= need else "MISS"
    print(f"covered {covered} of {len(tests)} (target >= {need}): {ok}")
    for t, error in zip(tests, errors, strict=True):
        verdict = "PASS" if error <= NET_ERROR_TARGET else "MISS"
        print(f"  {t.case:<22} point error {100 * error:5.1f}% <= 25%: {verdict}")


if __name__ == "__main__":
    main()
