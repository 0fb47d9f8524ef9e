"""Each leg's share of the network, before time: what it may use and how soon it can be there.

The time-free half of the time-space network (paper Section 3.3 with the
pre-processing of Section 5.1): for every leg its *corridor* (the space arcs
that lie on some origin -> destination path without reversing, `_corridor`),
the earliest step it can reach each place (forward reachability from its
earliest start, chained leg after leg), the steps still to run from each place
to its destination, and the possessions as closed (arc, start step) pairs.

Train classes, holds and priorities (issue 21): a leg's arcs take its class's
steps (`steps_of`), its earliest times start after its dwell and its hold, and its
delay terms (beta, alpha, rho) are multiplied by its weight; see docs/model.md.

Everything that places candidates in time — a delay band from the earliest
times, or a trust region around a plan — reads this, so the reachability is
computed once per scenario, however often a model is rebuilt around a plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from .legs import Leg, build_legs
from .network import LOAD, RUN, WAIT, PlaceNetwork, build_place_network, steps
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
    #: per class index: `closed` for that class's durations (the no-class one is `closed`)
    closed_by_class: dict[int, np.ndarray] = field(default_factory=dict)
    #: a caller's adjustment of the candidates (`solve.steer.Steer`; online re-planning):
    #: every model built from this expansion, prioritised planning and route costs apply it
    steer: object | None = field(default=None, repr=False)
    _step_costs: dict[float, np.ndarray] = field(default_factory=dict, repr=False)
    _held: dict[int, np.ndarray] = field(default_factory=dict, repr=False)
    #: what prioritised planning's search reads of the legs, made once (`solve.prioritised`)
    _search: dict = field(default_factory=dict, repr=False, compare=False)

    def steps_of(self, leg: int) -> np.ndarray:
        """Each space arc's duration in steps for leg `leg` (its train's class)."""
        return self.net.class_steps[self.legs[leg].cls]

    def closed_for(self, cls: int) -> np.ndarray:
        """`closed` for train class index `cls` (its arcs' own durations)."""
        return self.closed if cls == 0 else self.closed_by_class[cls]

    def held(self, leg: int) -> np.ndarray:
        """Per space arc: a run out of the leg's origin stop (its place, and a
        load-out's exit), which may not start before the leg's `hold_step`."""
        if leg not in self._held:
            lg, net = self.legs[leg], self.net
            stop = {lg.origin, net.departure_place(net.places[lg.origin].node)}
            self._held[leg] = (net.arc_kind == RUN) & np.isin(net.arc_from, list(stop))
        return self._held[leg]

    def arc_lo(self, leg: int, arcs: np.ndarray) -> np.ndarray | None:
        """The first step each of `arcs` may start at for leg `leg` (its hold), or None
        when the leg has no hold."""
        h = self.legs[leg].hold_step
        if h <= 0:
            return None
        return np.where(self.held(leg)[arcs], h, 0)

    def dwell_waits(self, leg: int, start: int) -> tuple[np.ndarray, np.ndarray]:
        """The wait moves (arcs, start steps) of a leg's dwell after arriving at `start`:
        one wait at its origin per step, up to the plan's end."""
        lg, net = self.legs[leg], self.net
        m = max(0, min(lg.dwell_steps, self.n_steps - start))
        if m == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        wait = np.flatnonzero((net.arc_kind == WAIT) & (net.arc_from == lg.origin))[0]
        return np.full(m, wait, dtype=np.int64), np.arange(start, start + m, dtype=np.int64)

    @property
    def reach(self) -> np.ndarray:
        """(legs, places): places on some path of the leg (every place, unpruned)."""
        return self.earliest < BIG

    # ---- the cost of every kind of arc (paper Section 4.1): one place for all users --

    @property
    def step_cost(self) -> np.ndarray:
        """Per space arc, the cost of one step on it for a train of weight 1: alpha
        waiting, gamma running/loading (a leg's own: `step_cost_of`)."""
        return self._weighted_step_cost(1.0)

    def _weighted_step_cost(self, weight: float) -> np.ndarray:
        if weight not in self._step_costs:
            w, g = self.scenario.weights, self.scenario.time_step_min
            self._step_costs[weight] = np.where(
                self.net.arc_kind == WAIT, w.alpha * weight, w.gamma
            ) * g  # fmt: skip
        return self._step_costs[weight]

    def step_cost_of(self, leg: int) -> np.ndarray:
        """Per space arc, leg `leg`'s cost of one step on it: w x alpha waiting, gamma
        running/loading (w: the leg's delay weight, priority x class delay_weight)."""
        return self._weighted_step_cost(self.legs[leg].weight)

    def move_cost(self, arcs: np.ndarray, leg: int) -> np.ndarray:
        """Leg `leg`'s cost of a move on each of `arcs` (its class's steps)."""
        return self.step_cost_of(leg)[arcs] * self.steps_of(leg)[arcs]

    def start_cost(self, leg: int, ks: np.ndarray) -> np.ndarray:
        """w x beta per minute a first leg departs after its train's departure time."""
        lg = self.legs[leg]
        if not lg.is_first:
            return np.zeros(len(ks))
        w, g = self.scenario.weights, self.scenario.time_step_min
        return lg.weight * w.beta * np.maximum(np.asarray(ks) * g - lg.depart_min, 0)

    def dwell_cost(self, leg: int, ks: np.ndarray) -> np.ndarray:
        """A later leg's start at `ks` stands its dwell at the origin first: w x alpha
        per minute of it (the cost of its `dwell_waits`)."""
        lg = self.legs[leg]
        if lg.dwell_steps == 0:
            return np.zeros(len(ks))
        w, g = self.scenario.weights, self.scenario.time_step_min
        m = np.clip(self.n_steps - np.asarray(ks), 0, lg.dwell_steps)
        return lg.weight * w.alpha * g * m

    def unfinished_cost(self, leg: int) -> float:
        """w x rho x the minutes the train's later legs still take: added to every way
        of leaving the plan unfinished (horizon and cut arcs)."""
        return self.legs[leg].weight * self.scenario.weights.rho * float(self.rest_after[leg])

    def horizon_cost(self, leg: int, places: np.ndarray) -> np.ndarray:
        """Standing at `places` at the plan's end: w x rho x the minutes still to run."""
        rem = np.nan_to_num(self.d_to[leg, places], posinf=0.0) * self.scenario.time_step_min
        rho = self.legs[leg].weight * self.scenario.weights.rho
        return rho * rem + self.unfinished_cost(leg)

    def cut_cost(self, leg: int, arcs: np.ndarray, t0: np.ndarray) -> np.ndarray:
        """A move the plan's end cuts off: its minutes inside the plan, then w x rho x
        what is left from its start place after them."""
        n, g = self.n_steps, self.scenario.time_step_min
        inside = (n - t0) * g
        left = np.nan_to_num(self.d_to[leg, self.net.arc_from[arcs]], posinf=0.0) * g - inside
        rho = self.legs[leg].weight * self.scenario.weights.rho
        return (
            self.step_cost_of(leg)[arcs] * (n - t0)
            + rho * np.maximum(left, 0)
            + self.unfinished_cost(leg)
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
    classes = sorted({leg.cls for leg in legs} | {0})
    dist = {c: _node_distances(s, net, c) for c in classes}
    shape = (len(legs), net.n_places)
    earliest = np.full(shape, BIG, dtype=np.int64)
    d_from_all = np.full(shape, np.inf)
    d_to_all = np.full(shape, np.inf)
    e_start = np.zeros(len(legs), dtype=np.int64)
    allowed_all: list[np.ndarray] = []
    corridors: dict[tuple[int, int, int], np.ndarray] = {}
    distances: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray]] = {}
    is_wait = net.arc_kind == WAIT
    for leg in legs:
        arc_steps = net.steps_for(leg.cls)
        if prune:
            key = (leg.origin, leg.dest, leg.cls)
            if key not in corridors:
                corridors[key] = _corridor(net, dist[leg.cls], leg.origin, leg.dest)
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
        # the runs between origin and destination depend on those and the class alone
        # (the waits left out above are not runs): one pair of searches per kind of leg
        key = (leg.origin, leg.dest, leg.cls)
        if key not in distances:
            d_from = _distances(net, allowed, leg.origin, arc_steps)
            distances[key] = d_from, _distances(net, allowed, leg.dest, arc_steps, reverse=True)
        d_from, d_to = distances[key]
        if prune:
            start = leg.start_step if leg.is_first else int(earliest[leg.pred, legs[leg.pred].dest])
            reach = np.isfinite(d_from) & np.isfinite(d_to)
            e = np.where(reach, start + np.nan_to_num(d_from, posinf=0), BIG)
            if leg.hold_step or leg.dwell_steps:
                e = _held_earliest(net, leg, e, d_from, reach, start)
        else:  # the raw model: every place at every step
            start = leg.start_step if leg.is_first else 0
            e = np.zeros(net.n_places)
        e_start[leg.index] = start
        earliest[leg.index] = np.minimum(e, BIG).astype(np.int64)
        d_from_all[leg.index], d_to_all[leg.index] = d_from, d_to
        allowed_all.append(allowed)
    min_run = np.array([d_to_all[leg.index, leg.origin] for leg in legs]) * g
    # a later leg's dwell is time the train still needs too (docs/model.md)
    min_run = np.nan_to_num(min_run, posinf=0.0) + np.array(
        [leg.dwell_steps for leg in legs], dtype=float
    ) * g  # fmt: skip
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
        closed=_closed_mask(s, net, n, net.arc_steps),
        pruned=prune,
        closed_by_class={c: _closed_mask(s, net, n, net.steps_for(c)) for c in classes if c},
    )


