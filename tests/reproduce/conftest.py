"""The measured single-wheel comparison, shared by its tests and its report section's."""

from __future__ import annotations

import pytest

from single_wheel_helpers import HAS_SHARED, SHARED_ABSENT
from terratrac.reproduce.single_wheel import SingleWheelComparison, compare_single_wheel_tests


@pytest.fixture(scope="module")
def comparison() -> SingleWheelComparison:
    """The five wheel tests against the routes (skipped without the shared data)."""
    if not HAS_SHARED:
        pytest.skip(SHARED_ABSENT)
    return compare_single_wheel_tests()
