"""The time-space network: one candidate variable per leg per time-space arc.

Paper Section 3.3 (arcs) with the pre-processing of Section 5.1: each leg gets
only the arcs that (a) lie in its *corridor* — movements that can be part of a
simple path from its origin to its destination, so a train never reverses or
wanders into a branch it has no business in — and (b) fall inside its time window:
no earlier than it can possibly be there (forward earliest-time reachability) and,
with a delay band, no later than band minutes past that. Possessions remove the
arcs that would occupy a closed link.

Every candidate is a row of parallel numpy arrays (`Candidates`); constraint rows
and solutions refer to candidates by position, never by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from .legs import Leg, build_legs
from .network import WAIT, PlaceNetwork, build_place_network, steps
from .scenario import Scenario

MOVE, START, COMPLETE, HORIZON, CANCEL, SKIP, CUT = range(7)
KIND_NAMES = ("move", "start", "complete", "horizon", "cancel", "skip", "cut")
#: candidates that occupy their space arc's resources over (t0, t1]
MOVING = (MOVE, CUT)
SOURCE = SINK = -1


@dataclass
class Candidates:
    """Time-space arcs per leg, as parallel arrays (one entry = one binary variable)."""

    leg: np.ndarray
    kind: np.ndarray  # MOVE, START, COMPLETE, HORIZON, CANCEL, SKIP, CUT
    arc: np.ndarray  # space arc for MOVE and CUT, else -1
    src: np.ndarray  # place left (SOURCE for START/SKIP)
    dst: np.ndarray  # place entered (SINK for sink arcs)
    t0: np.ndarray  # step the arc starts
    t1: np.ndarray  # step the arc ends
    cost: np.ndarray

    def __len__(self) -> int:
        return len(self.leg)

    def take(self, keep: np.ndarray) -> Candidates:
        """The candidates where `keep` is true, in the same order."""
        return Candidates(**{k: getattr(self, k)[keep] for k in Candidates.__dataclass_fields__})


@dataclass
class TimeSpace:
    """Everything the formulation and the heuristics need about one scenario."""

    scenario: Scenario
    net: PlaceNetwork
    legs: list[Leg]
    n_steps: int
    cand: Candidates
    earliest: np.ndarray  # (legs, places) earliest step, large where unreachable
    latest: np.ndarray  # (legs, places) latest step kept
    n_unpruned: int  # candidates the unpruned model (paper Section 3.3 as is) has
    band_steps: int | None


BIG = 10**9


@dataclass
class Adjustment:
    """Changes a caller (online re-planning, pins) makes to the candidates before the model.

    `extra_cost` is added per candidate (plan stability: a cost for deviating
    from the published plan); `forbid` removes candidates (pins, a frozen
    window). Skip arcs are never removed, so a plan always exists.
    """

    extra_cost: np.ndarray | None = None
    forbid: np.ndarray | None = None

    def apply(self, ts: TimeSpace) -> TimeSpace:
        cand = ts.cand
        if self.extra_cost is not None:
            cand.cost = cand.cost + self.extra_cost
        if self.forbid is not None:
            cand = cand.take(~(self.forbid & (cand.kind != SKIP)))
        ts.cand = cand
        return ts


class ModelTooLarge(ValueError):
    """The model a scenario asks for would not fit in memory; the message says why."""


def estimate_size(s: Scenario, band_min: float | None) -> tuple[float, int, int, float]:
    """(variables, legs, space arcs, steps per arc) of the model, estimated from above
    with arithmetic only: nothing of the size it estimates is built."""
    g = s.time_step_min
    n = s.horizon_min / g  # a float: a tiny step must not build a huge integer first
    legs = sum(len(t.stops) for t in s.trains)
    arcs = 0
    for link in s.links:
        ahead = min(link.run_min, link.back_min) / g
        arcs += 5 if link.kind == "siding" else 2 * max(1, min(link.capacity, ahead))
    stands = sum(2 if node.kind == "loadout" else 1 for node in s.nodes)
    arcs += 2 * stands  # waiting, loading
    window = n + 1 if band_min is None else min(n + 1, band_min / g * max(
        (len(t.stops) for t in s.trains), default=1) + 1)  # fmt: skip
    return float(legs) * arcs * window, legs, int(arcs), window


def check_size(s: Scenario, band_min: float | None) -> None:
    """Refuse, with the numbers and the settings to change, a model too large to build."""
    total, legs, arcs, window = estimate_size(s, band_min)
    limit = s.solver.max_model_vars
    if total <= limit:
        return
    band = "none" if band_min is None else f"{band_min:g}"
    raise ModelTooLarge(
        f"model: the time-space model would need about {total:.3g} variables ({legs} legs x "
        f"{arcs} arcs x {window:.3g} steps), more than solver.max_model_vars ({limit:,}); "
        f"raise time_step_min (now {s.time_step_min:g}), shorten horizon_min (now "
        f"{s.horizon_min:g}), narrow solver.delay_band_min (now {band}) or plan fewer trains"
    )


def build_timespace(s: Scenario, band_min: float | None = None, prune: bool = True) -> TimeSpace:
    """Candidate arcs per leg; `band_min` caps each leg's delay, `prune=False` is the raw model."""
    check_size(s, band_min)
    net = build_place_network(s)
    legs = build_legs(s, net)
    n = s.n_steps
    g = s.time_step_min
    w = s.weights
    band = None if band_min is None else math.ceil(band_min / g - 1e-9)
    closed = _closed_mask(s, net, n)
    dist = _node_distances(s, net)
    n_places = net.n_places
    earliest = np.full((len(legs), n_places), BIG, dtype=np.int64)
    latest = np.full((len(legs), n_places), -1, dtype=np.int64)
    min_run = np.zeros(len(legs))
    parts: list[tuple] = []
    corridors: dict[tuple[int, int], np.ndarray] = {}
    for leg in legs:
        if not prune:
            allowed = np.ones(net.n_arcs, dtype=bool)
        else:
            key = (leg.origin, leg.dest)
            if key not in corridors:
                corridors[key] = _corridor(net, dist, leg.origin, leg.dest)
            allowed = corridors[key].copy()
        is_wait = net.arc_kind == WAIT
        # waiting at a first leg's origin duplicates a later start; at the
        # destination it duplicates a later completion
        if leg.is_first:
            allowed &= ~(is_wait & (net.arc_from == leg.origin))
        allowed &= ~(is_wait & (net.arc_from == leg.dest))
        d_from = _distances(net, allowed, leg.origin)
        d_to = _distances(net, allowed, leg.dest, reverse=True)
        min_run[leg.index] = d_to[leg.origin] * g if np.isfinite(d_to[leg.origin]) else 0
        if prune:
            e_start = (
                leg.start_step if leg.is_first else int(earliest[leg.pred, legs[leg.pred].dest])
            )
            reach = np.isfinite(d_from) & np.isfinite(d_to)
            e = np.where(reach, e_start + np.nan_to_num(d_from, posinf=0), BIG).astype(np.int64)
            slack = n if band is None else band * leg.number
            lt = np.where(reach, np.minimum(e + slack, n), -1).astype(np.int64)
        else:
            e_start = leg.start_step if leg.is_first else 0
            e = np.zeros(n_places, dtype=np.int64)
            lt = np.full(n_places, n, dtype=np.int64)
        earliest[leg.index], latest[leg.index] = e, lt
        parts.append(_leg_candidates(net, leg, allowed, e, lt, e_start, n, closed, d_to, g, w))
    # rho * remaining: this leg's rest plus every later leg of the same train
    rest_after = np.zeros(len(legs))
    for leg in reversed(legs):
        nxt = leg.index + 1
        if nxt < len(legs) and legs[nxt].pred == leg.index:
            rest_after[leg.index] = rest_after[nxt] + min_run[nxt]
    cand = _concat(parts)
    unfinished = (cand.kind == HORIZON) | (cand.kind == CUT)
    cand.cost[unfinished] += w.rho * rest_after[cand.leg[unfinished]]
    return TimeSpace(
        scenario=s,
        net=net,
        legs=legs,
        n_steps=n,
        cand=cand,
        earliest=earliest,
        latest=latest,
        n_unpruned=_unpruned_count(net, legs, n),
        band_steps=band,
    )


