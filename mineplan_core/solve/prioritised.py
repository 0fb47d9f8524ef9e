"""Prioritised planning: trains one at a time, each on its cheapest path around the others.

Paper Section 5.2 asks for warm-start hints; this is the constructive heuristic
that provides the first plan in milliseconds and the answer of last resort.
Each train, in priority order, takes a cheapest path through its own
time-expanded network — all its legs chained, every step of the horizon — using
only moves that still fit around the trains placed before it (`Occupancy`,
which counts exactly as the formulation's rows do). The search is a shortest
path in C (scipy's Dijkstra) over a graph built with numpy, so a whole shift
plans in well under a second and needs no model: the trust region is built
around its result, not the other way round.

Train classes, holds and priorities (issue 21): a train's moves last its class's
steps and cost its own weights; no run leaves a held stop before its hold; a leg
with a dwell is entered `dwell` steps after its predecessor arrives, through that
many waits at the stop (written into its route, as `Expansion.dwell_waits`).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..model.expansion import BIG, Expansion
from ..model.network import WAIT
from ..model.routes import Plan, Route, plan_cost
from ..model.timespace import CANCEL, COMPLETE, CUT, HORIZON, MOVE, SKIP, START
from .occupancy import Occupancy

#: between equally cheap paths a train waits where it blocks nobody (at its depot,
#: not on the line) and keeps off passing sidings, which the trains after it may need
#: for their meets: each such step costs this much more in the search only
_TIE = 1e-4


def trains_of(exp: Expansion) -> list[list[int]]:
    """Each train's leg indices, in the scenario's train order."""
    out: dict[str, list[int]] = {}
    for leg in exp.legs:
        out.setdefault(leg.train, []).append(leg.index)
    return list(out.values())


def departure_order(exp: Expansion, rng: np.random.Generator | None = None) -> list[list[int]]:
    """Trains by requested departure (first come, first served); ties by delay weight
    (the heavier first), then in file order, or shuffled by `rng`."""
    trains = trains_of(exp)
    ties = rng.random(len(trains)) if rng is not None else np.arange(len(trains))
    keys = [(exp.legs[t[0]].depart_min, -exp.legs[t[0]].weight, ties[i])
            for i, t in enumerate(trains)]  # fmt: skip
    return [trains[i] for i in sorted(range(len(trains)), key=keys.__getitem__)]


class _Edges:
    """A train's time-expanded graph: u -> v and cost as arrays for the search; what each
    edge is (kind, leg, arc, start step, place) kept per block as given (scalars stay
    scalars) and read back only for the few edges on the path."""

    def __init__(self) -> None:
        self.u: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.cost: list[np.ndarray] = []
        self.blocks: list[tuple] = []  # (kind, leg, arc, t0, place) per block
        self.sizes: list[int] = []

    def add(self, u, v, cost, kind, leg, arc, t0, place) -> None:
        given = (u, v, cost, arc, t0, place)
        sizes = [np.size(x) for x in given]
        m = max(sizes)
        if m == 0 or any(k == 0 and np.ndim(x) > 0 for k, x in zip(sizes, given, strict=True)):
            return  # no edges of this kind
        for out, val, dtype in ((self.u, u, np.int64), (self.v, v, np.int64),
                                (self.cost, cost, np.float64)):  # fmt: skip
            if not (isinstance(val, np.ndarray) and val.dtype == dtype and val.shape == (m,)):
                val = np.broadcast_to(np.asarray(val, dtype=dtype), (m,))
            out.append(val)
        self.blocks.append((kind, leg, arc, t0, place))
        self.sizes.append(m)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.concatenate(self.u), np.concatenate(self.v), np.concatenate(self.cost)

    def info(self, edges: np.ndarray) -> list[tuple[int, int, int, int, int]]:
        """(kind, leg, arc, t0, place) of each edge (indices into `arrays`)."""
        offsets = np.cumsum([0, *self.sizes])
        which = np.searchsorted(offsets, edges, side="right") - 1
        at = edges - offsets[which]  # the index in its block
        out = np.empty((len(edges), 5), dtype=np.int64)
        for b in np.unique(which).tolist():  # a path meets few blocks: read per block
            rows = np.flatnonzero(which == b)
            for f, x in enumerate(self.blocks[b]):
                out[rows, f] = x if np.ndim(x) == 0 else np.asarray(x)[at[rows]]
        return [tuple(r) for r in out.tolist()]


def plan_train(
    exp: Expansion,
    legs: list[int],
    occ: Occupancy,
    windows: tuple[np.ndarray, np.ndarray] | None = None,
    step_costs: np.ndarray | None = None,
) -> Plan:
    """The cheapest routes for one train's legs that fit `occ` (not booked).

    `windows` = (lo, hi) per leg and place restricts when each leg may be where
    (default: from its earliest step to the plan's end); `step_costs` replaces
    the per-step cost of every space arc in the search (the objective of record
    is still the model's, see `route_cost`).

    The search looks only so far ahead in time and widens its look-out until the
    answer cannot be beaten by anything later: every step of a journey costs at
    least `c_min`, so a path found for cost C within T steps of the train's
    earliest start is optimal once c_min x T >= C.
    """
    return _plan_train(exp, legs, occ, windows, step_costs)[0]


def _plan_train(exp, legs, occ, windows=None, step_costs=None, hint: int = 0) -> tuple[Plan, int]:
    """`plan_train`, and the look-out (steps) it needed; it starts from `hint` when that
    is longer than the train's own journey asks for (the train before it in a
    congested order waited about as long: fewer widenings, the same answer)."""
    n = exp.n_steps
    first = int(exp.e_start[legs[0]])
    costs = None if step_costs is None else step_costs
    w = exp.scenario.weights
    each = [exp.step_cost_of(li) if costs is None else costs for li in legs]
    beta = min(exp.legs[li].weight for li in legs) * w.beta
    c_min = min(min(float(c.min(initial=np.inf)) for c in each),
                beta * exp.scenario.time_step_min)  # fmt: skip
    run = sum(float(np.nan_to_num(exp.d_to[li, exp.legs[li].origin], posinf=0)) for li in legs)
    span = max(int(3 * run + 30), hint)
    full = None  # the counts do not change while one train is planned
    while True:
        cap = min(n, first + span)
        if full is None or full.until < min(n + 1, cap + occ.longest):
            full = occ.fullness(first, until=cap + occ.longest)  # what its look-out reads
        routes, cost = _plan_within(exp, legs, occ, windows, costs, cap, full)
        # (before the plan's end the look-out holds only what can still complete in it:
        # what it left out ends in a cancellation, which costs at least w.cancel)
        if cap >= n or (c_min > 0 and cost <= c_min * (cap - first) and cost <= w.cancel):
            return routes, span
        span *= 2


def _plan_within(exp, legs, occ, windows, base_cost, cap: int, full) -> tuple[Plan, float]:
    """The cheapest routes that stay within steps base .. cap (and their search cost).

    Nothing of the train happens before its earliest start (`base`): the graph spans
    only its own look-out, so a train late in the day costs what an early one does
    (from step 0 it grew with the departure time, and the whole pass with its square).
    """
    net, n = exp.net, exp.n_steps
    base = int(exp.e_start[legs[0]])
    n1 = cap - base + 1
    P = net.n_places
    # a node per step of the look-out at each place a leg can reach, leg by leg and place
    # by place (the places it cannot reach have none: no edge meets them)
    reaches = exp.earliest[legs] < BIG
    rank = np.where(reaches, np.cumsum(reaches, axis=1) - 1, -1)
    first_node = np.r_[0, np.cumsum(reaches.sum(axis=1) * n1)]
    source, sink = int(first_node[-1]), int(first_node[-1]) + 1
    e = _Edges()
    at_end = cap >= n  # the plan's end lies inside the look-out

    def node(k: int, place, t):
        r = rank[k][place]
        at = first_node[k] + r * n1 + (np.asarray(t) - base)
        if np.size(at) and np.any(r < 0):
            raise RuntimeError("prioritised planning: an edge at a place its leg cannot reach")
        return at

    # Before the plan's end (cap < n) a leg is at place p no later than cap minus the
    # steps it still needs from p (its own rest, d_to, and every later leg's run): a
    # train there later cannot complete inside the look-out, only be cancelled, and a
    # look-out whose best is a cancellation widens anyway (`_plan_train`). The graph
    # then spans what the journey can use, not every place at every step of the
    # look-out: on a day of 100 trains that is a large share of its edges.
    need = np.zeros((len(legs), P))
    if not at_end:
        after = 0.0
        for k in range(len(legs) - 1, -1, -1):
            need[k] = exp.d_to[legs[k]] + after
            after += float(exp.d_to[legs[k], exp.legs[legs[k]].origin])

    def window(k: int, li: int) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = _window(exp, windows, li)
        if at_end:
            return lo, np.minimum(hi, cap)
        latest = np.where(np.isfinite(need[k]), cap - np.nan_to_num(need[k], posinf=0), -1)
        return lo, np.minimum(hi, latest.astype(np.int64))

    windows_of = [window(k, li) for k, li in enumerate(legs)]
    for k, li in enumerate(legs):
        leg = exp.legs[li]
        lo, hi = windows_of[k]
        reach = reaches[k]
        arcs, d, u, v, cost = _moves(exp, li, base_cost)
        if len(arcs) == 0 and leg.origin != leg.dest:
            continue
        # a move at t fits the windows when lo[u] <= t <= hi[u] and t + d <= hi[v], and
        # no run leaves a held stop before its hold: one interval of start steps per arc,
        # and only the steps some arc may start at are asked about
        held = exp.arc_lo(li, arcs)
        t_lo = lo[u] if held is None else np.maximum(lo[u], held)
        t_hi = np.minimum(hi[u], hi[v] - d)
        first_t = max(base, int(t_lo.min(initial=cap + 1)))
        last_t = min(cap, int(t_hi.max(initial=-1)))
        if first_t <= last_t:  # moves inside the plan
            t = np.arange(first_t, last_t + 1)
            ok = (t >= t_lo[:, None]) & (t <= t_hi[:, None])
            ok &= ~occ.blocked(arcs, prefix=full, upto=last_t, since=first_t, cls=leg.cls)
            ai, ti = np.nonzero(ok)
            ti += first_t
            at_u, at_v = node(k, u, 0)[ai], node(k, v, d)[ai]  # node(k, u, t) = at_u + t
            at_u += ti
            at_v += ti
            e.add(at_u, at_v, cost[ai], MOVE, li, arcs[ai], ti, u[ai])
        # arriving: the next leg starts where and when this one completes (added before
        # the edges into the sink: each node's edges in the order of where they lead)
        ks = np.arange(max(lo[leg.dest], base), hi[leg.dest] + 1)
        if k + 1 < len(legs):
            nxt = legs[k + 1]
            nlo, nhi = windows_of[k + 1]
            origin = exp.legs[nxt].origin
            ks = ks[(ks >= nlo[origin]) & (ks <= nhi[origin])]
            enter, cost = ks, 0.0
            if exp.legs[nxt].dwell_steps:  # the next leg stands its dwell first
                ks, enter, cost = _dwell_entries(exp, occ, full, nxt, ks, nhi, base, cap)
            e.add(node(k, leg.dest, ks), node(k + 1, origin, enter), cost, COMPLETE, li, -1,
                  ks, leg.dest)  # fmt: skip
        # moves the plan's end cuts off: started in its last d - 1 steps, so only those
        # steps are asked about (the rest of the look-out cannot hold one)
        cut_from = max(base, n - int(d.max(initial=1)) + 1)
        if at_end and cut_from <= n - 1:
            tc = np.arange(cut_from, n)
            ok = (tc >= t_lo[:, None]) & (tc <= hi[u][:, None]) & (tc + d[:, None] > n)
            ok &= ~occ.blocked(arcs, cut=True, prefix=full, upto=n - 1, since=cut_from,
                               cls=leg.cls)  # fmt: skip
            ai, ti = np.nonzero(ok)
            ti += cut_from
            e.add(node(k, u[ai], ti), sink, exp.cut_cost(li, arcs[ai], ti), CUT, li, arcs[ai],
                  ti, u[ai])  # fmt: skip
        # standing somewhere at the plan's end, or cancelled at a station
        places = np.flatnonzero(reach & (lo <= n) & (hi >= n))
        places = places[places != leg.dest]
        if len(places) and at_end:
            e.add(node(k, places, n), sink, exp.horizon_cost(li, places), HORIZON, li, -1, n,
                  places)  # fmt: skip
        at, ks = _steps_at(np.flatnonzero(reach & _stations(exp)), lo, hi, base)
        keep = ~occ.cancel_blocked(at, ks, full)  # it stands there to the plan's end
        at, ks = at[keep], ks[keep]
        e.add(node(k, at, ks), sink, exp.scenario.weights.cancel, CANCEL, li, -1, ks, at)
        if k + 1 == len(legs):  # arriving at the journey's end
            ks = np.arange(max(lo[leg.dest], base), hi[leg.dest] + 1)
            e.add(node(k, leg.dest, ks), sink, 0.0, COMPLETE, li, -1, ks, leg.dest)
    first = legs[0]
    origin = exp.legs[first].origin
    lo0, hi0 = _window(exp, windows, first)
    ks = np.arange(max(int(exp.e_start[first]), lo0[origin]), min(hi0[origin], cap) + 1)
    ks = ks[~occ.start_blocked(origin, full)[ks]]
    e.add(source, node(0, origin, ks), exp.start_cost(first, ks), START, first, -1, ks, origin)
    e.add(source, sink, exp.skip_cost(first), SKIP, first, -1, 0, -1)
    if exp.steer is not None:
        e = _steered(exp, legs, e)
    return _shortest_routes(exp, legs, e, source, sink, sink + 1)


def _steered(exp, legs: list[int], e: _Edges) -> _Edges:
    """The edges with a caller's adjustment (`solve.steer`): each edge's candidate's
    extra cost added and forbidden ones left out. An edge completing a leg into the
    next is both the completion and the next leg's start (at the arrival step, which
    its dwell, if any, follows), so it carries both candidates' adjustments."""
    steer = exp.steer
    nxt = dict(zip(legs[:-1], legs[1:], strict=True))
    out = _Edges()
    for (kind, leg, arc, t0, place), size, u, v, cost in zip(
        e.blocks, e.sizes, e.u, e.v, e.cost, strict=True
    ):
        where = arc if kind in (MOVE, CUT) else place
        start = exp.e_start[leg] if kind == SKIP else t0
        keys = np.broadcast_to(steer.keys(leg, kind, where, start), (size,))
        extra, forbidden = steer.look_up(keys)
        if kind == COMPLETE and leg in nxt:
            k = nxt[leg]
            more, no = steer.look_up(np.broadcast_to(
                steer.keys(k, START, exp.legs[k].origin, t0), (size,)))  # fmt: skip
            extra, forbidden = extra + more, forbidden | no
        keep = ~forbidden
        if not keep.any():
            continue
        pick = [np.broadcast_to(x, (size,))[keep] for x in (arc, t0, place)]
        out.add(u[keep], v[keep], cost[keep] + extra[keep], kind, leg, *pick)
    return out


