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
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from datetime import datetime

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ..model.scenario import Scenario
from ..results.kpis import fmt_time, run_time_min
from .labels import spread_labels, thin_labels
from .style import (
    POSSESSION_COLOR,
    VIOLATION_COLOR,
    apply_layout,
    scale,
    time_end,
    to_x,
    train_colors,
)
from .text import plot_text


def km_positions(scenario: Scenario, route: list[str] | None = None) -> dict[str, float]:
    """y of each drawn node: its km; with a route only the route's nodes, at their km if
    km runs one way along the route, else at the distance travelled along it."""
    if route is None:
        return {n.id: n.km for n in scenario.nodes}
    km = [scenario.node(n).km for n in route]
    steps = [b - a for a, b in zip(km, km[1:], strict=False)]
    if all(d >= 0 for d in steps) or all(d <= 0 for d in steps):
        return dict(zip(route, km, strict=True))
    pos = [km[0]]
    for d in steps:
        pos.append(pos[-1] + abs(d))
    return dict(zip(route, pos, strict=True))


def _node(value) -> str | None:
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else value


class _Line:
    """A polyline with one hover text (and a label, mostly empty) per point; None y
    breaks the line."""

    def __init__(self) -> None:
        self.t: list[float | None] = []
        self.y: list[float | None] = []
        self.text: list[str | None] = []
        self.label: list[str] = []

    def add(self, t: float, y: float | None, text: str, label: str = "") -> None:
        if y is None:
            if self.y and self.y[-1] is not None:
                self.t.append(None), self.y.append(None), self.text.append(None)
                self.label.append("")
            return
        if self.t and self.t[-1] == t and self.y[-1] == y:
            if label:
                self.label[-1] = label
            return
        self.t.append(t), self.y.append(y), self.text.append(text), self.label.append(label)

    def segment(self, t0: float, t1: float, y: float | None, text: str) -> None:
        """A separate flat piece (bars for loading and waiting)."""
        if y is not None:
            self.t += [t0, t1, None]
            self.y += [y, y, None]
            self.text += [text, text, None]
            self.label += ["", "", ""]


def track_lanes(scenario: Scenario) -> dict[str, int]:
    """The panel of each link: 0 for the first track between two nodes (a main line
    before a siding, then in file order), 1, 2, ... for the tracks beside it."""
    by_pair: dict[frozenset, list] = defaultdict(list)
    for i, link in enumerate(scenario.links):
        by_pair[frozenset((link.from_, link.to))].append((link.kind == "siding", i, link.id))
    return {lid: rank for group in by_pair.values() for rank, (*_, lid) in enumerate(sorted(group))}


def _run_points(scenario, row, pos, lines: dict, waits: dict, lane: int, text, label) -> None:
    """Points of one run row on its track's panel; a siding run longer than its run
    time waits at mid-siding. A run beside the main line breaks the main polyline
    between the run's ends."""
    link = scenario.link(row.resource)
    a, z = _node(row.from_node), _node(row.to_node)
    t0, t1 = float(row.start_min), float(row.end_min)
    ya = pos.get(a)
    other = link.to if a == link.from_ else link.from_
    y_other = pos.get(z or other)
    nominal = run_time_min(scenario, link.id, a)
    line, wait = lines[lane], waits[lane]
    if lane:
        lines[0].add(t0, ya, text)
        lines[0].add(t0, None, text)  # off the main line until it is back on it
        line.add(t0, None, text)  # a run of its own on this panel
    line.add(t0, ya, text, label)
    if ya is None or y_other is None:
        line.add(t1, None, text)
        return
    mid, dur = (ya + y_other) / 2, t1 - t0
    is_siding = link.kind == "siding"
    if is_siding and z is not None and dur > nominal + 1e-9:  # waited on the siding
        line.add(t0 + nominal / 2, mid, text)
        line.add(t1 - nominal / 2, mid, text)
        wait.segment(t0 + nominal / 2, t1 - nominal / 2, mid, text)
        line.add(t1, y_other, text)
    elif (
        is_siding
        and z is None
        and dur >= (half := run_time_min(scenario, link.id, a, to_middle=True))
    ):
        line.add(t0 + half, mid, text)  # stands on the siding at the horizon
        line.add(t1, mid, text)
        wait.segment(t0 + half, t1, mid, text)
    elif z is None:  # cut off by the horizon part-way along the link
        line.add(t1, ya + min(1.0, dur / nominal) * (y_other - ya), text)
    else:
        line.add(t1, y_other, text)
    if lane and z is not None:
        lines[0].add(t1, y_other, text)  # back on the main line


