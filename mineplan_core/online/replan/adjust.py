"""The candidate adjustment of one cycle: committed movements, reservations, pins, stability.

Built by `cycle_adjustment` and applied by `solve.plan_scenario` before the model
is formed (`timespace.Adjustment`):

* a portal train's first leg is forced to its one arrival step;
* a train's forced movements (`Entry.forced`) are reproduced arc by arc: every
  other candidate of its legs that starts before they end is removed;
* a train does not move on its own before it is `ready` (a hold, a late train);
* other trains keep clear of reserved movements: the links and loader they hold
  (a slow loading's extra time included), the junctions they pass at the instant
  they pass them;
* pins and the stability costs (`pins.py`, `stability.py`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...model.network import LOAD, WAIT
from ...model.timespace import (
    CANCEL,
    COMPLETE,
    CUT,
    HORIZON,
    MOVE,
    MOVING,
    SKIP,
    START,
    Adjustment,
    TimeSpace,
)
from ..publish.stability import Reference, stability_costs
from .cycle_model import CycleModel, Entry
from .pathmap import CandidateIndex, Mapped, begin_pending, begin_portal, map_rows
from .pins import pin_forbids
from .terminal import held_costs


@dataclass
class AdjustNotes:
    """What the adjustment could not do, for the cycle report."""

    unforced: list[str] = field(default_factory=list)
    pins: list[str] = field(default_factory=list)


def begin(ix: CandidateIndex, e: Entry) -> Mapped:
    """Where a train's own movements start in the model."""
    if e.kind == "portal":
        return begin_portal(ix, e.train, e.arrive)
    start = e.start if e.start is not None else e.arrive
    return begin_pending(ix, e.train, e.node, start)


def forced_path(ix: CandidateIndex, e: Entry) -> Mapped:
    """The candidates reproducing the train's forced movements."""
    rows = [m for _, m in sorted(e.forced, key=lambda x: x[1].start)]
    return map_rows(ix, e.train, begin(ix, e), rows)


def _force(ts: TimeSpace, ix: CandidateIndex, e: Entry, forbid, notes: AdjustNotes) -> list:
    """Forbid what contradicts the train's committed movements; their candidates."""
    c = ts.cand
    legs = ix.by_train[e.train]
    if e.kind == "portal":
        first = c.leg == legs[0]
        keep = ((c.kind == START) | (c.kind == MOVE)) & (c.t0 == e.arrive - 1)
        keep |= (c.kind == COMPLETE) & (c.t0 == e.arrive)
        forbid |= first & ~keep
        legs = legs[1:]
    mine = np.isin(c.leg, legs)
    if e.kind == "pending" and e.start is not None:
        forbid |= (c.leg == legs[0]) & (c.kind == START) & (c.t0 != e.start)
    if e.forced or e.kind == "portal":
        path = forced_path(ix, e)
        if not path.ok:
            notes.unforced.append(e.train)
            return []
        chosen = np.zeros(len(c), dtype=bool)
        chosen[path.chosen] = True
        forbid |= mine & ~chosen & (c.t0 < e.free_at)
    if e.ready > e.free_at:
        kind = np.where(c.arc >= 0, ts.net.arc_kind[np.maximum(c.arc, 0)], -1)
        moving = (c.kind == MOVE) & (kind != WAIT)
        forbid |= mine & moving & (c.t0 < e.ready) & (c.t0 >= e.free_at)
        # a cut move is moving too; standing until the plan's end (HORIZON) or being
        # taken off at a station (CANCEL) is not, and must stay possible when the
        # train is ready only after the plan's end (else only skipping the whole
        # train is left, and a portal train standing there would vanish from the plan)
        forbid |= mine & (c.kind == CUT) & (c.t0 < e.ready) & (c.t0 >= e.free_at)
    return path.chosen if e.forced or e.kind == "portal" else []


def _reserve(ts: TimeSpace, ix: CandidateIndex, e: Entry, forbid) -> None:
    """Keep every other train off what `e`'s reserved movements hold."""
    c, net = ts.cand, ts.net
    # cut moves (the plan's end cuts them off) hold their link too
    others = ~np.isin(c.leg, ix.by_train[e.train]) & np.isin(c.kind, MOVING)
    arc = np.maximum(c.arc, 0)
    link_of = np.where(c.arc >= 0, net.arc_link[arc], -1)
    for a in e.reserved:
        if a.kind == "load":
            m = a.moves[0]
            g_in = net.arrival_place(m.resource)
            load = others & (net.arc_kind[arc] == LOAD) & (c.src == g_in)
            forbid |= load & (c.t0 < m.end) & (c.t1 > m.start)
            continue
        for k, m in enumerate(a.moves):
            li = net.link_ids.index(m.resource)
            forbid |= others & (link_of == li) & (c.t0 < m.end) & (c.t1 > m.start)
            if k < len(a.moves) - 1 and m.to_node is not None:
                p = net.arrival_place(m.to_node)
                forbid |= others & (c.dst == p) & (c.t1 == m.end)
    for node, lo, hi in e.held_arrivals:
        arriving = (c.dst == net.arrival_place(node)) & (c.src != c.dst)
        forbid |= others & arriving & (c.t1 >= lo) & (c.t1 <= hi)
        # nor leave at that instant (a train departing its depot is there only then)
        leaving = (c.src == net.departure_place(node)) & (c.src != c.dst)
        forbid |= others & leaving & (c.t0 == hi)


