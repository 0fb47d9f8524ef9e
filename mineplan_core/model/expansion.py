"""Each leg's share of the network, before time: what it may use and how soon it can be there.

The time-free half of the time-space network (paper Section 3.3 with the
pre-processing of Section 5.1): for every leg its *corridor* (the space arcs
that lie on some origin -> destination path without reversing, `_corridor`),
the earliest step it can reach each place (forward reachability from its
earliest start, chained leg after leg), the steps still to run from each place
to its destination, and the possessions as closed (arc, start step) pairs.

Everything that places candidates in time — a delay band from the earliest
times, or a trust region around a plan — reads this, so the reachability is
computed once per scenario, however often a model is rebuilt around a plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from .legs import Leg, build_legs
from .network import LOAD, WAIT, PlaceNetwork, build_place_network, steps
from .scenario import Scenario

BIG = 10**9  # "never": the earliest step at a place a leg cannot reach


@dataclass
class Expansion:
    """Per leg: allowed space arcs, earliest steps, steps to go; and the closed arcs."""

    scenario: Scenario
    net: PlaceNetwork
    legs: list[Leg]
    n_steps: int
    allowed: list[np.ndarray]  # per leg: space arcs it may use (bool over arcs)
    earliest: np.ndarray  # (legs, places) earliest step there, BIG where unreachable
    d_from: np.ndarray  # (legs, places) steps from the leg's origin (inf: none)
    d_to: np.ndarray  # (legs, places) steps still to run to the leg's destination
    e_start: np.ndarray  # per leg: its earliest start step
    rest_after: np.ndarray  # per leg: minutes the train's later legs still take at best
    closed: np.ndarray  # (arcs, n + 1): arc started at that step meets a possession
    pruned: bool

    @property
    def reach(self) -> np.ndarray:
        """(legs, places): places on some path of the leg (every place, unpruned)."""
        return self.earliest < BIG

    # ---- the cost of every kind of arc (paper Section 4.1): one place for all users --

    @property
    def step_cost(self) -> np.ndarray:
        """Per space arc, the cost of one step on it: alpha waiting, gamma running/loading."""
        w, g = self.scenario.weights, self.scenario.time_step_min
        return np.where(self.net.arc_kind == WAIT, w.alpha, w.gamma) * g

    def move_cost(self, arcs: np.ndarray) -> np.ndarray:
        return self.step_cost[arcs] * self.net.arc_steps[arcs]

    def start_cost(self, leg: int, ks: np.ndarray) -> np.ndarray:
        """beta per minute a first leg departs after its train's departure time."""
        lg = self.legs[leg]
        if not lg.is_first:
            return np.zeros(len(ks))
        w, g = self.scenario.weights, self.scenario.time_step_min
        return w.beta * np.maximum(np.asarray(ks) * g - lg.depart_min, 0)

    def unfinished_cost(self, leg: int) -> float:
        """rho x the minutes the train's later legs still take: added to every way of
        leaving the plan unfinished (horizon and cut arcs)."""
        return self.scenario.weights.rho * float(self.rest_after[leg])

    def horizon_cost(self, leg: int, places: np.ndarray) -> np.ndarray:
        """Standing at `places` at the plan's end: rho x the minutes still to run."""
        rem = np.nan_to_num(self.d_to[leg, places], posinf=0.0) * self.scenario.time_step_min
        return self.scenario.weights.rho * rem + self.unfinished_cost(leg)

    def cut_cost(self, leg: int, arcs: np.ndarray, t0: np.ndarray) -> np.ndarray:
        """A move the plan's end cuts off: its minutes inside the plan, then rho x what
        is left from its start place after them."""
        n, g = self.n_steps, self.scenario.time_step_min
        inside = (n - t0) * g
        left = np.nan_to_num(self.d_to[leg, self.net.arc_from[arcs]], posinf=0.0) * g - inside
        rho = self.scenario.weights.rho
        return (
            self.step_cost[arcs] * (n - t0) + rho * np.maximum(left, 0) + self.unfinished_cost(leg)
        )

    def skip_cost(self, leg: int) -> float:
        """A leg not run: the cancellation penalty on a train's first leg, 0 after it,
        and 0 for a train departing after the plan's end (the plan cannot reach it:
        `not_departed`, not cancelled)."""
        if not self.legs[leg].is_first or self.unreachable(leg):
            return 0.0
        return self.scenario.weights.cancel

    def unreachable(self, leg: int) -> bool:
        """Does the leg's train depart after the plan's last step?"""
        return bool(self.e_start[leg] > self.n_steps)


