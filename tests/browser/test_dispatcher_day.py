"""A dispatcher's shift in real headless Chromium: edits that must not be lost, solving
that does what the screen says, the Live page through a whole shift, 30-train charts."""

from __future__ import annotations

import json
import re

import pytest
from playwright.sync_api import Page, expect

from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.scenario import load_scenario
from tests.helpers import DATA

from .driver import (
    LONG_MS,
    edit_cell,
    go,
    grid,
    load_bundled,
    sidebar_text,
    solve,
    type_here,
    wait_idle,
)

pytestmark = pytest.mark.browser
SHIFT_MS = 600_000  # a whole replayed shift on a busy 2-core machine


def no_traceback(page: Page) -> None:
    expect(page.locator('[data-testid="stException"]')).to_have_count(0)
    expect(page.get_by_text("This app has encountered an error")).to_have_count(0)


def upload(page: Page, tmp_path, scenario, name: str) -> None:
    """Scenario page: upload `scenario` as a JSON file."""
    path = tmp_path / name
    path.write_text(scenario.to_json())
    page.get_by_role("tab", name="Upload a scenario file").click()
    page.locator('[data-testid="stFileUploaderDropzoneInput"]').set_input_files(path)
    expect(page.get_by_text(f"Loaded {name}.")).to_be_visible()
    wait_idle(page)


def fill_numbers(page: Page, values: dict[str, float]) -> None:
    """Type each value into the number box of that label (Tab commits it)."""
    for label, value in values.items():
        field = page.get_by_label(label, exact=True)
        field.fill(str(value))
        field.press("Tab")


def start_live(page: Page, trains: int, hours: int, budget: int) -> None:
    """Live page: a generated shift of `trains` over `hours` with a solve budget."""
    go(page, "Live")
    fill_numbers(page, {"Trains": trains, "Hours": hours, "Budget (s)": budget})
    page.get_by_role("button", name="Start the shift").click()
    expect(page.get_by_role("button", name="Next cycle")).to_be_enabled()
    wait_idle(page)


def metric(page: Page, label: str) -> str:
    box = page.locator('[data-testid="stMetric"]').filter(has_text=label).first
    return box.locator('[data-testid="stMetricValue"]').inner_text()


def test_live_runs_to_the_end_of_a_shift_without_crashing(page):
    """Live → generated shift, 2 h, budget 3 s → Start → Run to the end: the shift ends
    with its verdict, chart and tables on screen, no error; it stays so on return."""
    start_live(page, 8, 2, 3)
    page.get_by_role("button", name="Run to the end").click()
    expect(page.get_by_text("Shift over:")).to_be_visible(timeout=SHIFT_MS)
    wait_idle(page, SHIFT_MS)
    no_traceback(page)
    expect(page.get_by_role("tab", name="Why it waits")).to_be_visible()
    assert page.evaluate("document.querySelectorAll('.js-plotly-plot').length") >= 2
    go(page, "Plan")
    go(page, "Live")
    no_traceback(page)
    expect(page.get_by_text("Shift over:")).to_be_visible()
    expect(page.get_by_role("tab", name="Cycles")).to_be_visible()


def test_a_new_train_row_survives_its_second_and_third_edit(page):
    """Case 4 → Trains: type an id in the empty bottom row (a 'departs from' problem
    appears), then a stop, then the departure place: the row stays through every edit
    and the sidebar counts four trains with no problems."""
    load_bundled(page, "Paper case 4")
    go(page, "Trains")
    edit_cell(page, grid(page, 0), 3, 0, "T9")  # the empty row under the three trains
    expect(page.get_by_text("Trains row 4 (T9), departs from: Field required")).to_be_visible()
    type_here(page, "G", "ArrowUp", "ArrowRight", "ArrowRight", "ArrowRight")  # stops
    expect(page.get_by_text("Trains row 4 (T9), departs from: Field required")).to_be_visible()
    expect(page.get_by_text("Trains row 4 (T9), stops: Field required")).to_have_count(0)
    type_here(page, "A", "ArrowUp", "ArrowLeft", "ArrowLeft")  # departs from (a drop-down)
    expect(page.get_by_text("Trains row 4 (T9)")).to_have_count(0)
    side = sidebar_text(page)
    assert "4 trains" in side and "problem" not in side, side
    no_traceback(page)


