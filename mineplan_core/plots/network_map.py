"""A schematic map of the physical network: x is km, branches stacked above and below.

The main line (the longest km path through the non-siding links) lies on y = 0;
each branch leaving it gets its own lane (+1, -1, +2, ...). Sidings are drawn as
a loop beside their main link, load-outs as squares, stations with their track
count, and links closed by possessions in red dashes.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import networkx as nx
import plotly.graph_objects as go

from ..model.scenario import Scenario
from .style import INK, POSSESSION_COLOR, apply_layout
from .text import plot_text

LINK_STYLE = {
    "main": dict(color="#3c4652", width=4),
    "siding": dict(color="#6f8fb0", width=3),
    "crossover": dict(color="#9aa3ad", width=2, dash="dot"),
}
NODE_STYLE = {
    "station": dict(symbol="circle", size=18, color="white", line=dict(color=INK, width=3)),
    "junction": dict(symbol="circle", size=9, color="#6b7580", line=dict(color="white", width=1)),
    "loadout": dict(symbol="square", size=22, color="#c47a2c", line=dict(color=INK, width=2)),
}


def _track_graph(scenario: Scenario) -> nx.Graph:
    graph = nx.Graph()
    graph.add_nodes_from(n.id for n in scenario.nodes)
    km = {n.id: n.km for n in scenario.nodes}
    for link in scenario.links:
        if link.kind != "siding":
            weight = abs(km[link.from_] - km[link.to]) or 1e-3
            graph.add_edge(link.from_, link.to, weight=weight)
    for link in scenario.links:  # a siding with no main beside it still connects
        if not graph.has_edge(link.from_, link.to):
            graph.add_edge(link.from_, link.to, weight=abs(km[link.from_] - km[link.to]) or 1e-3)
    return graph


def layout_positions(scenario: Scenario) -> dict[str, tuple[float, float]]:
    """(x, y) per node: x = km, y = 0 on the main line, a lane per branch elsewhere."""
    graph = _track_graph(scenario)
    km = {n.id: n.km for n in scenario.nodes}
    lane: dict[str, float] = {}
    next_lane = 0
    for comp in sorted(nx.connected_components(graph), key=lambda c: -len(c)):
        sub = graph.subgraph(comp)
        lengths = dict(nx.all_pairs_dijkstra_path_length(sub))
        a, b = max(((u, v) for u in comp for v in comp), key=lambda p: (lengths[p[0]][p[1]], p))
        main = nx.dijkstra_path(sub, a, b)
        base = next_lane
        lane.update({n: base for n in main})
        branches = 0
        for root in main:
            for nbr in sorted(sub.neighbors(root), key=lambda n: km[n]):
                if nbr in lane:
                    continue
                branches += 1
                offset = (branches + 1) // 2 * (1 if branches % 2 else -1)
                for node in nx.bfs_tree(nx.restricted_view(sub, main, []), nbr):
                    lane.setdefault(node, base + offset)
        next_lane = max(lane.values()) + 2
    return {n.id: (n.km, float(lane.get(n.id, 0))) for n in scenario.nodes}


def _loop(p, q, h: float, n: int = 24) -> tuple[list[float], list[float]]:
    """A smooth bulge of height h beside the straight segment p-q."""
    xs, ys = [], []
    for i in range(n + 1):
        s = i / n
        bump = min(1.0, s / 0.2, (1 - s) / 0.2)
        bump = bump * bump * (3 - 2 * bump)  # smoothstep ramps at both ends
        xs.append(p[0] + s * (q[0] - p[0]))
        ys.append(p[1] + s * (q[1] - p[1]) + h * bump)
    return xs, ys


def network_map_figure(
    scenario: Scenario, *, closed_links: Iterable[str] | None = None
) -> go.Figure:
    """Schematic track map; `closed_links` default: every link with a possession."""
    closed = {p.link for p in scenario.possessions} if closed_links is None else set(closed_links)
    pos = layout_positions(scenario)
    groups, labels = _link_drawing(scenario, pos, closed)
    fig = go.Figure()
    for trace in _link_traces(groups):
        fig.add_trace(trace)
    fig.add_trace(labels.trace())
    for trace in _node_traces(scenario, pos):
        fig.add_trace(trace)
    apply_layout(fig, f"{plot_text(scenario.name)} — network", False)
    ys = [y for _, y in pos.values()]
    fig.update_xaxes(title="km", showgrid=True, zeroline=False, mirror=False)
    fig.update_yaxes(visible=False, range=[min(ys) - 0.9, max(ys) + 0.8])
    return fig


@dataclass
class _LinkLabels:
    """One text label per link (where it sits, its text, hover and text position)."""

    x: list[float] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    text: list[str] = field(default_factory=list)
    hover: list[str] = field(default_factory=list)
    position: list[str] = field(default_factory=list)

    def trace(self) -> go.Scatter:
        return go.Scatter(
            x=self.x,
            y=self.y,
            mode="text",
            text=self.text,
            textposition=self.position,
            textfont=dict(size=11, color="#55606b"),
            hovertext=self.hover,
            hoverinfo="text",
            showlegend=False,
            meta="link_labels",
        )


def _link_drawing(
    scenario: Scenario, pos: dict, closed: set[str]
) -> tuple[dict[str, tuple[list, list]], _LinkLabels]:
    """The links' polylines by style (main, siding, crossover, closed) and their labels;
    a second track between two nodes is a loop beside the first."""
    groups: dict[str, tuple[list, list]] = {k: ([], []) for k in [*LINK_STYLE, "closed"]}
    labels = _LinkLabels()
    seen: dict[frozenset, int] = {}
    span = max(x for x, _ in pos.values()) - min(x for x, _ in pos.values()) or 1.0
    for link in sorted(scenario.links, key=lambda lk: lk.kind == "siding"):
        pair = frozenset((link.from_, link.to))
        nth = seen.get(pair, 0)
        seen[pair] = nth + 1
        p, q = pos[link.from_], pos[link.to]
        if nth == 0:
            xs, ys = [p[0], q[0]], [p[1], q[1]]
        else:
            xs, ys = _loop(p, q, 0.3 * ((nth + 1) // 2) * (1 if nth % 2 else -1))
        key = "closed" if link.id in closed else link.kind
        groups[key][0].extend([*xs, None])
        groups[key][1].extend([*ys, None])
        mid = len(xs) // 2
        cap = f" · ×{link.capacity}" if link.capacity > 1 else ""
        back = f"/{link.back_min:g}" if link.back_min != link.run_min else ""
        nudge = 0 if p[1] == q[1] else 0.015 * span  # beside a slanted spur, not on it
        labels.x.append(((xs[0] + xs[-1]) / 2 if nth == 0 else xs[mid]) + nudge)
        labels.y.append((ys[0] + ys[-1]) / 2 if nth == 0 else ys[mid])
        shut = " · closed" if link.id in closed else ""
        name = plot_text(link.id)
        labels.text.append(f"{name}<br>{link.run_min:g}{back} min{cap}{shut}")
        labels.position.append("top center" if p[1] == q[1] else "middle right")
        labels.hover.append(
            f"<b>{name}</b> ({link.kind}{', CLOSED' if link.id in closed else ''})<br>"
            f"{plot_text(link.from_)} → {plot_text(link.to)}: {link.run_min:g} min, "
            f"back {link.back_min:g} min<br>"
            f"capacity {link.capacity}"
        )
    return groups, labels


def _link_traces(groups: dict[str, tuple[list, list]]) -> list[go.Scatter]:
    """One line trace per link style that has links; closed links dashed red."""
    names = {"main": "Main line", "siding": "Siding", "crossover": "Crossover"}
    out = []
    for key, (xs, ys) in groups.items():
        if not xs:
            continue
        style = LINK_STYLE.get(key, dict(color=POSSESSION_COLOR, width=4, dash="dash"))
        out.append(
            go.Scatter(
                x=xs,
                y=ys,
                mode="lines",
                line=style,
                name=names.get(key, "Closed by possession"),
                meta=key,
                hoverinfo="skip",
            )
        )
    return out


def _node_traces(scenario: Scenario, pos: dict) -> list[go.Scatter]:
    """One marker trace per node kind present, each node labelled beside it."""
    names = {"station": "Station", "junction": "Junction", "loadout": "Load-out"}
    out = []
    for kind, style in NODE_STYLE.items():
        nodes = [n for n in scenario.nodes if n.kind == kind]
        if not nodes:
            continue
        out.append(
            go.Scatter(
                x=[pos[n.id][0] for n in nodes],
                y=[pos[n.id][1] for n in nodes],
                mode="markers+text",
                marker=style,
                text=[_node_label(n) for n in nodes],
                textposition=[_label_side(scenario, pos, n.id) for n in nodes],
                textfont=dict(size=13, color=INK),
                hovertext=[_node_hover(n) for n in nodes],
                hoverinfo="text",
                name=names[kind],
                meta=kind,
            )
        )
    return out


def _label_side(scenario: Scenario, pos: dict, node: str) -> str:
    """Label below a node, unless a link leaves it downwards or it sits above the line."""
    y = pos[node][1]
    down = any(
        pos[lk.to if lk.from_ == node else lk.from_][1] < y
        for lk in scenario.links
        if node in (lk.from_, lk.to)
    )
    return "top center" if down or y > 0 else "bottom center"


def _node_label(n) -> str:
    name = plot_text(n.id)
    if n.kind == "station":
        return f"<b>{name}</b><br>{n.tracks} track{'s' if n.tracks > 1 else ''}"
    if n.kind == "loadout":
        return f"<b>{name}</b><br>load {n.loading_min:g} min · loop {n.loop_capacity}"
    return name


def _node_hover(n) -> str:
    details = {
        "station": f"station, {n.tracks} track(s)",
        "junction": "junction",
        "loadout": f"load-out, loading {n.loading_min:g} min, loop holds {n.loop_capacity}",
    }
    return f"<b>{plot_text(n.id)}</b> · km {n.km:g}<br>{details[n.kind]}"
