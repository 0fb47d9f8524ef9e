"""Hostile names in real Chromium: a scenario and plans named with Markdown images and
links, backticks, LaTeX and HTML are shown as their text on every page; the browser
makes no request to the host they name and no link to it exists."""

from __future__ import annotations

import json
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import Page, expect

from tests.ui.hostile import HOST, PLAN_NAMES, SCENARIO_NAME, TRAINS, hostile_case

from .driver import LONG_MS, go, solve, wait_idle

pytestmark = pytest.mark.browser


def reads(page: Page, text: str) -> None:
    """Wait until the page shows `text` as written (the invisible word joiners that keep
    a URL from being autolinked aside)."""
    page.wait_for_function(
        "t => document.body.innerText.replaceAll('\\u2060', '').includes(t)", arg=text
    )


#: the links Plotly drew inside its charts' SVG, from a name's `<a href>` (Plotly sets
#: `xlink:href`, which a CSS `a[href]` selector does not see); our figures draw none
PLOTLY_LINKS = """() => Array.from(document.querySelectorAll('.js-plotly-plot svg a'))
    .map(a => a.getAttributeNS('http://www.w3.org/1999/xlink', 'href')
              || a.getAttribute('href') || '(no href)')"""


def legend_reads(page: Page, text: str) -> None:
    """Wait until a chart's legend shows `text` as written (its HTML as text)."""
    page.wait_for_function(
        """t => Array.from(document.querySelectorAll('.js-plotly-plot .legendtext'))
                   .some(e => e.textContent === t)""",
        arg=text,
    )


def no_live_markup(page: Page, where: str, shots) -> None:
    """No link or image to the hostile host (in the page or in a chart's SVG), no LaTeX
    rendered; a screenshot to look at."""
    wait_idle(page)
    expect(page.locator(f'a[href*="{HOST}"]')).to_have_count(0)
    assert page.evaluate(PLOTLY_LINKS) == [], where
    expect(page.locator(f'img[src*="{HOST}"]')).to_have_count(0)
    expect(page.locator(".katex")).to_have_count(0)
    expect(page.locator('img[src="x"]')).to_have_count(0)
    page.screenshot(path=str(shots / f"{where}.png"), full_page=True)


def test_a_hostile_scenario_fetches_nothing_and_links_nowhere(page, app_url, tmp_path):
    """Upload it, open every page, solve two plans with hostile names and compare them:
    the names read as typed, and not one request goes to the host they name."""
    requests: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.get_by_role("tab", name="Upload a scenario file").click()
    upload = tmp_path / "hostile.json"
    upload.write_text(json.dumps(hostile_case()))
    page.locator('[data-testid="stFileUploader"] input[type="file"]').set_input_files(upload)
    expect(page.get_by_text("Loaded hostile.json.")).to_be_visible(timeout=LONG_MS)
    reads(page, SCENARIO_NAME)
    reads(page, TRAINS["Mtest01"])
    no_live_markup(page, "scenario", tmp_path)
    for title in ("Network", "Trains"):
        go(page, title)
        no_live_markup(page, title.lower(), tmp_path)
    go(page, "Plan")
    for name in PLAN_NAMES:
        page.get_by_label("Plan name (optional)").fill(name)
        solve(page)
        reads(page, name)
    legend_reads(page, TRAINS["Mtest01"])  # the train with an `<a href>` in its id
    no_live_markup(page, "plan", tmp_path)
    go(page, "Compare", "Compare plans")
    reads(page, PLAN_NAMES[0])
    no_live_markup(page, "compare", tmp_path)
    go(page, "Experiments")
    no_live_markup(page, "experiments", tmp_path)
    hostile = [u for u in requests if urlsplit(u).netloc == HOST]
    assert hostile == []
    origin = app_url.rstrip("/")
    assert [u for u in requests if not u.startswith((origin, "data:", "blob:"))] == []
