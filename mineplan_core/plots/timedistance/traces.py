"""The traces of the time-distance chart: trains (a class by its dash and legend
group, issue 21), possessions and validator findings."""

from __future__ import annotations

from collections import defaultdict

import plotly.graph_objects as go

from ...model.scenario import Scenario
from ...results.kpis import fmt_time
from ..style import POSSESSION_COLOR, VIOLATION_COLOR, to_x
from ..text import plot_text
from .lines import Line, TrainLines, node_id  # noqa: F401


def possession_traces(scenario, pos, lanes, shift_start, k) -> list[tuple[int, go.Scatter]]:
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


def _where(line: Line, t: float) -> float | None:
    """km of a polyline at minute t, None where it does not run."""
    pts = list(zip(line.t, line.y, strict=True))
    for (ta, ya), (tb, yb) in zip(pts, pts[1:], strict=False):
        if None not in (ta, ya, tb, yb) and ta <= t <= tb:
            return ya if tb == ta else ya + (t - ta) / (tb - ta) * (yb - ya)
    return None


def _violation_place(scenario, pos, lines: dict[str, Line], v: dict, t: float) -> float | None:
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


#: the line style of each train class, in the scenario's order of classes (then again)
CLASS_DASHES = ("dash", "dot", "dashdot", "longdash", "longdashdot")
#: starts a class's legend group: no train id holds a control character, so a class's
#: group is never a train's own
CLASS_GROUP = "\x1fclass "


def class_dashes(scenario: Scenario) -> dict[str, str]:
    """The dash of each train class of `scenario`."""
    return {c.id: CLASS_DASHES[i % len(CLASS_DASHES)] for i, c in enumerate(scenario.train_classes)}


def train_traces(
    tid: str, drawn: TrainLines, color: str, shift_start, k: float, cls: tuple[str, str] | None
) -> list[tuple[int, go.Scatter]]:
    """(panel, trace) of one train: its line on each panel it uses, then its wait and
    loading bars. `cls`: (class id, dash) of the train's class; its trains share one
    legend group, titled with the class, and the class's dash (None: a solid line and
    the train's own group)."""
    name = plot_text(tid)  # the legend reads HTML too
    common = dict(legendgroup=name, hoverinfo="text", line_shape="linear")
    dash = "solid"
    if cls is not None:
        dash = cls[1]
        common["legendgroup"] = CLASS_GROUP + cls[0]
        common["legendgrouptitle"] = dict(text=f"Class {plot_text(cls[0])}")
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
            line=dict(color=color, width=3 * k, dash=dash),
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


def violation_traces(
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
