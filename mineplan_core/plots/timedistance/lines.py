"""The drawn lines of the time-distance chart: each train's polyline per panel, its
wait and loading bars, where each place and track is drawn, and the label thinning."""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

from ...model.scenario import Scenario
from ...results.kpis import fmt_time, run_time_min
from ..labels import thin_labels
from ..text import plot_text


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


def node_id(value) -> str | None:
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else value


class Line:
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
    a, z = node_id(row.from_node), node_id(row.to_node)
    t0, t1 = float(row.start_min), float(row.end_min)
    ya = pos.get(a)
    other = link.to if a == link.from_ else link.from_
    y_other = pos.get(z or other)
    nominal = run_time_min(scenario, link.id, a, train=row.train)  # in its class's time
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
        and dur >= (half := run_time_min(scenario, link.id, a, to_middle=True, train=row.train))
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


@dataclass
class TrainLines:
    """One train's drawing: its polyline, its waits per panel and its loading bars."""

    main: dict[int, Line]
    waits: dict[int, Line]
    loads: Line


def train_lines(scenario, tid, rows, pos, lanes, n_panels, shift_start) -> TrainLines:
    """The points of one train's schedule rows (sorted by time), panel by panel."""
    drawn = TrainLines(
        main={lane: Line() for lane in range(n_panels)},
        waits={lane: Line() for lane in range(n_panels)},
        loads=Line(),
    )
    legs_seen: set = set()
    for row in rows.itertuples():
        t0, t1 = float(row.start_min), float(row.end_min)
        a, z = node_id(row.from_node), node_id(row.to_node)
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


#: and of the km axis to a label kept already (each train keeps its first one)
LABEL_GAP = 0.025


def thin_train_labels(drawings: dict[str, TrainLines], dx: float, dy: float) -> None:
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
