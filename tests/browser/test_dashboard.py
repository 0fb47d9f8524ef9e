"""A dispatcher's path through the dashboard in real headless Chromium."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from playwright.sync_api import expect

from mineplan_core.model.scenario import load_scenario
from mineplan_core.solve import plan_scenario

from .driver import edit_cell, edit_cell_until, go, grid, load_bundled, plot_traces, solve
from .server import ROOT

pytestmark = pytest.mark.browser
LINKS = 1  # the Links editor is the second table on the Network page
CAPACITY = 4  # its capacity column (id, from, to, kind, capacity, ...)


def schedule_rows(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_dispatcher_solves_case_2_downloads_the_schedule_and_reruns_a_what_if(page, tmp_path):
    """Load paper case 2, solve, see two trains in the time-distance diagram, download
    the schedule CSV (the solver's rows), raise a link's capacity in the grid, re-solve."""
    load_bundled(page, "Paper case 2")
    go(page, "Plan")
    solve(page)

    traces = plot_traces(page, "time-distance")
    assert traces is not None, "no time-distance chart on the Plan page"
    trains = [t for t in traces if t["meta"] == "train"]
    assert sorted(t["name"] for t in trains) == ["Mtest01", "Mtest02"]
    assert all(t["n"] >= 2 for t in trains)

    with page.expect_download() as download:
        page.get_by_role("button", name="Schedule (CSV)").click()
    saved = tmp_path / "schedule.csv"
    download.value.save_as(saved)
    rows = schedule_rows(saved)
    expected = plan_scenario(load_scenario(ROOT / "data" / "paper_case2.json")).schedule
    assert list(rows[0]) == list(expected.columns)
    assert len(rows) == len(expected)
    got = {(r["train"], r["resource"], float(r["start_min"]), float(r["end_min"])) for r in rows}
    cols = ["train", "resource", "start_min", "end_min"]
    want = set(expected[cols].itertuples(index=False, name=None))
    assert got == want

    go(page, "Network")
    # row 2: B-G; the map's B-G label shows the new capacity
    edit_cell_until(page, grid(page, LINKS), 1, CAPACITY, "3", page.get_by_text("10 min · ×3"))
    go(page, "Plan")
    solve(page)
    expect(page.get_by_text("Changed since #1: Links B-G · capacity: 2 → 3")).to_be_visible()
    assert len([t for t in plot_traces(page, "time-distance") if t["meta"] == "train"]) == 2


def test_a_bad_cell_is_named_and_fixing_it_clears_the_message(page):
    """A run time of 0 in the grid: an error naming row and column, no traceback; a
    valid value makes it go away."""
    go(page, "Network")
    edit_cell(page, grid(page, LINKS), 1, 5, "0", was="10")  # B-G, run (min)
    message = page.get_by_text("Links row 2 (B-G), run (min): Input should be greater than 0")
    expect(message).to_be_visible()
    expect(page.locator('[data-testid="stException"]')).to_have_count(0)
    edit_cell(page, grid(page, LINKS), 1, 5, "12", was="0")
    expect(message).to_have_count(0)
    expect(page.get_by_text("12/10 min · ×2")).to_be_visible()  # the map: there and back