def _never_vanish(ts: TimeSpace, ix: CandidateIndex, model: CycleModel, forbid, extra) -> None:
    """No plan takes a train off the railway, which the railway cannot do.

    Offline, a train cancelled at a station leaves the plan (and the station);
    online it would still stand there, uncounted, so cancelling on the way is
    forbidden (a train not yet departed may still be cancelled: it never leaves).
    Skipping a train already on the line (or committed to leave) costs far more
    than any cancellation, so a plan drops one only if nothing else fits at all
    (standing where its commitments leave it always does, `warm.py`).
    """
    c = ts.cand
    forbid |= c.kind == CANCEL
    vanish = 100 * (model.scenario.weights.cancel + 1)
    for e in model.entries.values():
        if e.on_railway and e.train in ix.by_train:
            extra[(c.kind == SKIP) & (c.leg == ix.by_train[e.train][0])] += vanish


#: places a train may stand at when the plan ends: a hop's end (not a junction, not inside
#: a passing siding, which are on the way)
HOLD_PLACES = ("station", "loadout_in", "loadout_out")


def _whole_hops(ts: TimeSpace, ix: CandidateIndex, model: CycleModel, committed) -> np.ndarray:
    """The candidates that end the plan part-way through a hop, except committed ones.

    The simulator authorises whole hops only: a hop the plan's end cuts off is never
    started. Offered to the cycle, such a hop would be a departure that never
    happens, and it hides what lies beyond the plan's end (two opposing trains cut
    off on their way towards each other cost no more than two trains standing). So
    a cycle plans whole hops: a train's own movements end at a hold point, where
    it is charged rho for the rest of its journey (`expansion.horizon_cost`). A train
    committed up to the plan's end is left as its commitments leave it.
    """
    c, net = ts.cand, ts.net
    hold = np.array([p.kind in HOLD_PLACES for p in net.places] + [True])
    partial = (c.kind == CUT) | ((c.kind == HORIZON) & ~hold[c.src])
    busy = [e.train for e in model.entries.values() if e.free_at >= ts.n_steps]
    partial &= ~np.isin(c.leg, [k for t in busy for k in ix.by_train.get(t, [])])
    partial[np.asarray(committed, dtype=np.int64)] = False
    return partial


def cycle_adjustment(
    model: CycleModel,
    pins: list,
    refs: dict[str, Reference],
    weights: tuple[float, float],
    ref_until: int,
    notes: AdjustNotes,
):
    """The `adjust` callable for `plan_scenario` of this cycle."""

    def adjust(ts: TimeSpace) -> Adjustment:
        ix = CandidateIndex(ts)
        forbid = np.zeros(len(ts.cand), dtype=bool)
        notes.unforced.clear()
        kept = np.zeros(len(ts.cand), dtype=bool)
        committed = []
        for e in model.entries.values():
            committed += list(_force(ts, ix, e, forbid, notes))
            _reserve(ts, ix, e, kept)
        for e in model.beyond:
            _reserve(ts, ix, e, kept)
        # a reservation keeps the others off a whole link (direction and capacity
        # aside), but committed movements were booked by the interlocking against
        # the reserved ones exactly: they stay (else their train would be skipped)
        kept[committed] = False
        partial = _whole_hops(ts, ix, model, committed)
        pinned, notes.pins = pin_forbids(ts, model, ix, pins)
        extra = stability_costs(ts, model, refs, weights[0], weights[1], ref_until)
        if model.origin + ts.n_steps >= model.shift_end:
            # the plan's end is the shift's: a hop cut off there is authorised (the train
            # is on its way when the shift ends, as in the shift solve) and nothing lies
            # beyond; one step of running more than standing at a hold point, so that a
            # train that can finish its hop does (at unit weights the two tie)
            # (standing at the end inside a passing siding or at a junction stays out: the
            # next cycle cannot reproduce it as a committed movement)
            w = model.scenario.weights
            cut = partial & (ts.cand.kind == CUT)
            extra[cut] += w.gamma * ts.scenario.time_step_min
            forbid |= partial & ~cut
        else:
            forbid |= partial
        _never_vanish(ts, ix, model, forbid, extra)
        extra += held_costs(ts, ix, model)
        return Adjustment(extra_cost=extra, forbid=forbid | kept | pinned)

    return adjust
