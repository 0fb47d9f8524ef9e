"""The pipeline: scenario -> time-space -> formulation -> solver(s) -> plan -> validation.

`plan_scenario` is the one entry point the CLI, the dashboard, the online loop
and the experiments call. Whatever method runs, every plan goes through the
independent validator and the summary says which method produced it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .backends import SolveResult, relative_gap
from .formulation import Formulation, build_formulation
from .heuristics.greedy import greedy_plan
from .heuristics.improve import improve
from .plan import Plan, extract_plan
from .scenario import Scenario
from .timespace import Adjustment, TimeSpace, build_timespace
from .validate import ValidationReport, validate
from .warmstart import map_solution

#: progress callback: (phase, message, objective, bound, gap); values may be nan
Progress = Callable[[str, str, float, float, float], None]


@dataclass
class PlanResult:
    """A solved scenario: the plan, its validation and the solver summary."""

    scenario: Scenario
    plan: Plan
    validation: ValidationReport
    summary: dict
    x: np.ndarray = field(repr=False)
    timespace: TimeSpace = field(repr=False)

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
            f"{s['bound']:.1f}, gap {100 * s['gap']:.2f} %, {s['trains_completed']} completed, "
            f"{s['trains_cancelled']} cancelled, {s['trains_en_route']} en route, "
            f"{s['total_s']:.2f} s; {self.validation.summary()}"
        )


def _noop(*_args) -> None:
    return None


def plan_scenario(
    scenario: Scenario,
    *,
    time_limit_s: float | None = None,
    method: str | None = None,
    band_min: float | None = -1.0,
    warm_start: np.ndarray | Callable[[Formulation], np.ndarray] | None = None,
    adjust: Callable[[TimeSpace], Adjustment] | None = None,
    on_progress: Progress | None = None,
) -> PlanResult:
    """Solve a scenario with its solver settings (arguments override them).

    `warm_start` is a 0/1 vector over the formulation's variables, or a function
    building one from the formulation (online re-planning maps the last plan);
    `adjust` may add costs to or forbid candidates before the model is built.
    """
    t_start = time.perf_counter()
    settings = scenario.solver
    limit = settings.time_limit_s if time_limit_s is None else time_limit_s
    method = settings.method if method is None else method
    band = settings.delay_band_min if band_min == -1.0 else band_min
    say = on_progress or _noop
    say("build", "building the time-space network and the model", np.nan, np.nan, np.nan)
    ts, form = _build(scenario, band, adjust)
    while band is not None and band < scenario.horizon_min and _greedy_cancels(form):
        # the band is too tight for this shift: a train cannot be planned inside it
        band *= 2
        say("build", f"a train does not fit its delay band: widening it to {band:g} min",
            np.nan, np.nan, np.nan)  # fmt: skip
        ts, form = _build(scenario, band, adjust)
    if callable(warm_start):
        warm_start = warm_start(form)
    build_s = time.perf_counter() - t_start
    deadline = t_start + limit
    result, used, timings = _run(form, method, settings, deadline, warm_start, say)
    t_extract = time.perf_counter()
    plan = extract_plan(ts, result.x)
    extract_s = time.perf_counter() - t_extract
    wider = band is not None and band < scenario.horizon_min
    if wider and _needs_wider_band(ts, plan, result.x) and deadline - time.perf_counter() > 1:
        # a cancelled train, or one held to its band's edge: widen the band once and
        # re-solve from the same plan; keep whichever plan is better
        say("build", f"widening the delay band to {2 * band:g} min", result.objective,
            np.nan, np.nan)  # fmt: skip
        ts2, form2 = _build(scenario, 2 * band, adjust)
        res2, used2, _ = _run(
            form2, method, settings, deadline, map_solution(ts, result.x, form2), say
        )
        if res2.objective < result.objective - 1e-9:
            ts, form, result, used = ts2, form2, res2, f"{used2}, band widened to {2 * band:g} min"
            plan = extract_plan(ts, result.x)
    t_val = time.perf_counter()
    report = validate(scenario, plan.schedule, plan.trains)
    rejected = None
    if not report.ok:
        # never publish a plan the validator rejects: fall back to the best one it accepts
        rejected = {"method": used, "objective": float(result.objective),
                    "violations": report.to_dict()["violations"]}  # fmt: skip
        result, used, plan, report = _valid_fallback(form, result)
        say("fallback", f"the plan failed validation; publishing {used} instead",
            result.objective, result.bound, result.gap)  # fmt: skip
    validate_s = time.perf_counter() - t_val
    summary = _summary(scenario, ts, form, result, used, plan, report)
    summary["rejected_plan"] = rejected
    summary.update(
        build_s=build_s,
        extract_s=extract_s,
        validate_s=validate_s,
        total_s=time.perf_counter() - t_start,
        **timings,
    )
    say("done", result.status, result.objective, result.bound, result.gap)
    return PlanResult(scenario, plan, report, summary, result.x, ts)


def _run(form: Formulation, method: str, settings, deadline: float, warm, say):
    """Run the chosen method; returns (best SolveResult, method name, timings)."""
    timings = {"heuristic_s": 0.0, "lp_s": 0.0, "handoff_s": 0.0, "solve_s": 0.0}
    gap_target = settings.mip_rel_gap
    if settings.name not in ("highs", "heuristic"):
        from .backends.pyomo import solve_pyomo

        say("mip", f"solving with {settings.name} through Pyomo", np.nan, np.nan, np.nan)
        res = solve_pyomo(
            form,
            solver=settings.name,
            time_limit_s=max(deadline - time.perf_counter(), 0.1),
            mip_rel_gap=gap_target,
            warm_start=warm,
        )
        timings.update(handoff_s=res.handoff_s, solve_s=res.solve_s)
        return _or_cancel_all(form, res), f"mip ({settings.name})", timings
    if method == "mip":
        from .backends.highs import solve_highs

        say("mip", "solving the MIP with HiGHS", np.nan, np.nan, np.nan)
        res = solve_highs(
            form,
            time_limit_s=max(deadline - time.perf_counter(), 0.1),
            mip_rel_gap=gap_target,
            threads=settings.threads,
            seed=settings.seed,
            warm_start=warm,
            on_progress=lambda p, o, b, g: say(p, "MIP incumbent improved", o, b, g),
        )
        timings.update(handoff_s=res.handoff_s, solve_s=res.solve_s)
        return _or_cancel_all(form, res), "mip", timings
    t0 = time.perf_counter()
    say("heuristic", "prioritised planning: trains one at a time", np.nan, np.nan, np.nan)
    x0 = greedy_plan(form)
    if warm is not None and _feasible(form, warm) and form.cost @ warm < form.cost @ x0:
        x0 = warm
    timings["heuristic_s"] = time.perf_counter() - t0
    obj0 = float(form.cost @ x0)
    base = SolveResult("feasible", x0, obj0, -np.inf, np.inf, timings["heuristic_s"], 0.0, "greedy")
    say("heuristic", "first plan found", obj0, np.nan, np.nan)
    if method == "heuristic" or settings.name == "heuristic":
        return base, "heuristic (prioritised planning)", timings
    res, used, t_more = improve(form, x0, deadline, settings, say, full_mip=(method == "auto"))
    for key, value in t_more.items():
        timings[key] += value
    return res, used, timings


def _valid_fallback(form: Formulation, failed: SolveResult):
    """The best plan the validator accepts when the chosen one failed: prioritised
    planning, else everyone cancelled (which has no rows to break a rule)."""
    ts = form.ts
    candidates = [(greedy_plan(form), "heuristic (prioritised planning), fallback")]
    candidates.append((_cancel_all(form), "everyone cancelled, fallback"))
    report = None
    for x, name in candidates:
        plan = extract_plan(ts, x)
        report = validate(ts.scenario, plan.schedule, plan.trains)
        if report.ok:
            obj = float(form.cost @ x)
            bound = min(failed.bound, obj)
            res = SolveResult("feasible", x, obj, bound, relative_gap(obj, bound), 0.0)
            return res, name, plan, report
    # no plan validates (a validator or model bug): say so with the last one tried
    obj = float(form.cost @ x)
    return SolveResult("invalid", x, obj, failed.bound, np.inf, 0.0), name, plan, report


def _cancel_all(form: Formulation) -> np.ndarray:
    from .timespace import SKIP

    x = np.zeros(form.n_vars)
    x[np.flatnonzero(form.ts.cand.kind == SKIP)] = 1.0
    return x


def _build(scenario: Scenario, band, adjust) -> tuple[TimeSpace, Formulation]:
    ts = build_timespace(scenario, band_min=band)
    if adjust is not None:
        ts = adjust(ts).apply(ts)
    return ts, build_formulation(ts)


def _greedy_cancels(form: Formulation) -> bool:
    """Does prioritised planning have to cancel a train in this model? (milliseconds)"""
    from .timespace import CANCEL, SKIP

    x = greedy_plan(form)
    c = form.ts.cand
    chosen = np.flatnonzero(x[: form.n_x] > 0.5)
    first = np.array([leg.is_first for leg in form.ts.legs], dtype=bool)
    k = c.kind[chosen]
    return bool(np.any((k == CANCEL) | ((k == SKIP) & first[c.leg[chosen]])))


def _needs_wider_band(ts: TimeSpace, plan: Plan, x: np.ndarray) -> bool:
    """Is a train cancelled, or any leg's path at the latest step its band allows?"""
    if (plan.trains["status"] == "cancelled").any():
        return True
    c = ts.cand
    chosen = np.flatnonzero(x[: len(c)] > 0.5)
    moves = chosen[c.dst[chosen] >= 0]
    edge = ts.latest[c.leg[moves], c.dst[moves]]
    return bool(np.any((c.t1[moves] >= edge) & (edge < ts.n_steps)))


