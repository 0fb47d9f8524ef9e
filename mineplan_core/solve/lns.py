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

import numpy as np

from ..backends.highs import solve_highs
from ..expansion import Expansion
from ..formulation import LinearProgram, build_formulation
from ..routes import CandidateLookup, Plan, Route, plan_cost, route_cost, routes_from_vector
from ..timespace import build_timespace
from ..warmstart import directions_from_arcs
from .occupancy import Occupancy
from .params import SolveParams
from .prioritised import plan_train, trains_of
from .region import at_edge, region_windows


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

    def train_cost(self, k: int) -> float:
        return sum(route_cost(self.exp, self.plan[li]) for li in self.trains[k])

    def replan(self, chosen: list[int], order: list[int]) -> bool:
        """Re-plan trains `chosen` (indices into `trains`) in `order`; keep if cheaper."""
        old = [self.plan[li] for k in chosen for li in self.trains[k]]
        old_cost = sum(route_cost(self.exp, r) for r in old)
        for r in old:
            self.occ.book(r, -1)
        new: list[Route] = []
        for k in order:
            routes = plan_train(self.exp, self.trains[k], self.occ)
            for r in routes:
                self.occ.book(r)
            new += routes
        new_cost = sum(route_cost(self.exp, r) for r in new)
        if new_cost < old_cost - 1e-6:
            for r in new:
                self.plan[r.leg] = r
            self.cost += new_cost - old_cost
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


def neighbourhood(local: Local, rng: np.random.Generator, size: int, alone: np.ndarray) -> list:
    """Trains to take out together: around a delayed train, consecutive ones, or random."""
    n = len(local.trains)
    size = min(size, n)
    kind = rng.choice(["related", "consecutive", "random"], p=[0.5, 0.3, 0.2])
    starts = start_steps(local)
    if kind == "random":
        return sorted(rng.choice(n, size=size, replace=False).tolist())
    if kind == "consecutive":
        order = np.argsort(starts, kind="stable")
        first = int(rng.integers(0, max(1, n - size + 1)))
        return sorted(order[first : first + size].tolist())
    weight = np.maximum(delays(local, alone), 0) + 1.0
    seed = int(rng.choice(n, p=weight / weight.sum()))
    near = np.argsort(np.abs(starts - starts[seed]), kind="stable")
    return sorted(near[:size].tolist())


def recreate_order(local: Local, chosen: list[int], rng: np.random.Generator) -> list[int]:
    """The order to put taken-out trains back: random, by departure, or latest first."""
    starts = start_steps(local)
    how = rng.choice(["random", "departure", "reverse"], p=[0.6, 0.2, 0.2])
    if how == "random":
        return [chosen[i] for i in rng.permutation(len(chosen))]
    by_start = sorted(chosen, key=lambda k: starts[k])
    return by_start if how == "departure" else by_start[::-1]


class Region:
    """The trust-region model around a plan, ready for neighbourhood MIPs."""

    def __init__(self, exp: Expansion, plan: Plan, delta: np.ndarray):
        self.exp, self.delta = exp, delta
        self.windows = region_windows(exp, plan, delta)
        self.ts = build_timespace(exp.scenario, expansion=exp, windows=self.windows)
        self.form = build_formulation(self.ts)
        self.lookup = CandidateLookup(self.ts)
        self.csc = self.form.matrix.tocsc()
        self.csr = self.form.matrix.tocsr()
        if not self.set_plan(plan):
            raise ValueError("a plan is always inside the region built around it")

    def set_plan(self, plan: Plan) -> bool:
        """Make `plan` the point the neighbourhoods start from; False if outside."""
        x = self.lookup.vector(plan)
        if x is None:
            return False
        full = np.zeros(self.form.n_vars)
        full[: self.form.n_x] = x
        full[self.form.n_x :] = directions_from_arcs(self.form, full)
        self.x, self.ax = full, self.form.matrix @ full
        return True

    def sub_mip(self, legs: list[int], params: SolveParams, time_s: float) -> Plan | None:
        """Re-solve with `legs` free and everything else fixed; the better plan, or None."""
        form, c = self.form, self.ts.cand
        cols = np.flatnonzero(np.isin(c.leg, legs))
        if len(cols) == 0 or time_s <= 0.01:
            return None
        rows = np.unique(self.csc[:, cols].indices)
        extra = self.csr[rows].indices
        cols = np.union1d(cols, extra[extra >= form.n_x])  # their direction variables too
        a = self.csc[:, cols][rows]
        shift = self.ax[rows] - a @ self.x[cols]
        lp = LinearProgram(a.tocsr(), form.cost[cols], form.row_lo[rows] - shift,
                           form.row_hi[rows] - shift)  # fmt: skip
        res = solve_highs(
            lp,
            time_limit_s=time_s,
            threads=params.threads,
            seed=params.seed,
            warm_start=self.x[cols],
            options={"presolve": "off", "mip_max_nodes": params.sub_mip_nodes},
        )
        if not res.has_solution or res.objective >= float(form.cost[cols] @ self.x[cols]) - 1e-6:
            return None
        full = self.x.copy()
        full[cols] = np.round(res.x)
        return routes_from_vector(self.ts, full)

    def edges(self, plan: Plan) -> np.ndarray:
        """Per leg: does the plan sit on this region's edge?"""
        return at_edge(self.exp, plan, self.windows)