def _held_earliest(net: PlaceNetwork, leg: Leg, e, d_from, reach, start: int) -> np.ndarray:
    """Earliest steps of a leg with a hold and a dwell (docs/model.md, *holds*):

    e(p) = max(start + dwell + d(p), hold + d(p) - d(dep)) beyond its stop, where
    d = steps from the origin and dep = the stop's departure place (a load-out's exit,
    else the origin); the origin itself is reached on arrival (start).
    """
    dep = net.departure_place(net.places[leg.origin].node)
    d = np.nan_to_num(d_from, posinf=0)
    out = e + leg.dwell_steps
    beyond = reach.copy()
    beyond[[leg.origin, dep]] = False
    out = np.where(beyond, np.maximum(out, leg.hold_step + d - d[dep]), out)
    out[leg.origin] = start
    return np.where(reach, out, BIG)


def _closed_mask(s: Scenario, net: PlaceNetwork, n: int, arc_steps: np.ndarray) -> np.ndarray:
    """closed[a, t0]: space arc a started at t0 (taking `arc_steps[a]` steps) would
    occupy a link under possession."""
    closed = np.zeros((net.n_arcs, n + 1), dtype=bool)
    g = s.time_step_min
    t0 = np.arange(n + 1)
    for p in s.possessions:
        li = net.link_ids.index(p.link)
        for a in np.flatnonzero(net.arc_link == li):
            # the arc occupies (t0*g, t1*g]; it clashes when that meets [start, end)
            t1 = t0 + arc_steps[a]
            closed[a] |= (t0 * g < p.end_min) & (t1 * g > p.start_min)
    return closed


def _node_distances(s: Scenario, net: PlaceNetwork, cls: int = 0) -> np.ndarray:
    """Shortest run time in steps between physical nodes (nodes x nodes, inf: none), for
    train class index `cls` (its own run times: `Scenario.class_run_min`)."""
    index = {nid: i for i, nid in enumerate(net.node_ids)}
    longest = s.n_steps + 1
    class_id = net.class_ids[cls]
    u, v, w = [], [], []
    for link in s.links:
        a, z = index[link.from_], index[link.to]
        u += [a, z]
        v += [z, a]
        w += [steps(s.class_run_min(class_id, link.id, fwd), s.time_step_min, longest)
              for fwd in (True, False)]  # fmt: skip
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


def _distances(
    net: PlaceNetwork, allowed: np.ndarray, source: int, arc_steps: np.ndarray, reverse=False
) -> np.ndarray:
    """Shortest steps from `source` (to it, with reverse) over allowed non-wait arcs,
    each taking `arc_steps` (the leg's class's durations)."""
    mask = allowed & (net.arc_kind != WAIT)
    u, v = net.arc_from[mask], net.arc_to[mask]
    if reverse:
        u, v = v, u
    return _shortest(u, v, arc_steps[mask].astype(float), net.n_places, indices=source)