def _dwell_entries(exp, occ, full, leg: int, ks, hi, base: int, cap: int):
    """(arrivals, entry steps, costs): a leg with a dwell, its predecessor arriving at
    `ks`, is entered at min(k + dwell, n) after a wait at its origin in every step
    between, each inside its window and not blocked (the waits its route writes)."""
    lg, n = exp.legs[leg], exp.n_steps
    origin = lg.origin
    enter = np.minimum(ks + lg.dwell_steps, n)
    wait = exp.dwell_waits(leg, int(ks[0]))[0] if len(ks) and ks[0] < n else None
    if wait is None:
        keep = enter == ks
    else:
        bad = occ.blocked(wait[:1], prefix=full, upto=cap, since=base)[0].astype(np.int64)
        bad |= np.arange(base, cap + 1) + 1 > hi[origin]
        run = np.r_[0, np.cumsum(bad)]  # blocked waits among steps base .. k - 1
        reach = (enter <= cap) & (enter <= hi[origin])
        lo_i, hi_i = ks - base, np.minimum(enter, cap) - base
        keep = reach & (run[hi_i] - run[lo_i] == 0)
    ks, enter = ks[keep], enter[keep]
    return ks, enter, exp.dwell_cost(leg, ks)


def _moves(exp: Expansion, li: int, base_cost):
    """A leg's space arcs and, per arc, its steps, from and to places and the search's
    cost of a move on it (a tie-break added on waits away from its origin and on
    sidings); made once per leg when it has its own costs (`base_cost` None)."""
    key = ("moves", li)
    if base_cost is None and key in exp._search:
        return exp._search[key]
    net, leg = exp.net, exp.legs[li]
    arcs = np.flatnonzero(exp.allowed[li])
    d = net.steps_for(leg.cls)[arcs]
    # by where they lead, then their steps: a node's moves are then in the order of the
    # nodes they reach, the graph's order (parallel arcs in the order of their index)
    arcs = arcs[np.lexsort((arcs, d, net.arc_to[arcs]))]
    d = net.steps_for(leg.cls)[arcs]
    u, v = net.arc_from[arcs], net.arc_to[arcs]
    cost = (exp.step_cost_of(li) if base_cost is None else base_cost)[arcs] * d
    on_siding = _sidings(exp)[np.r_[u, v]].reshape(2, -1)
    tie = _TIE * (((net.arc_kind[arcs] == WAIT) & (u != leg.origin)) | on_siding.any(0))
    # (int32: what each move's edge records of its arc and place takes half the memory)
    out = arcs.astype(np.int32), d, u.astype(np.int32), v.astype(np.int32), cost + tie * d
    if base_cost is None:
        exp._search[key] = out
    return out


