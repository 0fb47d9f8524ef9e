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

import numpy as np

from ..model.expansion import Expansion
from ..model.network import LOAD
from ..model.routes import Route
from ..model.timespace import CANCEL, CUT


class Occupancy:
    """Counts per (resource, step), (place group, step) and (link, step, direction)."""

    def __init__(self, exp: Expansion):
        net, n = exp.net, exp.n_steps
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

    def full_prefix(self):
        """Prefix counts of full steps: P[x, k] = full steps of x among 0 .. k-1 (for
        `blocked`; compute once per train planned, the counts change only by booking)."""

        def prefix(full):
            return np.concatenate([np.zeros((full.shape[0], 1), dtype=np.int64),
                                   np.cumsum(full, axis=1)], axis=1)  # fmt: skip

        res = prefix(self.res >= self.res_cap[:, None])
        grp_full = self.grp >= self.grp_cap[:, None]
        grp = prefix(grp_full)
        opposing = self.dir[:, :, ::-1] > 0  # a move in one direction is blocked by the other
        return res, grp_full, grp, prefix(opposing[:, :, 0]), prefix(opposing[:, :, 1])

    def blocked(
        self,
        arcs: np.ndarray,
        cut: bool = False,
        prefix=None,
        upto: int | None = None,
        since: int = 0,
        cls: int = 0,
    ) -> np.ndarray:
        """(len(arcs), upto + 1 - since): the move on arc a started at step t0 would not
        fit (cut=True: the move the plan's end cuts off, held up to step n); start steps
        since .. upto (default: the whole plan). A train asks only from its own earliest
        start: the work is its journey's, not the day's up to it. Moves last train
        class `cls`'s steps (0: no class)."""
        exp, n = self.exp, self.n
        net = exp.net
        res_p, grp_full, grp_p, fwd_p, back_p = prefix or self.full_prefix()
        upto = n if upto is None else upto
        t0 = np.arange(since, upto + 1)[None, :]
        d = net.steps_for(cls)[arcs][:, None]
        t1 = np.minimum(t0 + d, n) if cut else np.minimum(t0 + d, n + 1)
        # prefix columns since + 1 .. the last step a move started at `upto` holds: only
        # those are gathered per arc (gathering whole-day rows per arc made every train
        # pay for the whole horizon, however short its look-out)
        first = since + 1
        top = int(t1.max(initial=since)) + 2
        lo, hi = t0 + 1 - first, t1 + 1 - first  # steps (t0, t1] as prefix indices
        out = exp.closed_for(cls)[arcs, since : upto + 1].copy()
        for k in range(self.arc_res.shape[1]):
            res = self.arc_res[arcs, k]
            has = res >= 0
            if has.any():
                rows = res_p[np.maximum(res, 0), first:top]
                hit = np.take_along_axis(rows, hi, 1) - np.take_along_axis(rows, lo, 1) > 0
                out |= hit & has[:, None]
        if not cut:
            dest = self.place_group[net.arc_to[arcs]]
            out |= grp_full[dest[:, None], np.minimum(t1, n + 1)]
        loads = self.is_load[arcs]
        if loads.any():
            rows = grp_p[self.place_group[net.arc_from[arcs]], first:top]
            inner_hi = hi if cut else t1 - first  # (t0, t1) while loading; (t0, n] when cut
            hit = np.take_along_axis(rows, inner_hi, 1) - np.take_along_axis(rows, lo, 1) > 0
            out |= hit & loads[:, None]
        link = self.arc_dir_link[arcs]
        directed = link >= 0
        if directed.any():
            side = self.arc_side[arcs]
            at = np.maximum(link, 0)
            rows = np.where((side == 0)[:, None], fwd_p[at, first:top], back_p[at, first:top])
            hit = np.take_along_axis(rows, hi, 1) - np.take_along_axis(rows, lo, 1) > 0
            out |= hit & directed[:, None]
        return out

    def stay_blocked(self, place: int) -> np.ndarray:
        """(n + 1,): a train standing at `place` from that step could not stay there
        to the plan's end (its group is full at some later step): no cancelling there."""
        g = self.place_group[place]
        full = self.grp[g, : self.n + 1] >= self.grp_cap[g]
        later = np.cumsum(full[::-1])[::-1]  # full steps from k on
        return np.concatenate([later[1:], [0]]) > 0

    def start_blocked(self, place: int) -> np.ndarray:
        """(n + 1,): a first leg could not start at `place` at that step (it is full)."""
        g = self.place_group[place]
        return self.grp[g, : self.n + 1] >= self.grp_cap[g]
