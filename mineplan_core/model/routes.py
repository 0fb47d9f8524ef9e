"""A plan as the model's own movements, independent of any one model's candidates.

A `Route` is what one leg does: when it starts, its moves (space arc, start
step), and how it ends (completed at its destination, standing somewhere at the
plan's end, cut off mid-move by the plan's end, cancelled at a station, or not
run). Plans are kept as routes between stages, so a model rebuilt around a plan
(a new trust region, a wider band) finds the same plan again by looking its
movements up, and every plan is priced by one function (`route_cost`).

A leg with a dwell (issue 21) stands it first: its route's first moves are that
many waits at its origin (`Expansion.dwell_waits`), which a model holds in the
leg's start arc (t0 = the arrival, t1 = after the dwell), not as wait candidates.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .expansion import Expansion
from .network import WAIT
from .timespace import CANCEL, COMPLETE, CUT, HORIZON, MOVE, SKIP, START, TimeSpace

#: how a route ends, as the candidate kinds of the model
ENDS = (COMPLETE, HORIZON, CUT, CANCEL, SKIP)


@dataclass(frozen=True)
class Route:
    """One leg's path: start step, moves (arc, start step) in order, and its end."""

    leg: int
    start: int | None  # step of its start arc; None when not run
    arcs: np.ndarray = field(repr=False)  # space arcs of its moves, in time order
    t0: np.ndarray = field(repr=False)  # the moves' start steps
    end: int = SKIP  # COMPLETE, HORIZON, CUT, CANCEL or SKIP
    end_place: int = -1  # where it ends (a cut: the place the cut move leaves)
    end_step: int = -1  # when its end arc starts
    end_arc: int = -1  # the space arc of a cut move

    @classmethod
    def skipped(cls, leg: int) -> Route:
        return cls(leg, None, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))

    @property
    def runs(self) -> bool:
        return self.start is not None


Plan = list[Route]  # one route per leg, indexed by leg


@dataclass(frozen=True)
class ObjectiveParts:
    """The objective by its terms (paper Section 4.1): gamma x minutes running and
    loading, alpha x minutes waiting, beta x minutes of late departure, rho x minutes
    still to run at the plan's end, and M per cancelled train."""

    running: float = 0.0
    waiting: float = 0.0
    late_departure: float = 0.0
    still_to_run: float = 0.0
    cancellations: float = 0.0

    @property
    def total(self) -> float:
        return (self.running + self.waiting + self.late_departure + self.still_to_run
                + self.cancellations)  # fmt: skip

    def __add__(self, other: ObjectiveParts) -> ObjectiveParts:
        return ObjectiveParts(*(a + b for a, b in zip(self.as_tuple(), other.as_tuple(),
                                                      strict=True)))  # fmt: skip

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        return (self.running, self.waiting, self.late_departure, self.still_to_run,
                self.cancellations)  # fmt: skip

    def to_dict(self) -> dict[str, float]:
        """summary.json's `objective_parts`: the five terms and their total."""
        names = ("running", "waiting", "late_departure", "still_to_run", "cancellations")
        return {**dict(zip(names, self.as_tuple(), strict=True)), "total": self.total}


def route_parts(exp: Expansion, r: Route) -> ObjectiveParts:
    """The objective's cost of one route by its terms (the same numbers as its model
    candidates)."""
    if r.start is None:
        return ObjectiveParts(cancellations=exp.skip_cost(r.leg))
    late = float(exp.start_cost(r.leg, np.array([r.start]))[0])
    waits = exp.net.arc_kind[r.arcs] == WAIT
    cost = exp.move_cost(r.arcs, r.leg)
    running, waiting = float(cost[~waits].sum()), float(cost[waits].sum())
    still, cancel = 0.0, 0.0
    if r.end == CUT:
        inside = float(exp.step_cost_of(r.leg)[r.end_arc]) * (exp.n_steps - r.end_step)
        total = float(exp.cut_cost(r.leg, np.array([r.end_arc]), np.array([r.end_step]))[0])
        running, still = running + inside, total - inside
    elif r.end == HORIZON:
        still = float(exp.horizon_cost(r.leg, np.array([r.end_place]))[0])
    elif r.end == CANCEL:
        cancel = exp.scenario.weights.cancel
    return ObjectiveParts(running, waiting, late, still, cancel)


def route_cost(exp: Expansion, r: Route) -> float:
    """The objective's cost of one route (the same numbers as its model candidates),
    with a caller's adjustment of them when the expansion carries one (`exp.steer`:
    inf for a route it forbids)."""
    cost = route_parts(exp, r).total
    return cost if exp.steer is None else cost + exp.steer.route_extra(r)


def plan_parts(exp: Expansion, plan: Plan) -> ObjectiveParts:
    total = ObjectiveParts()
    for r in plan:
        total = total + route_parts(exp, r)
    return total


def plan_cost(exp: Expansion, plan: Plan) -> float:
    return float(sum(route_cost(exp, r) for r in plan))


# ---- between routes and a model's 0/1 vector ----------------------------------------