def _sidings(exp: Expansion) -> np.ndarray:
    if "sidings" not in exp._search:
        exp._search["sidings"] = np.array([p.kind == "siding" for p in exp.net.places])
    return exp._search["sidings"]


def _stations(exp: Expansion) -> np.ndarray:
    if "stations" not in exp._search:
        exp._search["stations"] = np.array([p.kind == "station" for p in exp.net.places])
    return exp._search["stations"]


def _steps_at(places: np.ndarray, lo: np.ndarray, hi: np.ndarray, base: int):
    """(place, step) pairs: each of `places` at every step from max(lo, base) to hi, in
    order (place by place)."""
    first = np.maximum(lo[places], base)
    count = np.maximum(hi[places] + 1 - first, 0)
    at = np.repeat(places, count)
    offsets = np.repeat(first - (np.cumsum(count) - count), count)
    return at, np.arange(len(at)) + offsets


def _window(exp: Expansion, windows, li: int) -> tuple[np.ndarray, np.ndarray]:
    """A leg's [lo, hi] per place: the given windows (never before its earliest
    steps), or everything from its earliest steps to the plan's end."""
    if windows is None:
        return exp.earliest[li], np.where(exp.earliest[li] < BIG, exp.n_steps, -1)
    return np.maximum(windows[0][li], exp.earliest[li]), windows[1][li]


