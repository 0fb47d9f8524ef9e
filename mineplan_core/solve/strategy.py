"""The strategy: which stages run, in order, for each method, and what runs beside them.

Method auto, read top to bottom:

1. `first_plan` — prioritised planning in departure order (tens of milliseconds
   to a second): the answer of last resort and every stage's starting point;
2. `better_orders` — the same in other priority orders (short journeys first,
   batches from one place), often far better on a congested single track;
3. `neighbourhoods` — large-neighbourhood search until the deadline, on models
   that follow the plan (the trust region), never on the whole shift's model;
4. beside it on the second core (`parallel`), one of:
   * a small whole model (at most `whole_model_vars` candidates): HiGHS on it from
     the best plan — it proves the optimum;
   * a shift whose plan is already near its uncoupled bound (an easy shift):
     HiGHS on the trust region around the plan, in a process of its own — a proof
     there holds in the region;
   * a congested shift: a second search with another seed, in its own process.
   At the deadline the second core is told to stop and is not waited for: what it
   has handed back by then is taken (validated), the rest dropped.
   Without a second core, a small whole model follows the search as soon as the
   search stops finding better plans (at half the time at the latest).

With a caller's plan before the first stage (online re-planning: the last plan,
repaired; `steer.py`), a small whole model's MIP starts from it beside the search at
once, the LP bound stage is left to it, and the search only ruins and recreates
(a cycle's budget is a second or two); a process beside the search is never started
then (it would read the scenario without the caller's adjustment).

Everything a search does is counted in moves, not seconds, and the second core's
result is offered only when it ends: the objective after a budget T is never
worse than after a shorter one (same seed).
"""

from __future__ import annotations

import json
import threading
import time

from ..model.routes import Plan, plan_cost
from .backends import relative_gap
from .elsewhere import Elsewhere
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
    neighbourhoods_until_stuck,
    whole_model,
)

#: a shift whose plan is within this of the uncoupled bound is easy: its trains
#: barely wait for each other, and a MIP proves more than a second search finds
EASY_GAP = 0.10
#: a second search process needs about this long to start (imports) before it helps
PROCESS_START_S = 4.0
#: a child told to stop at the deadline gets this long to write what it has before it
#: is ended (its plan is then validated here, within the output reserve)
STOP_GRACE_S = 0.1
#: the child is asked to end this much before the stages' deadline, so that its plan is
#: written and read back by then
CHILD_EARLY_S = 0.3


def run_stages(ctx: Context, inc: Incumbent, deadline: float) -> None:
    """Run the method's stages into `inc` until `deadline` (the route-based path)."""
    small = exact_size(ctx.exp) <= ctx.params.whole_model_vars
    early = None
    if (inc.plan is not None and small and ctx.params.parallel
            and ctx.params.method != Method.HEURISTIC):  # fmt: skip
        # a caller's plan is there before the first stage (online: the last plan,
        # repaired): the whole model's MIP starts from it on the second core at once,
        # while the search runs here (a cycle's budget is a second or two)
        early = _MipBeside(ctx, inc, deadline)
        ctx.whole_mip_beside = True
    beside = _search(ctx, inc, deadline, small, early)
    if beside is not None:  # whichever way the search ended
        beside.join(inc)


def _search(ctx: Context, inc: Incumbent, deadline: float, small: bool, early):
    """The stages on this core; the second core's work to collect at the end."""
    _stage(ctx, inc, deadline, first_plan)
    if ctx.params.method == Method.HEURISTIC:
        return early
    if small and early is None:  # the whole model's LP bound: often a proof at once
        _stage(ctx, inc, deadline, lp_bound)
    if ctx.done(deadline) or inc.proven(ctx.params.mip_rel_gap):
        return early
    _stage(ctx, inc, deadline, better_orders)
    if ctx.done(deadline) or inc.proven(ctx.params.mip_rel_gap):
        return early
    if small and not ctx.params.parallel:
        half = time.perf_counter() + 0.5 * ctx.left(deadline)
        _stage(ctx, inc, half, neighbourhoods_until_stuck)
        _stage(ctx, inc, deadline, whole_model)
        return None
    beside = early
    if ctx.params.parallel and early is None:
        if small:
            beside = _MipBeside(ctx, inc, deadline)
        elif ctx.exp.steer is not None:
            # a process of its own would read the scenario without the caller's
            # adjustment (online: commitments, reservations, stability)
            beside = None
        elif ctx.left(deadline) < PROCESS_START_S:
            beside = None
        elif relative_gap(inc.objective, inc.bound) <= EASY_GAP:
            beside = _RegionBeside(ctx, inc, deadline)
        else:
            beside = _SearchBeside(ctx, deadline)
    _stage(ctx, inc, deadline, neighbourhoods)
    return beside


def _stage(ctx: Context, inc: Incumbent, deadline: float, stage) -> None:
    before = inc.objective
    if not ctx.done(deadline) or stage is first_plan:
        stage(ctx, inc, deadline)
    improved = int(inc.objective < before - 1e-9)
    ctx.records.append(StageRecord(stage.__name__, round(time.perf_counter() - ctx.t_start, 3),
                                   inc.objective, improved))  # fmt: skip