def _leg_candidates(net, leg, allowed, e, lt, e_start, n, closed, d_to, g, w) -> tuple:
    arcs = np.flatnonzero(allowed)
    u, v, d = net.arc_from[arcs], net.arc_to[arcs], net.arc_steps[arcs]
    lo = e[u]
    hi = np.minimum.reduce([lt[u], n - d, lt[v] - d])
    counts = np.clip(hi - lo + 1, 0, None)
    arc_rep = np.repeat(arcs, counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    t0 = np.repeat(lo, counts) + offsets
    keep = ~closed[arc_rep, t0]
    arc_rep, t0 = arc_rep[keep], t0[keep]
    t1 = t0 + net.arc_steps[arc_rep]
    step_cost = np.where(net.arc_kind == WAIT, w.alpha, w.gamma) * g
    move_cost = step_cost[arc_rep] * net.arc_steps[arc_rep]
    out = [(MOVE, arc_rep, net.arc_from[arc_rep], net.arc_to[arc_rep], t0, t1, move_cost)]
    out.append(_cut_candidates(net, arcs, e, lt, n, closed, d_to, step_cost, g, w))

    def window(place: int, k_lo: int) -> np.ndarray:
        return np.arange(max(k_lo, e[place]), min(lt[place], n) + 1)

    ks = window(leg.origin, e_start)
    start_cost = (
        w.beta * np.maximum(ks * g - leg.depart_min, 0) if leg.is_first else np.zeros(len(ks))
    )
    out.append((START, None, SOURCE, leg.origin, ks, ks, start_cost))
    ks = window(leg.dest, 0)
    out.append((COMPLETE, None, leg.dest, SINK, ks, ks, np.zeros(len(ks))))
    # a train still standing somewhere at the plan's end leaves with rho x its
    # remaining travel time (paper: the k = |Q| case of the sink arcs); one still
    # moving leaves by a cut arc, so every unfinished train's rows reach the end
    in_corridor = (e < BIG) & (lt >= 0)
    for p in np.flatnonzero(in_corridor):
        if p == leg.dest:
            continue
        ks = window(p, n)
        rem = d_to[p] * g if np.isfinite(d_to[p]) else 0.0
        out.append((HORIZON, None, p, SINK, ks, ks, np.full(len(ks), w.rho * rem)))
        if net.places[p].kind == "station":
            ks = window(p, 0)
            out.append((CANCEL, None, p, SINK, ks, ks, np.full(len(ks), w.cancel)))
    skip = np.array([e_start])
    out.append(
        (SKIP, None, SOURCE, SINK, skip, skip, np.array([w.cancel if leg.is_first else 0.0]))
    )
    return leg.index, out


def _cut_candidates(net, arcs, e, lt, n, closed, d_to, step_cost, g, w) -> tuple:
    """Moves the plan's end cuts off: started by step n - 1, they would end after n.

    Each becomes a CUT candidate from its place at t0 to the sink, occupying the
    arc's resources over (t0, n], costing the minutes run inside the plan plus rho
    x what is left from its start place after them.
    """
    d = net.arc_steps[arcs]
    lo = np.maximum(e[net.arc_from[arcs]], n - d + 1)
    hi = np.minimum(lt[net.arc_from[arcs]], n - 1)
    counts = np.clip(hi - lo + 1, 0, None)
    arc_rep = np.repeat(arcs, counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    t0 = np.repeat(lo, counts) + offsets
    keep = ~closed[arc_rep, t0]
    arc_rep, t0 = arc_rep[keep], t0[keep]
    inside = (n - t0) * g
    rest = np.nan_to_num(d_to[net.arc_from[arc_rep]], posinf=0) * g - inside
    cost = step_cost[arc_rep] * (n - t0) + w.rho * np.maximum(rest, 0)
    src = net.arc_from[arc_rep]
    return (CUT, arc_rep, src, np.full(len(t0), SINK), t0, np.full(len(t0), n), cost)


def _concat(parts) -> Candidates:
    cols: dict[str, list[np.ndarray]] = {k: [] for k in Candidates.__dataclass_fields__}
    for leg_index, blocks in parts:
        for kind, arc, src, dst, t0, t1, cost in blocks:
            m = len(t0)
            cols["leg"].append(np.full(m, leg_index, dtype=np.int64))
            cols["kind"].append(np.full(m, kind, dtype=np.int64))
            cols["arc"].append(np.full(m, -1, dtype=np.int64) if arc is None else arc)
            cols["src"].append(np.broadcast_to(np.asarray(src, dtype=np.int64), (m,)))
            cols["dst"].append(np.broadcast_to(np.asarray(dst, dtype=np.int64), (m,)))
            cols["t0"].append(np.asarray(t0, dtype=np.int64))
            cols["t1"].append(np.asarray(t1, dtype=np.int64))
            cols["cost"].append(np.asarray(cost, dtype=np.float64))
    def join(key: str, blocks: list[np.ndarray]) -> np.ndarray:
        if blocks:
            return np.concatenate(blocks)
        return np.zeros(0, dtype=np.float64 if key == "cost" else np.int64)  # no trains

    return Candidates(**{k: join(k, v) for k, v in cols.items()})


def _closed_mask(s: Scenario, net: PlaceNetwork, n: int) -> np.ndarray:
    """closed[a, t0]: space arc a started at t0 would occupy a link under possession."""
    closed = np.zeros((net.n_arcs, n + 1), dtype=bool)
    g = s.time_step_min
    t0 = np.arange(n + 1)
    for p in s.possessions:
        li = net.link_ids.index(p.link)
        for a in np.flatnonzero(net.arc_link == li):
            # the arc occupies (t0*g, t1*g]; it clashes when that meets [start, end)
            t1 = t0 + net.arc_steps[a]
            closed[a] |= (t0 * g < p.end_min) & (t1 * g > p.start_min)
    return closed


def _node_distances(s: Scenario, net: PlaceNetwork) -> np.ndarray:
    """Shortest run time in steps between physical nodes (nodes x nodes, inf: none)."""
    index = {nid: i for i, nid in enumerate(net.node_ids)}
    longest = s.n_steps + 1
    u, v, w = [], [], []
    for link in s.links:
        a, z = index[link.from_], index[link.to]
        u += [a, z]
        v += [z, a]
        w += [steps(link.run_min, s.time_step_min, longest),
              steps(link.back_min, s.time_step_min, longest)]  # fmt: skip
    return _shortest(np.array(u, dtype=np.int64), np.array(v, dtype=np.int64),
                     np.array(w, dtype=float), len(index))  # fmt: skip


def _shortest(u: np.ndarray, v: np.ndarray, w: np.ndarray, n: int, indices=None) -> np.ndarray:
    """Dijkstra over arcs u -> v of length w; parallel arcs keep their shortest."""
    order = np.argsort(w, kind="stable")
    _, first = np.unique((u * n + v)[order], return_index=True)
    pick = order[first]
    m = csr_matrix((w[pick], (u[pick], v[pick])), shape=(n, n))
    return dijkstra(m, directed=True, indices=indices)


def _corridor(net: PlaceNetwork, dist: np.ndarray, origin: int, dest: int) -> np.ndarray:
    """The arcs a leg may use: no reversal anywhere, so every path is a simple path.

    A train turns only at its stops, i.e. between legs. Within a leg every link is
    run in one direction, the one that leads from the origin towards the
    destination: physical nodes are ranked by phi(u) = d(origin, u) - d(u, dest)
    (ties by position in the file) and a link may be run only from the lower rank
    to the higher. phi rises strictly along every shortest path, so those all
    survive, sidings beside the main between the same two nodes included; a
    detour that runs back towards the origin is excluded, and with it every way
    of entering a siding, a dummy segment or a junction and leaving it by the
    way the train came. The ranks form a strict order, so the allowed arcs are
    acyclic and no path can visit a place twice. What is kept is what lies on
    some origin -> destination path of that acyclic graph.
    """
    o_node = _node_of(net, origin)
    d_node = _node_of(net, dest)
    to_o, to_d = dist[o_node], dist[:, d_node]
    ok = np.isfinite(to_o) & np.isfinite(to_d)
    phi = np.where(ok, np.nan_to_num(to_o - to_d, posinf=0, neginf=0), np.inf)
    rank = np.empty(len(phi), dtype=np.int64)
    rank[np.lexsort((np.arange(len(phi)), phi))] = np.arange(len(phi))
    leave, enter = net.arc_leave_node, net.arc_enter_node
    run = leave >= 0
    allowed = np.zeros(net.n_arcs, dtype=bool)
    allowed[run] = ok[leave[run]] & ok[enter[run]] & (rank[leave[run]] < rank[enter[run]])
    place_ok = np.array([_place_ok(net, p, ok) for p in net.places])
    standing = ~run  # loading and waiting: inside one place or node
    allowed[standing] = place_ok[net.arc_from[standing]] & place_ok[net.arc_to[standing]]
    moving = allowed & (net.arc_kind != WAIT)
    fwd = _reach(net, moving, origin, reverse=False)
    back = _reach(net, moving, dest, reverse=True)
    return allowed & fwd[net.arc_from] & back[net.arc_to] & fwd[net.arc_to] & back[net.arc_from]


def _node_of(net: PlaceNetwork, place: int) -> int:
    return net.node_ids.index(net.places[place].node)


def _place_ok(net: PlaceNetwork, place, ok: np.ndarray) -> bool:
    """A place is usable when its node (or both ends of the link it lies on) are."""
    if place.node is not None:
        return bool(ok[net.node_ids.index(place.node)])
    on_link = net.arc_link == net.link_ids.index(place.link)
    arcs = np.flatnonzero(on_link & (net.arc_leave_node >= 0))
    ends = np.concatenate([net.arc_leave_node[arcs], net.arc_enter_node[arcs]])
    return bool(ok[ends].all())


def _reach(net: PlaceNetwork, mask: np.ndarray, start: int, reverse: bool) -> np.ndarray:
    """Places reachable from `start` over the arcs in `mask` (to `start`, with reverse)."""
    u, v = net.arc_from[mask], net.arc_to[mask]
    if reverse:
        u, v = v, u
    m = csr_matrix((np.ones(len(u)), (u, v)), shape=(net.n_places, net.n_places))
    seen = np.zeros(net.n_places, dtype=bool)
    seen[breadth_first_order(m, start, directed=True, return_predecessors=False)] = True
    return seen


def _distances(net: PlaceNetwork, allowed: np.ndarray, source: int, reverse=False) -> np.ndarray:
    """Shortest steps from `source` (to it, with reverse) over allowed non-wait arcs."""
    mask = allowed & (net.arc_kind != WAIT)
    u, v = net.arc_from[mask], net.arc_to[mask]
    if reverse:
        u, v = v, u
    return _shortest(u, v, net.arc_steps[mask].astype(float), net.n_places, indices=source)


def _unpruned_count(net: PlaceNetwork, legs: list[Leg], n: int) -> int:
    """Variables of the model without pre-processing: every leg on every arc at every time."""
    moves = int(np.clip(n + 1 - net.arc_steps, 0, None).sum())
    stations = sum(1 for p in net.places if p.kind == "station")
    sinks = (n + 1) * (1 + net.n_places + stations)  # complete, horizon, cancel
    return len(legs) * (moves + (n + 1) + sinks + 1)
