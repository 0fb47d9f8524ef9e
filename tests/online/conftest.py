"""The two tiny online railways the loop tests share (tests/data/online_*.json)."""

from __future__ import annotations

import pytest

from mineplan_core.model.scenario import Scenario
from tests.helpers import tiny


@pytest.fixture(scope="module")
def line() -> Scenario:
    """Two depots, a junction, a passing siding beside each section (online_line.json)."""
    return tiny("online_line")


@pytest.fixture(scope="module")
def stations() -> Scenario:
    """Three stations on a single line, a load-out at the end (online_stations.json)."""
    return tiny("online_stations")