class _MipBeside:
    """HiGHS on the (small) whole model, from the best plan, in a thread (highspy
    releases the interpreter while it solves); a proof stops the search."""

    def __init__(self, ctx: Context, inc: Incumbent, deadline: float):
        self.ctx, self.done, self.deadline = ctx, [], deadline
        plan = inc.plan
        # built here, before the search starts: the thread then only runs HiGHS, which
        # releases the interpreter (building it beside the search would wait on it)
        self.model = WholeModel(ctx)
        ctx.model = (self.model.ts, self.model.form)

        def work() -> None:
            self.model.solve(plan, deadline)
            self.done.append(self.model)
            if self.model.result is not None and self.model.result.status == "optimal":
                ctx.stop.set()

        # not a daemon: a HiGHS still running when the interpreter exits aborts the
        # process ("terminate called without an active exception", exit 134), so the
        # interpreter waits for it at exit — after the output is written
        self.thread = threading.Thread(target=work, name="mineplan-second-core")
        self.thread.start()

    def join(self, inc: Incumbent) -> None:
        if self.ctx.proven(inc.objective):
            # the search's plan is proven optimal: nothing the MIP finds can be better.
            # Its HiGHS is told to stop and is waited for all the same: a HiGHS still
            # running in a thread when the interpreter exits aborts the process
            # ("terminate called without an active exception", exit 134).
            self.model.cancel()
            self.thread.join()
            # the bound that proved it is reported with the plan (else its gap would be
            # measured to the weaker bound the search had)
            inc.raise_bound(self.ctx.beside_bound, BoundKind.LP)
            for model in list(self.done):
                model.offer_to(inc)
            self.ctx.records.append(StageRecord("second core: stopped, the plan is proven",
                                                round(time.perf_counter() - self.ctx.t_start, 3),
                                                inc.objective))  # fmt: skip
            return
        # HiGHS has the deadline as its time limit but may overrun it (its root node is
        # not interruptible): at the deadline it is told to stop and is not waited for
        # (its answer, if it comes, is dropped: the plan goes out on time)
        self.thread.join(timeout=max(0.0, self.deadline - time.perf_counter()))
        if self.thread.is_alive():
            self.model.cancel()
            self.thread.join(timeout=STOP_GRACE_S)
        for model in list(self.done):
            model.offer_to(inc)
            self.ctx.model = (model.ts, model.form)
        late = "" if self.done else " (not done by the deadline: dropped)"
        self.ctx.records.append(StageRecord(f"second core: MIP on the whole model{late}",
                                            round(time.perf_counter() - self.ctx.t_start, 3),
                                            inc.objective))  # fmt: skip


class _SearchBeside:
    """A second search (another seed) in its own process, for the second core."""

    label = "large-neighbourhood search (second core, another seed)"

    name = "second core: search with another seed"

    def __init__(self, ctx: Context, deadline: float, region: Plan | None = None):
        self.ctx, self.deadline = ctx, deadline
        p = ctx.params
        # asked to end early enough to be written, read back and validated in time
        until = time.time() + ctx.left(deadline) - CHILD_EARLY_S
        child = p.replace(seed=p.seed + 1, parallel=False)
        self.child = Elsewhere(ctx.exp.scenario.to_json(), child, until, region=region)

    def join(self, inc: Incumbent) -> None:
        # waited for only until the deadline (it was asked to end before it), then told
        # to stop; a child that has not written its plan by then is ended and dropped
        # (early enough that a better plan it hands back can still be validated here)
        end = self.deadline + self.ctx.grace_s - inc.validation.estimate_s
        routes = self.child.result(timeout=end - STOP_GRACE_S - time.perf_counter(),
                                   grace=STOP_GRACE_S)  # fmt: skip
        taken = ""
        if routes is not None:
            self.bounds(inc)
        if routes is None:
            taken = " (nothing handed back by the deadline)"
        elif plan_cost(self.ctx.exp, routes) >= inc.objective - 1e-6:
            taken = " (no better plan)"
        elif inc.validation.fits(self.deadline + self.ctx.grace_s):
            self.offer(inc, routes)
        else:
            taken = " (no time left to validate its plan: dropped)"
        self.ctx.records.append(StageRecord(self.name + taken,
                                            round(time.perf_counter() - self.ctx.t_start, 3),
                                            inc.objective))  # fmt: skip

    def offer(self, inc: Incumbent, routes) -> None:
        inc.offer(routes, self.label)

    def bounds(self, inc: Incumbent) -> None:
        """Bounds the child handed back (a search has none)."""


class _RegionBeside(_SearchBeside):
    """HiGHS on the trust region around the best plan, in a process of its own (it can
    be ended at the deadline, where HiGHS in a thread runs on for seconds); a proof
    stops the search."""

    label = "mip (HiGHS, trust region, second core)"
    name = "second core: MIP on the trust region"

    def __init__(self, ctx: Context, inc: Incumbent, deadline: float):
        super().__init__(ctx, deadline, region=inc.plan)
        # a proof in the region ends the search (as the thread's did): watched from a
        # thread that only waits on the child
        self.watch = threading.Thread(target=self._watch, name="mineplan-region-watch",
                                      daemon=True)  # fmt: skip
        self.watch.start()

    def _watch(self) -> None:
        self.child.proc.wait()
        try:
            answer = json.loads(self.child.out.read_text())
        except (OSError, ValueError):
            return
        if answer.get("optimal"):
            self.ctx.stop.set()

    def bounds(self, inc: Incumbent) -> None:
        # the region's bounds hold in the region only: kept apart (`region_bound`)
        for key in ("lp_bound", "region_bound"):
            if self.child.answer.get(key) is not None:
                inc.raise_bound(float(self.child.answer[key]), BoundKind.REGION)
