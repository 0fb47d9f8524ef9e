"""LP-guided improvement of a warm start, then the full MIP if time and gap call for it.

The LP relaxation of this model is tight (its bound sits within about 1 % of the
optimum) and nearly all of a plain MIP's time goes into finding good plans. So:
solve the LP, fix to zero every arc that both the LP and the warm start leave
unused, and solve the much smaller MIP that remains, warm-started. The warm start
stays feasible in the restricted MIP, so the result is never worse than it. The
LP's bound is valid for the full model, so the gap reported is an honest one.
"""

from __future__ import annotations

import time

import numpy as np

from ..backends import SolveResult, relative_gap
from ..backends.highs import solve_highs
from ..formulation import Formulation

LP_ZERO = 1e-6


def improve(form: Formulation, x0: np.ndarray, deadline: float, settings, say, full_mip=True):
    """Improve warm start `x0` until `deadline`; returns (result, method, timings)."""
    timings = {"lp_s": 0.0, "handoff_s": 0.0, "solve_s": 0.0}
    target = settings.mip_rel_gap
    best = SolveResult("feasible", x0, float(form.cost @ x0), -np.inf, np.inf, 0.0)
    method = "heuristic (prioritised planning)"

    def left() -> float:
        return deadline - time.perf_counter()

    if left() <= 0.05:
        return _finish(best, target, timed_out=True), method, timings
    say("lp", "solving the LP relaxation", best.objective, np.nan, np.nan)
    lp = solve_highs(form, time_limit_s=left(), relax=True, threads=settings.threads)
    timings["lp_s"] = lp.solve_s
    timings["handoff_s"] += lp.handoff_s
    bound = lp.bound if lp.status == "optimal" else -np.inf
    best.bound = bound
    say("lp", "LP bound found", best.objective, bound, relative_gap(best.objective, bound))
    if relative_gap(best.objective, bound) <= target or lp.x is None or left() <= 0.05:
        return _finish(best, target, timed_out=left() <= 0.05), method, timings
    fix_zero = (lp.x < LP_ZERO) & (x0 < 0.5)
    fix_zero[form.n_x :] = False
    say("mip", f"LP-guided MIP on {int((~fix_zero).sum())} free variables", best.objective, bound, np.nan)
    sub = solve_highs(
        form,
        time_limit_s=left(),
        mip_rel_gap=target,
        threads=settings.threads,
        seed=settings.seed,
        warm_start=x0,
        fix_zero=fix_zero,
        on_progress=lambda p, o, b, g: say(p, "LP-guided incumbent improved", o, bound, relative_gap(o, bound)),
    )
    timings["handoff_s"] += sub.handoff_s
    timings["solve_s"] += sub.solve_s
    if sub.has_solution and sub.objective < best.objective - 1e-9:
        best = SolveResult("feasible", sub.x, sub.objective, bound, np.inf, sub.solve_s)
        method = "lp_guided (LP-fixed MIP from the heuristic warm start)"
    best.bound = bound
    if full_mip and relative_gap(best.objective, bound) > target and left() > 0.5:
        say("mip", "full MIP from the best plan so far", best.objective, bound, np.nan)
        full = solve_highs(
            form,
            time_limit_s=left(),
            mip_rel_gap=target,
            threads=settings.threads,
            seed=settings.seed,
            warm_start=best.x,
            on_progress=lambda p, o, b, g: say(p, "MIP incumbent improved", o, max(b, bound), g),
        )
        timings["handoff_s"] += full.handoff_s
        timings["solve_s"] += full.solve_s
        if np.isfinite(full.bound):
            best.bound = max(bound, full.bound)
        if full.has_solution and full.objective < best.objective - 1e-9:
            best.x, best.objective = full.x, full.objective
            method = "mip (warm-started from the LP-guided plan)"
    return _finish(best, target, timed_out=left() <= 0.05), method, timings


def _finish(best: SolveResult, target: float, timed_out: bool) -> SolveResult:
    best.gap = relative_gap(best.objective, best.bound)
    if best.gap <= target + 1e-9:
        best.status = "optimal"
    else:
        best.status = "time_limit" if timed_out else "feasible"
    return best
