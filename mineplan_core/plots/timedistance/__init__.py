"""The time-distance (string-line, Marey) chart of a plan: x time, y km along the line.

Each train is one polyline (trace `meta="train"`, labelled with its id where each
leg starts); loading is a thick bar at the load-out (`meta="load"`), waiting is
highlighted (`meta="wait"`), possessions are hatched rectangles over the closed
link's km span (`meta="possession"`) and validator findings are red crosses
(`meta="violation"`).

Parallel tracks between the same two nodes (a passing siding beside its main line)
cover the same km, so one km axis cannot tell them apart: the main line is the top
panel, each further track (`track_lanes`) a panel of its own below it on the same
time axis. A run on a siding is drawn there (`meta="train_loop"`), and the train's
main line breaks between the siding's ends; a possession is drawn in the panel of
the track it closes.

A train of a train class (issue 21) is drawn in its class's dash (`traces.CLASS_DASHES`,
in the order of the scenario's classes), and the trains of a class form one legend
group titled with the class (clicking one shows or hides the class); a train without
a class keeps a solid line and a group of its own. The modules: `lines` (the points
of each train's drawing), `traces` (the Plotly traces), this one (the figure, axes).
"""

from __future__ import annotations

from datetime import datetime

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ...model.scenario import Scenario
from ..labels import spread_labels
from ..style import apply_layout, scale, time_end, to_x, train_colors
from ..text import plot_text
from .lines import (
    LABEL_GAP,
    Line,
    TrainLines,
    km_positions,
    thin_train_labels,
    track_lanes,
    train_lines,
)
from .traces import class_dashes, possession_traces, train_traces, violation_traces

__all__ = ["LABEL_GAP", "km_positions", "time_distance_figure", "track_lanes"]


def _panel(lane: int) -> dict:
    """Keyword arguments that put a trace on panel `lane` of the figure."""
    return dict(row=lane + 1, col=1)


def time_distance_figure(
    scenario: Scenario,
    schedule: pd.DataFrame,
    *,
    violations: list[dict] | None = None,
    shift_start: datetime | None = None,
    route: list[str] | None = None,
    presentation: bool = False,
    whole_shift: bool = False,
    title: str | None = None,
) -> go.Figure:
    """String-line chart: one polyline per train over time (x) and km (y); tracks
    beside the main line in panels of their own (see the module docstring). The time
    axis ends just after the plan's last activity, or with `whole_shift` at the end of
    the horizon (`style.time_end`). `title` (a user's text, shown as text) replaces
    "<scenario name> — time-distance chart"."""
    k = scale(presentation)
    pos = km_positions(scenario, route)
    lanes = {
        lid: lane
        for lid, lane in track_lanes(scenario).items()
        if scenario.link(lid).from_ in pos and scenario.link(lid).to in pos
    }
    n_panels = 1 + max(lanes.values(), default=0)
    fig = _panels(n_panels)
    ids = list(dict.fromkeys([t.id for t in scenario.trains] + list(schedule["train"])))
    colors = train_colors(ids)
    for lane, trace in possession_traces(scenario, pos, lanes, shift_start, k):
        fig.add_trace(trace, **_panel(lane))
    lines: dict[str, dict[int, Line]] = {}
    drawings: dict[str, TrainLines] = {}
    for tid in ids:
        rows = schedule[schedule["train"] == tid].sort_values(["start_min", "leg", "seq"])
        if rows.empty:
            continue
        drawings[tid] = train_lines(scenario, tid, rows, pos, lanes, n_panels, shift_start)
        lines[tid] = drawings[tid].main
    span_km = (max(pos.values()) - min(pos.values())) if pos else 1.0
    span_min = time_end(scenario, schedule, whole_shift)
    # bigger type on a slide: the labels need more room
    thin_train_labels(drawings, LABEL_GAP * k * span_min, LABEL_GAP * k * span_km)
    dashes = class_dashes(scenario)
    of_train = {t.id: t.class_ for t in scenario.trains}
    for tid, drawn in drawings.items():
        cls = of_train.get(tid)
        style = None if cls is None else (cls, dashes[cls])
        for lane, trace in train_traces(tid, drawn, colors[tid], shift_start, k, style):
            fig.add_trace(trace, **_panel(lane))
    for lane, trace in violation_traces(scenario, pos, lines, lanes, violations, shift_start, k):
        fig.add_trace(trace, **_panel(lane))
    _axes(fig, scenario, schedule, pos, lanes, shift_start, presentation, whole_shift, title)
    return fig


