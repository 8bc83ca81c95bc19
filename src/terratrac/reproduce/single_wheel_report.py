"""The report's section on the measured single-wheel tests: the table and what it says.

The rows are :class:`~terratrac.reproduce.single_wheel.WheelComparison` (the sinkage,
torque and net-traction routes against each test's measured DP/W maximum);
:func:`single_wheel_markdown` tabulates them and says what they show, route by route,
with the targets' verdicts.
"""

from __future__ import annotations

import math

from terratrac.reproduce.single_wheel import (
    DIGITISED_TORQUE_REL,
    NET_COVER_MISSES,
    NET_ERROR_TARGET,
    NET_READING_SD,
    SINGLE_WHEEL_FILE,
    TARGET_RELATIVE_ERROR,
    TORQUE_SLIP_MAX,
    SingleWheelComparison,
    WheelComparison,
)
from terratrac.reproduce.tables import fmt, markdown_table

__all__ = ["net_targets", "single_wheel_markdown"]


def _interval(mid: float, lo: float, hi: float, digits: int) -> str:
    if not math.isfinite(mid):
        return "none"
    return f"{fmt(mid, digits)} [{fmt(lo, digits)}, {fmt(hi, digits)}]"


def _signed_pct(fraction: float) -> str:
    """``-0.458`` -> ``-46 %`` (``n/a`` if not finite)."""
    return "n/a" if not math.isfinite(fraction) else f"{100.0 * fraction:+.0f} %"


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def _wheel_row(w: WheelComparison) -> tuple[str, ...]:
    """One row of the report's table (the torque route's cells ``no torque`` without one)."""
    if w.has_torque:
        torque = (
            _interval(w.torque_mu_peak, w.torque_mu_peak_lo, w.torque_mu_peak_hi, 3),
            _interval(w.torque_slip_peak, w.torque_slip_peak_lo, w.torque_slip_peak_hi, 2),
            _signed_pct(w.torque_relative_error),
            f"{_yes(w.covers_mu)} / {_yes(w.torque_covers_mu)}",
            f"{_yes(w.model_mismatch)} / {_yes(w.torque_model_mismatch)}",
            f"{fmt(w.measured_mr_ratio_at_max, 3)} / {fmt(w.predicted_mr_ratio_at_max, 3)}",
            _yes(w.torque_target_met),
            f"{w.reasons}; {w.torque_reasons}",
        )
    else:
        torque = (
            "no torque",
            "",
            "",
            f"{_yes(w.covers_mu)} / -",
            f"{_yes(w.model_mismatch)} / -",
            "",
            "-",
            w.reasons,
        )
    return (
        w.case,
        f"{w.measured_dp_ratio_max:.3f} at S {w.measured_slip_at_max:g}",
        _interval(w.mu_peak, w.mu_peak_lo, w.mu_peak_hi, 3),
        _interval(w.slip_peak, w.slip_peak_lo, w.slip_peak_hi, 2),
        _signed_pct(w.relative_error),
        f"{fmt(w.point_mu_peak_median, 3)} ({fmt(w.point_mu_peak_min, 3)} .. "
        f"{fmt(w.point_mu_peak_max, 3)})",
        *torque,
        f"{_interval(w.net_mu_peak, w.net_mu_peak_lo, w.net_mu_peak_hi, 3)} at S "
        f"{fmt(w.net_slip_peak, 2)} ({w.net_family})",
        f"{_signed_pct(w.net_relative_error)} / {_yes(w.net_covers_mu)}",
        f"{fmt(w.net_observed_mu_peak, 3)} at S {fmt(w.net_observed_slip_peak, 2)} / "
        f"{_yes(w.net_peak_observed)}",
    )


_HEADER = (
    "wheel test",
    "measured DP/W max",
    "sinkage route mu_p [95 %]",
    "sinkage route S_p [95 %]",
    "sinkage route error",
    "mu_p per point: median (range)",
    "torque route mu_p [95 %]",
    "torque route S_p [95 %]",
    "torque route error",
    "interval covers (sinkage / torque)",
    "model_mismatch (sinkage / torque)",
    "MR/W at the max: measured / eq. 4",
    "target met (torque route)",
    "reasons (sinkage; torque)",
    "net traction, S <= 0.3: mu_p [95 %]",
    "net traction error / covers",
    "net traction, all points: peak / observed",
)


