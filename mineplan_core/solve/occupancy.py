"""How full every limited thing is at every step, counted exactly as the formulation does.

Prioritised planning places trains one at a time around the trains already
placed; it needs, for every space arc and start step, "would this move still
fit?". The answer follows the formulation's capacity rows one for one
(`formulation.py`), so a plan built here is feasible in every model that holds
its movements:

* node capacity: a move into a place counts in its group at the step it arrives
  (waits included), a first leg's start counts at its origin, a loading holds its
  load-out's loop over (t0, t1] (to the plan's end when cut off), a train
  cancelled at a station holds its track from then to the plan's end;
* track capacity: a move holds each resource of its arc over (t0, t1];
* direction: on a link of capacity > 1, opposing moves (siding waits included)
  never share a step.

A move lasts its leg's train class's steps (`Expansion.steps_of`); a dwell is a
route's explicit waits, counted as any wait.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ..model.expansion import Expansion
from ..model.network import LOAD
from ..model.routes import Route
from ..model.timespace import CANCEL, CUT


class Fullness(NamedTuple):
    """`Occupancy.fullness`: per resource, loop being loaded in and (directional link,
    direction) the first full step among j .. until at or after each step j = since ..
    until + 1 (column j - since; `NEVER` where there is none; the extra last row is
    never full: "no such resource"), and per place group where it is full."""

    since: int
    until: int
    res: np.ndarray  # (resources + 1, until + 2 - since)
    grp_full: np.ndarray  # (groups, n + 2): the group is full at that step
    grp_ahead: np.ndarray  # (groups, n + 2 + the longest move): step n + 1's beyond it
    loads: np.ndarray  # (load-out loops + 1, until + 2 - since): `Occupancy.load_groups`
    dirs: np.ndarray  # (2 x directional links + 1, until + 2 - since): forward, backward
    last_full: np.ndarray  # per group: its last full step since .. n (-1: none)


#: "no full step ahead": later than any move could end (steps are int32 here: half the
#: memory a look-out's reads go through)
NEVER = 2**30


def _next_full(full: np.ndarray, since: int, until: int) -> np.ndarray:
    """(rows + 1, until + 2 - since): the first step among j .. until where `full` (rows,
    n + 2) holds, for j = since .. until + 1; `NEVER` where there is none."""
    rows, width = full.shape[0], max(until + 1 - since, 0)  # none: a train after the end
    out = np.full((rows + 1, width + 1), NEVER, dtype=np.int32)
    at = np.arange(since, since + width, dtype=np.int32)
    steps = np.where(full[:, since : since + width], at, np.int32(NEVER))
    out[:rows, :-1] = np.minimum.accumulate(steps[:, ::-1], axis=1)[:, ::-1]
    return out


class Occupancy:
    """Counts per (resource, step), (place group, step) and (link, step, direction)."""

    def __init__(self, exp: Expansion):
        net, n = exp.net, exp.n_steps
        if n + 2 + max(int(s.max(initial=1)) for s in net.class_steps) >= NEVER:
            raise ValueError(f"a plan of {n} steps is longer than Occupancy can count")
        self.exp, self.n = exp, n
        self.res_cap = np.array([r.capacity for r in net.resources], dtype=np.int64)
        self.grp_cap = np.array([g.capacity for g in net.groups], dtype=np.int64)
        self.res = np.zeros((len(net.resources), n + 2), dtype=np.int64)
        self.grp = np.zeros((len(net.groups), n + 2), dtype=np.int64)
        self.dir = np.zeros((len(net.link_ids), n + 2, 2), dtype=np.int64)
        self.place_group = np.array([p.group for p in net.places], dtype=np.int64)
        width = max((len(r) for r in net.arc_resources), default=0)
        self.arc_res = np.full((net.n_arcs, max(width, 1)), -1, dtype=np.int64)
        for a, rs in enumerate(net.arc_resources):
            self.arc_res[a, : len(rs)] = rs
        directional = np.zeros(len(net.link_ids), dtype=bool)
        directional[net.direction_links] = True
        link = np.maximum(net.arc_link, 0)
        self.arc_dir_link = np.where((net.arc_link >= 0) & directional[link] & (net.arc_dir != 0),
                                     net.arc_link, -1)  # fmt: skip
        self.arc_side = (net.arc_dir < 0).astype(np.int64)  # 0 forward, 1 backward
        self.is_load = net.arc_kind == LOAD
        # the rows `fullness` reads ahead in, per arc (-1: none, its never-full row):
        # the loops being loaded in, and each direction of the directional links
        self.load_groups = np.unique(self.place_group[net.arc_from[self.is_load]])
        row = np.searchsorted(self.load_groups, self.place_group[net.arc_from])
        self.arc_load_row = np.where(self.is_load, row, -1)
        self.dir_links = np.unique(self.arc_dir_link[self.arc_dir_link >= 0])
        along = np.searchsorted(self.dir_links, self.arc_dir_link)
        row = self.arc_side * len(self.dir_links) + along
        self.arc_dir_row = np.where(self.arc_dir_link >= 0, row, -1)
        self.longest = max((int(s.max(initial=1)) for s in net.class_steps), default=1)

    # ---- booking ---------------------------------------------------------------------

    def book(self, r: Route, sign: int = 1) -> None:
        """Add (sign=-1: remove) one leg's route to the counts."""
        if r.start is None:
            return
        exp = self.exp
        if exp.legs[r.leg].is_first:
            self.grp[self.place_group[exp.legs[r.leg].origin], r.start] += sign
        arc_steps = exp.steps_of(r.leg)
        for a, t0 in zip(r.arcs.tolist(), r.t0.tolist(), strict=True):
            self._hold(a, t0, t0 + int(arc_steps[a]), sign, arrives=True)
        if r.end == CUT:
            self._hold(r.end_arc, r.end_step, self.n, sign, arrives=False)
        elif r.end == CANCEL:  # it stands at its station, on its track, to the end
            self.grp[self.place_group[r.end_place], r.end_step + 1 : self.n + 1] += sign

    def book_plan(self, plan, sign: int = 1) -> None:
        for r in plan:
            self.book(r, sign)

    def _hold(self, a: int, t0: int, t1: int, sign: int, arrives: bool) -> None:
        net = self.exp.net
        for res in self.arc_res[a]:
            if res >= 0:
                self.res[res, t0 + 1 : t1 + 1] += sign
        if arrives:
            self.grp[self.place_group[net.arc_to[a]], t1] += sign
        if self.is_load[a]:  # mid-loading: standing in the loop
            inner_end = t1 if arrives else t1 + 1
            self.grp[self.place_group[net.arc_from[a]], t0 + 1 : inner_end] += sign
        link = self.arc_dir_link[a]
        if link >= 0:
            self.dir[link, t0 + 1 : t1 + 1, self.arc_side[a]] += sign

    # ---- what still fits ------------------------------------------------------------------

    def fullness(self, since: int = 0, until: int | None = None) -> Fullness:
        """Where the counts are full, from step `since` on (for `blocked`; compute once
        per train planned, from its earliest start: the counts change only by booking).
        Moves are read ahead up to step `until` (default: the plan's end, n + 1): a
        train's look-out needs only its own (`blocked` reads further when asked to)."""
        n = self.n
        until = n + 1 if until is None else min(until, n + 1)
        grp_full = self.grp >= self.grp_cap[:, None]
        opposing = self.dir[self.dir_links][:, :, ::-1] > 0  # one direction blocks the other
        later = grp_full[:, since : n + 1][:, ::-1]  # a cancellation is asked about from since
        last = n - later.argmax(axis=1) if later.shape[1] else -1
        return Fullness(
            since=since,
            until=until,
            res=_next_full(self.res >= self.res_cap[:, None], since, until),
            grp_full=grp_full,
            grp_ahead=np.concatenate([grp_full, np.repeat(grp_full[:, -1:], self.longest, 1)], 1),
            loads=_next_full(grp_full[self.load_groups], since, until),
            dirs=_next_full(np.concatenate([opposing[:, :, 0], opposing[:, :, 1]]), since, until),
            last_full=np.where(later.any(axis=1), last, -1),
        )

    def blocked(
        self,
        arcs: np.ndarray,
        cut: bool = False,
        prefix: Fullness | None = None,
        upto: int | None = None,
        since: int = 0,
        cls: int = 0,
    ) -> np.ndarray:
        """(len(arcs), upto + 1 - since): the move on arc a started at step t0 would not
        fit (cut=True: the move the plan's end cuts off, held up to step n); start steps
        since .. upto (default: the whole plan). A train asks only from its own earliest
        start: the work is its journey's, not the day's up to it. Moves last train
        class `cls`'s steps (0: no class). `prefix`: `fullness()` from `since` or before.

        A move started at t0 that holds something over steps (t0, t1] is blocked when
        the first full step of it at or after t0 + 1 is at most t1: per arc that is one
        row of `Fullness` read over consecutive columns (no per-step gathering)."""
        exp, n = self.exp, self.n
        net = exp.net
        full = prefix if prefix is not None else self.fullness(since)
        if since < full.since:
            raise ValueError(f"blocked from step {since}: the fullness starts at {full.since}")
        upto = n if upto is None else upto
        t0 = np.arange(since, upto + 1, dtype=np.int32)[None, :]
        d = net.steps_for(cls)[arcs].astype(np.int32)
        if full.until < min(n + 1, upto + int(d.max(initial=0))):  # asked beyond its reach
            full = self.fullness(full.since)
        # held up to step n + 1 at most (n when cut off); no step after n + 1 is ever
        # full, so a move not cut off is asked about up to t0 + d itself
        t1 = np.minimum(t0 + d[:, None], n) if cut else t0 + d[:, None]
        # columns of steps t0 + 1 in the Fullness rows (a missing row reads as never full)
        c0, c1 = since + 1 - full.since, upto + 2 - full.since
        out = exp.closed_for(cls)[arcs, since : upto + 1]
        if upto < since:
            return out
        for k in range(self.arc_res.shape[1]):
            out |= full.res[self.arc_res[arcs, k], c0:c1] <= t1
        if not cut:  # the place it arrives in is full at t1 (read along its row)
            dest = self.place_group[net.arc_to[arcs]]
            out |= sliding_window_view(full.grp_ahead, upto + 1 - since, axis=1)[dest, since + d]
        rows = self.arc_load_row[arcs]
        loads = np.flatnonzero(rows >= 0)
        if len(loads):  # (t0, t1) while loading; (t0, n] when cut
            last = t1[loads] if cut else np.minimum(t1[loads], n + 1) - 1
            out[loads] |= full.loads[rows[loads], c0:c1] <= last
        rows = self.arc_dir_row[arcs]
        if (rows >= 0).any():
            out |= full.dirs[rows, c0:c1] <= t1
        return out

    def cancel_blocked(self, places: np.ndarray, ks: np.ndarray, prefix: Fullness) -> np.ndarray:
        """Per (place, step) pair: a train standing at the place from that step (from
        `prefix.since` on) could not stay there to the plan's end (its group is full at
        some later step): no cancelling there."""
        return prefix.last_full[self.place_group[places]] > ks

    def start_blocked(self, place: int, prefix: Fullness | None = None) -> np.ndarray:
        """(n + 1,): a first leg could not start at `place` at that step (it is full);
        read from `prefix` (`fullness()`) when given."""
        g = self.place_group[place]
        if prefix is not None:
            return prefix.grp_full[g, : self.n + 1]
        return self.grp[g, : self.n + 1] >= self.grp_cap[g]
