"""Where the measured single-wheel tests are, and the marks of tests that need them."""

from __future__ import annotations

import pytest

from terratrac.io.single_wheel import EXPERIMENTS_FILE, SHARED_DATA_ENV, default_single_wheel_dir
from terratrac.io.soils import SOIL_FILE

SHARED = default_single_wheel_dir()
SHARED_ABSENT = f"the measured single-wheel data are not at {SHARED} (set {SHARED_DATA_ENV})"
HAS_SHARED = (SHARED / EXPERIMENTS_FILE).is_file()
needs_shared_data = pytest.mark.skipif(not HAS_SHARED, reason=SHARED_ABSENT)
HAS_SHARED_SOILS = HAS_SHARED and (SHARED / SOIL_FILE).is_file()
needs_shared_soils = pytest.mark.skipif(not HAS_SHARED_SOILS, reason=SHARED_ABSENT)
"""The tests, and the soils' Bekker parameters beside them (``soil_simulants.csv``)."""
