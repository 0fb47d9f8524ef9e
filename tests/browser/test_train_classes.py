"""Train classes, priorities and holds edited in the dashboard (issue 21), in real
headless Chromium: a class added on Network, given to a train with a priority and a
hold at an intermediate stop on Trains, solved, and seen on Plan; bad cells named."""

from __future__ import annotations

import pytest
from playwright.sync_api import Locator, Page, expect

from .driver import (
    edit_cell,
    edit_cell_until,
    go,
    grid,
    sidebar_text,
    solve,
    type_here,
    wait_idle,
)

pytestmark = pytest.mark.browser
CLASSES = 2  # Network's editors: nodes, links, classes, class run times, possessions
STOPS, CLASS, PRIORITY = 3, 4, 5  # Trains' columns: id, departs from, departs at, ...
HOLD = "B (after 06:10, dwell 5) → G"  # the sample's shift starts at 06:00


def cell_text(page: Page, editor: Locator, row: int, col: int) -> str:
    """What cell (row, col) of a data editor holds: the grid is a canvas, so its cell
    editor is opened (as `driver.edit_cell` does), read and closed unchanged."""
    editor.scroll_into_view_if_needed()
    box = editor.bounding_box()
    assert box is not None, "data editor not laid out"
    page.mouse.click(box["x"] + 34 + 12, box["y"] + 35 + 35 / 2)  # its first cell
    page.wait_for_timeout(200)
    for key in ["ArrowRight"] * col + ["ArrowDown"] * row + ["Enter"]:
        page.keyboard.press(key)
    overlay = page.locator("[id^='gdg-overlay'] input, [id^='gdg-overlay'] textarea")
    expect(overlay.first).to_be_visible(timeout=10_000)
    value = overlay.first.input_value()
    page.keyboard.press("Escape")
    expect(overlay).to_have_count(0)
    wait_idle(page)
    return value


def no_traceback(page: Page) -> None:
    expect(page.locator('[data-testid="stException"]')).to_have_count(0)


def class_legend(page: Page) -> list[dict]:
    """legend group title and dash of each train line of the time-distance chart."""
    return page.evaluate(
        """() => {
            const div = Array.from(document.querySelectorAll('.js-plotly-plot')).find(
                d => ((d.layout || {}).title || {}).text?.includes('time-distance'));
            return div.data.filter(t => t.meta === 'train').map(t => ({
                name: t.name, group: (t.legendgrouptitle || {}).text || null,
                dash: (t.line || {}).dash || null}));
        }"""
    )


def _first_row(page, editor_index: int, text: str) -> None:
    """Type `text` into the first cell of an empty editor. That first edit adds the row,
    and the app's rerun on the new row can close the cell editor before the text is in
    (seen in a fresh-clone CI under load): then the row exists, and it is edited again."""
    for attempt in range(3):
        try:
            edit_cell(page, grid(page, editor_index), 0, 0, text)
            return
        except AssertionError:
            if attempt == 2:
                raise
            page.keyboard.press("Escape")
            page.wait_for_timeout(1000)  # the rerun that added the row


def test_a_class_a_priority_and_a_hold_are_edited_solved_and_shown_per_class(page):
    # Network: a class "loaded", 1.4x slower, in the empty Classes table
    go(page, "Network")
    _first_row(page, CLASSES, "loaded")
    type_here(page, "1.4", "ArrowUp", "ArrowRight")  # run factor
    assert cell_text(page, grid(page, CLASSES), 0, 1) == "1.4"
    assert "problem" not in sidebar_text(page)

    # Trains: the sample's one train gets the class, priority 2 and a hold at B
    go(page, "Trains")
    edit_cell(page, grid(page, 0), 0, STOPS, HOLD, was="G")
    type_here(page, "loaded", "ArrowUp", "ArrowRight")  # class (a drop-down)
    type_here(page, "2", "ArrowUp", "ArrowRight")  # priority
    assert cell_text(page, grid(page, 0), 0, STOPS) == HOLD
    assert cell_text(page, grid(page, 0), 0, PRIORITY) == "2"
    assert "problem" not in sidebar_text(page)
    no_traceback(page)

    # a negative dwell names its train, stop and field; the class and priority stay
    bad = HOLD.replace("dwell 5", "dwell -5")
    message = page.get_by_text(
        "Trains row 1 (Mtest01), stops (stop 1, dwell): Input should be greater than or equal to 0"
    )
    edit_cell_until(page, grid(page, 0), 0, STOPS, bad, message)
    assert cell_text(page, grid(page, 0), 0, PRIORITY) == "2"
    edit_cell(page, grid(page, 0), 0, STOPS, HOLD, was=bad)
    expect(message).to_have_count(0)

    # renaming the class leaves the train with a class that does not exist: named
    go(page, "Network")
    unknown = page.get_by_text("Trains row 1 (Mtest01), class: unknown train class 'loaded'")
    edit_cell_until(page, grid(page, CLASSES), 0, 0, "heavy", unknown)
    assert cell_text(page, grid(page, CLASSES), 0, 1) == "1.4"  # its other cell stays
    edit_cell(page, grid(page, CLASSES), 0, 0, "loaded", was="heavy")
    expect(unknown).to_have_count(0)
    assert "problem" not in sidebar_text(page)

    # Plan: the class in the diagram's legend and in the KPIs per class
    go(page, "Plan")
    solve(page)
    no_traceback(page)
    [line] = class_legend(page)
    assert line == {"name": "Mtest01", "group": "Class loaded", "dash": "dash"}
    expect(page.get_by_role("heading", name="By train class")).to_be_visible()
    table = page.locator('[data-testid="stTable"]').filter(has_text="Late departure (min)")
    expect(table.get_by_role("cell", name="loaded", exact=True)).to_be_visible()
