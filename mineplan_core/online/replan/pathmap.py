"""Schedule rows -> the candidate arcs of a time-space network that reproduce them.

The online cycle needs this twice: to *force* a train's committed movements in
the new model (forbid everything else over their span), and to carry the last
published plan into the new model as a warm start. Rows are matched by place and
step (places by the ids of `network.py`), so the mapping survives a rebuilt
network; it stops at the first row the new candidates cannot reproduce.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field, replace

import numpy as np

from ...model.network import LOAD, WAIT
from ...model.timespace import COMPLETE, HORIZON, MOVING, START, TimeSpace
from ..state import Move


class _Keyed:
    """Candidate indices by (leg, place, step), looked up like a dict's `get`: sorted
    keys and a binary search. (Dicts of every candidate, built in Python, took 0.2 s
    of a 2-s cycle on a congested line, twice a cycle; a cycle looks up a few hundred.)"""

    def __init__(self, ts: TimeSpace, pick, place, many: bool):
        idx = np.flatnonzero(pick)
        self._width, self._steps = ts.net.n_places + 2, ts.n_steps + 2
        keys = self._key(ts.cand.leg[idx], place[idx], ts.cand.t0[idx])
        order = np.argsort(keys, kind="stable")  # equal keys keep the candidates' order
        self._keys, self._idx, self._many = keys[order], idx[order], many

    def _key(self, leg, place, t0):
        return (np.asarray(leg, dtype=np.int64) * self._width + place + 1) * self._steps + t0

    def get(self, key: tuple, default=None):
        """All candidates of `key` (a list; moves), or the last one (the others)."""
        leg, place, t0 = key if len(key) == 3 else (key[0], -1, key[1])
        k = int(self._key(leg, place, t0))
        lo, hi = np.searchsorted(self._keys, [k, k + 1])
        if lo == hi:
            return default
        return self._idx[lo:hi].tolist() if self._many else int(self._idx[hi - 1])

    def __getitem__(self, key: tuple):
        found = self.get(key)
        if found is None:
            raise KeyError(key)
        return found


class CandidateIndex:
    """Lookups of a time-space network's candidates by (leg, place, step)."""

    def __init__(self, ts: TimeSpace):
        self.ts = ts
        c = ts.cand
        none = np.full(len(c), -1, dtype=np.int64)  # start/complete: keyed by (leg, step)
        # a cut move too: a committed run the plan's end cuts off
        self.moves = _Keyed(ts, np.isin(c.kind, MOVING), c.src, many=True)
        self.start = _Keyed(ts, c.kind == START, none, many=False)
        self.complete = _Keyed(ts, c.kind == COMPLETE, none, many=False)
        self.horizon = _Keyed(ts, c.kind == HORIZON, c.src, many=False)
        self.by_train: dict[str, list[int]] = defaultdict(list)
        for leg in ts.legs:
            self.by_train[leg.train].append(leg.index)

    def place(self, node: str, leaving: bool) -> int:
        net = self.ts.net
        return net.departure_place(node) if leaving else net.arrival_place(node)


@dataclass
class Mapped:
    """The candidates found for a train's rows, and where the mapping stopped."""

    chosen: list[int] = field(default_factory=list)
    leg_pos: int = 0  # index into the train's legs of the leg in progress
    place: int = -1
    t: int = 0
    ok: bool = True  # every row was reproduced
    finished: bool = False  # the train's last leg completed


def _run_path(ix: CandidateIndex, leg: int, place: int, t: int, m: Move) -> list[int] | None:
    """Candidates of one run row: moves on its link from (place, t) to its end."""
    net = ix.ts.net
    link = net.link_ids.index(m.resource)
    # a run ends at its node's arrival place, or, passing a load-out it does not stop
    # at, at its exit (the corridor of the leg keeps only the one that fits it)
    targets = None if m.to_node is None else {ix.place(m.to_node, leaving=False),
                                              ix.place(m.to_node, leaving=True)}  # fmt: skip
    failed: set[tuple[int, int]] = set()

    def search(p: int, k: int) -> list[int] | None:
        if k == m.end:
            return [] if targets is None or p in targets else None
        if k > m.end or (p, k) in failed:
            return None
        for i in ix.moves.get((leg, p, k), []):
            a = int(ix.ts.cand.arc[i])
            if net.arc_link[a] != link:
                continue
            rest = search(int(ix.ts.cand.dst[i]), int(ix.ts.cand.t1[i]))
            if rest is not None:
                return [i, *rest]
        failed.add((p, k))
        return None

    return search(place, t)


