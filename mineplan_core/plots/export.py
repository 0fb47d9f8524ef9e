"""Figures as files: PNG through kaleido and the system Chromium, standalone HTML.

PNG export uses kaleido 1.x, which drives a Chromium-family browser through
choreographer. We never download a browser: when `BROWSER_PATH` is unset we
point it at the system's Chromium (Debian: /usr/bin/chromium), and MathJax is
switched off so the page loads nothing from the network.
"""

from __future__ import annotations

import os
import shutil

import plotly.graph_objects as go

SYSTEM_BROWSERS = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")


def ensure_browser() -> str | None:
    """Point kaleido at a system Chromium (via BROWSER_PATH) unless one is set already."""
    if os.environ.get("BROWSER_PATH"):
        return os.environ["BROWSER_PATH"]
    for path in (*SYSTEM_BROWSERS, shutil.which("chromium"), shutil.which("google-chrome")):
        if path and os.path.isfile(path) and os.access(path, os.X_OK):
            os.environ["BROWSER_PATH"] = path
            return path
    return None


def figure_png_bytes(fig: go.Figure, width: int = 1600, height: int = 900, scale: int = 2) -> bytes:
    """Render a figure to PNG with kaleido and the system Chromium, fully offline."""
    import kaleido  # imported here: only PNG export needs it

    ensure_browser()
    opts = dict(format="png", width=width, height=height, scale=scale)
    return kaleido.calc_fig_sync(fig, opts=opts, kopts=dict(mathjax=False))


def figure_html_bytes(fig: go.Figure) -> bytes:
    """A standalone HTML page of the figure, plotly.js included inline (works offline)."""
    return fig.to_html(include_plotlyjs=True, full_html=True).encode("utf-8")
