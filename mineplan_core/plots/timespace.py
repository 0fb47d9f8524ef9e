"""The paper's time-space network drawing with each train's chosen path on top.

y is a place of the expanded network (`build_place_network`: stations, load-out
entry/exit, dummy nodes in multi-train links, siding nodes), ordered by km and named
in plain words (`labels.place_words`); x is the time instant, as a clock time when
the shift start is known. Grey: every space arc copied to every start step that ends
inside the horizon (`meta="arcs"`); dots: the grid of places x instants
(`meta="grid"`); coloured: one path per train (`meta="train"`).
"""

from __future__ import annotations

import math
from datetime import datetime

import numpy as np
import pandas as pd
import plotly.graph_objects as go

from ..model.network import RUN, PlaceNetwork, build_place_network
from ..model.scenario import Scenario
from ..results.kpis import fmt_time
from .labels import place_words
from .style import ARC_GREY, GRID_GREY, apply_layout, scale, train_colors
from .text import plot_text


def place_order(net: PlaceNetwork) -> list[int]:
    """Place indices bottom to top: by km, then in the network's own order."""
    return sorted(range(net.n_places), key=lambda i: (net.places[i].km, i))


def _node(value) -> str | None:
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else value


def _run_chain(
    net: PlaceNetwork, li: int, direction: int, start: int, end: int | None, dur: float,
    arc_steps: np.ndarray,
):  # fmt: skip
    """Space arcs a run takes from place `start` to `end` (None: as far as `dur` allows),
    each taking `arc_steps` (the train's class's steps)."""
    arcs = np.flatnonzero((net.arc_link == li) & (net.arc_kind == RUN) & (net.arc_dir == direction))
    chain, cur, used = [], start, 0.0
    for _ in range(len(arcs)):
        if cur == end:
            break
        nxt = [a for a in arcs if net.arc_from[a] == cur]
        if not nxt:
            break
        a = int(nxt[0])
        if end is None and (
            net.places[net.arc_to[a]].node is not None  # cut off before the far end
            or used + arc_steps[a] * net.step_min > dur + 1e-9
        ):
            break
        chain.append(a)
        used += arc_steps[a] * net.step_min
        cur = int(net.arc_to[a])
    return chain


def train_place_path(
    scenario: Scenario, net: PlaceNetwork, rows: pd.DataFrame
) -> list[tuple[float, int]]:
    """(minute, place index) points of one train's path through the place network."""
    pts: list[tuple[float, int]] = []
    link_index = {lid: i for i, lid in enumerate(net.link_ids)}
    first = rows.sort_values(["start_min", "leg", "seq"]).iloc[0] if len(rows) else None
    train = next((t for t in scenario.trains if first is not None and t.id == first.train), None)
    # a train starts at its departure node's exit (loaded and ready, at a load-out)
    cur: int | None = net.departure_place(train.depart_node) if train else None
    # the train's own steps on every arc (its class's run and loading times)
    arc_steps = net.steps_for(net.class_index(train.class_ if train else None))

    def add(t: float, p: int) -> None:
        if p >= 0 and (not pts or pts[-1] != (t, p)):
            pts.append((t, p))

    for row in rows.sort_values(["start_min", "leg", "seq"]).itertuples():
        t0, t1 = float(row.start_min), float(row.end_min)
        a, z = _node(row.from_node), _node(row.to_node)
        if row.activity == "load":
            add(t0, net.arrival_place(a))
            cur = net.departure_place(a)
            add(t1, cur)
        elif row.activity == "wait":
            here = cur if cur is not None and net.places[cur].node == a else net.arrival_place(a)
            add(t0, here), add(t1, here)
            cur = here
        else:
            link = scenario.link(row.resource)
            direction = 1 if a == link.from_ else -1
            start = net.departure_place(a)
            end = net.arrival_place(z) if z is not None else None
            chain = _run_chain(net, link_index[link.id], direction, start, end, t1 - t0, arc_steps)
            nominal = sum(float(arc_steps[c]) * net.step_min for c in chain)
            excess = max(0.0, (t1 - t0) - nominal)
            waits = [i for i, c in enumerate(chain[:-1]) if net.places[net.arc_to[c]].can_wait]
            fits = (waits and excess > 0) or z is None or nominal == 0
            stretch = 1.0 if fits else (t1 - t0) / nominal
            t = t0
            add(t, start)
            for i, c in enumerate(chain):
                t += float(arc_steps[c]) * net.step_min * stretch
                add(t, int(net.arc_to[c]))
                if waits and i == waits[0]:
                    t += excess
                    add(t, int(net.arc_to[c]))
            cur = int(net.arc_to[chain[-1]]) if chain else start
            if t < t1:
                add(t1, cur)
    return pts