def _shortest_routes(exp, legs, edges: _Edges, source: int, sink: int, n_nodes: int):
    """Dijkstra from source to sink; the edges on the path, read back into routes."""
    index = np.int32 if n_nodes < 2**31 else np.int64  # what the graph keeps: no copy
    u = np.concatenate(edges.u, dtype=index, casting="same_kind")
    v = np.concatenate(edges.v, dtype=index, casting="same_kind")
    cost = np.concatenate(edges.cost)
    # one edge per (u, v), the cheapest: the others cost nothing and are summed into it
    # as the graph is built (x + 0 is x), which costs less than taking them out
    extra = _cheapest_parallel(exp, u, v, cost, sink, n_nodes, exp.legs[legs[0]].cls)
    cost[extra] = 0.0
    g = csr_matrix((cost, (u, v)), shape=(n_nodes, n_nodes))
    g.sort_indices()  # the order Dijkstra meets equal paths in: by (u, v), as always
    dist, pred = dijkstra(g, directed=True, indices=source, return_predecessors=True)
    nodes, at = [sink], sink
    while at != source:
        at = pred[at]
        if at < 0:
            raise RuntimeError("prioritised planning found no path (the skip arc is missing)")
        nodes.append(at)
    # the path's edges without sorting them all: (u, v) is on it when v is on the path
    # and u is v's predecessor
    path = np.array(nodes[::-1], dtype=np.int64)
    on = np.zeros(n_nodes, dtype=bool)
    on[path[1:]] = True
    into = np.flatnonzero(on[v])
    into = into[pred[v[into]] == u[into]]
    into = into[~np.isin(into, extra)]
    position = np.empty(n_nodes, dtype=np.int64)
    position[path] = np.arange(len(path))
    chosen = into[np.argsort(position[v[into]])]
    return _routes(exp, legs, edges.info(chosen)), float(dist[sink])


