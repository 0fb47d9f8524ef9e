"""Figures as files: PNG through kaleido and the system Chromium, standalone HTML."""

from __future__ import annotations

import os

from mineplan_core.plots import time_distance_figure
from mineplan_core.plots.export import ensure_browser, figure_html_bytes, figure_png_bytes
from tests.helpers import case3_siding

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_png_export_uses_the_system_chromium_offline():
    """figure_png_bytes returns a PNG rendered by kaleido with the system Chromium."""
    s, schedule = case3_siding()
    assert ensure_browser() is not None and os.path.isfile(os.environ["BROWSER_PATH"])
    png = figure_png_bytes(time_distance_figure(s, schedule), width=800, height=450, scale=1)
    assert png.startswith(PNG_SIGNATURE)
    assert int.from_bytes(png[16:20], "big") == 800  # IHDR width


def test_html_export_is_standalone():
    """The HTML page embeds plotly.js inline and the figure's traces."""
    s, schedule = case3_siding()
    html = figure_html_bytes(time_distance_figure(s, schedule)).decode("utf-8")
    assert html.lstrip().lower().startswith(("<!doctype html>", "<html"))
    assert "plotly" in html and "Mtest01" in html
    assert '<script src="http' not in html and len(html) > 1_000_000  # plotly.js inline
