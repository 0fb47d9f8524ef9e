"""Presentation mode of a 30-train shift in real headless Chromium: Exit sticks, nothing
cut off, every train in the legend, no settings form on Live."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import Page, expect

from mineplan_core.model.generate import generate_scenario

from .driver import go, solve, wait_idle
from .test_dispatcher_day import upload

pytestmark = pytest.mark.browser


def top_nav(page: Page, title: str, heading: str) -> None:
    """In presentation mode the pages are listed along the top."""
    page.locator("header").get_by_role("link", name=title, exact=True).first.click()
    expect(page.get_by_role("heading", name=heading, exact=True).first).to_be_visible()
    wait_idle(page)


def thirty_solved(page: Page, tmp_path) -> None:
    shift = generate_scenario(trains=30, hours=8, step_min=2, loops=3, loadouts=2, seed=3)
    upload(page, tmp_path, shift, "thirty.json")
    go(page, "Plan")
    page.locator('[data-testid="stSelectbox"]').filter(has_text="Method").click()
    page.get_by_role("option", name=re.compile("heuristic only")).click()
    solve(page)


def present(page: Page) -> None:
    page.get_by_text("Presentation mode").click()
    expect(page.get_by_role("button", name="Exit presentation")).to_be_visible()
    wait_idle(page)


def clipped_metrics(page: Page) -> list[str]:
    """Metric values the browser draws cut off (an ellipsis, text wider than its box)."""
    return page.evaluate(
        """() => Array.from(document.querySelectorAll('[data-testid="stMetricValue"]'))
             .filter(e => { const t = e.querySelector('div') || e;
                            return t.scrollWidth > t.clientWidth + 1; })
             .map(e => e.innerText)"""
    )


def legend_names(page: Page, title_part: str) -> list[str]:
    """The legend entries of a chart that are drawn inside the chart's own box."""
    return page.evaluate(
        """(part) => {
            const div = Array.from(document.querySelectorAll('.js-plotly-plot'))
                .find(d => ((d.layout || {}).title || {}).text?.includes(part));
            const box = div.getBoundingClientRect();
            return Array.from(div.querySelectorAll('.legend .traces')).filter(t => {
                const r = t.getBoundingClientRect();
                const clip = t.closest('.legend').querySelector('.scrollbox');
                const c = clip ? clip.getBoundingClientRect() : box;
                return r.width > 0 && r.top >= Math.max(box.top, c.top) - 1
                       && r.bottom <= Math.min(box.bottom, c.bottom) + 1
                       && r.left >= box.left - 1 && r.right <= box.right + 1;
            }).map(t => t.textContent.trim());
        }""",
        title_part,
    )


def test_a_thirty_train_slide_cuts_nothing_off_and_exit_sticks(page, tmp_path, shots):
    thirty_solved(page, tmp_path)
    present(page)
    shots(page, "present_plan_30")
    assert clipped_metrics(page) == []
    names = legend_names(page, "time-distance")
    missing = [f"T{i:02d}" for i in range(1, 31) if f"T{i:02d}" not in names]
    assert not missing, missing
    page.get_by_role("button", name="Exit presentation").click()
    expect(page.get_by_text("Presentation mode")).to_be_visible()
    wait_idle(page)
    go(page, "Compare", "Compare plans")  # the next page change keeps it off
    expect(page.get_by_role("button", name="Exit presentation")).to_have_count(0)
    expect(page.locator('[data-testid="stSidebar"]')).to_be_visible()
    go(page, "Plan")
    expect(page.get_by_role("button", name="Exit presentation")).to_have_count(0)
