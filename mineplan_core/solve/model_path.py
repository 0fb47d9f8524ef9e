"""The model of record, solved on its own candidates: methods mip and lp_guided, other
solvers through Pyomo, with a caller's adjustment of the candidates when it asks for
one of them (online re-planning with `OnlineSettings(method="mip")`).

The model is built with the scenario's delay band (widened while prioritised
planning has to cancel a train inside it), the caller's adjustment applied,
and solved from a first plan: the best feasible one of the route-based
prioritised planning in departure order (the first plan method auto starts from
too), prioritised planning on the model's own rows, and the caller's warm start.
Every method, `mip` and Pyomo's solvers included, returns that first plan when it
finds nothing better by the deadline: no method is ever worse than it.
"""

from __future__ import annotations

import time

import numpy as np

from .. import interrupt
from ..model.formulation import Formulation, build_formulation
from ..model.routes import CandidateLookup
from ..model.scenario import Scenario
from ..model.timespace import CANCEL, SKIP, TimeSpace, build_timespace
from ..results.plan import Plan, extract_plan
from ..results.validate import validate
from .backends import SolveResult, relative_gap
from .greedy import greedy_plan
from .improve import improve
from .params import Method, SolveParams
from .prioritised import prioritised_plan
from .warmstart import directions_from_arcs, map_solution


def solve_on_model(scenario: Scenario, params: SolveParams, deadline: float, warm_start,
                   adjust, say):  # fmt: skip
    """(timespace, formulation, result, method name, timings) on the model of record."""
    band = params.band_min
    if band is not None and band <= 0:  # doubling 0 never widens it (README, "delay band")
        raise ValueError(f"delay band: must be > 0 minutes, or None for no band (got {band:g})")
    say("build", "building the time-space network and the model", np.nan, np.nan, np.nan)
    ts, form = _build(scenario, band, adjust)
    # the first plan every method starts from must be a plan of the model (issue 17)
    first = prioritised_plan(ts.expansion) if adjust is None else None

    def too_tight() -> bool:
        if _greedy_cancels(form):
            return True
        return first is not None and CandidateLookup(ts).vector(first) is None

    # every loop checks the deadline; a band is > 0 (the scenario refuses 0), so it grows
    while (band is not None and band < scenario.horizon_min and _left(deadline) > 0
           and too_tight()):  # fmt: skip
        # the band is too tight for this shift: a train cannot be planned inside it
        band *= 2
        say("build", f"a train does not fit its delay band: widening it to {band:g} min",
            np.nan, np.nan, np.nan)  # fmt: skip
        ts, form = _build(scenario, band, adjust)
    if callable(warm_start):
        warm_start = warm_start(form)
    # a caller's adjusted model (online: pins, stability costs) has its own warm start;
    # the routes of the unadjusted railway would rarely fit it
    routes_first = adjust is None
    result, used, timings = _run(form, params, deadline, warm_start, say, routes_first)
    wider = band is not None and band < scenario.horizon_min
    if wider and _left(deadline) > 1:
        plan = extract_plan(ts, result.x)
        if _needs_wider_band(ts, plan, result.x):
            # a cancelled train, or one held to its band's edge: widen the band once and
            # re-solve from the same plan; keep whichever plan is better
            say("build", f"widening the delay band to {2 * band:g} min", result.objective,
                np.nan, np.nan)  # fmt: skip
            ts2, form2 = _build(scenario, 2 * band, adjust)
            res2, used2, _ = _run(form2, params, deadline, map_solution(ts, result.x, form2), say,
                                  routes_first)  # fmt: skip
            if res2.objective < result.objective - 1e-9:
                ts, form, result = ts2, form2, res2
                used = f"{used2}, band widened to {2 * band:g} min"
    return ts, form, result, used, timings


def _left(deadline: float) -> float:
    return 0.0 if interrupt.requested() else deadline - time.perf_counter()


