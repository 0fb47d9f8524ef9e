"""A dispatcher's work survives a reload and a server restart, in real headless Chromium."""

from __future__ import annotations

import pytest
from playwright.sync_api import expect

from .driver import LONG_MS, edit_cell_until, go, grid, load_bundled, sidebar_text, solve, wait_idle
from .server import free_port, streamlit_server

pytestmark = pytest.mark.browser
LINKS, CAPACITY = 1, 4  # the Links editor on the Network page and its capacity column


def open_on(page, url: str) -> None:
    page.goto(url)
    expect(page.get_by_role("heading", name="Plan the next shift")).to_be_visible(timeout=LONG_MS)
    wait_idle(page)


def plan_is_there(page) -> None:
    """The Plan page shows the solved what-if, and the edit is in the scenario."""
    go(page, "Plan")
    expect(page.get_by_text("No plan yet")).to_have_count(0)
    expect(page.get_by_role("heading", name="#1 Paper test case 2")).to_be_visible()
    go(page, "Network")
    expect(page.get_by_text("10 min · ×3")).to_be_visible()  # the map: B-G capacity 3


def test_edit_solve_reload_and_restart_the_server_keep_everything(browser, tmp_path, shots):
    """Case 2, B-G capacity 2 -> 3, solve; a reload and then a restarted server (same
    store) open on the edited scenario with its plan, the sidebar saying it restored it."""
    port = free_port()
    env = {"MINEPLAN_KEEP_WORK": "1"}
    context = browser.new_context(viewport={"width": 1500, "height": 1000})
    page = context.new_page()
    page.set_default_timeout(LONG_MS)
    try:
        with streamlit_server(tmp_path / "first.log", port=port, env=env) as url:
            open_on(page, url)
            load_bundled(page, "Paper case 2")
            go(page, "Network")
            edit_cell_until(
                page, grid(page, LINKS), 1, CAPACITY, "3", page.get_by_text("10 min · ×3")
            )
            go(page, "Plan")
            solve(page)
            expect(page.locator('[data-testid="stSidebar"]')).to_contain_text("Your work is kept")

            page.reload()  # a new Streamlit session
            wait_idle(page)
            assert "Restored your work from" in sidebar_text(page)
            assert "1 plan" in sidebar_text(page)
            plan_is_there(page)
            shots(page, "kept_work_reloaded")
        # the same store file (beside the logs), a new server process
        with streamlit_server(tmp_path / "second.log", port=port, env=env) as url:
            open_on(page, url)
            assert "Restored your work from" in sidebar_text(page)
            plan_is_there(page)
            shots(page, "kept_work_restarted")
    finally:
        context.close()
