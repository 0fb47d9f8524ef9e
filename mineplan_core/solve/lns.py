"""Large-neighbourhood search: take some trains out of the plan and put them back better.

Two kinds of move, both deterministic for a seed (counted in moves, never in
seconds, so a longer budget repeats a shorter one's moves and then does more):

* ruin and recreate: the chosen trains' routes are removed from the occupancy
  and re-planned one at a time by prioritised planning, in a new order, around
  everybody else; kept when the plan got cheaper. Milliseconds a move.
* neighbourhood MIP: in the trust-region model around the plan, every candidate
  of the chosen trains is free and everything else stays as planned; the small
  MIP (warm-started from the plan, a node limit as its work limit) may reorder
  their meets and their turns at the load-outs in ways one-at-a-time planning
  cannot.

Neighbourhoods: trains that delay each other (a train and those running closest
to it in time), trains departing one after another, and random sets; their size
adapts (grows after a failure, shrinks after a success).
"""

from __future__ import annotations

import time

import numpy as np

from ..model.expansion import Expansion
from ..model.formulation import Taken, build_formulation
from ..model.routes import (
    CandidateLookup,
    Plan,
    Route,
    plan_cost,
    route_cost,
    routes_from_vector,
)
from ..model.timespace import CANCEL, CUT, MOVE, START, Adjustment, build_timespace
from .backends.highs import HighsOptions, solve_mip
from .occupancy import Occupancy
from .params import SolveParams
from .prioritised import plan_train, trains_of
from .region import at_edge, region_windows
from .warmstart import directions_from_arcs


class Local:
    """The plan being improved, with its occupancy booked, for ruin-and-recreate moves."""

    def __init__(self, exp: Expansion, plan: Plan):
        self.exp = exp
        self.plan = list(plan)
        self.occ = Occupancy(exp)
        self.occ.book_plan(self.plan)
        self.cost = plan_cost(exp, self.plan)
        self.trains = trains_of(exp)
        self.alone = np.zeros(len(self.trains))  # filled by `delays_known`
        self.tries = np.zeros(len(self.trains), dtype=np.int64)  # moves on a cancelled train

    def train_cost(self, k: int) -> float:
        return sum(route_cost(self.exp, self.plan[li]) for li in self.trains[k])

    def replan(self, chosen: list[int], order: list[int], accept,
               deadline: float | None = None) -> bool:  # fmt: skip
        """Re-plan trains `chosen` (indices into `trains`) in `order`; keep the result
        when `accept(new total cost)` says so, else put the old routes back. At
        `deadline` (perf_counter) the move is given up and the old routes put back: a
        move freeing everybody from some moment on is a whole prioritised pass."""
        old = [self.plan[li] for k in chosen for li in self.trains[k]]
        old_cost = sum(route_cost(self.exp, r) for r in old)
        for r in old:
            self.occ.book(r, -1)
        new: list[Route] = []
        late = False
        for k in order:
            if deadline is not None and time.perf_counter() >= deadline:
                late = True
                break
            routes = plan_train(self.exp, self.trains[k], self.occ)
            for r in routes:
                self.occ.book(r)
            new += routes
        total = self.cost + sum(route_cost(self.exp, r) for r in new) - old_cost
        if not late and accept(total):
            for r in new:
                self.plan[r.leg] = r
            self.cost = total
            return True
        for r in new:
            self.occ.book(r, -1)
        for r in old:
            self.occ.book(r)
        return False


def delays(local: Local, alone: np.ndarray) -> np.ndarray:
    """Per train: what it costs in the plan beyond what it would cost alone."""
    return np.array([local.train_cost(k) for k in range(len(local.trains))]) - alone


def start_steps(local: Local) -> np.ndarray:
    """Per train: the step its first leg starts (its requested step if not run)."""
    out = []
    for legs in local.trains:
        r = local.plan[legs[0]]
        out.append(r.start if r.start is not None else local.exp.e_start[legs[0]])
    return np.array(out, dtype=float)


#: how to choose the trains taken out, and the order they are put back in
DESTROY = ("related", "consecutive", "platoon", "random", "suffix")
REPAIR = ("random", "departure", "current", "batched", "shortest", "delayed", "weighted")