def _cheapest_parallel(exp, u, v, cost, sink: int, n_nodes: int, cls: int = 0) -> np.ndarray:
    """The edges that repeat a (u, v) pair: all but the cheapest (the first of equals)
    of each, as edge indices.

    Pairs repeat only into the sink (completing, cancelling, standing at the plan's
    end) and, on a network with parallel arcs of the same length, between moves:
    only those are sorted (sorting every edge of a long look-out cost more than the
    shortest path itself).
    """
    net = exp.net
    key = ("parallel", cls)
    if key not in exp._search:
        shape = np.stack([net.arc_from, net.arc_to, net.steps_for(cls)])
        exp._search[key] = np.unique(shape, axis=1).shape[1] < net.n_arcs
    idx = np.arange(len(u)) if exp._search[key] else np.flatnonzero(v == sink)
    pair = u[idx].astype(np.int64) * n_nodes + v[idx]
    order = np.lexsort((cost[idx], pair))
    ks = pair[order]
    again = np.r_[False, ks[1:] == ks[:-1]]
    return idx[order[again]]


def _routes(exp, legs, path: list[tuple[int, int, int, int, int]]) -> Plan:
    """The path's edges (kind, leg, arc, t0, place), in order, as one route per leg (a
    leg with a dwell: its dwell's waits first)."""
    by_leg: dict[int, dict] = {li: {"start": None, "arcs": [], "t0": [], "end": None}
                               for li in legs}  # fmt: skip
    for kind, li, arc, t0, place in path:
        rec = by_leg[li]
        if kind == START:
            rec["start"] = t0
        elif kind == MOVE:
            rec["arcs"].append(arc)
            rec["t0"].append(t0)
        elif kind == SKIP:
            break
        else:
            rec["end"] = (kind, place, t0, arc)
            if kind == COMPLETE and li != legs[-1]:
                by_leg[legs[legs.index(li) + 1]]["start"] = t0
    plan = []
    for li in legs:
        rec = by_leg[li]
        if rec["start"] is None or rec["end"] is None:
            plan.append(Route.skipped(li))
            continue
        kind, place, t0, arc = rec["end"]
        arcs, starts = np.array(rec["arcs"], dtype=np.int64), np.array(rec["t0"], dtype=np.int64)
        if exp.legs[li].dwell_steps:
            waits, at = exp.dwell_waits(li, rec["start"])
            arcs, starts = np.concatenate([waits, arcs]), np.concatenate([at, starts])
        plan.append(Route(li, rec["start"], arcs, starts, kind, place, t0,
                          arc if kind == CUT else -1))  # fmt: skip
    return plan