def stand(ix: CandidateIndex, leg: int, place: int, t0: int, t1: int) -> list[int] | None:
    """Waiting candidates at `place` for the steps t0 .. t1 - 1."""
    out = []
    net = ix.ts.net
    for k in range(t0, t1):
        moves = ix.moves.get((leg, place, k), [])
        hit = [i for i in moves if net.arc_kind[ix.ts.cand.arc[i]] == WAIT]
        if not hit:
            return None
        out.append(hit[0])
    return out


def map_rows(ix: CandidateIndex, train: str, begin: Mapped, rows: list[Move]) -> Mapped:
    """Extend `begin` (a train's position in the model) along `rows`, in time order."""
    ts, c = ix.ts, ix.ts.cand
    legs = ix.by_train[train]
    out = Mapped(list(begin.chosen), begin.leg_pos, begin.place, begin.t, begin.ok, begin.finished)
    net = ts.net
    for m in rows:
        if out.finished or out.leg_pos >= len(legs):
            break
        leg = legs[out.leg_pos]
        got: list[int] | None = []
        if m.activity == "wait" and m.start < out.t:
            # a wait inside a dwell the start arc already stands: only the rest is waiting
            if m.end <= out.t:
                continue
            m = replace(m, start=out.t)
        if m.start > out.t:
            got = stand(ix, leg, out.place, out.t, m.start)
        elif m.start < out.t:
            got = None
        if got is not None and m.activity == "run":
            path = _run_path(ix, leg, out.place, m.start, m)
            got = None if path is None else got + path
        elif got is not None and m.activity == "load":
            hit = [
                i
                for i in ix.moves.get((leg, out.place, m.start), [])
                if net.arc_kind[c.arc[i]] == LOAD
            ]
            got = got + hit[:1] if hit and int(c.t1[hit[0]]) <= m.end else None
            if got is not None and int(c.t1[got[-1]]) < m.end:  # a slow loading: wait it out
                p_out = int(c.dst[got[-1]])
                more = stand(ix, leg, p_out, int(c.t1[got[-1]]), m.end)
                got = None if more is None else got + more
        elif got is not None and m.activity == "wait":
            more = stand(ix, leg, out.place, m.start, m.end)
            got = None if more is None else got + more
        if got is None:
            out.ok = False
            return out
        out.chosen += got
        if got:
            out.place, out.t = int(c.dst[got[-1]]), int(c.t1[got[-1]])
        _leg_ends(ix, train, out)
    return out


def _leg_ends(ix: CandidateIndex, train: str, out: Mapped) -> None:
    """Complete the leg in progress if it reached its destination; chain the next one."""
    legs = ix.by_train[train]
    while out.leg_pos < len(legs) and out.place == ix.ts.legs[legs[out.leg_pos]].dest:
        leg = legs[out.leg_pos]
        done = ix.complete.get((leg, out.t))
        if done is None:
            out.ok = False
            return
        out.chosen.append(done)
        out.leg_pos += 1
        if out.leg_pos == len(legs):
            out.finished = True
            return
        nxt = ix.start.get((legs[out.leg_pos], out.t))
        if nxt is None:
            out.ok = False
            return
        out.chosen.append(nxt)
        # a leg with a dwell starts by standing it: its start arc reaches the origin at
        # arrival + dwell (model/timespace.py), and the rows' waits until then are in it
        out.t = int(ix.ts.cand.t1[nxt])


def begin_pending(ix: CandidateIndex, train: str, node: str, start: int) -> Mapped:
    """A train departing `node` at step `start` (its first leg's start arc)."""
    legs = ix.by_train[train]
    i = ix.start.get((legs[0], start))
    if i is None:
        return Mapped(ok=False)
    return Mapped([i], 0, ix.place(node, leaving=True), start)


def begin_portal(ix: CandidateIndex, train: str, arrive: int) -> Mapped:
    """A portal train: its one-step first leg from the portal, arriving at step `arrive`."""
    c = ix.ts.cand
    legs = ix.by_train[train]
    first = legs[0]
    s = ix.start.get((first, arrive - 1))
    if s is None:
        return Mapped(ok=False)
    moves = [i for i in ix.moves.get((first, int(c.dst[s]), arrive - 1), []) if c.t1[i] == arrive]
    if not moves:
        return Mapped(ok=False)
    out = Mapped([s, moves[0]], 0, int(c.dst[moves[0]]), arrive)
    _leg_ends(ix, train, out)
    if out.leg_pos == 0:
        out.ok = False
    return out