def time_space_figure(
    scenario: Scenario,
    schedule: pd.DataFrame,
    *,
    presentation: bool = False,
    shift_start: datetime | None = None,
) -> go.Figure:
    """Grid of places x instants, all arcs in grey, each train's path in its colour."""
    k = scale(presentation)
    net = build_place_network(scenario)
    # the places' words name nodes and links (ours around them hold no markup)
    ends = {link.id: (link.from_, link.to) for link in scenario.links}
    words = [plot_text(w) for w in place_words(net.places, ends)]
    order = place_order(net)
    y_of = {p: row for row, p in enumerate(order)}
    dense = scenario.n_steps > 30  # thinner grid and fewer ticks on long horizons
    fig = go.Figure()
    fig.add_trace(_arcs_trace(scenario, net, y_of, dense, k))
    fig.add_trace(_grid_trace(scenario, order, words, dense, shift_start, k))
    ids = list(dict.fromkeys([t.id for t in scenario.trains] + list(schedule["train"])))
    colors = train_colors(ids)
    for tid in ids:
        rows = schedule[schedule["train"] == tid]
        if rows.empty:
            continue
        pts = train_place_path(scenario, net, rows)
        fig.add_trace(
            go.Scatter(
                x=[t for t, _ in pts],
                y=[y_of[p] for _, p in pts],
                mode="lines+markers",
                line=dict(color=colors[tid], width=4 * k),
                marker=dict(size=(6 if dense else 9) * k, color=colors[tid]),
                name=plot_text(tid),
                legendgroup=plot_text(tid),
                meta="train",
                text=[
                    f"<b>{plot_text(tid)}</b><br>{words[p]} at {fmt_time(t, shift_start)}"
                    for t, p in pts
                ],
                hoverinfo="text",
            )
        )
    apply_layout(fig, f"{plot_text(scenario.name)} — time-space network", presentation)
    _axes(fig, scenario, order, words, shift_start)
    return fig


def _arcs_trace(scenario: Scenario, net, y_of: dict, dense: bool, k: float) -> go.Scatter:
    """Every arc of the network at every instant it can start, in grey."""
    g, n = scenario.time_step_min, scenario.n_steps
    ax: list[float | None] = []
    ay: list[float | None] = []
    for a in range(net.n_arcs):
        d = int(net.arc_steps[a])
        u, v = y_of[int(net.arc_from[a])], y_of[int(net.arc_to[a])]
        for t0 in range(0, n - d + 1):
            ax += [t0 * g, (t0 + d) * g, None]
            ay += [u, v, None]
    return go.Scatter(
        x=ax,
        y=ay,
        mode="lines",
        line=dict(color=ARC_GREY, width=(0.5 if dense else 1) * k),
        name="Network arcs",
        meta="arcs",
        hoverinfo="skip",
        legendrank=2000,
    )


def _grid_trace(scenario: Scenario, order, words, dense: bool, shift_start, k: float) -> go.Scatter:
    """A white dot for each place at each instant, named in words."""
    times = np.arange(scenario.n_steps + 1) * scenario.time_step_min
    gx = np.tile(times, len(order))
    gy = np.repeat(np.arange(len(order)), len(times))
    return go.Scatter(
        x=gx,
        y=gy,
        mode="markers",
        marker=dict(
            size=(3 if dense else 7) * k,
            color="white",
            line=dict(color=GRID_GREY, width=1 if dense else 1.5),
        ),
        name="Places × instants",
        meta="grid",
        text=[
            f"{words[order[r]]} at {fmt_time(t, shift_start)}" for r, t in zip(gy, gx, strict=True)
        ],
        hoverinfo="text",
        showlegend=False,
    )


def _axes(fig: go.Figure, scenario: Scenario, order, words, shift_start) -> None:
    """Time along x (at most ~24 labelled instants), the places by km along y."""
    g, n = scenario.time_step_min, scenario.n_steps
    times = np.arange(n + 1) * g
    every = max(1, math.ceil(n / 24))
    fig.update_xaxes(
        title="Time" if shift_start else "Time from horizon start (min)",
        tickvals=times[::every],
        ticktext=[fmt_time(t, shift_start) if shift_start else f"{t:g}" for t in times[::every]],
        range=[-g * 0.3, n * g + g * 0.3],
        showgrid=False,
        zeroline=False,
    )
    fig.update_yaxes(
        title="Place (by km)",
        tickvals=list(range(len(order))),
        ticktext=[words[p] for p in order],
        range=[-0.6, len(order) - 0.4],
        showgrid=False,
        zeroline=False,
    )
