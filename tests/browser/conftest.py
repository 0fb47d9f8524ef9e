"""Fixtures of the browser tests: one dashboard server and one Chromium per session."""

from __future__ import annotations

import os

import pytest

from .driver import LONG_MS, open_app
from .server import CHROMIUM, launch_chromium, streamlit_server


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "browser: drives the dashboard in real headless Chromium (Playwright)"
    )


@pytest.fixture(scope="session")
def app_url(tmp_path_factory):
    """The dashboard (`streamlit run app.py`) on a free 127.0.0.1 port, healthy."""
    with streamlit_server(tmp_path_factory.mktemp("streamlit") / "streamlit.log") as url:
        yield url


@pytest.fixture(scope="session")
def browser():
    """Debian's headless Chromium (never a downloaded one)."""
    if not os.access(CHROMIUM, os.X_OK):
        pytest.skip(f"{CHROMIUM} is not installed (make system-deps installs it)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        chromium = launch_chromium(pw)
        yield chromium
        chromium.close()


@pytest.fixture
def page(browser, app_url):
    """A fresh browser session (a new Streamlit session) on the app's home page."""
    context = browser.new_context(viewport={"width": 1500, "height": 1000}, accept_downloads=True)
    page = context.new_page()
    page.set_default_timeout(LONG_MS)
    open_app(page, app_url)
    yield page
    context.close()


@pytest.fixture
def shots(tmp_path):
    """`shots(page, name)`: a full-page PNG to look at, in `MINEPLAN_SHOTS` (a folder) if
    set, else in the test's temporary folder."""
    from pathlib import Path

    from .driver import full_page

    where = Path(os.environ.get("MINEPLAN_SHOTS") or tmp_path)
    where.mkdir(parents=True, exist_ok=True)

    def take(page, name: str) -> Path:
        path = where / f"{name}.png"
        full_page(page, path)
        return path

    return take