def _panels(n_panels: int) -> go.Figure:
    """The empty figure: the main line's panel on top, one smaller panel per further
    track below it, all on one time axis."""
    return make_subplots(
        rows=n_panels,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.07 if n_panels > 1 else 0.0,
        row_heights=[0.68, *[0.32 / (n_panels - 1)] * (n_panels - 1)] if n_panels > 1 else None,
    )


def _axes(
    fig, scenario, schedule, pos, lanes, shift_start, presentation, whole_shift=False, title=None
) -> None:
    """Title, the km axis of each panel with its places, the lanes' track names and
    the time axis (marked where the horizon ends when the plan runs past it)."""
    shown = plot_text(title) if title else f"{plot_text(scenario.name)} — time-distance chart"
    apply_layout(fig, shown, presentation)
    k = scale(presentation)
    order = sorted(pos, key=pos.get)
    pad = 0.04 * ((pos[order[-1]] - pos[order[0]]) if order else 1.0) or 0.4
    _km_axes(fig, scenario, pos, lanes, order, pad)
    _lane_names(fig, scenario, pos, lanes, k)
    end = time_end(scenario, schedule, whole_shift)
    if end > scenario.horizon_min:  # the plan runs past the horizon: mark where it ends
        _horizon_mark(fig, to_x(scenario.horizon_min, shift_start))
    step = scenario.time_step_min
    fig.update_xaxes(
        range=[to_x(0, shift_start), to_x(end, shift_start)],
        dtick=None if shift_start or end > 24 * step else step,
        tickformat="%H:%M" if shift_start else None,
        type="date" if shift_start else "linear",
    )
    n_panels = 1 + max(lanes.values(), default=0)
    fig.update_xaxes(
        title="Time" if shift_start else "Time from horizon start (min)", row=n_panels, col=1
    )


def _km_axes(fig, scenario, pos, lanes, order: list[str], pad: float) -> None:
    """The km axis of the main panel (every place) and of each lane (its tracks' ends)."""
    kinds = {n.id: n.kind for n in scenario.nodes}
    marks = {"station": "", "junction": " (junction)", "loadout": " ◆"}
    n_panels = 1 + max(lanes.values(), default=0)

    def ticks(nodes: list[str]) -> dict:
        texts = [f"<b>{plot_text(n)}</b>{marks[kinds[n]]}" for n in nodes]
        return dict(tickvals=[pos[n] for n in nodes], ticktext=spread_labels(
            [pos[n] for n in nodes], texts))  # fmt: skip

    fig.update_yaxes(
        title="Main line (km)" if n_panels > 1 else "Distance along the line (km)",
        gridcolor="#c9ced6",
        zeroline=False,
        range=[pos[order[0]] - pad, pos[order[-1]] + pad] if order else None,
        **ticks(order),
        row=1,
        col=1,
    )
    for lane in range(1, n_panels):
        mine = [scenario.link(lid) for lid, x in lanes.items() if x == lane]
        ends = sorted({n for link in mine for n in (link.from_, link.to)}, key=pos.get)
        sidings = all(link.kind == "siding" for link in mine)
        fig.update_yaxes(
            title="Passing loops" if sidings else "Parallel tracks",
            gridcolor="#c9ced6",
            zeroline=False,
            range=[pos[ends[0]] - pad, pos[ends[-1]] + pad],
            **ticks(ends),
            row=lane + 1,
            col=1,
        )


def _lane_names(fig, scenario, pos, lanes, k: float) -> None:
    """A dotted line along each track of a lane, with the track's name on it."""
    for lane in range(1, 1 + max(lanes.values(), default=0)):
        for link in [scenario.link(lid) for lid, x in lanes.items() if x == lane]:
            mid = (pos[link.from_] + pos[link.to]) / 2
            fig.add_hline(
                y=mid, line=dict(color="#9aa3ad", width=1, dash="dot"), layer="below",
                row=lane + 1, col=1,
            )  # fmt: skip
            fig.add_annotation(
                x=0.005, xref=f"x{lane + 1} domain", y=mid, yref=f"y{lane + 1}",
                text=f"{plot_text(link.id)} ({link.kind})", showarrow=False, xanchor="left",
                yanchor="bottom", font=dict(size=11 * k, color="#6b7580"),
            )  # fmt: skip


def _horizon_mark(fig, x) -> None:
    """A dashed line where the horizon ends (the plan runs past it)."""
    fig.add_shape(
        type="line", x0=x, x1=x, y0=0, y1=1, yref="paper",
        line=dict(color="#6b7580", width=1.5, dash="dash"),
    )  # fmt: skip
    fig.add_annotation(
        x=x, y=1, yref="paper", text="horizon end", showarrow=False,
        xanchor="right", yanchor="top", font=dict(color="#6b7580"),
    )  # fmt: skip