class Operators:
    """Adaptive choice of (destroy, repair) pairs, as in adaptive large-neighbourhood
    search: a pair that found better plans is chosen more often. Scores are counted
    in moves, so the choice is the same for a seed however fast the machine is."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.pairs = [(d, r) for d in DESTROY for r in REPAIR]
        self.weight = np.ones(len(self.pairs))
        self.score = np.zeros(len(self.pairs))
        self.used = np.zeros(len(self.pairs))
        self.moves = 0

    def pick(self) -> int:
        return int(self.rng.choice(len(self.pairs), p=self.weight / self.weight.sum()))

    def reward(self, i: int, gain: float) -> None:
        """gain: 3 a new best plan, 1 a better current plan, 0.3 kept, 0 rejected."""
        self.score[i] += gain
        self.used[i] += 1
        self.moves += 1
        if self.moves % 50 == 0:
            seen = self.used > 0
            self.weight[seen] = 0.7 * self.weight[seen] + 0.3 * (
                0.05 + self.score[seen] / self.used[seen]
            )
            self.score[:] = 0
            self.used[:] = 0


#: moves spent on one cancelled train before the search stops insisting on it (it may
#: not fit at all: then cancelling it is right)
CANCEL_TRIES = 30


def cancelled(local: Local) -> np.ndarray:
    """Trains the plan cancels or does not run, worth bringing back first: a cancellation
    is the most expensive term of the objective. One tried `CANCEL_TRIES` times is left."""
    out = [k for k, legs in enumerate(local.trains)
           if local.tries[k] < CANCEL_TRIES and (local.plan[legs[0]].start is None or any(
               local.plan[li].end == CANCEL for li in legs))]  # fmt: skip
    return np.array(out, dtype=np.int64)


def neighbourhood(local: Local, rng: np.random.Generator, size: int, alone: np.ndarray,
                  kind: str) -> list[int]:  # fmt: skip
    """Trains to take out together (indices into `local.trains`). While the plan cancels
    a train, every neighbourhood is one around it (the trains nearest it in time), so
    the search removes cancellations before anything else."""
    n = len(local.trains)
    size = min(size, n)
    starts = start_steps(local)
    lost = cancelled(local)
    if len(lost):
        seed = int(lost[0])  # the earliest in train order: the same for a seed
        local.tries[seed] += 1
        near = np.argsort(np.abs(starts - starts[seed]), kind="stable")
        # the cancelled train first: a neighbourhood MIP frees the first few only
        return [seed, *sorted(k for k in near[:size].tolist() if k != seed)][:size]
    if kind == "random":
        return sorted(rng.choice(n, size=size, replace=False).tolist())
    if kind == "consecutive":
        order = np.argsort(starts, kind="stable")
        first = int(rng.integers(0, max(1, n - size + 1)))
        return sorted(order[first : first + size].tolist())
    if kind == "suffix":  # everybody from some moment on: a new order for the rest
        order = np.argsort(starts, kind="stable")
        first = int(rng.integers(0, max(1, n - 2)))
        return sorted(order[first:].tolist())
    if kind == "platoon":  # trains from one origin, one after another
        origins = np.array([local.exp.legs[t[0]].origin for t in local.trains])
        pick = origins == origins[int(rng.integers(0, n))]
        same = np.flatnonzero(pick)[np.argsort(starts[pick], kind="stable")]
        first = int(rng.integers(0, max(1, len(same) - size + 1)))
        return sorted(same[first : first + size].tolist())
    weight = np.maximum(delays(local, alone), 0) + 1.0
    seed = int(rng.choice(n, p=weight / weight.sum()))
    near = np.argsort(np.abs(starts - starts[seed]), kind="stable")
    return sorted(near[:size].tolist())


def _requested(local: Local, k: int) -> float:
    return local.exp.legs[local.trains[k][0]].depart_min


def _weight(local: Local, k: int) -> float:
    """Train k's delay weight (priority x its class's delay_weight)."""
    return local.exp.legs[local.trains[k][0]].weight


def recreate_order(local: Local, chosen: list[int], rng: np.random.Generator, how: str,
                   alone: np.ndarray) -> list[int]:  # fmt: skip
    """The order to put taken-out trains back."""
    if how == "random":
        return [chosen[i] for i in rng.permutation(len(chosen))]
    if how == "departure":  # ties: the heavier delay weight (priority x class) first
        return sorted(chosen, key=lambda k: (_requested(local, k), -_weight(local, k), k))
    if how == "current":
        starts = start_steps(local)
        return sorted(chosen, key=lambda k: (starts[k], k))
    if how == "shortest":  # the train that costs least on its own first
        return sorted(chosen, key=lambda k: (alone[k], k))
    if how == "delayed":  # the most (weighted) delay first
        late = delays(local, alone)
        return sorted(chosen, key=lambda k: (-late[k] * _weight(local, k), k))
    if how == "weighted":  # requested departure plus some of the train's own length
        w = float(rng.choice([0.25, 0.5, 1.0, 2.0]))
        return sorted(chosen, key=lambda k: (_requested(local, k) + w * alone[k], k))
    # batched: by origin, in batches of k, each origin's trains by departure
    k = int(rng.integers(2, 5))
    streams: dict[int, list[int]] = {}
    for t in recreate_order(local, chosen, rng, "departure", alone):
        streams.setdefault(local.exp.legs[local.trains[t][0]].origin, []).append(t)
    lanes = list(streams.values())
    if rng.random() < 0.5:
        lanes.reverse()
    out: list[int] = []
    for i in range(0, max(len(x) for x in lanes), k):
        for lane in lanes:
            out += lane[i : i + k]
    return out


def neighbourhood_mip(local: Local, chosen: list[int], delta: np.ndarray, params: SolveParams,
                     time_s: float) -> bool:  # fmt: skip
    """Re-solve trains `chosen` together as a MIP, everybody else fixed; True when the
    plan got cheaper (and `local` now holds it).

    The model holds only the chosen trains' candidates inside the trust region
    around their routes, minus every candidate the fixed trains block, with the
    capacity the fixed trains leave (`formulation.Taken`): tens of milliseconds to
    build, however long the shift. `delta` (steps per leg) doubles for a leg whose
    new route sits on the region's edge.
    """
    exp, occ = local.exp, local.occ
    legs = sorted(li for k in chosen for li in local.trains[k])
    old = [local.plan[li] for li in legs]
    if time_s <= 0.01:
        return False
    for r in old:
        occ.book(r, -1)
    try:
        windows = region_windows(exp, local.plan, delta)
        ts = build_timespace(exp.scenario, expansion=exp, windows=windows, legs=legs)
        ts = Adjustment(forbid=_blocked_candidates(ts, occ)).apply(ts)
        form = build_formulation(ts, Taken(groups=occ.grp, resources=occ.res))
        x = CandidateLookup(ts).vector(old)
        if x is None:  # the old routes always fit around the others: a bug if not
            return False
        warm = np.zeros(form.n_vars)
        warm[: form.n_x] = x
        warm[form.n_x :] = directions_from_arcs(form, warm)
        opts = HighsOptions(
            time_limit_s=time_s,
            threads=params.threads,
            seed=params.seed,
            extra={"presolve": "off", "mip_max_nodes": params.sub_mip_nodes},
        )
        res = solve_mip(form, opts, warm_start=warm)
        if not res.has_solution or res.objective >= float(form.cost @ warm) - 1e-6:
            return False
        routes = routes_from_vector(ts, np.round(res.x))
        new = [routes[li] for li in legs]
        # the region grows where the new plan sits on its edge (bounded: 8 x)
        grow = np.flatnonzero(at_edge(exp, routes, windows))
        grow = grow[np.isin(grow, legs)]
        delta[grow] = np.minimum(delta[grow] * 2, 8 * delta.min(initial=1))
    finally:
        for r in old:
            occ.book(r)
    for r in old:
        occ.book(r, -1)
    for r in new:
        occ.book(r)
        local.plan[r.leg] = r
    local.cost = plan_cost(exp, local.plan)
    return True


def _blocked_candidates(ts, occ: Occupancy) -> np.ndarray:
    """Candidates the booked trains block outright (a move that would not fit)."""
    c = ts.cand
    out = np.zeros(len(c), dtype=bool)
    cls_of = np.array([leg.cls for leg in ts.legs], dtype=np.int64)
    for kind, cut in ((MOVE, False), (CUT, True)):
        for cls in np.unique(cls_of):  # a move lasts its train class's steps
            idx = np.flatnonzero((c.kind == kind) & (cls_of[c.leg] == cls))
            if len(idx) == 0:
                continue
            arcs, pos = np.unique(c.arc[idx], return_inverse=True)
            out[idx] = occ.blocked(arcs, cut=cut, cls=int(cls))[pos, c.t0[idx]]
    starts = np.flatnonzero((c.kind == START) & np.array(
        [ts.legs[int(leg)].is_first for leg in c.leg], dtype=bool))  # fmt: skip
    for i in starts:
        out[i] = occ.start_blocked(int(c.dst[i]))[int(c.t1[i])]
    return out
