"""traverse(payloads=False), the sweep's default: the same answer without the payload searches."""

from __future__ import annotations

import dataclasses
import math

import pytest

from terratrac.robot import load_robot
from terratrac.traversability import traverse

ROBOT = load_robot("default")
PAYLOAD_FIELDS = {
    "best_payload_kg",
    "best_payload_limit",
    "best_payload_slope_deg",
    "best_payload_drawbar_kg",
    "best_payload_drawbar_limit",
    "best_payload_drawbar_slope_deg",
}


@pytest.mark.parametrize(
    ("rci", "slope", "payload", "form"),
    [
        ("sandy", 15.0, 0.0, "physical"),
        (900.0, -20.0, 200.0, "paper"),
        (60.0, 5.0, 50.0, "physical"),
    ],
)
def test_skipping_the_payloads_changes_no_other_field(rci, slope, payload, form):
    full = traverse(ROBOT, rci, slope, payload, form=form)
    quick = traverse(ROBOT, rci, slope, payload, form=form, payloads=False)
    for f in dataclasses.fields(full):
        if f.name in PAYLOAD_FIELDS:
            assert getattr(quick, f.name) is None
        else:
            a, b = getattr(full, f.name), getattr(quick, f.name)
            same_nan = isinstance(a, float) and math.isnan(a) and math.isnan(b)
            assert a == b or same_nan, f.name  # the same floats (NaN alike)


def test_the_memo_gives_the_same_floats_as_a_fresh_computation():
    from terratrac import traversability

    first = traverse(ROBOT, 700.0, 10.0, 30.0)
    traversability._limits.cache_clear()
    traversability._best_payloads.cache_clear()
    assert traverse(ROBOT, 700.0, 10.0, 30.0) == first
    # a second slope at the same robot, soil and payload reuses the climb limits
    before = traversability._limits.cache_info().hits
    other = traverse(ROBOT, 700.0, 3.0, 30.0)
    assert traversability._limits.cache_info().hits == before + 1
    assert other.max_slope_deg == first.max_slope_deg