def _possession_traces(scenario, pos, lanes, shift_start, k) -> list[tuple[int, go.Scatter]]:
    """(panel, hatched rectangle) of each possession: on the panel of the closed track."""
    out = []
    for i, p in enumerate(scenario.possessions):
        link = scenario.link(p.link)
        ya, yb = pos.get(link.from_), pos.get(link.to)
        if ya is None or yb is None:
            continue
        lo, hi = min(ya, yb), max(ya, yb)
        x0, x1 = to_x(p.start_min, shift_start), to_x(p.end_min, shift_start)
        text = (
            f"Possession on {plot_text(p.link)}<br>"
            f"{plot_text(link.from_)}–{plot_text(link.to)} closed "
            f"{fmt_time(p.start_min, shift_start)}–{fmt_time(p.end_min, shift_start)}"
        )
        out.append(
            (lanes.get(p.link, 0), go.Scatter(
                x=[x0, x1, x1, x0, x0],
                y=[lo, lo, hi, hi, lo],
                fill="toself",
                mode="lines",
                line=dict(color=POSSESSION_COLOR, width=1.2 * k),
                fillcolor="rgba(178,34,34,0.08)",
                fillpattern=dict(shape="/", fgcolor=POSSESSION_COLOR, size=10, solidity=0.15),
                name="Possession",
                legendgroup="possession",
                legendrank=2000,
                showlegend=i == 0,
                meta="possession",
                hoveron="fills+points",
                text=text,
                hoverinfo="text",
            ))
        )  # fmt: skip
    return out


def _where(line: _Line, t: float) -> float | None:
    """km of a polyline at minute t, None where it does not run."""
    pts = list(zip(line.t, line.y, strict=True))
    for (ta, ya), (tb, yb) in zip(pts, pts[1:], strict=False):
        if None not in (ta, ya, tb, yb) and ta <= t <= tb:
            return ya if tb == ta else ya + (t - ta) / (tb - ta) * (yb - ya)
    return None


def _violation_place(scenario, pos, lines: dict[str, _Line], v: dict, t: float) -> float | None:
    """km of a violation at minute t: its node; on a link, where its trains were on it
    (their crossing, say), else the link's middle; else where its trains were."""
    named = [n.strip() for n in str(v.get("train") or "").split(",") if n.strip()]
    at = [
        y for n in named for line in lines.get(n, {}).values() if (y := _where(line, t)) is not None
    ]
    res = str(v.get("resource") or "")
    link_ids = {link.id for link in scenario.links}
    for name in (res, res.split(":")[0], res.split("#")[0]):
        if name in pos:
            return pos[name]
        if name in link_ids:
            link = scenario.link(name)
            if link.from_ in pos and link.to in pos:
                lo, hi = sorted((pos[link.from_], pos[link.to]))
                on = [y for y in at if lo - 1e-9 <= y <= hi + 1e-9]
                return sum(on) / len(on) if on else (lo + hi) / 2
    return sum(at) / len(at) if at else None


def _violation_lane(v: dict, lanes: dict[str, int]) -> int:
    res = str(v.get("resource") or "")
    return next((lanes[n] for n in (res, res.split("#")[0]) if n in lanes), 0)


def _violation_trace(scenario, pos, lines, violations, shift_start, k) -> go.Scatter:
    xs, ys, texts = [], [], []
    span = [min(pos.values()), max(pos.values())]
    for v in violations:
        t0 = float(v.get("start_min") or 0)
        t1 = float(v.get("end_min") if v.get("end_min") is not None else t0)
        y = _violation_place(scenario, pos, lines, v, (t0 + t1) / 2)
        xs.append(to_x((t0 + t1) / 2, shift_start))
        ys.append(y if y is not None else sum(span) / 2)
        # the validator's findings name the scenario's trains and resources
        texts.append(
            f"<b>{plot_text(v.get('kind', 'violation'))}</b> {plot_text(v.get('train') or '')} "
            f"{plot_text(v.get('resource') or '')}<br>{fmt_time(t0, shift_start)}–"
            f"{fmt_time(t1, shift_start)}<br>{plot_text(v.get('message', ''))}"
        )
    return go.Scatter(
        x=xs,
        y=ys,
        mode="markers",
        marker=dict(
            symbol="x", size=16 * k, color=VIOLATION_COLOR, line=dict(width=1, color="white")
        ),
        name="Violation",
        meta="violation",
        legendrank=2001,
        text=texts,
        hoverinfo="text",
    )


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
    for lane, trace in _possession_traces(scenario, pos, lanes, shift_start, k):
        fig.add_trace(trace, **_panel(lane))
    lines: dict[str, dict[int, _Line]] = {}
    drawings: dict[str, _TrainLines] = {}
    for tid in ids:
        rows = schedule[schedule["train"] == tid].sort_values(["start_min", "leg", "seq"])
        if rows.empty:
            continue
        drawings[tid] = _train_lines(scenario, tid, rows, pos, lanes, n_panels, shift_start)
        lines[tid] = drawings[tid].main
    span_km = (max(pos.values()) - min(pos.values())) if pos else 1.0
    span_min = time_end(scenario, schedule, whole_shift)
    # bigger type on a slide: the labels need more room
    _thin_train_labels(drawings, LABEL_GAP * k * span_min, LABEL_GAP * k * span_km)
    for tid, drawn in drawings.items():
        for lane, trace in _train_traces(tid, drawn, colors[tid], shift_start, k):
            fig.add_trace(trace, **_panel(lane))
    for lane, trace in _violation_traces(scenario, pos, lines, lanes, violations, shift_start, k):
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


