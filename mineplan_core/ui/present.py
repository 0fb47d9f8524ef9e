"""The dashboard's look: page CSS, presentation-mode CSS and figure sizes."""

from __future__ import annotations

import plotly.graph_objects as go

from ..plots.style import legend_height

#: always on: tighter top padding, tabular numbers in metrics, clear section rules
BASE_CSS = """
<style>
.block-container { padding-top: 2.2rem; padding-bottom: 3rem; max-width: 1500px; }
[data-testid="stMetricValue"] { font-variant-numeric: tabular-nums; font-size: 1.5rem; }
[data-testid="stMetric"] { background: #f5f7fa; border-radius: 0.5rem; padding: 0.6rem 0.8rem; }
h2, h3 { letter-spacing: -0.01em; }
</style>
"""

#: presentation mode: bigger type, the whole width (no sidebar; the pages are listed
#: along the top), no editing chrome
PRESENTATION_CSS = """
<style>
html { font-size: 19px; }
.block-container { max-width: 1900px; padding-top: 4.2rem; padding-left: 2.5rem;
                   padding-right: 2.5rem; }
[data-testid="stSidebar"], [data-testid="stSidebarCollapsedControl"],
[data-testid="stExpandSidebarButton"] { display: none; }
[data-testid="stMetricValue"] { font-size: 2.4rem; }
[data-testid="stMetricLabel"] p { font-size: 1.05rem; }
[data-testid="stTable"] td, [data-testid="stTable"] th { font-size: 1.05rem; }
</style>
"""

FIGURE_HEIGHT = {"normal": 560, "presentation": 760}
MAP_HEIGHT = {"normal": 470, "presentation": 600}


def css(presentation: bool) -> str:
    """The CSS to inject on every page."""
    return BASE_CSS + (PRESENTATION_CSS if presentation else "")


def figure_height(presentation: bool, kind: str = "plan") -> int:
    """Height in pixels of a plan figure (or the network map) on the page."""
    table = MAP_HEIGHT if kind == "map" else FIGURE_HEIGHT
    return table["presentation" if presentation else "normal"]


def sized(fig: go.Figure, height: int, presentation: bool = False) -> go.Figure:
    """A copy of `fig` at `height` px, or taller if its legend needs it to show every
    entry; presentation mode also scales fonts and markers of figures that have no
    presentation switch of their own (map, Gantt)."""
    out = go.Figure(fig)
    if presentation:
        k = 1.35
        base = out.layout.font.size or 13
        out.update_layout(font=dict(size=round(base * k)))
        if out.layout.title and out.layout.title.font and out.layout.title.font.size:
            out.update_layout(title_font_size=round(out.layout.title.font.size * k))
        if out.layout.legend and out.layout.legend.font and out.layout.legend.font.size:
            out.update_layout(legend_font_size=round(out.layout.legend.font.size * k))
        for trace in out.data:
            font = getattr(trace, "textfont", None)
            if font is not None and font.size:
                trace.textfont.size = round(font.size * k)
    out.update_layout(height=max(height, legend_height(out)))
    return out


def same_axes(*figs: go.Figure) -> list[go.Figure]:
    """Copies of the figures sharing one time range and, panel by panel, one y range
    (the union of theirs), so plans can be compared side by side."""
    out = [go.Figure(f) for f in figs]

    def axes(f: go.Figure, letter: str) -> list[str]:
        return [k for k in f.layout.to_plotly_json() if k.startswith(f"{letter}axis")]

    keys = {k for f in out for k in axes(f, "y")}
    groups = [[k for f in out for k in axes(f, "x")], *[[k] for k in sorted(keys)]]
    for names in groups:
        ranges = [
            f.layout[k].range for f in out for k in set(names) if k in axes(f, k[0])
            if f.layout[k].range is not None
        ]  # fmt: skip
        if not ranges:
            continue
        lo = min(r[0] for r in ranges)
        hi = max(r[1] for r in ranges)
        for f in out:
            for k in set(names):
                if k in axes(f, k[0]):
                    f.layout[k].range = [lo, hi]
    return out
