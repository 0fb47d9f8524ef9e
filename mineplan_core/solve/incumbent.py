"""The incumbent: one best plan through the whole solve, only ever replaced by a better one.

Every stage offers its plans here; a plan replaces the incumbent only when it is
cheaper and the independent validator accepts it, so the objective after a
budget T is never worse than after any shorter budget: stages only add to it.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..model.expansion import Expansion
from ..model.routes import Plan, plan_cost
from ..results.plan import Plan as PlanTables
from ..results.plan import plan_tables
from ..results.validate import ValidationReport, validate
from .backends import relative_gap
from .pace import Pace
from .params import BoundKind, bound_words

#: progress callback: (phase, message, objective, bound, gap); values may be nan
Progress = Callable[[str, str, float, float, float], None]


#: what reading out and validating a plan takes per leg before one was timed: 0.23 s
#: for 162 legs of 100 trains over 24 h under a load of 5 on 2 cores, 0.5 s for 120
#: legs under a load of 5.5
VALIDATE_S_PER_LEG = 0.0025


class Incumbent:
    """The best validated plan so far, the stage that found it, and the bound."""

    def __init__(self, exp: Expansion, say: Progress, t_start: float):
        self.exp, self.say, self.t_start = exp, say, t_start
        self.plan: Plan | None = None
        self.objective = float("inf")
        self.method = "none"
        self.bound = -float("inf")
        self.bound_kind = BoundKind.NONE
        self.region_bound = -float("inf")  # the trust region's MIP bound (not the problem's)
        self.improvements: list[tuple[float, float]] = []
        self.rejected = 0  # cheaper plans the validator turned down (a bug if ever > 0)
        self.first_plan_s: float | None = None
        self.tables: PlanTables | None = None  # the plan's tables, as validated
        self.report: ValidationReport | None = None
        self.last_rejected: tuple[str, float, ValidationReport] | None = None
        #: how long reading out and validating a plan takes: a stage offers a better
        #: plan only when that still ends in time
        self.validation = Pace("validation", first_s=VALIDATE_S_PER_LEG * len(exp.legs))
        #: called with each plan taken (the second core's child writes it out)
        self.on_plan: Callable[[Plan], None] | None = None

    def offer(self, plan: Plan, method: str, cost: float | None = None) -> bool:
        """Take `plan` if it is cheaper and valid; True when it became the incumbent."""
        cost = plan_cost(self.exp, plan) if cost is None else cost
        if cost >= self.objective - 1e-6:
            return False
        with self.validation.timed():
            tables = plan_tables(self.exp, plan)
            report = validate(self.exp.scenario, tables.schedule, tables.trains)
        if not report.ok:
            self.rejected += 1
            self.last_rejected = (method, cost, report)  # named in the summary if it mattered
            return False
        # a copy: the search goes on changing its own list of routes in place
        self.plan, self.objective, self.method = list(plan), cost, method
        # kept: the pipeline publishes these very tables and their report at the end,
        # with no time to read out and validate the plan a second time past the deadline
        self.tables, self.report = tables, report
        now = time.perf_counter() - self.t_start
        self.improvements.append((round(now, 3), cost))
        if self.first_plan_s is None:
            self.first_plan_s = now
        self.say("improve", f"{method}: a better plan", cost, self.bound, self.gap)
        if self.on_plan is not None:
            self.on_plan(self.plan)
        return True

    def raise_bound(self, bound: float, kind: BoundKind) -> None:
        """A lower bound arrived: keep it if it is higher (never above the plan). A bound
        of the trust region holds inside the region only: it is kept apart, never
        reported as the problem's bound."""
        if not np.isfinite(bound):
            return
        if kind == BoundKind.REGION:
            self.region_bound = max(self.region_bound, min(bound, self.objective))
        elif bound > self.bound + 1e-9:
            self.bound, self.bound_kind = min(bound, self.objective), kind
            # said once per better bound, with what it is: a gap means little without it
            self.say("bound", f"lower bound ({kind}): {bound_words(kind)}", self.objective,
                     self.bound, self.gap)  # fmt: skip

    @property
    def gap(self) -> float:
        return relative_gap(self.objective, self.bound)

    def proven(self, target: float) -> bool:
        return self.gap <= target + 1e-9
