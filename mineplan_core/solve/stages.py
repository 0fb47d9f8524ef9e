"""The stages of a solve: each takes the incumbent and a deadline and leaves a better one.

`stage(ctx, incumbent, deadline)` offers plans to the incumbent (which keeps
only better, validated ones) and returns when its work is done or the deadline
has passed. The strategy (`strategy.py`) is a flat list of them.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

import numpy as np

from .. import interrupt
from ..model.expansion import Expansion
from ..model.formulation import Formulation, build_formulation
from ..model.routes import CandidateLookup, Plan, plan_cost, routes_from_vector
from ..model.timespace import TimeSpace, build_timespace
from .backends import SolveResult, relative_gap
from .backends.highs import HighsOptions, solve_lp, solve_mip
from .incumbent import Incumbent, Progress
from .lns import Local, Operators, neighbourhood, neighbourhood_mip, recreate_order
from .occupancy import Occupancy
from .pace import Clock, Pace
from .params import BoundKind, SolveParams, StageRecord
from .prioritised import plan_train, prioritised_plan, trains_of
from .region import region_windows
from .warmstart import directions_from_arcs


@dataclass
class Context:
    """What every stage reads: the problem, the parameters, and shared bookkeeping."""

    exp: Expansion
    params: SolveParams
    say: Progress
    t_start: float
    rng: np.random.Generator = field(init=False)
    alone: np.ndarray = field(init=False)  # per train: its cost alone on the railway
    stop: threading.Event = field(default_factory=threading.Event)
    #: a global lower bound found beside the search (the whole model's LP): set by the
    #: second core's thread, read by the search to stop once its plan is proven
    beside_bound: float = -float("inf")
    #: the search's best objective so far, for the second core to see it is proven
    best_objective: float = float("inf")
    model: tuple[TimeSpace, Formulation] | None = None  # the last model built
    #: the whole model (exact reachability, no band), once built (`whole_model`)
    whole: tuple[TimeSpace, Formulation] | None = None
    timings: dict = field(default_factory=lambda: dict.fromkeys(
        ("heuristic_s", "lp_s", "handoff_s", "solve_s"), 0.0))  # fmt: skip
    records: list[StageRecord] = field(default_factory=list)
    #: the clock every stage's deadline is read on (a test may give its own)
    clock: Clock = time.perf_counter
    #: how far past a stage's deadline a better plan may still be validated and taken
    #: (the pipeline's output reserve: the final plan is not validated again)
    grace_s: float = 0.0
    #: how long each kind of work takes (`pace.py`): work that would end past the
    #: deadline is not started
    paces: dict[str, Pace] = field(default_factory=dict)
    #: the whole model's MIP runs beside the search from its start (a caller's plan:
    #: online), so the search leaves MIPs to it and only ruins and recreates
    whole_mip_beside: bool = False

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.params.seed)
        self.alone = np.zeros(len(trains_of(self.exp)))
        step = self.exp.scenario.time_step_min
        self.base_delta = max(1, int(np.ceil(self.params.trust_region_min / step - 1e-9)))

    def proven(self, objective: float) -> bool:
        """Does a lower bound found beside the search prove `objective` optimal?"""
        return relative_gap(objective, self.beside_bound) <= self.params.mip_rel_gap + 1e-9

    def left(self, deadline: float) -> float:
        if interrupt.requested():  # the user's Ctrl-C: no time left for any stage
            return 0.0
        return deadline - self.clock()

    def pace(self, name: str, first_s: float = 0.0) -> Pace:
        """The solve's one estimate of how long `name` work takes (made on first use)."""
        if name not in self.paces:
            self.paces[name] = Pace(name, first_s, self.clock)
        return self.paces[name]

    def done(self, deadline: float) -> bool:
        return self.stop.is_set() or self.left(deadline) <= 0.0

    def whole_model(self) -> tuple[TimeSpace, Formulation]:
        """The whole model and its formulation, built on first use (its LP bound and
        the MIP beside the search read the same one)."""
        if self.whole is None:
            ts = build_timespace(self.exp.scenario, band_min=None, expansion=self.exp)
            self.whole = (ts, build_formulation(ts))
        return self.whole