def _sinkage_sentences(comparison: SingleWheelComparison) -> list[str]:
    """Say what the sinkage route's columns show."""
    wheels = comparison.wheels
    valid = [w for w in wheels if w.valid]
    none = [w.case for w in wheels if not w.valid]
    covered = [w.case for w in wheels if w.covers_mu]
    flagged = [w.case for w in wheels if w.model_mismatch]
    ratios = [w.ratio for w in valid]
    parts = []
    if ratios:
        parts.append(
            f"Where the sinkage route gives an estimate ({len(valid)} of {len(wheels)} "
            f"wheels) its mu_p is {min(ratios):.2f} to {max(ratios):.2f} times the measured "
            "maximum drawbar-pull ratio."
        )
    point = [w.point_ratio for w in wheels if math.isfinite(w.point_ratio)]
    if point:
        parts.append(
            "Point by point (`terratrac predict`), the median mu_p is "
            f"{min(point):.2f} to {max(point):.2f} times it."
        )
    if none:
        parts.append(
            f"On {', '.join(none)} it gives none: after the warm-up it rejects every point "
            "as an outlier, too few in a row to restart."
        )
    parts.append(
        f"Its 95 % interval (with the model discrepancy) covers the measured maximum on "
        f"{len(covered)} of {len(wheels)} wheels, and `model_mismatch` is raised "
        f"on {len(flagged)}: a test of 5 or 6 points is far too short for the slip-band test "
        "(it needs 20 points in each band), so nothing in its output says that the "
        "wheels are outside the models' domain."
    )
    return parts


def _torque_sentences(comparison: SingleWheelComparison) -> list[str]:
    """Say what the torque route's columns show, and whether it meets the single-wheel target."""
    wheels = [w for w in comparison.wheels if w.has_torque]
    if not wheels:
        return ["No wheel test reports a torque: the torque route did not run."]
    valid = [w for w in wheels if w.torque_valid]
    parts = [
        f"The torque route ran on the {len(wheels)} wheels that report a torque "
        f"({', '.join(w.case for w in wheels)}), on their points at S <= {TORQUE_SLIP_MAX:g} "
        f"with a torque noise of {100 * DIGITISED_TORQUE_REL:g} % of each test's largest torque "
        "(digitised curves)."
    ]
    if valid:
        errors = ", ".join(f"{w.case} {_signed_pct(w.torque_relative_error)}" for w in valid)
        parts.append(f"Its mu_p against the measured maximum: {errors}.")
    for w in wheels:
        if w.torque_valid:
            continue
        above = (
            f"; {w.torque_points_above_eq3} of its {w.torque_points} points "
            f"{'lies' if w.torque_points_above_eq3 == 1 else 'lie'} above the "
            "largest gross traction eq. 3 allows at their slip (C1 g(S) + C4, Bn -> inf)"
            if w.torque_points_above_eq3
            else ""
        )
        gate = (
            ", the name under which the torque route reports its gate on the slip noise in g(S)"
            if "sinkage_below_noise" in w.torque_reasons
            else ""
        )
        parts.append(f"On {w.case} it gives no estimate (reasons {w.torque_reasons}{gate}){above}.")
    covered = [w.case for w in wheels if w.torque_covers_mu]
    flagged = [w.case for w in wheels if w.torque_model_mismatch]
    parts.append(
        f"Its interval covers the measured maximum on {len(covered)} of {len(wheels)} "
        f"({', '.join(covered) or 'none'}) and its `model_mismatch` is raised on "
        f"{len(flagged)} ({', '.join(flagged) or 'none'})."
    )
    mr = [w for w in valid if math.isfinite(w.measured_mr_ratio_at_max)]
    if mr:
        pairs = ", ".join(
            f"{w.case} {w.measured_mr_ratio_at_max:.3f} against {w.predicted_mr_ratio_at_max:.3f}"
            for w in mr
        )
        split = ", ".join(
            f"{w.case} {w.predicted_gt_ratio_at_max - w.measured_gt_ratio_at_max:+.3f} "
            f"and {w.measured_mr_ratio_at_max - w.predicted_mr_ratio_at_max:+.3f}"
            for w in mr
        )
        parts.append(
            "The rig measures the gross traction (the torque) and the net traction (the "
            "drawbar pull) of the same wheel, so T/(r W) - DP/W is the motion resistance it "
            f"saw; at the measured maximum, against eq. 4 at the torque route's Bn: {pairs}. "
            "The route's error in DP/W at that slip is the error of eq. 3's gross traction "
            "plus that of eq. 4's resistance (eq. 3 predicted minus measured GT/W, measured "
            f"minus eq. 4's MR/W): {split}."
        )
    met = comparison.target_met_wheels
    parts.append(
        f"The single-wheel target (mu_p within {100 * TARGET_RELATIVE_ERROR:g} % of the measured "
        "maximum, or the mismatch flag raised and the interval covering it) is met by the "
        f"torque route on {len(met)} of {len(wheels)} wheels ({', '.join(met) or 'none'})"
        + (
            "."
            if comparison.target_met
            else f"; it is not met. Domain per wheel, and every number: `{SINGLE_WHEEL_FILE}`."
        )
    )
    return parts


