"""Resource occupation chart: one row per station, load-out and link, bars per occupation.

Bars are coloured by train (one trace per train, `meta="train"`) and patterned by
activity (run plain, wait dotted, load crossed); trains sharing a resource at the
same time are drawn side by side within its row. Possessions are red hatched bars.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

import pandas as pd
import plotly.graph_objects as go

from ..model.scenario import Scenario
from ..results.kpis import fmt_time
from .style import POSSESSION_COLOR, apply_layout, time_end, to_x, train_colors
from .text import plot_text

PATTERN = {"run": "", "wait": ".", "load": "x"}
KIND_LABEL = {"loadout": "load-out", "station": "station", "main": "main"}
KIND_LABEL |= {"siding": "siding", "crossover": "crossover"}


def resource_order(scenario: Scenario) -> list[str]:
    """Stations, load-outs and links bottom to top by km (a link at its middle)."""
    km = {n.id: n.km for n in scenario.nodes}
    items = [(n.km, 0, n.id) for n in scenario.nodes if n.kind != "junction"]
    items += [((km[lk.from_] + km[lk.to]) / 2, 1, lk.id) for lk in scenario.links]
    return [rid for *_, rid in sorted(items)]


def _lanes(schedule: pd.DataFrame) -> tuple[pd.Series, pd.Series]:
    """Lane of each row within its resource (overlaps side by side) and lanes per resource."""
    lane = pd.Series(0, index=schedule.index)
    count = pd.Series(1, index=schedule.index)
    for _, rows in schedule.groupby("resource"):
        ends: list[float] = []
        for i, row in rows.sort_values(["start_min", "end_min"]).iterrows():
            free = next((j for j, e in enumerate(ends) if e <= row["start_min"]), len(ends))
            if free == len(ends):
                ends.append(0.0)
            ends[free] = row["end_min"]
            lane[i] = free
        count[rows.index] = len(ends)
    return lane, count


def gantt_figure(
    scenario: Scenario,
    schedule: pd.DataFrame,
    shift_start: datetime | None = None,
    whole_shift: bool = False,
) -> go.Figure:
    """Per-resource occupation over time (x: minutes, or clock time with shift_start),
    to just after the plan's last activity or, `whole_shift`, the horizon's end."""
    order = resource_order(scenario)
    order += [r for r in dict.fromkeys(schedule["resource"]) if r not in order]
    ids = list(dict.fromkeys([t.id for t in scenario.trains] + list(schedule["train"])))
    colors = train_colors(ids)
    lane, count = _lanes(schedule)
    width = 0.8 / count
    offset = -0.4 + lane * width
    fig = go.Figure()
    if scenario.possessions:
        fig.add_trace(_possession_bars(scenario, shift_start))
    for tid in ids:
        mine = schedule["train"] == tid
        if mine.any():
            rows, where = schedule[mine], (width[mine], offset[mine])
            fig.add_trace(_train_bars(tid, rows, *where, colors[tid], shift_start))
    fig.add_trace(  # keeps idle resources on the axis
        go.Scatter(
            y=[plot_text(r) for r in order],
            x=[to_x(0, shift_start)] * len(order),
            mode="markers",
            marker=dict(opacity=0),
            showlegend=False,
            hoverinfo="skip",
            meta="axis",
        )
    )
    _axes(fig, scenario, schedule, order, shift_start, whole_shift)
    return fig


def _bars(rows: pd.DataFrame, y: str, shift_start: datetime | None, **style: Any) -> go.Bar:
    """Horizontal bars on the rows named by column `y`, each from its `start_min` to its
    `end_min` in the x axis' units (ms for a date axis), hovering their `hovertext`."""
    start, end = rows["start_min"], rows["end_min"]
    # the rows are the resources' names as the axis shows them (escaped, as every label)
    shown = [plot_text(r) for r in rows[y]]
    if shift_start is None:
        base, length = list(start), list(end - start)
    else:
        base, length = [to_x(s, shift_start) for s in start], list((end - start) * 60_000)
    return go.Bar(y=shown, base=base, x=length, orientation="h", hoverinfo="text", **style)


def _possession_bars(scenario: Scenario, shift_start: datetime | None) -> go.Bar:
    """A red hatched bar per possession on its link's row."""
    poss = pd.DataFrame([p.model_dump() for p in scenario.possessions])
    return _bars(
        poss,
        "link",
        shift_start,
        width=0.9,
        marker=dict(
            color="rgba(178,34,34,0.12)",
            line=dict(color=POSSESSION_COLOR, width=1),
            pattern=dict(shape="/", fgcolor=POSSESSION_COLOR, solidity=0.2),
        ),
        name="Possession",
        meta="possession",
        legendrank=2000,
        hovertext=[
            f"Possession {plot_text(r.link)}<br>{fmt_time(r.start_min, shift_start)}–"
            f"{fmt_time(r.end_min, shift_start)}"
            for r in poss.itertuples()
        ],
    )


def _train_bars(
    tid: str,
    rows: pd.DataFrame,
    width: pd.Series,
    offset: pd.Series,
    color: str,
    shift_start: datetime | None,
) -> go.Bar:
    """One train's occupations: bars in its colour, patterned by activity, each in its
    lane of the resource's row (`width`, `offset`)."""
    return _bars(
        rows,
        "resource",
        shift_start,
        width=list(width),
        offset=list(offset),
        marker=dict(
            color=color,
            line=dict(color="white", width=1),
            pattern=dict(
                shape=[PATTERN.get(a, "") for a in rows["activity"]],
                fgcolor="white",
                fgopacity=0.45,
                solidity=0.25,
            ),
        ),
        text=[plot_text(tid) if a == "run" else f"{plot_text(tid)} {a}" for a in rows["activity"]],
        textposition="inside",
        insidetextanchor="middle",
        textfont=dict(color="white"),
        name=plot_text(tid),
        legendgroup=plot_text(tid),
        meta="train",
        hovertext=[
            f"<b>{plot_text(tid)}</b> · {r.activity} on {plot_text(r.resource)}<br>"
            f"{fmt_time(r.start_min, shift_start)}–{fmt_time(r.end_min, shift_start)}"
            f" ({r.end_min - r.start_min:g} min)"
            for r in rows.itertuples()
        ],
    )


def _axes(
    fig: go.Figure,
    scenario: Scenario,
    schedule: pd.DataFrame,
    order: list[str],
    shift_start: datetime | None,
    whole_shift: bool = False,
) -> None:
    """Title, the resources as categories (named with their kind) and the time axis."""
    kinds = {n.id: n.kind for n in scenario.nodes} | {lk.id: lk.kind for lk in scenario.links}
    apply_layout(fig, f"{plot_text(scenario.name)} — resource occupation")
    shown = [plot_text(r) for r in order]
    fig.update_layout(barmode="overlay", bargap=0.2)
    fig.update_yaxes(
        title="Resource",
        type="category",
        categoryorder="array",
        categoryarray=shown,
        tickvals=shown,
        ticktext=[f"{plot_text(r)} · {KIND_LABEL.get(kinds.get(r), '')}" for r in order],
        showgrid=True,
    )
    end = time_end(scenario, schedule, whole_shift)
    fig.update_xaxes(
        title="Time" if shift_start else "Time from horizon start (min)",
        type="date" if shift_start else "linear",
        range=[to_x(0, shift_start), to_x(end, shift_start)],
        tickformat="%H:%M" if shift_start else None,
    )
