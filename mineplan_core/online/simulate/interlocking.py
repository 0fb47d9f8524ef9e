"""The simulator's interlocking: who holds which resource when, and is a move safe.

It keeps exactly the occupations the validator checks (`validate.py`), in steps:
runs on links over [start, end) with their direction, visits to nodes over the
closed [arrive, depart] (open-ended while a train stands and has no authority to
leave), loadings over [start, end), and link closures. A movement is booked only
if it breaks none of the validator's rules against everything booked before it,
so an executed shift is conflict-free by construction (and validated anyway).

Nothing past the shift's end (`end`, the plan's last step) is a conflict: the
validator judges the shift up to there, and a plan's runs are cut there.

Bookings can be made tentatively (`begin`, then `commit` or `undo`): booking a
movement together with the departures it relies on is all or nothing.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass

from ...model.scenario import Scenario

INF = 10**12

#: a train's planned end of its open-ended visit (None: none planned, it stays)
PlannedEnd = Callable[[str], int | None]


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
        self.end = scenario.n_steps
        self.runs: dict[str, list[tuple[int, int, int, str]]] = defaultdict(list)
        self.visits: dict[str, list[list]] = defaultdict(list)  # [train, start, end|None]
        self.loads: dict[str, list[tuple[int, int, str]]] = defaultdict(list)
        self.closures: dict[str, list[tuple[int, int]]] = defaultdict(list)
        self._undo: list[Callable[[], object]] | None = None  # None: not tentative

    # ---- checks ------------------------------------------------------------------

    def run_conflict(self, link: str, direction: int, s: int, e: int, train: str):
        """Can `train` run on `link` (+1 from->to, -1 back) during [s, e)?"""
        if s >= self.end:
            return None
        e = min(e, self.end)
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

    def visit_conflict(
        self, node: str, s: int, e: int | None, train: str, planned: PlannedEnd | None = None
    ):
        """Can `train` be at `node` over [s, e] (e None: from s on, open-ended)? With
        `planned`, the others' open-ended visits end when `planned` says (a train
        standing leaves as planned), else they never end."""
        if s > self.end:
            return None
        spec = self.nodes[node]
        cap = {"station": spec.tracks, "junction": 1}.get(spec.kind, spec.loop_capacity)
        hi = self.end if e is None else min(e, self.end)
        others = []
        for t, a, b in self.visits.get(node, []):
            if t == train:
                continue
            if b is None:
                b = planned(t) if planned is not None else None
                b = INF if b is None else b
            if a <= hi and b >= s:
                others.append((a, b, t))
        peak = _peak(others, s, hi, closed=True)
        if len(peak) + 1 > cap:
            return Conflict("full", node, tuple(peak), max(b for a, b, t in others if t in peak))
        return None

    def open_stays(self, node: str, s: int, e: int | None, train: str) -> list[str]:
        """Trains other than `train` standing at `node` without authority to leave, since
        a time up to e: those whose planned departure a visit over [s, e] may rely on."""
        hi = self.end if e is None else min(e, self.end)
        return [t for t, a, b in self.visits.get(node, []) if t != train and b is None and a <= hi]

    def load_conflict(self, node: str, s: int, e: int, train: str):
        """Is the loader of `node` free during [s, e)?"""
        if s >= self.end:
            return None
        e = min(e, self.end)
        busy = [x for x in self.loads.get(node, []) if x[2] != train and s < x[1] and e > x[0]]
        if busy:
            return Conflict("loader", node, tuple(x[2] for x in busy), max(x[1] for x in busy))
        return None

    def direction(self, link: str, from_node: str | None) -> int:
        return 1 if from_node == self.links[link].from_ else -1

    # ---- bookings ----------------------------------------------------------------

    def _add(self, table: list, item) -> None:
        table.append(item)
        if self._undo is not None:
            self._undo.append(table.pop)

    def book_run(self, link: str, direction: int, s: int, e: int, train: str) -> None:
        if s < self.end:
            self._add(self.runs[link], (s, min(e, self.end), direction, train))

    def book_load(self, node: str, s: int, e: int, train: str) -> None:
        if s < self.end:
            self._add(self.loads[node], (s, min(e, self.end), train))

    def open_visit(self, node: str, s: int, train: str, e: int | None = None) -> list | None:
        """Book a visit (None: it begins after the shift's end, nothing to book)."""
        if s > self.end:
            return None
        visit = [train, s, e]
        self._add(self.visits[node], visit)
        return visit

    def close_visit(self, node: str, t: int, train: str) -> None:
        """End `train`'s open-ended visit to `node` at t."""
        for v in self.visits.get(node, []):
            if v[0] == train and v[2] is None:
                v[2] = t
                if self._undo is not None:
                    self._undo.append(lambda v=v: v.__setitem__(2, None))
                return

    def add_closure(self, link: str, start: int, end: int) -> tuple[int, int] | None:
        """Close `link`; the closure starts once trains booked over it have cleared."""
        busy = [r[1] for r in self.runs.get(link, []) if r[1] > start and r[0] < end]
        start = max([start, *busy])
        if start >= end:
            return None
        self.closures[link].append((start, end))
        return start, end

    # ---- tentative bookings ----------------------------------------------------------

    def begin(self) -> None:
        """From now on, bookings are tentative until `commit` (kept) or `undo` (gone)."""
        self._undo = []

    def commit(self) -> None:
        self._undo = None

    def undo(self) -> None:
        """Take back every booking since `begin`, latest first."""
        for step in reversed(self._undo or []):
            step()
        self._undo = None