def key_of(ts: TimeSpace, leg, kind, where, t0) -> np.ndarray:
    """One integer per candidate: (leg, kind, arc or place, start step)."""
    width = max(ts.net.n_arcs, ts.net.n_places) + 2
    return ((np.asarray(leg) * 8 + kind) * width + (np.asarray(where) + 1)) * (
        ts.n_steps + 2
    ) + np.asarray(t0)


def candidate_keys(ts: TimeSpace) -> np.ndarray:
    c = ts.cand
    where = np.where(np.isin(c.kind, (MOVE, CUT)), c.arc, np.where(c.src >= 0, c.src, c.dst))
    where = np.where(c.kind == SKIP, -1, where)
    return key_of(ts, c.leg, c.kind, where, c.t0)


def route_keys(ts: TimeSpace, r: Route) -> np.ndarray:
    """The keys of the candidates a route uses, in any model of the same scenario."""
    legs, kinds, where, t0 = [], [], [], []
    if r.start is None:
        return key_of(ts, [r.leg], SKIP, [-1], [int(ts.expansion.e_start[r.leg])])
    origin = ts.legs[r.leg].origin
    legs.append(r.leg), kinds.append(START), where.append(origin), t0.append(r.start)
    skip = len(ts.expansion.dwell_waits(r.leg, r.start)[0])  # the start arc holds these
    m = len(r.arcs) - skip
    legs += [r.leg] * m
    kinds += [MOVE] * m
    where += r.arcs[skip:].tolist()
    t0 += r.t0[skip:].tolist()
    legs.append(r.leg)
    kinds.append(r.end)
    where.append(r.end_arc if r.end == CUT else r.end_place)
    t0.append(r.end_step)
    return key_of(ts, legs, np.array(kinds), where, t0)


class CandidateLookup:
    """Find routes' candidates in a model by key (sorted keys, binary search)."""

    def __init__(self, ts: TimeSpace):
        self.ts = ts
        keys = candidate_keys(ts)
        self.order = np.argsort(keys, kind="stable")
        self.sorted = keys[self.order]

    def find(self, keys: np.ndarray) -> np.ndarray:
        """Candidate index per key, -1 where the model has no such candidate."""
        pos = np.searchsorted(self.sorted, keys)
        pos = np.minimum(pos, len(self.sorted) - 1)
        hit = (len(self.sorted) > 0) & (self.sorted[pos] == keys)
        return np.where(hit, self.order[pos], -1)

    def vector(self, plan: Plan) -> np.ndarray | None:
        """The plan as a 0/1 vector over the model's arc candidates; None if some
        movement of it is not a candidate of this model."""
        x = np.zeros(len(self.ts.cand))
        for r in plan:
            idx = self.find(route_keys(self.ts, r))
            if (idx < 0).any():
                return None
            x[idx] = 1.0
        return x


def leg_paths(ts: TimeSpace, x: np.ndarray) -> list[np.ndarray]:
    """Candidate indices chosen for each leg, in path order (start ... sink): the order
    the timetable is written in."""
    chosen = np.flatnonzero(x[: len(ts.cand)] > 0.5)
    c = ts.cand
    # zero-length arcs (start, sinks) sort around the moves that share their step
    rank = np.select([c.kind[chosen] == START, c.kind[chosen] == MOVE], [0, 1], 2)
    # (a cut move ends its leg: it sorts with the sinks, after the moves into its place)
    order = np.lexsort((c.t1[chosen], rank, c.t0[chosen], c.leg[chosen]))
    chosen = chosen[order]
    bounds = np.searchsorted(c.leg[chosen], np.arange(len(ts.legs) + 1))
    return [chosen[bounds[i] : bounds[i + 1]] for i in range(len(ts.legs))]


def routes_from_vector(ts: TimeSpace, x: np.ndarray) -> Plan:
    """Read each leg's route back from a model's 0/1 solution."""
    c = ts.cand
    plan: Plan = []
    for leg, path in zip(ts.legs, leg_paths(ts, x), strict=True):
        kinds = c.kind[path]
        start = path[kinds == START]
        moves = path[kinds == MOVE]
        ends = path[np.isin(kinds, ENDS)]
        if len(start) == 0 or len(ends) == 0 or c.kind[ends[0]] == SKIP:
            plan.append(Route.skipped(leg.index))
            continue
        e = int(ends[0])
        kind = int(c.kind[e])
        begin = int(c.t0[start[0]])
        arcs, t0 = c.arc[moves].astype(np.int64), c.t0[moves].astype(np.int64)
        if leg.dwell_steps:  # the start arc stood the dwell: its waits, written out
            waits, at = ts.expansion.dwell_waits(leg.index, begin)
            arcs, t0 = np.concatenate([waits, arcs]), np.concatenate([at, t0])
        plan.append(Route(
            leg.index, begin, arcs, t0, kind,
            int(c.src[e]) if kind != COMPLETE else int(leg.dest),
            int(c.t0[e]), int(c.arc[e]) if kind == CUT else -1,
        ))  # fmt: skip
    return plan
