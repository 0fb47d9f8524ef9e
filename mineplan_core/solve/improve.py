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
4. a MIP over the LP's support, the plan and the lowest-reduced-cost arcs only.

This is method lp_guided (`model_path.py`). Method auto once ended here with the full
MIP raced by two HiGHS settings; it now runs the route-based search, online cycles
included (issue 18), and that stage went with it.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .. import interrupt
from ..model.formulation import Formulation
from .backends import SolveResult, relative_gap
from .backends.highs import HighsOptions, solve_lp, solve_mip
from .greedy import lp_guided_greedy, uncoupled_bound
from .windows import improve_by_trains, improve_by_windows

LP_ZERO = 1e-6
#: above this many variables time windows replace the LP-support MIP
LARGE_MODEL = 60_000
#: weights of the LP guidance tried (minutes of cost per unit of LP value)
GUIDE_WEIGHTS = (5.0, 20.0, 100.0)
#: shares of the time left that a stage may take before the next one starts. Measured
#: in bench/run.py: beside the LP the train groups help only until the LP arrives
#: (they stop then, or at this share); on large models the train groups and the time
#: windows find what the full MIP cannot in a minute, so they get most of it
BESIDE_LP_SHARE = 0.4
TRAIN_GROUPS_SHARE = 0.3
TIME_WINDOWS_SHARE = 0.6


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


@dataclass
class _Run:
    """What every stage reads and adds to: the model, the incumbent (only better plans
    replace it), the LP once solved, the deadline and the time spent per phase."""

    form: Formulation
    best: _Best
    settings: object  # SolveParams or SolverSettings: mip_rel_gap, parallel, threads, seed
    say: object
    deadline: float
    timings: dict = field(default_factory=lambda: {"lp_s": 0.0, "handoff_s": 0.0, "solve_s": 0.0})
    lp: SolveResult | None = None

    def left(self) -> float:
        if interrupt.requested():  # the user's Ctrl-C: no time left for any stage
            return 0.0
        return self.deadline - time.perf_counter()

    def until(self, share: float) -> float:
        """The moment `share` of the time left from now has passed."""
        return time.perf_counter() + share * self.left()

    def open(self, margin: float = 0.05) -> bool:
        """More than `margin` s left and the gap above its target."""
        return self.left() > margin and self.best.gap() > self.settings.mip_rel_gap

    @property
    def reduced_costs(self) -> np.ndarray:
        rc = None if self.lp is None else self.lp.reduced_costs
        return rc if rc is not None else np.zeros(self.form.n_vars)

    def spent(self, res: SolveResult) -> None:
        self.timings["handoff_s"] += res.handoff_s
        self.timings["solve_s"] += res.solve_s


def improve(form: Formulation, x0: np.ndarray, deadline: float, settings, say):
    """Improve warm start `x0` until `deadline`; returns (result, method, timings).

    The stages, in order; each starts from the best plan so far and only offers
    better ones: the LP (train groups beside it), LP-guided prioritised planning,
    on large models train groups and time windows, then the full MIP (method auto)
    or the MIP over the LP's support (lp_guided).
    """
    best = _Best(form, x0, say)
    best.bound = uncoupled_bound(form)
    run = _Run(form, best, settings, say, deadline)
    stages = [lp_relaxation, lp_guided_orders]
    if form.n_vars > LARGE_MODEL:
        # measured (bench/run.py): on large models the full MIP finds nothing in a
        # minute, so the neighbourhoods do the work; on smaller ones they only delay it
        stages += [train_groups, time_windows]
    stages.append(lp_support_mip)
    for stage in stages:
        if run.left() <= 0.05 or (run.lp is not None and run.lp.x is None):
            break
        stage(run)
    timed_out = run.left() <= 0.05
    return best.result(settings.mip_rel_gap, timed_out), best.method, run.timings


def lp_relaxation(run: _Run) -> None:
    """The LP relaxation for an honest bound; with a second core, train groups are
    re-planned beside it until it arrives (highspy releases the interpreter)."""
    form, best, settings = run.form, run.best, run.settings
    run.say("lp", "solving the LP relaxation for a bound", best.objective, np.nan, np.nan)
    if settings.parallel:
        with ThreadPoolExecutor(max_workers=1) as pool:
            job = pool.submit(_lp, form, run.left(), 1)
            stop = run.until(BESIDE_LP_SHARE)
            x, k = improve_by_trains(form, best.x, stop, settings, run.say, should_stop=job.done)
            best.offer(x, f"train groups ({k} improved)")
            run.lp = job.result()
    else:
        run.lp = _lp(form, run.left(), settings.threads)
    run.timings["lp_s"] = run.lp.solve_s
    run.timings["handoff_s"] += run.lp.handoff_s
    best.bound = max(best.bound, run.lp.bound if run.lp.status == "optimal" else -np.inf)
    run.say("lp", "LP bound found", best.objective, best.bound, best.gap())


def lp_guided_orders(run: _Run) -> None:
    """Prioritised planning guided by the LP's values, at a few weights."""
    if not run.open(0.0):
        return
    for weight in GUIDE_WEIGHTS:
        guided = lp_guided_greedy(run.form, run.lp.x, weight)
        run.best.offer(guided, f"LP-guided prioritised planning (w={weight:g})")


def train_groups(run: _Run) -> None:
    """Small groups of trains re-planned together (`windows.improve_by_trains`)."""
    if run.open(0.2):
        stop = run.until(TRAIN_GROUPS_SHARE)
        x, k = improve_by_trains(run.form, run.best.x, stop, run.settings, run.say)
        run.best.offer(x, f"train groups ({k} improved)")


def time_windows(run: _Run) -> None:
    """The shift re-planned window by window (`windows.improve_by_windows`)."""
    if run.open(0.2):
        stop = run.until(TIME_WINDOWS_SHARE)
        x, k = improve_by_windows(run.form, run.best.x, stop, run.settings, run.say)
        run.best.offer(x, f"time windows ({k} improved)")


def lp_support_mip(run: _Run) -> None:
    """LP-guided improvement: a MIP over the LP's support, the plan and the
    lowest-reduced-cost arcs; everything else fixed at 0 (never worse: the plan
    stays feasible in it)."""
    if not run.open(0.2):
        return
    form, best, settings = run.form, run.best, run.settings
    fix_zero = _neighbourhood(form, run.lp.x, run.reduced_costs, best.x)
    run.say(
        "mip", f"LP-guided MIP on {int((~fix_zero).sum())} arcs", best.objective, best.bound, np.nan
    )
    opts = HighsOptions(
        time_limit_s=run.left(),
        mip_rel_gap=settings.mip_rel_gap,
        threads=settings.threads,
        seed=settings.seed,
        extra={"presolve": "off"},  # see windows.py
    )
    sub = solve_mip(form, opts, warm_start=best.x, fix_zero=fix_zero)
    run.spent(sub)
    if sub.has_solution:
        best.offer(sub.x, "lp_guided (MIP over the LP's support)")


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