def test_text_in_a_number_cell_is_named_and_the_old_value_kept(page):
    """Network → Links: 'abc' as B-G's capacity (2) is named by row and column, the map
    keeps '×2', and Plan does not solve until it is fixed (it says why)."""
    load_bundled(page, "Paper case 4")
    go(page, "Network")
    edit_cell(page, grid(page, 1), 1, 4, "abc", was="2")  # B-G, capacity
    expect(page.get_by_text(re.compile(r"Links row 2 \(B-G\), capacity: .+"))).to_be_visible()
    expect(page.get_by_text("10 min · ×2")).to_be_visible()  # the map: last valid version
    assert "1 problem in your edits" in sidebar_text(page)
    go(page, "Plan")
    expect(page.get_by_text("Plan solves only a scenario without problems")).to_be_visible()
    expect(page.get_by_text(re.compile(r"Links row 2 \(B-G\), capacity"))).to_be_visible()
    page.get_by_role("button", name="Solve", exact=True).click()
    wait_idle(page)
    expect(page.get_by_text("Not solved: the scenario has problems.")).to_be_visible()
    expect(page.get_by_text("No plan yet")).to_be_visible()
    go(page, "Network")
    edit_cell(page, grid(page, 1), 1, 4, "3", was="abc")
    expect(page.get_by_text("10 min · ×3")).to_be_visible()
    assert "problem" not in sidebar_text(page)


def test_enter_in_a_setting_does_not_solve_and_a_solve_outlives_leaving_the_page(page, tmp_path):
    """Enter in a Plan setting only confirms it (no solve, no plan); Solve, then leaving
    for Network mid-solve: the sidebar says it goes on, then that it is solved, and
    Plan shows the plan."""
    shift = generate_scenario(trains=10, hours=4, step_min=1, loops=2, loadouts=2, seed=1)
    upload(page, tmp_path, shift, "ten.json")
    go(page, "Plan")
    limit = page.get_by_role("spinbutton", name="Time limit (s)")
    limit.fill("8")
    limit.press("Enter")
    page.get_by_role("spinbutton", name="Gap (%)").press("Enter")
    wait_idle(page)
    expect(page.get_by_text("No plan yet")).to_be_visible()
    expect(page.locator('[data-testid="stExpander"]').filter(has_text="Solv")).to_have_count(0)
    page.get_by_role("button", name="Solve", exact=True).click()
    expect(
        page.get_by_text(re.compile(r"Solving|Building|Heuristic|Improving")).first
    ).to_be_visible()
    page.locator('[data-testid="stSidebarNav"]').get_by_role("link", name="Network").click()
    expect(page.get_by_role("heading", name="Network", exact=True)).to_be_visible()
    expect(page.get_by_text(re.compile(r"Solving since \d\d:\d\d:\d\d"))).to_be_visible()
    expect(page.get_by_text(re.compile(r"Solved: #1 "))).to_be_visible(timeout=120_000)
    wait_idle(page)
    go(page, "Plan")
    expect(page.get_by_role("heading", name=re.compile(r"^#1 "))).to_be_visible()
    no_traceback(page)


def test_live_page_follows_each_cycle_and_stops_on_stop(page):
    """Before the first cycle the chart's time axis is the shift's clock; "Run 6 cycles"
    shows the clock move cycle by cycle (not one jump at the end); a run to the end
    stops when Stop is pressed, saying where."""
    start_live(page, 6, 3, 1)
    x_range = page.evaluate(
        """() => document.querySelector('.js-plotly-plot').layout.xaxis.range"""
    )
    assert all(re.match(r"\d{4}-\d\d-\d\d[T ]\d\d:\d\d", str(v)) for v in x_range), x_range
    assert x_range[0].endswith("06:00:00") and x_range[1] > x_range[0]
    seen: list[str] = []
    page.get_by_role("button", name="Run 6 cycles").click()
    for _ in range(600):
        value = metric(page, "Cycles")
        if not seen or seen[-1] != value:
            seen.append(value)
        if value == "6":
            break
        page.wait_for_timeout(100)
    assert seen[-1] == "6" and len([v for v in seen if v not in ("0", "6")]) >= 2, seen
    wait_idle(page)
    page.get_by_role("button", name="Run to the end").click()
    expect(page.get_by_text(re.compile(r"Re-planning cycle (8|9|10) "))).to_be_visible()
    before = int(metric(page, "Cycles"))
    page.get_by_test_id("stMainBlockContainer").get_by_role("button", name="Stop").click()
    # the count shown once the click is sent: Playwright's click first waits for the
    # button to be stable while the page redraws every cycle, and cycles go on meanwhile
    at_click = int(metric(page, "Cycles"))
    stopped = page.get_by_text(re.compile(r"Stopped at \d\d:\d\d after \d+ cycles"))
    expect(stopped).to_be_visible(timeout=LONG_MS)
    wait_idle(page)
    cycles = int(metric(page, "Cycles"))
    assert f"after {cycles} cycles" in stopped.inner_text()
    assert before <= at_click <= cycles <= at_click + 1  # at most the cycle in progress
    assert cycles < 36  # 3 h of 5-min cycles: stopped well before the end
    expect(page.get_by_text("Shift over:")).to_have_count(0)
    page.wait_for_timeout(3000)  # nothing runs on after the stop
    assert int(metric(page, "Cycles")) == cycles
    no_traceback(page)