def _run(form: Formulation, params: SolveParams, deadline: float, warm, say,
         routes_first: bool = True):  # fmt: skip
    """Run the chosen method from the first plan; returns (best SolveResult, method
    name, timings). The result is never worse than the first plan."""
    timings = {"heuristic_s": 0.0, "lp_s": 0.0, "handoff_s": 0.0, "solve_s": 0.0}
    gap_target = params.mip_rel_gap
    method = params.method.value
    t0 = time.perf_counter()
    say("heuristic", "prioritised planning: trains one at a time", np.nan, np.nan, np.nan)
    x0 = first_plan_vector(form, warm, routes_first)
    timings["heuristic_s"] = time.perf_counter() - t0
    obj0 = float(form.cost @ x0)
    base = SolveResult("feasible", x0, obj0, -np.inf, np.inf, timings["heuristic_s"], 0.0, "greedy")
    say("heuristic", "first plan found", obj0, np.nan, np.nan)
    if params.solver != "highs":
        from .backends.pyomo import solve_pyomo

        used = f"mip ({params.solver})"
        if params.method == Method.AUTO:  # the search and its stages run on highspy only
            used += ": method auto runs the search on solver highs only, so the whole MIP"
        say("mip", f"solving with {params.solver} through Pyomo ({used})", np.nan, np.nan,
            np.nan)  # fmt: skip
        res = solve_pyomo(
            form,
            solver=params.solver,
            time_limit_s=max(deadline - time.perf_counter(), 0.1),
            mip_rel_gap=gap_target,
            warm_start=x0,
        )
        timings.update(handoff_s=res.handoff_s, solve_s=res.solve_s)
        return (*_not_worse(form, res, base, used), timings)
    if method == "mip":
        from .backends.highs import HighsOptions, solve_mip

        say("mip", "solving the MIP with HiGHS", np.nan, np.nan, np.nan)
        opts = HighsOptions(
            time_limit_s=max(deadline - time.perf_counter(), 0.1),
            mip_rel_gap=gap_target,
            threads=params.threads,
            seed=params.seed,
        )
        res = solve_mip(
            form,
            opts,
            warm_start=x0,
            on_progress=lambda p, o, b, g: say(p, "MIP incumbent improved", o, b, g),
        )
        timings.update(handoff_s=res.handoff_s, solve_s=res.solve_s)
        return (*_not_worse(form, res, base, "mip"), timings)
    # (methods auto and heuristic on highs run the route-based search: never here)
    res, used, t_more = improve(form, x0, deadline, params, say)
    for key, value in t_more.items():
        timings[key] += value
    return res, used, timings


def first_plan_vector(
    form: Formulation, warm: np.ndarray | None = None, routes_first: bool = True
) -> np.ndarray:
    """The cheapest feasible first plan of `form`: prioritised planning in departure
    order on the routes (what method auto starts from; `routes_first`), the same on the
    model's own rows, and the caller's warm start."""
    options = [greedy_plan(form)]
    routes = prioritised_plan(form.ts.expansion) if routes_first else None
    arcs = None if routes is None else CandidateLookup(form.ts).vector(routes)
    if arcs is not None:
        full = np.zeros(form.n_vars)
        full[: form.n_x] = arcs
        full[form.n_x :] = directions_from_arcs(form, full)
        options.append(full)
    if warm is not None:
        options.append(np.asarray(warm, dtype=float))
    ok = [x for x in options if feasible(form, x)]
    return min(ok, key=lambda x: float(form.cost @ x))


def _not_worse(
    form: Formulation, res: SolveResult, base: SolveResult, name: str
) -> tuple[SolveResult, str]:
    """(result, method) of the solver's plan if it found one at least as good as the
    first plan, else of the first plan with the solver's bound (a solver stopped early
    by its time limit may have found nothing, or something worse)."""
    if res.has_solution and float(form.cost @ res.x) <= base.objective + 1e-9:
        return res, name
    bound = min(res.bound, base.objective)
    status = "time_limit" if res.status == "time_limit" else "feasible"
    gap = relative_gap(base.objective, bound)
    first = SolveResult(status, base.x, base.objective, bound, gap, res.solve_s, res.handoff_s)
    return first, f"heuristic (prioritised planning; {name} found nothing better)"


def valid_fallback(form: Formulation, failed: SolveResult):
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


def feasible(form: Formulation, x: np.ndarray, tol: float = 1e-6) -> bool:
    """Does 0/1 vector x satisfy every row? (A caller's warm start may not.)"""
    if len(x) != form.n_vars:
        return False
    ax = form.matrix @ x
    return bool(np.all(ax <= form.row_hi + tol) and np.all(ax >= form.row_lo - tol))
