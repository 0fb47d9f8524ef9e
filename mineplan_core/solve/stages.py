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

from ..backends import SolveResult
from ..backends.highs import race_highs, solve_highs
from ..expansion import Expansion
from ..formulation import Formulation, build_formulation
from ..routes import CandidateLookup, Plan, plan_cost, routes_from_vector
from ..timespace import TimeSpace, build_timespace
from ..warmstart import directions_from_arcs
from .incumbent import Incumbent, Progress
from .lns import Local, Region, neighbourhood, recreate_order
from .occupancy import Occupancy
from .params import BoundKind, SolveParams, StageRecord
from .prioritised import departure_order, plan_train, prioritised_plan, trains_of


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
    model: tuple[TimeSpace, Formulation] | None = None  # the last model built
    timings: dict = field(default_factory=lambda: dict.fromkeys(
        ("heuristic_s", "lp_s", "handoff_s", "solve_s"), 0.0))  # fmt: skip
    records: list[StageRecord] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.params.seed)
        self.alone = np.zeros(len(trains_of(self.exp)))

    def left(self, deadline: float) -> float:
        return deadline - time.perf_counter()

    def done(self, deadline: float) -> bool:
        return self.stop.is_set() or self.left(deadline) <= 0.0


def first_plan(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """Prioritised planning in departure order: the first plan, and every train's cost
    alone (the uncoupled bound, and how much each train is delayed by the others)."""
    t0 = time.perf_counter()
    ctx.say("heuristic", "prioritised planning: trains one at a time", np.nan, np.nan, np.nan)
    inc.offer(prioritised_plan(ctx.exp), "heuristic (prioritised planning)")
    empty = Occupancy(ctx.exp)
    ctx.alone = np.array([plan_cost(ctx.exp, plan_train(ctx.exp, legs, empty))
                          for legs in trains_of(ctx.exp)])  # fmt: skip
    inc.raise_bound(float(ctx.alone.sum()), BoundKind.UNCOUPLED)
    ctx.timings["heuristic_s"] += time.perf_counter() - t0


def batch_orders(exp: Expansion) -> list[list[list[int]]]:
    """Priority orders that let trains from one place run in batches of k (k = 2, 3, 4, 6),
    each place's trains in departure order: on a single track a batch running one way
    behind each other crosses the opposing trains once instead of once per train."""
    base = departure_order(exp)
    by_origin: dict[int, list[list[int]]] = {}
    for legs in base:
        by_origin.setdefault(exp.legs[legs[0]].origin, []).append(legs)
    streams = list(by_origin.values())
    orders = []
    for k in (2, 3, 4, 6):
        for first in range(min(2, len(streams))):
            turn = streams[first:] + streams[:first]
            order = []
            for i in range(0, max(len(s) for s in turn), k):
                for s in turn:
                    order += s[i : i + k]
            orders.append(order)
    return orders


def better_orders(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """Prioritised planning again in other priority orders (batches by origin)."""
    t0 = time.perf_counter()
    for order in batch_orders(ctx.exp):
        if ctx.done(deadline):
            break
        inc.offer(prioritised_plan(ctx.exp, order), "prioritised planning, batched order")
    ctx.timings["heuristic_s"] += time.perf_counter() - t0


def neighbourhoods(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """Large-neighbourhood search until the deadline (see `lns.py`): mostly ruin and
    recreate; now and then a neighbourhood MIP in the trust region around the plan."""
    p = ctx.params
    exp = ctx.exp
    local = Local(exp, inc.plan)
    lo, hi = p.lns_trains
    size = lo
    base = max(1, int(np.ceil(p.trust_region_min / exp.scenario.time_step_min - 1e-9)))
    delta = np.full(len(exp.legs), base, dtype=np.int64)
    region: Region | None = None
    fails, mip_rate = 0, 0.1
    while not ctx.done(deadline):
        chosen = neighbourhood(local, ctx.rng, size, ctx.alone)
        if ctx.rng.random() >= mip_rate:
            improved = local.replan(chosen, recreate_order(local, chosen, ctx.rng))
            if improved:
                inc.offer(local.plan, "large-neighbourhood search (ruin and recreate)")
        else:
            region = _region_for(ctx, local.plan, region, delta, base)
            legs = [li for k in chosen for li in local.trains[k]]
            t0 = time.perf_counter()
            new = region.sub_mip(legs, p, min(p.sub_mip_time_s, ctx.left(deadline)))
            ctx.timings["solve_s"] += time.perf_counter() - t0
            improved = new is not None and plan_cost(exp, new) < local.cost - 1e-6
            if improved:
                local = Local(exp, new)
                inc.offer(local.plan, "large-neighbourhood search (neighbourhood MIP)")
                region.set_plan(local.plan)
            mip_rate = min(0.5, mip_rate * 1.5) if improved else max(0.05, mip_rate * 0.9)
        if improved:
            fails, size = 0, max(lo, size - 1)
        else:
            fails += 1
            if fails % 8 == 0:
                size = lo + (size - lo + 1) % (hi - lo + 1)  # sizes cycle lo .. hi


def _region_for(ctx: Context, plan: Plan, region: Region | None, delta, base) -> Region:
    """The trust region holding `plan`: the current one if it still does, else a new one
    around it (legs that sat on the old edge get twice the room)."""
    if region is not None and region.set_plan(plan):
        return region
    if region is not None:
        grow = region.edges(plan)
        delta[grow] = np.minimum(delta[grow] * 2, 8 * base)
    t0 = time.perf_counter()
    region = Region(ctx.exp, plan, delta)
    ctx.model = (region.ts, region.form)
    ctx.timings["handoff_s"] += time.perf_counter() - t0
    return region


class WholeModel:
    """The whole model (exact reachability, no band): solved by HiGHS from the plan,
    beside the search on the second core or as the last stage."""

    def __init__(self, ctx: Context):
        self.ctx = ctx
        self.ts = build_timespace(ctx.exp.scenario, band_min=None, expansion=ctx.exp)
        self.form = build_formulation(self.ts)
        self.result: SolveResult | None = None

    def warm(self, plan: Plan) -> np.ndarray | None:
        x = CandidateLookup(self.ts).vector(plan)
        if x is None:
            return None
        full = np.zeros(self.form.n_vars)
        full[: self.form.n_x] = x
        full[self.form.n_x :] = directions_from_arcs(self.form, full)
        return full

    def solve(self, plan: Plan, deadline: float, race: bool) -> None:
        p, ctx = self.ctx.params, self.ctx
        warm = self.warm(plan)
        limit = max(0.05, deadline - time.perf_counter())
        kw = {"time_limit_s": limit, "mip_rel_gap": p.mip_rel_gap, "threads": p.threads}
        if race:  # HiGHS from scratch and from the plan, the first to prove stops both
            variants = [{"seed": p.seed}, {"seed": p.seed + 1, "warm_start": warm,
                                           "options": {"mip_allow_restart": False}}]  # fmt: skip
            res = race_highs(self.form, variants, **kw)
        else:
            res = solve_highs(self.form, seed=p.seed, warm_start=warm, **kw)
        ctx.timings["handoff_s"] += res.handoff_s
        ctx.timings["solve_s"] += res.solve_s
        self.result = res

    def offer_to(self, inc: Incumbent) -> None:
        res = self.result
        if res is None:
            return
        if res.has_solution:
            inc.offer(routes_from_vector(self.ts, res.x), "mip (HiGHS, whole model)")
        inc.raise_bound(res.bound, BoundKind.MIP)


def whole_model(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """The last stage on a small model: HiGHS on the whole model from the plan."""
    whole = WholeModel(ctx)
    ctx.model = (whole.ts, whole.form)
    ctx.say("mip", f"whole model ({whole.form.n_vars} variables) from the best plan",
            inc.objective, inc.bound, inc.gap)  # fmt: skip
    whole.solve(inc.plan, deadline, race=False)
    whole.offer_to(inc)


def lp_bound(ctx: Context, deadline: float) -> SolveResult:
    """The LP relaxation of the whole model, for a bound (interior point, no crossover)."""
    ts = build_timespace(ctx.exp.scenario, band_min=None, expansion=ctx.exp)
    form = build_formulation(ts)
    return solve_highs(
        form,
        time_limit_s=max(0.05, deadline - time.perf_counter()),
        relax=True,
        threads=ctx.params.threads,
        options={"solver": "ipm", "run_crossover": "off"},
    )


def exact_size(exp: Expansion) -> int:
    """Move candidates of the whole model (exact reachability): how big it is."""
    n, total = exp.n_steps, 0
    for leg in exp.legs:
        arcs = np.flatnonzero(exp.allowed[leg.index])
        first = exp.earliest[leg.index, exp.net.arc_from[arcs]]
        total += int(np.clip(n - first + 1, 0, None).sum())
    return total
