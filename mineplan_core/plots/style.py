"""Shared look of every MinePlan figure: train colours, template, fonts, clock axis."""

from __future__ import annotations

from collections.abc import Iterable
from datetime import datetime, timedelta

import plotly.graph_objects as go

#: the paper's Mtest01..03 colours, then a colour-blind-friendly qualitative palette
PAPER_COLORS = ["#2ca02c", "#1f77b4", "#ff7f0e"]
QUALITATIVE = [
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
    "#d62728",
    "#393b79",
    "#637939",
    "#8c6d31",
    "#843c39",
    "#7b4173",
]
TEMPLATE = "plotly_white"
GRID_GREY = "#d0d4da"
ARC_GREY = "#c3c8cf"
POSSESSION_COLOR = "#b22222"
VIOLATION_COLOR = "#e00000"
INK = "#2b2f36"
FONT = "Inter, Segoe UI, Helvetica, Arial, sans-serif"


def train_colors(train_ids: Iterable[str]) -> dict[str, str]:
    """A colour per train in order: green, blue, orange (the paper's), then a palette."""
    palette = PAPER_COLORS + QUALITATIVE
    out: dict[str, str] = {}
    for tid in train_ids:
        if tid not in out:
            out[tid] = palette[len(out) % len(palette)]
    return out


def scale(presentation: bool) -> float:
    """Size multiplier for fonts, lines and markers (presentation mode is bigger)."""
    return 1.45 if presentation else 1.0


def apply_layout(fig: go.Figure, title: str, presentation: bool = False) -> go.Figure:
    """White template, readable fonts, a title and a horizontal legend above the plot."""
    k = scale(presentation)
    fig.update_layout(
        template=TEMPLATE,
        title=dict(text=title, x=0.01, xanchor="left", font=dict(size=round(20 * k))),
        font=dict(family=FONT, size=round(13 * k), color=INK),
        legend=dict(
            orientation="h",
            yanchor="bottom",
            y=1.01,
            xanchor="right",
            x=1.0,
            font=dict(size=round(13 * k)),
        ),
        margin=dict(l=70, r=30, t=round(90 * k), b=60),
        hoverlabel=dict(font=dict(family=FONT)),
        plot_bgcolor="white",
    )
    fig.update_xaxes(showline=True, linecolor="#888", mirror=True, gridcolor="#eceef1")
    fig.update_yaxes(showline=True, linecolor="#888", mirror=True, gridcolor="#eceef1")
    return fig


def to_x(minutes: float | None, shift_start: datetime | None):
    """A schedule minute as an x value: the minute itself, or clock time from shift_start."""
    if minutes is None:
        return None
    return minutes if shift_start is None else shift_start + timedelta(minutes=float(minutes))