#: the least time the first plan is given, whatever the limit (README: the deadline)
FIRST_PLAN_MIN_S = 0.4


def first_plan(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """Prioritised planning in departure order: the first plan, and every train's cost
    alone (the uncoupled bound, and how much each train is delayed by the others)."""
    t0 = ctx.clock()
    ctx.say("heuristic", "prioritised planning: trains one at a time", np.nan, np.nan, np.nan)
    # every method promises at least this plan (issue 17): under a limit shorter than
    # FIRST_PLAN_MIN_S it still gets that long, so a tiny limit is not "everyone cancelled"
    # on a line whose first plan takes a few hundredths of a second
    # it ends early enough for its plan to be validated by the deadline
    until = max(deadline - inc.validation.estimate_s, ctx.t_start + FIRST_PLAN_MIN_S)
    trains = trains_of(ctx.exp)
    # the pass is timed per train placed: other priority orders cost about as much
    with ctx.pace("pass").timed():
        plan = prioritised_plan(ctx.exp, deadline=until)
    placed = sum(r.start is not None for r in plan)  # legs: a pass cut short places fewer
    ctx.pace("train").record(ctx.clock() - t0, max(1, placed * len(trains) / max(1, len(plan))))
    inc.offer(plan, "heuristic (prioritised planning)")
    _uncoupled(ctx, inc, deadline, trains)
    ctx.best_objective = inc.objective
    ctx.timings["heuristic_s"] += ctx.clock() - t0


def _uncoupled(ctx: Context, inc: Incumbent, deadline: float, trains) -> None:
    """Every train alone (`ctx.alone`) and their sum, the uncoupled bound: as much work
    again as the first plan, done train by train while a train still fits before the
    deadline; the bound is raised only when every train was planned (a partial sum is
    not a bound of the whole: the plan goes out without one)."""
    empty = Occupancy(ctx.exp)
    alone = ctx.pace("alone", first_s=ctx.pace("train").estimate_s)
    costs = []
    for legs in trains:
        if ctx.done(deadline) or not alone.fits(deadline):
            break
        with alone.timed():
            costs.append(plan_cost(ctx.exp, plan_train(ctx.exp, legs, empty)))
    ctx.alone[: len(costs)] = costs
    if len(costs) == len(trains):
        inc.raise_bound(float(ctx.alone.sum()), BoundKind.UNCOUPLED)


def priority_orders(exp: Expansion, alone: np.ndarray) -> list[list[list[int]]]:
    """Priority orders worth trying on a congested line, the most promising first.

    Short journeys first within spans of requested departure (a train that is done
    soon frees the line for everybody: shortest-job-first, the rule that minimises
    total time on one machine), departure plus some of the journey's own length,
    and trains from one place in batches of k (a batch running one way behind each
    other crosses the opposing trains once instead of once per train). Where trains'
    delay weights differ (priorities, classes: issue 21), the heaviest first (by
    departure within a weight) leads.
    """
    trains = trains_of(exp)
    dep = np.array([exp.legs[t[0]].depart_min for t in trains])
    idx = np.arange(len(trains))
    orders = []
    weight = np.array([exp.legs[t[0]].weight for t in trains])
    if len(trains) and weight.min() < weight.max():
        orders.append(np.lexsort((idx, dep, -weight)))
    for span in (120.0, 240.0, 60.0):
        orders.append(np.lexsort((idx, alone, dep // span)))
    for w in (0.5, 0.25, 1.0, 2.0):
        orders.append(np.lexsort((idx, dep + w * alone)))
    orders.append(np.lexsort((idx, alone)))
    by_origin: dict[int, list[int]] = {}
    for k in np.lexsort((idx, dep)):
        by_origin.setdefault(exp.legs[trains[k][0]].origin, []).append(int(k))
    streams = list(by_origin.values())
    for batch in (2, 4, 3, 6):
        for first in range(min(2, len(streams))):
            turn = streams[first:] + streams[:first]
            order = []
            for i in range(0, max(len(s) for s in turn), batch):
                for lane in turn:
                    order += lane[i : i + batch]
            orders.append(np.array(order))
    return [[trains[int(k)] for k in order] for order in orders]


#: a neighbourhood MIP's expected time (its build and HiGHS) until the first one is timed:
#: measured 0.85 s for 2 of 100 trains over 24 h under a load of 4, and 5 s for one of
#: 60 trains (3 s of them HiGHS's time limit) under a load of 5.5
MIP_FIRST_S = 1.0

#: the share of the time left that other priority orders may take (the most promising
#: come first; 100 trains over 24 h: about 1 s of work each, 16 orders)
ORDERS_SHARE = 0.25


def neighbourhoods_until_stuck(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """The search as a warm start for the whole model: until it finds nothing better."""
    neighbourhoods(ctx, inc, deadline, until_stuck=True)


def better_orders(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """Prioritised planning again in other priority orders (`priority_orders`), for at
    most `ORDERS_SHARE` of the time left: on a whole day each order costs as much as
    the first plan, and the search gains more from the rest."""
    t0 = ctx.clock()
    deadline = min(deadline, t0 + ORDERS_SHARE * ctx.left(deadline))
    passes = ctx.pace("pass")
    for order in priority_orders(ctx.exp, ctx.alone):
        # a pass cut short by the deadline cancels the trains it did not place: worse
        # than the plan in hand, so one that would not end in time is not begun
        if ctx.done(deadline) or not passes.fits(deadline):
            break
        with passes.timed():
            inc.offer(prioritised_plan(ctx.exp, order, deadline=deadline),
                      "prioritised planning, another order")  # fmt: skip
    ctx.best_objective = inc.objective
    ctx.timings["heuristic_s"] += ctx.clock() - t0


def neighbourhoods(
    ctx: Context, inc: Incumbent, deadline: float, until_stuck: bool = False
) -> None:
    """Large-neighbourhood search until the deadline (see `lns.py`): mostly ruin and
    recreate; now and then a neighbourhood MIP in the trust region around the plan.

    A move is kept when the plan stays within a threshold of the best plan known
    (record-to-record travel: the search may cross a ridge to a better valley);
    the threshold halves every `lns_half_life` moves, and the search returns to the
    best plan after `lns_restart` moves that found nothing better. Only better
    plans reach the incumbent. `until_stuck`: end there instead (the whole model
    follows on the same core). `max_moves` ends it too.
    """
    p = ctx.params
    exp = ctx.exp
    if inc.plan is None:  # no plan validated yet (nothing to search around): the fallback
        return
    local = Local(exp, inc.plan)
    lo, hi = p.lns_trains
    size = lo
    delta = np.full(len(exp.legs), ctx.base_delta, dtype=np.int64)
    fails, since_best, moves = 0, 0, 0
    mip_rate = 0.0 if ctx.whole_mip_beside else p.lns_mip_rate

    def accept(total: float) -> bool:
        slack = p.lns_threshold * 0.5 ** (moves / p.lns_half_life)
        return total < local.cost - 1e-6 or total <= inc.objective * (1 + slack)

    ops = Operators(ctx.rng)
    # what a move costs, learnt from the moves before it: a move that would end past
    # the deadline is not begun (the search ends there: a prefix of a longer search)
    train, mip = ctx.pace("train"), ctx.pace("neighbourhood MIP", first_s=MIP_FIRST_S)
    while not ctx.done(deadline) and not ctx.proven(inc.objective):
        if p.max_moves is not None and moves >= p.max_moves:
            break
        moves += 1
        op = ops.pick()
        destroy, repair = ops.pairs[op]
        chosen = neighbourhood(local, ctx.rng, size, ctx.alone, destroy)
        before = local.cost
        t0 = ctx.clock()
        if ctx.rng.random() >= mip_rate:
            order = recreate_order(local, chosen, ctx.rng, repair, ctx.alone)
            if not train.fits(deadline):
                break
            # no train is begun that would end past the deadline: the move is given up
            kept = local.replan(chosen, order, accept, deadline - train.estimate_s)
            train.record(ctx.clock() - t0, len(order))
        else:
            # a few trains: a neighbourhood MIP grows fast with every train set free
            if not mip.fits(deadline):
                break
            # HiGHS gets the time left less what the move's build took before (a whole
            # move's time: the build's is in it); it stops on its node limit first
            # unless time is short, so the search stays the same for a seed
            left = ctx.left(deadline) - mip.estimate_s
            kept = neighbourhood_mip(local, chosen[: p.mip_trains], delta, p,
                                     min(p.sub_mip_time_s, left))  # fmt: skip
            mip.record(ctx.clock() - t0)
            ctx.timings["solve_s"] += ctx.clock() - t0
            mip_rate = min(0.5, mip_rate * 1.5) if kept else max(0.01, mip_rate * 0.9)
        improved = local.cost < before - 1e-6
        better = local.cost < inc.objective - 1e-6
        # a better plan is taken only validated: if that would end too late, the search
        # ends here with the best plan validated so far
        if better and not inc.validation.fits(deadline + ctx.grace_s):
            break
        best = better and inc.offer(local.plan, "large-neighbourhood search", local.cost)
        ctx.best_objective = inc.objective
        ops.reward(op, 3.0 if best else 1.0 if improved else 0.3 if kept else 0.0)
        since_best = 0 if best else since_best + 1
        if since_best >= p.lns_restart:  # back to the best plan known
            if until_stuck:
                break
            local, since_best = Local(exp, inc.plan), 0
        if improved:
            fails, size = 0, max(lo, size - 1)
        else:
            fails += 1
            if fails % 8 == 0:
                size = lo + (size - lo + 1) % (hi - lo + 1)  # sizes cycle lo .. hi


class WholeModel:
    """The whole model (exact reachability, no band): solved by HiGHS from the plan,
    beside the search on the second core or as the last stage."""

    bound_kind, lp_kind = BoundKind.MIP, BoundKind.LP
    label = "mip (HiGHS, whole model)"
    lp_bound: float | None = None
    highs = None  # the running HiGHS, to cancel
    cancelled = False
    lock = threading.Lock()

    def __init__(self, ctx: Context):
        self.ctx = ctx
        self.ts, self.form = ctx.whole_model()
        self.result: SolveResult | None = None

    def warm(self, plan: Plan | None) -> np.ndarray | None:
        if plan is None:  # no plan validated yet: a cold start
            return None
        x = CandidateLookup(self.ts).vector(plan)
        if x is None:
            return None
        full = np.zeros(self.form.n_vars)
        full[: self.form.n_x] = x
        full[self.form.n_x :] = directions_from_arcs(self.form, full)
        return full

    def solve(self, plan: Plan, deadline: float) -> None:
        """The LP relaxation first (its bound often proves the plan optimal at once on
        an easy shift), then the MIP from the plan until the deadline."""
        p, ctx = self.ctx.params, self.ctx
        left = max(0.05, deadline - time.perf_counter())
        if self.lp_kind != BoundKind.REGION and np.isfinite(ctx.beside_bound):
            lp = SolveResult("optimal", None, ctx.beside_bound, ctx.beside_bound, 0.0, 0.0)
        else:  # not solved before the search began
            lp = solve_lp(self.form, HighsOptions(time_limit_s=left, threads=p.threads))
            ctx.timings["lp_s"] += lp.solve_s
            ctx.timings["handoff_s"] += lp.handoff_s
        warm = self.warm(plan)
        objective = float(self.form.cost @ warm) if warm is not None else float("inf")
        if lp.status == "optimal":
            self.lp_bound = lp.objective
            if self.lp_kind != BoundKind.REGION:
                ctx.beside_bound = lp.objective
            # proven already (the search beside may have found the optimum meanwhile):
            # no MIP to run, its root alone can take seconds to interrupt
            best = min(objective, ctx.best_objective)
            if relative_gap(best, lp.objective) <= p.mip_rel_gap + 1e-9:
                self.result = SolveResult("optimal", None, best, lp.objective, 0.0, 0.0)
                return
        opts = HighsOptions(
            time_limit_s=max(0.05, deadline - time.perf_counter()),
            mip_rel_gap=p.mip_rel_gap,
            threads=p.threads,
            seed=p.seed,
        )
        res = solve_mip(
            self.form,
            opts,
            warm_start=warm,
            on_start=self._started,
        )
        ctx.timings["handoff_s"] += res.handoff_s
        ctx.timings["solve_s"] += res.solve_s
        self.result = res

    def _started(self, highs) -> None:
        with self.lock:
            self.highs = highs
            if self.cancelled:
                highs.cancelSolve()

    def cancel(self) -> None:
        """Stop the MIP now (the search beside it proved its plan optimal)."""
        with self.lock:
            self.cancelled = True
            if self.highs is not None:
                self.highs.cancelSolve()

    def offer_to(self, inc: Incumbent) -> None:
        if self.lp_bound is not None:
            inc.raise_bound(self.lp_bound, self.lp_kind)
        res = self.result
        if res is None:
            return
        if res.has_solution:
            inc.offer(routes_from_vector(self.ts, res.x), self.label)
        inc.raise_bound(res.bound, self.bound_kind)


class RegionModel(WholeModel):
    """The trust region around a plan, solved whole by HiGHS: a bound (and a proof)
    that holds inside the region only."""

    bound_kind = lp_kind = BoundKind.REGION
    label = "mip (HiGHS, trust region)"

    def __init__(self, ctx: Context, plan: Plan, delta: np.ndarray):
        self.ctx = ctx
        windows = region_windows(ctx.exp, plan, delta)
        self.ts = build_timespace(ctx.exp.scenario, expansion=ctx.exp, windows=windows)
        self.form = build_formulation(self.ts)
        self.result = None


def lp_bound(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """The LP relaxation of a small whole model: a global bound in milliseconds."""
    form = ctx.whole_model()[1]
    opts = HighsOptions(time_limit_s=max(0.05, ctx.left(deadline)), threads=ctx.params.threads)
    lp = solve_lp(form, opts)
    ctx.timings["lp_s"] += lp.solve_s
    if lp.status == "optimal":
        inc.raise_bound(lp.objective, BoundKind.LP)
        ctx.beside_bound = max(ctx.beside_bound, lp.objective)


def whole_model(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """The last stage on a small model: HiGHS on the whole model from the plan."""
    whole = WholeModel(ctx)
    ctx.model = (whole.ts, whole.form)
    ctx.say("mip", f"whole model ({whole.form.n_vars} variables) from the best plan",
            inc.objective, inc.bound, inc.gap)  # fmt: skip
    whole.solve(inc.plan, deadline)
    whole.offer_to(inc)


def exact_size(exp: Expansion) -> int:
    """Move candidates of the whole model (exact reachability): how big it is."""
    n, total = exp.n_steps, 0
    for leg in exp.legs:
        arcs = np.flatnonzero(exp.allowed[leg.index])
        first = exp.earliest[leg.index, exp.net.arc_from[arcs]]
        total += int(np.clip(n - first + 1, 0, None).sum())
    return total
