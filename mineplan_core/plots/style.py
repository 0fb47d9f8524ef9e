"""Shared look of every MinePlan figure: train colours, template, fonts, clock axis."""

from __future__ import annotations

import math
from collections.abc import Iterable
from datetime import datetime, timedelta

import colorcet as cc
import plotly.graph_objects as go

#: the paper's Mtest01..03 colours come first
PAPER_COLORS = ["#2ca02c", "#1f77b4", "#ff7f0e"]
TEMPLATE = "plotly_white"
GRID_GREY = "#d0d4da"
ARC_GREY = "#c3c8cf"
POSSESSION_COLOR = "#b22222"
VIOLATION_COLOR = "#e00000"
INK = "#2b2f36"
FONT = "Inter, Segoe UI, Helvetica, Arial, sans-serif"


NOW_COLOR = "#d62728"
#: colours the figures use for other things than trains
RESERVED = (POSSESSION_COLOR, VIOLATION_COLOR, NOW_COLOR, "#ffffff")


def _rgb(color: str) -> tuple[int, int, int]:
    return tuple(int(color[i : i + 2], 16) for i in (1, 3, 5))  # type: ignore[return-value]


def _luminance(color: str) -> float:
    r, g, b = (c / 255 for c in _rgb(color))
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def color_distance(a: str, b: str) -> float:
    """A rough perceptual distance of two '#rrggbb' colours ("redmean" RGB distance)."""
    (r1, g1, b1), (r2, g2, b2) = _rgb(a), _rgb(b)
    rm = (r1 + r2) / 2
    return ((2 + rm / 256) * (r1 - r2) ** 2 + 4 * (g1 - g2) ** 2
            + (2 + (255 - rm) / 256) * (b1 - b2) ** 2) ** 0.5  # fmt: skip


def _palette(size: int = 64) -> list[str]:
    """The paper's colours, then colorcet's Glasbey palette (made for many categories:
    each colour as far from the earlier ones as possible), less colours too pale on
    white or too close to the reds of possessions, violations and the clock."""
    out = list(PAPER_COLORS)
    for color in cc.palette["glasbey_category10"]:
        if len(out) == size:
            break
        if _luminance(color) > 0.62:
            continue
        if min(color_distance(color, c) for c in (*out, *RESERVED)) < 90:
            continue
        out.append(color)
    return out


#: categorical colours for trains (and sweep curves), distinct well past 30 trains
QUALITATIVE = _palette()


def train_colors(train_ids: Iterable[str]) -> dict[str, str]:
    """A colour per train in order: green, blue, orange (the paper's), then Glasbey's."""
    out: dict[str, str] = {}
    for tid in train_ids:
        if tid not in out:
            out[tid] = QUALITATIVE[len(out) % len(QUALITATIVE)]
    return out


def scale(presentation: bool) -> float:
    """Size multiplier for fonts, lines and markers (presentation mode is bigger)."""
    return 1.45 if presentation else 1.0


def apply_layout(fig: go.Figure, title: str, presentation: bool = False) -> go.Figure:
    """White template, readable fonts, the title above the plot and the legend in a
    column right of it: however many trains the legend lists, it never reaches the
    title (a legend row above the plot grows up into it from about ten trains)."""
    k = scale(presentation)
    fig.update_layout(
        template=TEMPLATE,
        title=dict(
            text=title,
            x=0.01,
            xanchor="left",
            y=0.98,
            yanchor="top",
            yref="container",
            font=dict(size=round(20 * k)),
        ),  # fmt: skip
        font=dict(family=FONT, size=round(13 * k), color=INK),
        legend=dict(
            orientation="v",
            yanchor="top",
            y=1.0,
            xanchor="left",
            x=1.01,
            font=dict(size=round(12 * k)),
            tracegroupgap=2,
        ),
        margin=dict(l=70, r=30, t=round(70 * k), b=60),
        hoverlabel=dict(font=dict(family=FONT)),
        plot_bgcolor="white",
    )
    fig.update_xaxes(showline=True, linecolor="#888", mirror=True, gridcolor="#eceef1")
    fig.update_yaxes(showline=True, linecolor="#888", mirror=True, gridcolor="#eceef1")
    return fig


#: a vertical legend entry's height per pixel of its font (measured in Chromium: 30
#: trains in 17-px type take about 900 px)
LEGEND_ENTRY_PER_FONT_PX = 1.7


def legend_height(fig: go.Figure) -> int:
    """The figure height (px) its vertical legend needs to show every entry without a
    scroll bar (30 trains on a slide hid T21-T30 below the fold)."""
    n = sum(1 for t in fig.data if t.showlegend is not False)
    if n == 0 or fig.layout.showlegend is False:
        return 0
    size = fig.layout.legend.font.size or fig.layout.font.size or 12
    gap = fig.layout.legend.tracegroupgap or 0
    margin = fig.layout.margin
    return math.ceil(
        n * (LEGEND_ENTRY_PER_FONT_PX * size + gap) + (margin.t or 80) + (margin.b or 80) + 20
    )


def time_end(scenario, schedule, whole_shift: bool = False) -> float:
    """Where a plan chart's time axis ends, in minutes: just after the plan's last
    activity (a 30-train plan home by 12:55 is not drawn to the end of its 12-h shift),
    or, `whole_shift`, at the end of the horizon (or the plan, if it runs past it)."""
    ends = [float(x) for x in schedule["end_min"].tolist()] if len(schedule) else []
    last = max(ends, default=float(scenario.horizon_min))
    if whole_shift:
        return max(float(scenario.horizon_min), last)
    # a little room after the last arrival (two time steps, at least 2 % of the span)
    return last + max(2 * scenario.time_step_min, 0.02 * last)


def to_x(minutes: float | None, shift_start: datetime | None):
    """A schedule minute as an x value: the minute itself, or clock time from shift_start."""
    if minutes is None:
        return None
    return minutes if shift_start is None else shift_start + timedelta(minutes=float(minutes))
