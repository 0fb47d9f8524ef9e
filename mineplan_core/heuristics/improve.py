"""From the heuristic's first plan to a proven-good one, within the time limit.

The LP relaxation of this model is tight (its bound within about 1-5 % of the
optimum) while nearly all of a plain MIP's time goes into finding good plans. So
the strategy, every step warm-started from the best plan so far (never worse):

1. the LP relaxation, for an honest bound (on large models in a second thread,
   using the second core while step 2 runs: highspy releases the GIL in run());
2. large models: time-window decomposition (`windows.py`);
   small and medium ones: LP-guided improvement, a MIP over the LP's support,
   the warm start and the lowest-reduced-cost arcs, everything else fixed at 0;
3. the full MIP, with reduced-cost fixing (an arc whose reduced cost exceeds
   incumbent - bound cannot be in a better plan), while the gap is above target.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..backends import SolveResult, relative_gap
from ..backends.highs import solve_highs
from ..formulation import Formulation
from .windows import improve_by_windows

LP_ZERO = 1e-6
#: above this many variables the windows replace LP-guided improvement
LARGE_MODEL = 60_000


def _lp(form: Formulation, limit: float, threads: int) -> SolveResult:
    return solve_highs(form, time_limit_s=limit, relax=True, threads=threads)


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
    large = form.n_vars > LARGE_MODEL
    say("lp", "solving the LP relaxation for a bound", best.objective, np.nan, np.nan)
    if large:
        lp, x, windows = _windows_beside_lp(form, x0, deadline, settings, say)
        if form.cost @ x < best.objective - 1e-9:
            best.x, best.objective = x, float(form.cost @ x)
            method = f"time windows ({windows} improved) from the heuristic plan"
    else:
        lp = _lp(form, left(), settings.threads)
    timings["lp_s"] = lp.solve_s
    timings["handoff_s"] += lp.handoff_s
    bound = lp.bound if lp.status == "optimal" else -np.inf
    best.bound = bound
    say("lp", "LP bound found", best.objective, bound, relative_gap(best.objective, bound))
    if relative_gap(best.objective, bound) <= target or lp.x is None or left() <= 0.05:
        return _finish(best, target, timed_out=left() <= 0.05), method, timings
    rc = lp.reduced_costs if lp.reduced_costs is not None else np.zeros(form.n_vars)
    if not large:
        fix_zero = _neighbourhood(form, lp.x, rc, best.x)
        say("mip", f"LP-guided MIP on {int((~fix_zero).sum())} arcs", best.objective, bound, np.nan)
        sub = solve_highs(
            form,
            time_limit_s=left(),
            mip_rel_gap=target,
            threads=settings.threads,
            seed=settings.seed,
            warm_start=best.x,
            fix_zero=fix_zero,
            options={"presolve": "off"},  # see windows.py
        )
        timings["handoff_s"] += sub.handoff_s
        timings["solve_s"] += sub.solve_s
        if sub.has_solution and sub.objective < best.objective - 1e-9:
            best.x, best.objective = sub.x, sub.objective
            method = "lp_guided (MIP over the LP's support, from the heuristic plan)"
            say("mip", "LP-guided plan", best.objective, bound, relative_gap(best.objective, bound))
    if full_mip and relative_gap(best.objective, bound) > target and left() > 0.5:
        exact = (rc > best.objective - bound + 1e-6) & (best.x < 0.5)
        exact[form.n_x :] = False
        say(
            "mip",
            f"full MIP from the best plan ({int(exact.sum())} arcs fixed by reduced cost)",
            best.objective,
            bound,
            np.nan,
        )
        full = solve_highs(
            form,
            fix_zero=exact,
            time_limit_s=left(),
            mip_rel_gap=target,
            threads=settings.threads,
            seed=settings.seed,
            warm_start=best.x,
            on_progress=lambda p, o, b, g: say(p, "MIP incumbent improved", o, max(b, bound), g),
        )
        timings["handoff_s"] += full.handoff_s
        timings["solve_s"] += full.solve_s
        if full.status == "optimal" or np.isfinite(full.bound):
            # the restricted model's bound holds for the full one: fixed arcs cannot help
            best.bound = max(
                bound, min(full.bound, full.objective if full.has_solution else np.inf)
            )
        if full.has_solution and full.objective < best.objective - 1e-9:
            best.x, best.objective = full.x, full.objective
            method = "mip (warm-started from the best plan)"
    return _finish(best, target, timed_out=left() <= 0.05), method, timings


def _windows_beside_lp(form: Formulation, x0, deadline, settings, say):
    """Solve the LP in a second thread while the windows improve the plan in this one."""
    budget = max(0.1, deadline - time.perf_counter())
    with ThreadPoolExecutor(max_workers=1) as pool:
        job = pool.submit(_lp, form, budget, 1)
        # leave the last fifth of the time for the full MIP
        x, windows = improve_by_windows(form, x0, time.perf_counter() + 0.8 * budget, settings, say)
        lp = job.result()
    return lp, x, windows


def _neighbourhood(form: Formulation, x_lp, rc, x0, factor: float = 30.0) -> np.ndarray:
    """Mask of arcs to fix to 0: all but the LP's support, the warm start and the
    lowest-reduced-cost arcs (about `factor` times the support in all)."""
    keep = (x_lp > LP_ZERO) | (x0 > 0.5)
    budget = int(factor * keep.sum())
    rest = np.flatnonzero(~keep[: form.n_x])
    if budget > keep.sum() and len(rest):
        extra = rest[np.argsort(rc[rest], kind="stable")[: budget - int(keep.sum())]]
        keep[extra] = True
    keep[form.n_x :] = True
    return ~keep


def _finish(best: SolveResult, target: float, timed_out: bool) -> SolveResult:
    best.gap = relative_gap(best.objective, best.bound)
    if best.gap <= target + 1e-9:
        best.status = "optimal"
    else:
        best.status = "time_limit" if timed_out else "feasible"
    return best
