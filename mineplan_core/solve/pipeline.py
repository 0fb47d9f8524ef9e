"""The pipeline: scenario -> model -> stages -> plan -> validation -> summary.

`plan_scenario` is the one entry point the CLI, the dashboard, the online loop
and the experiments call. Methods auto and heuristic run the route-based
strategy (`strategy.py`): prioritised planning, better orders, then search on a
model that follows the plan; a caller that adjusts the candidates (online
re-planning) steers that same search (`steer.py`) and offers its warm start as
the first plan. Methods mip and lp_guided and other solvers solve the model of
record on its own candidates (`model_path.py`). Either way the plan goes
through the independent validator, and a plan it rejects is never the answer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .. import interrupt
from ..model.expansion import expand
from ..model.formulation import Formulation
from ..model.routes import CandidateLookup, Route, plan_cost, plan_parts, routes_from_vector
from ..model.scenario import Scenario
from ..model.timespace import Adjustment, TimeSpace, check_size, unpruned_count
from ..results.plan import Plan, extract_plan, plan_tables
from ..results.validate import ValidationReport, validate
from .backends import SolveResult, relative_gap
from .incumbent import Incumbent, Progress
from .model_path import solve_on_model, valid_fallback
from .params import (
    KEEP,
    BoundKind,
    Method,
    SolveParams,
    SolveStatus,
    SolveSummary,
    StageRecord,
    bound_words,
)
from .prioritised import prioritised_plan, uncoupled_bound
from .stages import Context
from .steer import steered_start
from .strategy import run_stages


@dataclass
class PlanResult:
    """A solved scenario: the plan, its validation and the solver summary.

    `timespace` and `x` are the last model built and the plan in it (None when
    no model was needed, e.g. prioritised planning alone).
    """

    scenario: Scenario
    plan: Plan
    validation: ValidationReport
    summary: dict
    x: np.ndarray | None = field(default=None, repr=False)
    timespace: TimeSpace | None = field(default=None, repr=False)
    routes: list[Route] | None = field(default=None, repr=False)  # the plan as movements

    @property
    def schedule(self):
        return self.plan.schedule

    @property
    def trains(self):
        return self.plan.trains

    def summary_text(self) -> str:
        s = self.summary
        return (
            f"{s['status']} by {s['method']}: objective {s['objective']:.1f}, bound "
            f"{s['bound']:.1f} ({s['bound_kind']}: {bound_words(s['bound_kind'])}), gap to "
            f"it {100 * s['gap']:.2f} %, "
            f"{s['trains_completed']} completed, {s['trains_cancelled']} cancelled, "
            f"{s['trains_en_route']} en route, {s['total_s']:.2f} s; {self.validation.summary()}"
        )


#: seconds kept back from the stages for reading out, validating and writing the plan
#: (about what they take for 100 trains over 24 hours)
OUTPUT_RESERVE_S = 0.3


def _noop(*_args) -> None:
    return None


def plan_scenario(
    scenario: Scenario,
    *,
    time_limit_s: float | None = None,
    method: str | None = None,
    band_min=KEEP,
    warm_start: np.ndarray | Callable[[Formulation], np.ndarray] | None = None,
    adjust: Callable[[TimeSpace], Adjustment] | None = None,
    on_progress: Progress | None = None,
    params: SolveParams | None = None,
    on_plan: Callable[[list[Route]], None] | None = None,
) -> PlanResult:
    """Solve a scenario with its solver settings (arguments override them).

    `band_min` overrides the delay band of the model of record (None: no band);
    `warm_start` is a 0/1 vector over that model's variables, or a function
    building one from it (online re-planning maps the last plan); `adjust` may
    add costs to or forbid candidates before the model is built. `params` replaces
    all of the settings at once (benchmarks and tuning). `on_plan` is called with
    each better validated plan as it is found (methods auto and heuristic: the second
    core's search hands its best plan so far to the caller this way).
    """
    t_start = time.perf_counter()
    if params is None:
        params = SolveParams.from_scenario(
            scenario, time_limit_s=time_limit_s, method=method, band_min=band_min
        )
    say = on_progress or _noop
    deadline = t_start + params.time_limit_s
    route_based = params.method in (Method.AUTO, Method.HEURISTIC) and params.solver == "highs"
    if route_based:
        return _route_based(scenario, params, t_start, deadline, say, on_plan, adjust,
                            warm_start)  # fmt: skip
    return _model_based(scenario, params, t_start, deadline, warm_start, adjust, say)


def _route_based(scenario, params: SolveParams, t_start, deadline, say, on_plan=None,
                 adjust=None, warm_start=None) -> PlanResult:  # fmt: skip
    # the search's own tables are steps x arcs: refuse a shift too long to hold them
    check_size(scenario, 4 * params.trust_region_min)
    say("build", "expanding the network in time", np.nan, np.nan, np.nan)
    exp = expand(scenario)
    inc = Incumbent(exp, say, t_start)
    inc.on_plan = on_plan
    ctx = Context(exp, params, say, t_start)
    if adjust is not None or warm_start is not None:
        # a caller's adjustment (online re-planning) steers the same search; its warm
        # start is the first plan offered
        steered_start(ctx, inc, adjust, warm_start)
        ctx.records.append(StageRecord("warm_start", round(time.perf_counter() - t_start, 3),
                                       inc.objective, int(inc.plan is not None)))  # fmt: skip
    build_s = time.perf_counter() - t_start
    # the stages end a little early: the plan is still to be read out and validated
    # (and the caller writes it) within the limit
    reserve = min(OUTPUT_RESERVE_S, 0.1 * params.time_limit_s)
    stages_end = deadline - reserve
    # a better plan found just before the stages' end may still be validated in the
    # reserve (the final plan is not validated again): half of it, the rest is output
    ctx.grace_s = 0.5 * reserve
    run_stages(ctx, inc, stages_end)
    t_extract = time.perf_counter()
    routes = inc.plan
    rejected = None
    method = inc.method
    t_val = time.perf_counter()
    if routes is None:  # every plan offered failed validation (a bug, if ever): fall back
        extract_s = 0.0
        rejected = _rejected(*inc.last_rejected) if inc.last_rejected else None
        routes, method, plan, report = _route_fallback(exp)
        inc.objective = plan_cost(exp, routes)
        say("fallback", f"no plan offered passed validation; publishing {method}",
            inc.objective, inc.bound, inc.gap)  # fmt: skip
    else:
        # the incumbent's tables and report are those of this very plan, made when it
        # was accepted by the same validator: not made again past the deadline
        plan = inc.tables if inc.tables is not None else plan_tables(exp, routes)
        extract_s = time.perf_counter() - t_extract
        t_val = time.perf_counter()
        report = inc.report if inc.report is not None else validate(scenario, plan.schedule,
                                                                     plan.trains)  # fmt: skip
    if not report.ok:  # never publish a plan the validator rejects
        rejected = _rejected(method, inc.objective, report)
        routes, method, plan, report = _route_fallback(exp)
        inc.objective = plan_cost(exp, routes)
        say("fallback", f"the plan failed validation; publishing {method} instead",
            inc.objective, inc.bound, inc.gap)  # fmt: skip
    validate_s = time.perf_counter() - t_val
    # the model sizes are those of the last model the solve built (none: the search
    # needed none); nothing is built after the deadline, which the output must meet
    ts, form = ctx.model if ctx.model is not None else (None, None)
    x = None
    if ts is not None:
        arcs = CandidateLookup(ts).vector(routes)
        x = None if arcs is None else np.concatenate([arcs, np.zeros(form.n_vars - form.n_x)])
    timed_out = time.perf_counter() >= stages_end - 0.05 and not ctx.stop.is_set()
    status = _status(report, inc.proven(params.mip_rel_gap), timed_out)
    unpruned = unpruned_count(exp.net, exp.legs, exp.n_steps)
    summary = SolveSummary(
        scenario=scenario.name,
        status=status,
        method=method,
        objective=float(inc.objective),
        bound=float(inc.bound),
        gap=float(inc.gap),
        bound_kind=inc.bound_kind,
        **_sizes(form),
        n_vars_unpruned=unpruned,
        vars_removed_by_pruning=unpruned - (int(form.n_x) if form is not None else 0),
        delay_band_min=None,
        trust_region_min=params.trust_region_min,
        **_counts(plan),
        validation=report.to_dict(),
        build_s=build_s,
        extract_s=extract_s,
        validate_s=validate_s,
        first_plan_s=inc.first_plan_s or 0.0,
        plan_end_min=scenario.plan_end_min,
        region_bound=inc.region_bound if np.isfinite(inc.region_bound) else None,
        rejected_plan=rejected,
        objective_parts=plan_parts(exp, routes).to_dict(),
        stages=ctx.records,
        improvements=inc.improvements,
        interrupted=interrupt.requested(),
        **ctx.timings,
    )
    summary.total_s = time.perf_counter() - t_start
    say("done", status.value, inc.objective, inc.bound, inc.gap)
    return PlanResult(scenario, plan, report, summary.to_dict(), x, ts, routes)


def _route_fallback(exp) -> tuple[list[Route], str, Plan, ValidationReport]:
    """The best plan the validator accepts: prioritised planning, else nobody runs."""
    options = [(prioritised_plan(exp), "heuristic (prioritised planning), fallback"),
               ([Route.skipped(i) for i in range(len(exp.legs))],
                "everyone cancelled, fallback")]  # fmt: skip
    for routes, name in options:
        plan = plan_tables(exp, routes)
        report = validate(exp.scenario, plan.schedule, plan.trains)
        if report.ok:
            return routes, name, plan, report
    return routes, name, plan, report


def _model_based(scenario, params, t_start, deadline, warm_start, adjust, say) -> PlanResult:
    check_size(scenario, params.band_min)
    ts, form, result, used, timings = solve_on_model(
        scenario, params, deadline, warm_start, adjust, say
    )
    build_s = 0.0  # building is part of the model path's own timings below
    t_extract = time.perf_counter()
    plan = extract_plan(ts, result.x)
    extract_s = time.perf_counter() - t_extract
    t_val = time.perf_counter()
    report = validate(scenario, plan.schedule, plan.trains)
    rejected = None
    if not report.ok:  # never publish a plan the validator rejects
        rejected = _rejected(used, result.objective, report)
        result, used, plan, report = valid_fallback(form, result)
        say("fallback", f"the plan failed validation; publishing {used} instead",
            result.objective, result.bound, result.gap)  # fmt: skip
    validate_s = time.perf_counter() - t_val
    bound_kind = BoundKind.MIP if np.isfinite(result.bound) else BoundKind.NONE
    status = SolveStatus(result.status) if result.status in SolveStatus._value2member_map_ else (
        SolveStatus.FEASIBLE)  # fmt: skip
    bound, band_bound = float(result.bound), None
    if _band_restricts(ts):
        # the model's bound holds inside its delay band only: a plan that delays a train
        # more may be cheaper (issue 17). The problem's bound is every train alone.
        band_bound = bound if np.isfinite(bound) else None
        bound = min(uncoupled_bound(ts.expansion), float(result.objective))
        bound_kind = BoundKind.UNCOUPLED
        if status == SolveStatus.OPTIMAL and (
            relative_gap(result.objective, bound) > params.mip_rel_gap + 1e-9
        ):
            status = SolveStatus.FEASIBLE
    if not report.ok:
        status = SolveStatus.INVALID
    if interrupt.requested() and status == SolveStatus.TIME_LIMIT:
        status = SolveStatus.FEASIBLE  # HiGHS stopped by the user, not by its limit
    # parallel to the search path's summary above: the same record, filled from a MIP result
    summary = SolveSummary(
        scenario=scenario.name,
        status=status,
        method=used,
        objective=float(result.objective),
        bound=bound,
        gap=float(relative_gap(result.objective, bound)),
        bound_kind=bound_kind,
        **_sizes(form),
        n_vars_unpruned=int(ts.n_unpruned),
        vars_removed_by_pruning=int(ts.n_unpruned - form.n_x),
        delay_band_min=None if ts.band_steps is None else ts.band_steps * scenario.time_step_min,
        trust_region_min=None,
        **_counts(plan),
        validation=report.to_dict(),
        build_s=build_s,
        extract_s=extract_s,
        validate_s=validate_s,
        plan_end_min=scenario.plan_end_min,
        rejected_plan=rejected,
        band_bound=band_bound,
        # the scenario's terms (an online caller's stability costs are not among them)
        objective_parts=plan_parts(ts.expansion, routes_from_vector(ts, result.x)).to_dict(),
        interrupted=interrupt.requested(),
        **timings,
    )
    summary.first_plan_s = timings.get("heuristic_s", 0.0)
    summary.total_s = time.perf_counter() - t_start
    say("done", status.value, result.objective, bound, summary.gap)
    return PlanResult(scenario, plan, report, summary.to_dict(), result.x, ts)


def _band_restricts(ts: TimeSpace) -> bool:
    """Does the model's delay band cut some leg off before the plan's end somewhere it
    could be (so that the model is a restriction of the problem)?"""
    if ts.band_steps is None:
        return False
    return bool(np.any((ts.latest >= 0) & (ts.latest < ts.n_steps)))


def _status(report: ValidationReport, proven: bool, timed_out: bool) -> SolveStatus:
    if not report.ok:
        return SolveStatus.INVALID
    if proven:
        return SolveStatus.OPTIMAL
    return SolveStatus.TIME_LIMIT if timed_out else SolveStatus.FEASIBLE


def _rejected(method: str, objective: float, report: ValidationReport) -> dict:
    return {"method": method, "objective": float(objective),
            "violations": report.to_dict()["violations"]}  # fmt: skip


def _sizes(form) -> dict:
    """The model's size for the summary (all 0 when no model was built)."""
    if form is None:
        return {"n_vars": 0, "n_constraints": 0, "n_nonzeros": 0}
    return {"n_vars": int(form.n_vars), "n_constraints": int(form.n_rows),
            "n_nonzeros": int(form.nnz)}  # fmt: skip


def _counts(plan: Plan) -> dict:
    counts = plan.trains["status"].value_counts()
    return {
        "trains_completed": int(counts.get("completed", 0)),
        "trains_cancelled": int(counts.get("cancelled", 0)),
        "trains_en_route": int(counts.get("en_route", 0)),
        "trains_not_departed": int(counts.get("not_departed", 0)),
    }


__all__ = ["PlanResult", "SolveResult", "plan_scenario"]