def prioritised_plan(
    exp: Expansion,
    order: list[list[int]] | None = None,
    occ: Occupancy | None = None,
    fixed: Plan | None = None,
    step_costs: np.ndarray | None = None,
    deadline: float | None = None,
) -> Plan:
    """Every train of `order` (default: by departure) on its cheapest route around those
    before it and around `fixed` (routes kept as they are, booked first).

    At `deadline` (a `time.perf_counter()` value) the trains not yet placed stay off
    the plan (not run): a valid plan on time, the best there is when a shift is too
    big to plan whole within its limit."""
    occ = occ if occ is not None else Occupancy(exp)
    plan: list[Route | None] = [None] * len(exp.legs)
    for r in fixed or []:
        plan[r.leg] = r
        occ.book(r)
    span = 0
    for legs in order or departure_order(exp):
        if all(plan[li] is not None for li in legs):
            continue
        if deadline is not None and time.perf_counter() >= deadline:
            break
        routes, used = _plan_train(exp, legs, occ, step_costs=step_costs, hint=span // 2)
        span = used
        for r in routes:
            plan[r.leg] = r
            occ.book(r)
    return [r if r is not None else Route.skipped(i) for i, r in enumerate(plan)]


def uncoupled_bound(exp: Expansion) -> float:
    """A lower bound: every train on its cheapest route as if it were alone.

    Dropping all capacity rows leaves independent shortest-path problems, so the
    sum of their optima bounds the model from below (weak on a congested shift,
    where trains must wait for each other, but ready in milliseconds).
    """
    empty = Occupancy(exp)
    return float(sum(plan_cost(exp, plan_train(exp, legs, empty)) for legs in trains_of(exp)))
