"""Small helpers shared by the core tests."""

from __future__ import annotations

from pathlib import Path

from mineplan_core.scenario import Scenario, load_scenario

DATA = Path(__file__).parent / "data"
ROOT_DATA = Path(__file__).parent.parent / "data"


def tiny(name: str) -> Scenario:
    """A hand-checkable scenario from tests/data."""
    return load_scenario(DATA / f"{name}.json")


def paper_case(k: int) -> Scenario:
    return load_scenario(ROOT_DATA / f"paper_case{k}.json")


def runs(schedule, train: str):
    """The run rows of one train, in order."""
    rows = schedule[(schedule["train"] == train) & (schedule["activity"] == "run")]
    return rows.sort_values(["leg", "seq"]).reset_index(drop=True)