def _feasible(form: Formulation, x: np.ndarray, tol: float = 1e-6) -> bool:
    """Does 0/1 vector x satisfy every row? (A caller's warm start may not.)"""
    if len(x) != form.n_vars:
        return False
    ax = form.matrix @ x
    return bool(np.all(ax <= form.row_hi + tol) and np.all(ax >= form.row_lo - tol))


def _or_cancel_all(form: Formulation, res: SolveResult) -> SolveResult:
    """A solver that found nothing still yields a plan: everyone cancelled (skip arcs)."""
    if res.has_solution:
        return res
    x = _cancel_all(form)
    obj = float(form.cost @ x)
    return SolveResult(
        res.status, x, obj, res.bound, relative_gap(obj, res.bound), res.solve_s, res.handoff_s
    )


def _summary(scenario, ts, form, result: SolveResult, used, plan: Plan, report) -> dict:
    counts = plan.trains["status"].value_counts()
    return {
        "scenario": scenario.name,
        "status": result.status,
        "method": used,
        "objective": float(result.objective),
        "bound": float(result.bound),
        "gap": float(result.gap),
        "n_vars": int(form.n_vars),
        "n_constraints": int(form.n_rows),
        "n_nonzeros": int(form.nnz),
        "n_vars_unpruned": int(ts.n_unpruned),
        "vars_removed_by_pruning": int(ts.n_unpruned - form.n_x),
        "delay_band_min": None
        if ts.band_steps is None
        else ts.band_steps * ts.scenario.time_step_min,
        "trains_completed": int(counts.get("completed", 0)),
        "trains_cancelled": int(counts.get("cancelled", 0)),
        "trains_en_route": int(counts.get("en_route", 0)),
        "validation": report.to_dict(),
    }
