"""The validator's shared record: the scenario's lookups, the violations found and
the occupations gathered from the rows (judged together in `resources.py`)."""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass, field

from ...model.scenario import Link, Node, Scenario, Train
from .report import Violation
from .rows import TOL, Row


@dataclass
class Replay:
    """The scenario's lookups, the violations found and the occupations gathered."""

    s: Scenario
    #: an executed shift: a disturbed train really ran slower than its run time
    runs_may_be_slow: bool = False
    out: list[Violation] = field(default_factory=list)
    # link -> (start, end, direction, train): +1 from->to, -1 back, 0 unknown
    runs: dict[str, list[tuple[float, float, int, str]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    loads: dict[str, list[tuple[float, float, str]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    visits: dict[str, list[tuple[float, float, str]]] = field(
        default_factory=lambda: defaultdict(list)
    )

    def __post_init__(self) -> None:
        self.nodes: dict[str, Node] = {n.id: n for n in self.s.nodes}
        self.links = {link.id: link for link in self.s.links}
        self.trains: dict[str, Train] = {tr.id: tr for tr in self.s.trains}
        self.end = self.s.plan_end_min

    def add(self, kind: str, train: str, resource: str, start: float, end: float, msg: str):
        """Record one violation."""
        self.out.append(Violation(kind, train, resource, start, end, msg))

    def run_need(self, train: str, link: Link, forward: bool) -> float:
        """Minutes `train` takes on `link` (its class's time, `Scenario.run_min`); a train
        the scenario lacks (reported as unknown_train) at the link's own time."""
        if train in self.trains:
            return self.s.run_min(train, link.id, forward)
        return link.run_min if forward else link.back_min

    def loading_need(self, train: str, node: Node) -> float:
        """Minutes `train` loads at load-out `node` (its class's time)."""
        if train in self.trains:
            return self.s.loading_min(train, node.id)
        return node.loading_min

    def of_class(self, train: str) -> str:
        """' (class C)' for a train of a class, for a message; '' otherwise."""
        cls = self.trains[train].class_ if train in self.trains else None
        return "" if cls is None else f" (class {cls})"

    def at_end(self, minute: float) -> bool:
        """Is `minute` the plan's end (where unfinished journeys are cut off)?"""
        return abs(minute - self.end) <= TOL

    def in_steps(self, minutes: float) -> float:
        """`minutes` rounded up to whole time steps, as the planner runs them (at least
        one step: no move takes no time)."""
        g = self.s.time_step_min
        return max(1, math.ceil(minutes / g - 1e-9)) * g

    def cannot_depart(self, train: Train) -> bool:
        """Does `train` depart after the plan's last step (the plan cannot reach it)?"""
        g = self.s.time_step_min
        return math.ceil(train.depart_min / g - 1e-9) * g > self.end + TOL


def by_leg(rows: list[Row]) -> dict[int, list[Row]]:
    """A train's rows by leg number, in order."""
    legs: dict[int, list[Row]] = {}
    for r in rows:
        legs.setdefault(r.leg, []).append(r)
    return legs


def gather_visits(v: Replay, train_id: str, rows: list[Row], stays: bool = False) -> None:
    """Turn a train's rows into closed node visits [arrive, depart]; with `stays` (a
    train cancelled at a station) its last visit lasts to the plan's end."""
    visits: list[list] = []  # [node, arrive, depart]

    def at(node: str, arrive: float, depart: float, stay: bool) -> None:
        """Be at `node` over [arrive, depart]; `stay` continues the current visit."""
        if stay and visits and visits[-1][0] == node:
            visits[-1][2] = max(visits[-1][2], depart)
        else:
            visits.append([node, arrive, max(arrive, depart)])

    for i, r in enumerate(rows):
        if r.activity in ("wait", "load"):
            at(r.resource, r.start, r.end, stay=True)
        else:  # a run (or an unknown activity) moves from_node -> to_node
            at(r.from_node, r.start, r.start, stay=i > 0)
            if r.to_node:  # empty: still on the link at the plan's end
                at(r.to_node, r.end, r.end, stay=False)
    if stays and visits:
        visits[-1][2] = max(visits[-1][2], v.end)
    for node, arrive, depart in visits:
        v.visits[node].append((arrive, depart, train_id))
