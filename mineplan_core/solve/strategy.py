"""The strategy: which stages run, in order, for each method, and what runs beside them.

Method auto, read top to bottom:

1. `first_plan` — prioritised planning in departure order (tens of milliseconds
   to a second): the answer of last resort and every stage's starting point;
2. `better_orders` — the same in batched priority orders (trains from one place
   running behind each other), often far better on a congested single track;
3. a small whole model (at most `whole_model_vars` candidates): HiGHS on the whole
   model, beside the search on the second core when `parallel`, else last;
4. `neighbourhoods` — large-neighbourhood search until the deadline, on a model
   that follows the plan (the trust region), never on the whole shift's model;
   beside it, on the second core, the LP bound of the whole model when it is
   small enough to matter (`lp_bound_vars`).

Everything the search does is counted in moves, not seconds, and the parallel
work only ever adds a better plan or a bound at the end: the objective after a
budget T is never worse than after a shorter one (same seed).
"""

from __future__ import annotations

import threading
import time

from .incumbent import Incumbent
from .params import BoundKind, Method, StageRecord
from .stages import (
    Context,
    WholeModel,
    better_orders,
    exact_size,
    first_plan,
    lp_bound,
    neighbourhoods,
    whole_model,
)


def run_stages(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """Run the method's stages into `inc` until `deadline` (the route-based path)."""
    method = ctx.params.method
    _stage(ctx, inc, deadline, first_plan)
    if method == Method.HEURISTIC:
        return
    _stage(ctx, inc, deadline, better_orders)
    if ctx.done(deadline) or inc.proven(ctx.params.mip_rel_gap):
        return
    small = exact_size(ctx.exp) <= ctx.params.whole_model_vars
    if small and not ctx.params.parallel:
        half = time.perf_counter() + 0.5 * ctx.left(deadline)
        _stage(ctx, inc, half, neighbourhoods)
        _stage(ctx, inc, deadline, whole_model)
        return
    beside = _beside(ctx, inc, deadline, small)
    _stage(ctx, inc, deadline, neighbourhoods)
    if beside is not None:
        beside.join()


def _stage(ctx: Context, inc: Incumbent, deadline: float, stage) -> None:
    before = inc.objective
    if not ctx.done(deadline) or stage is first_plan:
        stage(ctx, inc, deadline)
    improved = int(inc.objective < before - 1e-9)
    ctx.records.append(StageRecord(stage.__name__, round(time.perf_counter() - ctx.t_start, 3),
                                   inc.objective, improved))  # fmt: skip


def _beside(ctx: Context, inc: Incumbent, deadline: float, small: bool):
    """Start the second core's work: the whole small model's MIP, or the LP bound."""
    if not ctx.params.parallel:
        return None
    plan = inc.plan

    def whole() -> None:
        w = WholeModel(ctx)
        w.solve(plan, deadline, race=False)
        # offered at the end only, so the search beside it never sees it mid-way
        # (the search stays the same for a seed, however fast this thread is)
        results.append(w)
        if w.result is not None and w.result.status == "optimal":
            ctx.stop.set()

    def bound() -> None:
        t0 = time.perf_counter()
        res = lp_bound(ctx, deadline)
        ctx.timings["lp_s"] += time.perf_counter() - t0
        if res.status == "optimal":
            lp_bounds.append(res.objective)

    results: list[WholeModel] = []
    lp_bounds: list[float] = []
    if small:
        target = whole
    elif exact_size(ctx.exp) <= ctx.params.lp_bound_vars:
        target = bound
    else:
        return None
    thread = threading.Thread(target=target, name="mineplan-second-core", daemon=True)
    thread.start()

    class _Join:
        def join(self) -> None:
            thread.join()
            for w in results:
                w.offer_to(inc)
                ctx.model = (w.ts, w.form)
            for b in lp_bounds:
                inc.raise_bound(b, BoundKind.LP)
            ctx.records.append(StageRecord("second core: " + target.__name__,
                                           round(time.perf_counter() - ctx.t_start, 3),
                                           inc.objective))  # fmt: skip

    return _Join()