def expand(s: Scenario, prune: bool = True) -> Expansion:
    """The time-free expansion of `s`; `prune=False` lets every leg use everything."""
    net = build_place_network(s)
    legs = build_legs(s, net)
    n = s.n_steps
    g = s.time_step_min
    dist = _node_distances(s, net)
    shape = (len(legs), net.n_places)
    earliest = np.full(shape, BIG, dtype=np.int64)
    d_from_all = np.full(shape, np.inf)
    d_to_all = np.full(shape, np.inf)
    e_start = np.zeros(len(legs), dtype=np.int64)
    allowed_all: list[np.ndarray] = []
    corridors: dict[tuple[int, int], np.ndarray] = {}
    is_wait = net.arc_kind == WAIT
    for leg in legs:
        if prune:
            key = (leg.origin, leg.dest)
            if key not in corridors:
                corridors[key] = _corridor(net, dist, leg.origin, leg.dest)
            allowed = corridors[key].copy()
        else:
            allowed = np.ones(net.n_arcs, dtype=bool)
        # only a stop is a load: a leg loads only at the entry it starts from
        allowed &= (net.arc_kind != LOAD) | (net.arc_from == leg.origin)
        # waiting at a first leg's origin duplicates a later start; at the
        # destination it duplicates a later completion
        if leg.is_first:
            allowed &= ~(is_wait & (net.arc_from == leg.origin))
        allowed &= ~(is_wait & (net.arc_from == leg.dest))
        d_from = _distances(net, allowed, leg.origin)
        d_to = _distances(net, allowed, leg.dest, reverse=True)
        if prune:
            start = leg.start_step if leg.is_first else int(earliest[leg.pred, legs[leg.pred].dest])
            reach = np.isfinite(d_from) & np.isfinite(d_to)
            e = np.where(reach, start + np.nan_to_num(d_from, posinf=0), BIG)
        else:  # the raw model: every place at every step
            start = leg.start_step if leg.is_first else 0
            e = np.zeros(net.n_places)
        e_start[leg.index] = start
        earliest[leg.index] = np.minimum(e, BIG).astype(np.int64)
        d_from_all[leg.index], d_to_all[leg.index] = d_from, d_to
        allowed_all.append(allowed)
    min_run = np.array([d_to_all[leg.index, leg.origin] for leg in legs]) * g
    min_run = np.nan_to_num(min_run, posinf=0.0)
    # rho * remaining: this leg's rest plus every later leg of the same train
    rest_after = np.zeros(len(legs))
    for leg in reversed(legs):
        nxt = leg.index + 1
        if nxt < len(legs) and legs[nxt].pred == leg.index:
            rest_after[leg.index] = rest_after[nxt] + min_run[nxt]
    return Expansion(
        scenario=s,
        net=net,
        legs=legs,
        n_steps=n,
        allowed=allowed_all,
        earliest=earliest,
        d_from=d_from_all,
        d_to=d_to_all,
        e_start=e_start,
        rest_after=rest_after,
        closed=_closed_mask(s, net, n),
        pruned=prune,
    )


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
    # only a stop is a load (a load-out passed on the way is run through, see network.py)
    allowed &= (net.arc_kind != LOAD) | (net.arc_from == origin)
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