def net_targets(comparison: SingleWheelComparison) -> tuple[bool, tuple[str, ...]]:
    """Decide the offline net-traction peak's targets on the wheel tests.

    Parameters
    ----------
    comparison
        The comparison.

    Returns
    -------
    tuple
        Whether its interval covers the measured maximum on all tests but at most
        :data:`NET_COVER_MISSES`, and the tests whose point error exceeds
        :data:`NET_ERROR_TARGET`.
    """
    wheels = comparison.wheels
    covered = sum(w.net_covers_mu for w in wheels)
    far = tuple(w.case for w in wheels if not abs(w.net_relative_error) <= NET_ERROR_TARGET)
    return covered >= len(wheels) - NET_COVER_MISSES, far


def _net_sentences(comparison: SingleWheelComparison) -> list[str]:
    """Say what the net-traction columns show, and whether they meet their targets."""
    wheels = comparison.wheels
    covered = [w.case for w in wheels if w.net_covers_mu]
    errors = ", ".join(f"{w.case} {_signed_pct(w.net_relative_error)}" for w in wheels)
    observed = [w.case for w in wheels if w.net_peak_observed]
    cover_met, far = net_targets(comparison)
    need = len(wheels) - NET_COVER_MISSES
    return [
        "The net-traction columns take no soil model: the measured DP/W points themselves, "
        f"with a reading error of {NET_READING_SD:g} in DP/W. Fitted on the points at "
        f"S <= {TORQUE_SLIP_MAX:g} (`net_traction_peak`: the Akaike-weighted peak of the curve "
        "families that peak below full slip, and an interval from the observed maximum to the "
        "honest extrapolation, the families still rising at full slip included) the predicted "
        f"peak's error against the measured maximum is {errors}; its interval covers it on "
        f"{len(covered)} of {len(wheels)} ({', '.join(covered) or 'none'}). On all points "
        "(`observed_peak`) the curve is seen turning over or levelling off on "
        f"{len(observed)} of {len(wheels)} ({', '.join(observed) or 'none'}).",
        f"Net-traction targets: the interval covers the measured maximum on >= {need} of "
        f"{len(wheels)}: {'met' if cover_met else 'not met'} ({len(covered)}); the point "
        f"error within {100 * NET_ERROR_TARGET:g} % on each: "
        + ("met." if not far else f"not met on {', '.join(far)}."),
    ]


def single_wheel_markdown(comparison: SingleWheelComparison | None, skipped: str) -> str:
    """Return the variable part of the report's section on the measured single-wheel tests.

    Parameters
    ----------
    comparison
        The comparison, or None when it was skipped.
    skipped
        Why it was skipped.

    Returns
    -------
    str
        Markdown: the table (wheel, measured DP/W maximum and its slip, both routes'
        mu_p and S_p with their 95 % intervals and errors, coverage and flags of both,
        the motion resistance at the maximum against eq. 4, the target's verdict, the
        routes' reasons) and what it says, or that the section was skipped, why, and what
        it would compare (no result described).
    """
    if comparison is None:
        return (
            f"Skipped: {skipped}. `{SINGLE_WHEEL_FILE}` holds its header only. With the "
            "published data (five single-wheel tests: Ding et al. 2011, Wang & Han 2016, "
            "Hurrell et al. 2025), this section compares the estimator's sinkage and torque "
            "routes, and the offline net-traction peak, with the measured traction of real "
            "wheels."
        )
    parts = [markdown_table(_HEADER, [_wheel_row(w) for w in comparison.wheels])]
    parts += _sinkage_sentences(comparison)
    parts += _torque_sentences(comparison)
    parts += _net_sentences(comparison)
    return "\n\n".join(parts)
