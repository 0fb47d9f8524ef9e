"""How far a cycle plans: the lookahead asked for, extended until a train can make its next hop.

The simulator authorises whole hops only (hold point to hold point: a hop the
plan's end cuts off is not started), and the cycle plans whole hops only
(`adjust.py`). A lookahead shorter than a hop would then leave a train no
departure it can ever be given: it stands at its origin all shift. So the plan
of a cycle reaches at least

    freeze + cycle + 2 x longest hop + longest loading

minutes ahead: a train ready at the end of the freeze window, in the cycle that
follows, loads if it has to, lets an opposing train clear its next hop and then
runs that hop, all inside the plan. A longer lookahead is kept as it is; a
shorter one is extended for every train (one time-space model has one horizon)
and the replay says so once.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

from ...model.scenario import Scenario
from ...results.kpis import run_time_min


@dataclass(frozen=True)
class Lookahead:
    """The lookahead asked for and the one the cycles use (minutes), and why if they differ."""

    asked_min: float
    used_min: float
    longest_hop_min: float

    @property
    def extended(self) -> bool:
        return self.used_min > self.asked_min + 1e-9

    def sentence(self) -> str:
        return (
            f"lookahead {self.asked_min:g} min cannot hold a train's next hop (the longest hop "
            f"takes {self.longest_hop_min:g} min): the cycles plan {self.used_min:g} min ahead"
        )


def longest_hop_min(s: Scenario) -> float:
    """The longest of the shortest runs between two hold points with only junctions between."""
    holds = {n.id for n in s.nodes if n.kind != "junction"}
    # per direction, the quickest link between two nodes (a main line beside its siding)
    quickest: dict[str, dict[str, float]] = {}
    # one train of each class: the slowest class's hop must fit (issue 21)
    kinds = list({t.class_: t.id for t in s.trains}.values()) or [None]
    for link in s.links:
        for a, b in ((link.from_, link.to), (link.to, link.from_)):
            t = max(run_time_min(s, link.id, a, train=k) for k in kinds)
            row = quickest.setdefault(a, {})
            row[b] = min(row.get(b, t), t)
    longest = 0.0
    for h in sorted(holds):
        best = {h: 0.0}
        heap = [(0.0, h)]
        while heap:  # Dijkstra that stops at every hold point (a hop ends there)
            d, u = heapq.heappop(heap)
            if d > best[u]:
                continue
            if u != h and u in holds:
                longest = max(longest, d)
                continue
            for v, t in quickest.get(u, {}).items():
                if d + t < best.get(v, float("inf")):
                    best[v] = d + t
                    heapq.heappush(heap, (d + t, v))
    return longest


def cycle_lookahead(
    s: Scenario, asked_min: float, cycle_min: float, freeze_min: float
) -> Lookahead:
    """The lookahead the cycles of this shift use (see the module's formula)."""
    hop = longest_hop_min(s)
    loading = max((n.loading_min for n in s.nodes if n.kind == "loadout"), default=0.0)
    loading = max([loading, *(s.loading_min(t.id, n.id) for t in s.trains for n in s.nodes
                              if n.kind == "loadout")])  # fmt: skip
    need = freeze_min + cycle_min + 2 * hop + loading
    return Lookahead(asked_min, max(asked_min, need), hop)