@dataclass
class _TrainLines:
    """One train's drawing: its polyline, its waits per panel and its loading bars."""

    main: dict[int, _Line]
    waits: dict[int, _Line]
    loads: _Line


def _train_lines(scenario, tid, rows, pos, lanes, n_panels, shift_start) -> _TrainLines:
    """The points of one train's schedule rows (sorted by time), panel by panel."""
    drawn = _TrainLines(
        main={lane: _Line() for lane in range(n_panels)},
        waits={lane: _Line() for lane in range(n_panels)},
        loads=_Line(),
    )
    legs_seen: set = set()
    for row in rows.itertuples():
        t0, t1 = float(row.start_min), float(row.end_min)
        a, z = _node(row.from_node), _node(row.to_node)
        place = (
            f"{plot_text(a)} → {plot_text(z) if z else '…'} on {plot_text(row.resource)}"
            if row.activity == "run"
            else plot_text(a)
        )
        text = (
            f"<b>{plot_text(tid)}</b> · {row.activity}<br>{place}<br>"
            f"{fmt_time(t0, shift_start)}–{fmt_time(t1, shift_start)} ({t1 - t0:g} min)"
        )
        # each leg is labelled with the train's name where it starts running
        label = plot_text(tid) if row.activity == "run" and row.leg not in legs_seen else ""
        if row.activity == "run":
            legs_seen.add(row.leg)
            lane = lanes.get(row.resource, 0)
            _run_points(scenario, row, pos, drawn.main, drawn.waits, lane, text, label)
        else:
            drawn.main[0].add(t0, pos.get(a), text)
            drawn.main[0].add(t1, pos.get(a), text)
            bar = drawn.loads if row.activity == "load" else drawn.waits[0]
            bar.segment(t0, t1, pos.get(a), text)
    return drawn


#: a train's label is left off a leg that starts closer than this share of the time axis
#: and of the km axis to a label kept already (each train keeps its first one)
LABEL_GAP = 0.025


def _thin_train_labels(drawings: dict[str, _TrainLines], dx: float, dy: float) -> None:
    """Leave off the labels that would pile up (trains leaving a load-out one after
    another), panel by panel; each train keeps the label of its first leg."""
    lanes = {lane for d in drawings.values() for lane in d.main}
    for lane in sorted(lanes):
        where = []  # (line, index of the label on it, is the train's first label)
        for d in drawings.values():
            line = d.main.get(lane)
            if line is None:
                continue
            firsts = lane == 0 or not any(d.main[0].label)
            for i, text in enumerate(line.label):
                if text and line.y[i] is not None:
                    where.append((line, i, firsts))
                    firsts = False
        keep = thin_labels(
            [(ln.t[i], ln.y[i]) for ln, i, _ in where], [f for _, _, f in where], dx, dy
        )
        for (line, i, _), kept in zip(where, keep, strict=True):
            if not kept:
                line.label[i] = ""


def _train_traces(
    tid: str, drawn: _TrainLines, color: str, shift_start, k: float
) -> list[tuple[int, go.Scatter]]:
    """(panel, trace) of one train: its line on each panel it uses, then its wait and
    loading bars."""
    name = plot_text(tid)  # the legend reads HTML too
    common = dict(legendgroup=name, hoverinfo="text", line_shape="linear")
    out = []
    for lane, line in drawn.main.items():
        if lane and not any(y is not None for y in line.y):
            continue
        trace = go.Scatter(
            x=[to_x(t, shift_start) for t in line.t],
            y=line.y,
            hovertext=line.text,
            text=line.label,
            mode="lines+markers+text",
            textposition="top left",
            textfont=dict(color=color, size=round(11 * k)),
            line=dict(color=color, width=3 * k),
            marker=dict(size=6 * k, color=color),
            name=name,
            meta="train" if lane == 0 else "train_loop",
            showlegend=lane == 0,
            cliponaxis=False,
            **common,
        )
        out.append((lane, trace))
    parts = [(lane, "wait", w, 9, 0.35) for lane, w in drawn.waits.items()]
    for lane, kind, part, width, opacity in [*parts, (0, "load", drawn.loads, 16, 0.8)]:
        if part.t:
            trace = go.Scatter(
                x=[to_x(t, shift_start) for t in part.t],
                y=part.y,
                hovertext=part.text,
                mode="lines",
                line=dict(color=color, width=width * k),
                opacity=opacity,
                name=f"{name} {kind}",
                showlegend=False,
                meta=kind,
                **common,
            )
            out.append((lane, trace))
    return out


def _violation_traces(
    scenario, pos, lines, lanes, violations: list[dict] | None, shift_start, k
) -> list[tuple[int, go.Scatter]]:
    """(panel, markers) of the violations, one trace per panel; one legend entry."""
    by_lane: dict[int, list[dict]] = defaultdict(list)
    for v in violations or []:
        by_lane[_violation_lane(v, lanes)].append(v)
    out = []
    for i, (lane, found) in enumerate(sorted(by_lane.items())):
        trace = _violation_trace(scenario, pos, lines, found, shift_start, k)
        trace.showlegend = i == 0
        out.append((lane, trace))
    return out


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
