"""From the heuristic's first plan to a proven-good one, within the time limit.

The LP relaxation of this model is tight (its bound within a few per cent of the
optimum) while nearly all of a plain MIP's time goes into finding good plans. So
the strategy, every step starting from the best plan so far (so never worse):

1. the LP relaxation, for an honest bound, in a second thread (highspy releases
   the GIL in run(), so this uses the second core) while this thread re-plans
   small groups of trains (`windows.improve_by_trains`) until the LP is done;
2. prioritised planning guided by the LP values (`greedy.lp_guided_greedy`);
3. on large models, train-group re-planning again and time-window
   decomposition (`windows.improve_by_windows`);
4. method "auto": the full MIP with reduced-cost fixing (an arc whose reduced
   cost exceeds incumbent - bound cannot be in a better plan), a portfolio of
   two HiGHS settings raced on the two cores, while the gap is above target;
   method "lp_guided": instead a MIP over the LP's support, the plan and the
   lowest-reduced-cost arcs only.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..model.formulation import Formulation
from .backends import SolveResult, relative_gap
from .backends.highs import HighsOptions, RaceRun, race_highs, solve_lp, solve_mip
from .greedy import lp_guided_greedy, uncoupled_bound
from .windows import improve_by_trains, improve_by_windows

LP_ZERO = 1e-6
#: above this many variables time windows replace the LP-support MIP
LARGE_MODEL = 60_000
#: weights of the LP guidance tried (minutes of cost per unit of LP value)
GUIDE_WEIGHTS = (5.0, 20.0, 100.0)


def _lp(form: Formulation, limit: float, threads: int) -> SolveResult:
    return solve_lp(form, HighsOptions(time_limit_s=limit, threads=threads))


class _Best:
    """The incumbent: the cheapest plan offered so far and the method that found it."""

    def __init__(self, form: Formulation, x0: np.ndarray, say):
        self.form, self.say = form, say
        self.x = x0
        self.objective = float(form.cost @ x0)
        self.bound = -np.inf
        self.method = "heuristic (prioritised planning)"

    def offer(self, x: np.ndarray, method: str) -> None:
        objective = float(self.form.cost @ x)
        if objective < self.objective - 1e-9:
            self.x, self.objective, self.method = x, objective, method
            gap = relative_gap(objective, self.bound)
            self.say("improve", f"{method}: better plan", objective, self.bound, gap)

    def gap(self) -> float:
        return relative_gap(self.objective, self.bound)

    def result(self, target: float, timed_out: bool) -> SolveResult:
        gap = self.gap()
        status = "time_limit" if timed_out else "feasible"
        if gap <= target + 1e-9:
            status = "optimal"
        return SolveResult(status, self.x, self.objective, self.bound, gap, 0.0)


def improve(form: Formulation, x0: np.ndarray, deadline: float, settings, say, full_mip=True):
    """Improve warm start `x0` until `deadline`; returns (result, method, timings)."""
    timings = {"lp_s": 0.0, "handoff_s": 0.0, "solve_s": 0.0}
    target = settings.mip_rel_gap
    best = _Best(form, x0, say)
    best.bound = uncoupled_bound(form)

    def left() -> float:
        return deadline - time.perf_counter()

    def done() -> tuple[SolveResult, str, dict]:
        return best.result(target, timed_out=left() <= 0.05), best.method, timings

    if left() <= 0.05:
        return done()
    say("lp", "solving the LP relaxation for a bound", best.objective, np.nan, np.nan)
    large = form.n_vars > LARGE_MODEL
    if settings.parallel:
        with ThreadPoolExecutor(max_workers=1) as pool:
            job = pool.submit(_lp, form, left(), 1)
            stop = time.perf_counter() + 0.4 * left()
            x, k = improve_by_trains(form, best.x, stop, settings, say, should_stop=job.done)
            best.offer(x, f"train groups ({k} improved)")
            lp = job.result()
    else:
        lp = _lp(form, left(), settings.threads)
    timings["lp_s"] = lp.solve_s
    timings["handoff_s"] += lp.handoff_s
    bound = max(best.bound, lp.bound if lp.status == "optimal" else -np.inf)
    best.bound = bound
    say("lp", "LP bound found", best.objective, bound, best.gap())
    if lp.x is None:
        return done()
    for weight in GUIDE_WEIGHTS:
        guided = lp_guided_greedy(form, lp.x, weight)
        best.offer(guided, f"LP-guided prioritised planning (w={weight:g})")
    if best.gap() <= target or left() <= 0.05:
        return done()
    rc = lp.reduced_costs if lp.reduced_costs is not None else np.zeros(form.n_vars)
    if large and best.gap() > target and left() > 0.2:
        # measured (bench/run.py): on large models the full MIP finds nothing in a
        # minute, so the neighbourhoods do the work; on smaller ones they only delay it
        x, k = improve_by_trains(form, best.x, time.perf_counter() + 0.3 * left(), settings, say)
        best.offer(x, f"train groups ({k} improved)")
        stop = time.perf_counter() + 0.6 * left()
        x, k = improve_by_windows(form, best.x, stop, settings, say)
        best.offer(x, f"time windows ({k} improved)")
    if not full_mip and best.gap() > target and left() > 0.2:
        _lp_support_mip(form, best, lp.x, rc, left(), settings, say, timings)
    if full_mip and best.gap() > target and left() > 0.5:
        _full_mip(form, best, rc, bound, left(), settings, say, timings)
    return done()


def _lp_support_mip(form, best: _Best, x_lp, rc, limit, settings, say, timings) -> None:
    """LP-guided improvement: a MIP over the LP's support, the plan and the
    lowest-reduced-cost arcs; everything else fixed at 0 (never worse: the plan
    stays feasible in it)."""
    fix_zero = _neighbourhood(form, x_lp, rc, best.x)
    say(
        "mip", f"LP-guided MIP on {int((~fix_zero).sum())} arcs", best.objective, best.bound, np.nan
    )
    opts = HighsOptions(
        time_limit_s=limit,
        mip_rel_gap=settings.mip_rel_gap,
        threads=settings.threads,
        seed=settings.seed,
        extra={"presolve": "off"},  # see windows.py
    )
    sub = solve_mip(form, opts, warm_start=best.x, fix_zero=fix_zero)
    timings["handoff_s"] += sub.handoff_s
    timings["solve_s"] += sub.solve_s
    if sub.has_solution:
        best.offer(sub.x, "lp_guided (MIP over the LP's support)")


#: the portfolio raced on the two cores: HiGHS from scratch (fastest to a proven
#: optimum at 30 legs in bench/run.py) and HiGHS from the best plan with restarts
#: off (the fastest warm-started setting in bench/tune.py)
PORTFOLIO = (
    {"seed": 0, "warm": False},
    {"seed": 1, "warm": True, "options": {"mip_allow_restart": False}},
)


def _full_mip(form, best: _Best, rc, bound, limit, settings, say, timings) -> None:
    exact = (rc > best.objective - bound + 1e-6) & (best.x < 0.5)
    exact[form.n_x :] = False
    say(
        "mip",
        f"full MIP from the best plan ({int(exact.sum())} arcs fixed by reduced cost)",
        best.objective,
        bound,
        np.nan,
    )
    portfolio = PORTFOLIO if settings.parallel else PORTFOLIO[1:]
    runs = [
        RaceRun(
            seed=v["seed"] + settings.seed,
            extra=v.get("options", {}),
            warm_start=best.x if v["warm"] else None,
        )
        for v in portfolio
    ]
    opts = HighsOptions(
        time_limit_s=limit, mip_rel_gap=settings.mip_rel_gap, threads=settings.threads
    )
    full = race_highs(
        form,
        runs,
        opts,
        fix_zero=exact,
        on_progress=lambda p, o, b, g: say(p, "MIP incumbent improved", o, max(b, bound), g),
    )
    timings["handoff_s"] += full.handoff_s
    timings["solve_s"] += full.solve_s
    if full.has_solution:
        best.offer(full.x, "mip (HiGHS portfolio: from scratch and from the best plan)")
    if np.isfinite(full.bound):
        # the restricted model's bound holds for the full one: fixed arcs cannot help
        best.bound = max(bound, min(full.bound, best.objective))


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
