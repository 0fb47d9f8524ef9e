"""The simulator's interlocking: who holds which resource when, and is a move safe.

It keeps exactly the occupations the validator checks (`validate.py`), in steps:
runs on links over [start, end) with their direction, visits to nodes over the
closed [arrive, depart] (open-ended while a train stands and has no authority to
leave), loadings over [start, end), and link closures. A movement is booked only
if it breaks none of the validator's rules against everything booked before it,
so an executed shift is conflict-free by construction (and validated anyway).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from ...model.scenario import Scenario

INF = 10**12


@dataclass(frozen=True)
class Conflict:
    """Why a movement cannot be booked: the rule, the resource and who is in the way."""

    kind: str  # closed | opposing | full | loader
    resource: str
    others: tuple[str, ...]
    until: int  # when the obstruction ends as far as known (INF: open-ended)


def _peak(intervals: list[tuple[int, int, str]], lo: int, hi: int, closed: bool) -> list[str]:
    """Trains of the largest set of `intervals` that share one instant of [lo, hi]."""
    best: list[str] = []
    points = [lo] + [a for a, _, _ in intervals if lo <= a <= hi]
    for p in points:
        if not closed and p >= hi and p != lo:
            continue
        inside = [t for a, b, t in intervals if a <= p and (p <= b if closed else p < b)]
        if len(inside) > len(best):
            best = inside
    return best


class Interlocking:
    """Occupation tables of one shift, and the checks a booking must pass."""

    def __init__(self, scenario: Scenario):
        self.links = {x.id: x for x in scenario.links}
        self.nodes = {n.id: n for n in scenario.nodes}
        self.runs: dict[str, list[tuple[int, int, int, str]]] = defaultdict(list)
        self.visits: dict[str, list[list]] = defaultdict(list)  # [train, start, end|None]
        self.loads: dict[str, list[tuple[int, int, str]]] = defaultdict(list)
        self.closures: dict[str, list[tuple[int, int]]] = defaultdict(list)

    # ---- checks ------------------------------------------------------------------

    def run_conflict(self, link: str, direction: int, s: int, e: int, train: str):
        """Can `train` run on `link` (+1 from->to, -1 back) during [s, e)?"""
        for cs, ce in self.closures.get(link, []):
            if s < ce and e > cs:
                return Conflict("closed", link, (), ce)
        spec = self.links[link]
        others = [r for r in self.runs.get(link, []) if r[3] != train and s < r[1] and e > r[0]]
        opposing = [r for r in others if r[2] != direction]
        if opposing:
            who = tuple(r[3] for r in opposing)
            return Conflict("opposing", link, who, max(r[1] for r in opposing))
        same = [(a, b, t) for a, b, d, t in others if spec.kind == "siding" or d == direction]
        peak = _peak(same, s, e, closed=False)
        if len(peak) + 1 > spec.capacity:
            return Conflict("full", link, tuple(peak), max(b for a, b, t in same if t in peak))
        return None

    def visit_conflict(self, node: str, s: int, e: int | None, train: str):
        """Can `train` be at `node` over [s, e] (e None: from s on, open-ended)?"""
        spec = self.nodes[node]
        cap = {"station": spec.tracks, "junction": 1}.get(spec.kind, spec.loop_capacity)
        hi = INF if e is None else e
        others = [
            (a, INF if b is None else b, t)
            for t, a, b in self.visits.get(node, [])
            if t != train and a <= hi and (b is None or b >= s)
        ]
        peak = _peak(others, s, hi, closed=True)
        if len(peak) + 1 > cap:
            return Conflict("full", node, tuple(peak), max(b for a, b, t in others if t in peak))
        return None

    def load_conflict(self, node: str, s: int, e: int, train: str):
        """Is the loader of `node` free during [s, e)?"""
        busy = [x for x in self.loads.get(node, []) if x[2] != train and s < x[1] and e > x[0]]
        if busy:
            return Conflict("loader", node, tuple(x[2] for x in busy), max(x[1] for x in busy))
        return None

    def direction(self, link: str, from_node: str | None) -> int:
        return 1 if from_node == self.links[link].from_ else -1

    # ---- bookings ----------------------------------------------------------------

    def book_run(self, link: str, direction: int, s: int, e: int, train: str) -> None:
        self.runs[link].append((s, e, direction, train))

    def book_load(self, node: str, s: int, e: int, train: str) -> None:
        self.loads[node].append((s, e, train))

    def open_visit(self, node: str, s: int, train: str, e: int | None = None) -> None:
        self.visits[node].append([train, s, e])

    def arrivals(self, node: str, trains) -> list[int]:
        """When each visit of these trains to `node` begins."""
        return [a for t, a, _ in self.visits.get(node, []) if t in trains]

    def visit_end(self, node: str, s: int, train: str) -> int | None:
        """When `train`'s visit to `node` from s ends (None: open-ended, or no such visit)."""
        return next((b for t, a, b in self.visits.get(node, []) if t == train and a == s), None)

    def close_visit(self, node: str, t: int, train: str) -> None:
        """End `train`'s open-ended visit to `node` at t."""
        for v in self.visits.get(node, []):
            if v[0] == train and v[2] is None:
                v[2] = t
                return

    def add_closure(self, link: str, start: int, end: int) -> tuple[int, int] | None:
        """Close `link`; the closure starts once trains booked over it have cleared."""
        busy = [r[1] for r in self.runs.get(link, []) if r[1] > start and r[0] < end]
        start = max([start, *busy])
        if start >= end:
            return None
        self.closures[link].append((start, end))
        return start, end