def boxes(page: Page, title_part: str) -> dict:
    """Screen boxes of the title, the legend and the plot area of a chart."""
    return page.evaluate(
        """(part) => {
            const div = Array.from(document.querySelectorAll('.js-plotly-plot'))
                .find(d => ((d.layout || {}).title || {}).text?.includes(part));
            const box = (sel) => { const e = div.querySelector(sel);
                if (!e) return null; const r = e.getBoundingClientRect();
                return {x0: r.left, x1: r.right, y0: r.top, y1: r.bottom}; };
            return {title: box('.g-gtitle'), legend: box('.legend'), plot: box('.nsewdrag')};
        }""",
        title_part,
    )


def apart(a: dict, b: dict) -> bool:
    return a["x1"] <= b["x0"] or b["x1"] <= a["x0"] or a["y1"] <= b["y0"] or b["y1"] <= a["y0"]


def test_thirty_train_charts_keep_the_legend_off_the_title_and_the_plot(page, tmp_path):
    """A 30-train shift, solved: in the time-distance and occupation charts the legend
    overlaps neither the title nor the plot, in the working view and on a slide; the
    chart lists 30 trains in 30 colours."""
    shift = generate_scenario(trains=30, hours=8, step_min=2, loops=3, loadouts=2, seed=3)
    upload(page, tmp_path, shift, "thirty.json")
    go(page, "Plan")
    page.locator('[data-testid="stSelectbox"]').filter(has_text="Method").click()
    page.get_by_role("option", name=re.compile("heuristic only")).click()
    solve(page)
    for presentation in (False, True):
        if presentation:
            page.get_by_text("Presentation mode").click()
            expect(page.get_by_role("button", name="Exit presentation")).to_be_visible()
            wait_idle(page)
        for chart in ("time-distance", "resource occupation"):
            b = boxes(page, chart)
            assert b["title"] and b["legend"] and b["plot"], (chart, b)
            assert apart(b["legend"], b["title"]), (chart, presentation, b)
            assert apart(b["legend"], b["plot"]), (chart, presentation, b)
    colours = page.evaluate(
        """() => { const div = Array.from(document.querySelectorAll('.js-plotly-plot'))
              .find(d => d.layout.title.text.includes('time-distance'));
            return div.data.filter(t => t.meta === 'train').map(t => t.line.color); }"""
    )
    assert len(colours) == 30 and len(set(colours)) == 30, json.dumps(colours)
    no_traceback(page)


def test_live_dispatches_every_train_where_trains_also_start_at_the_load_out(page, tmp_path):
    """Issue 18: the Live page on the issue's 10-train line (4 h, 2-min steps; trains
    from the depot every 13 min and trains that start at the load-out), undisturbed:
    every train departs, and the headline and the 'Never departed' KPI say how the
    trains ended (the issue saw 8 of the 10 never leave on its version of this line)."""
    scenario = load_scenario(DATA / "line_4_loops_loadout_starts.json")
    upload(page, tmp_path, scenario, "loadout_starts.json")
    go(page, "Live")
    page.get_by_text("Current scenario", exact=True).click()
    fill_numbers(page, {"Cycle (min)": 10, "Budget (s)": 2})
    page.get_by_role("button", name="Start the shift").click()
    expect(page.get_by_role("button", name="Run to the end")).to_be_enabled()
    wait_idle(page)
    page.get_by_role("button", name="Run to the end").click()
    expect(page.get_by_text("Shift over:")).to_be_visible(timeout=SHIFT_MS)
    wait_idle(page, SHIFT_MS)
    no_traceback(page)
    expect(
        page.get_by_text(re.compile(r"of 10 trains home, \d+ on their way, 0 never"))
    ).to_be_visible()
    assert metric(page, "Never departed") == "0"
