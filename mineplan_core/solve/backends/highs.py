"""Hand the formulation's arrays straight to highspy (the default, fast path).

Two entry points, `solve_lp` (the LP relaxation) and `solve_mip`, both taking the
run's settings as one `HighsOptions`.
"""

from __future__ import annotations

import ctypes
import os
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import highspy
import numpy as np

from ... import interrupt
from ...model.formulation import Formulation
from . import Progress, SolveResult, relative_gap


def _first_highs_quietly() -> None:
    """HiGHS prints its banner on the process's stdout (C level, before any option can
    be set) when the first `Highs` of a process is made: make that one with stdout on
    /dev/null, so the banner never mixes with a command's output."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError):  # no usable stdout: nothing to keep clean
        highspy.Highs()
        return
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            highspy.Highs()
            ctypes.CDLL(None).fflush(None)  # what C buffered goes to /dev/null too
    finally:
        os.dup2(saved, 1)
        os.close(saved)


_first_highs_quietly()

_STATUS = {
    highspy.HighsModelStatus.kOptimal: "optimal",
    highspy.HighsModelStatus.kTimeLimit: "time_limit",
    highspy.HighsModelStatus.kInfeasible: "infeasible",
    highspy.HighsModelStatus.kInterrupt: "time_limit",
    highspy.HighsModelStatus.kSolutionLimit: "feasible",
}

#: called with the `Highs` object just before it runs (a racer may cancel it)
OnStart = Callable[[highspy.Highs], None]


@dataclass(frozen=True)
class HighsOptions:
    """How one HiGHS run is set up: its limits, tolerance, threads, seed and any
    further HiGHS options by their HiGHS name (`extra`, e.g. {"presolve": "off"})."""

    time_limit_s: float = 60.0
    mip_rel_gap: float = 0.0
    threads: int = 1
    seed: int = 0
    extra: Mapping[str, object] = field(default_factory=dict)


def solve_lp(form: Formulation, opts: HighsOptions = HighsOptions()) -> SolveResult:
    """The LP relaxation with HiGHS: its optimum is a bound, with reduced costs."""
    t0 = time.perf_counter()
    h = _highs(opts)
    h.passModel(_model(form, integer=False))
    handoff = time.perf_counter() - t0
    t1 = time.perf_counter()
    _run(h)
    solve_s = time.perf_counter() - t1
    status, x = _outcome(h)
    solution = h.getSolution()
    reduced = np.asarray(solution.col_dual) if solution.dual_valid else None
    # the objective of the point actually returned, not the solver's own report
    objective = float(form.cost @ x) if x is not None else float("inf")
    bound = objective if status == "optimal" else -float("inf")
    gap = relative_gap(objective, bound) if x is not None else float("inf")
    return SolveResult(status, x, objective, bound, gap, solve_s, handoff, "highs-lp", reduced)


def solve_mip(
    form: Formulation,
    opts: HighsOptions = HighsOptions(),
    *,
    warm_start: np.ndarray | None = None,
    fix_zero: np.ndarray | None = None,
    fix_values: np.ndarray | None = None,
    on_progress: Progress | None = None,
    on_start: OnStart | None = None,
) -> SolveResult:
    """Solve the MIP with HiGHS.

    `warm_start` is a full 0/1 vector handed over with setSolution; `fix_zero`
    is a boolean mask of variables fixed (to 0, or to `fix_values` where given:
    LP-guided improvement and window re-optimisation); they are left out of the
    model handed over (see `_FixedLeftOut`).
    """
    if fix_zero is None or not fix_zero.any():
        return _run_mip(form, opts, warm_start, on_progress, on_start)
    fixed = _FixedLeftOut(form, fix_zero, fix_values)
    sub = _run_mip(fixed.form, opts, fixed.restrict(warm_start), on_progress, on_start)
    return fixed.lift(sub)


class _FixedLeftOut:
    """Fixed variables left out of the model handed to HiGHS rather than bounded.

    Smaller, and a work-around: HiGHS 1.16 mis-maps a warm start through presolve
    when fixed columns are present (it reported an objective below the LP bound).
    """

    def __init__(self, full: Formulation, fix_zero: np.ndarray, fix_values: np.ndarray | None):
        self.full, self.fix_zero = full, fix_zero
        self.keep = np.flatnonzero(~fix_zero)
        self.values = np.zeros(full.n_vars) if fix_values is None else fix_values
        self.form = full.restricted(self.keep, self.values)

    def restrict(self, x: np.ndarray | None) -> np.ndarray | None:
        """A full vector cut to the variables left free."""
        return None if x is None else x[self.keep]

    def lift(self, sub: SolveResult) -> SolveResult:
        """The restricted model's result on the full model: the fixed values put back,
        and their cost added to the objective and the bound."""
        if sub.x is None:
            return sub
        full = self.values.astype(float).copy()
        full[self.keep] = sub.x
        sub.x = full
        sub.objective = float(self.full.cost @ full)
        sub.bound = sub.bound + float(self.full.cost[self.fix_zero] @ self.values[self.fix_zero])
        sub.gap = relative_gap(sub.objective, sub.bound)
        return sub


def _run_mip(
    form: Formulation,
    opts: HighsOptions,
    warm_start: np.ndarray | None,
    on_progress: Progress | None,
    on_start: OnStart | None,
) -> SolveResult:
    """One MIP run of HiGHS on `form` as it is (no variable fixed)."""
    t0 = time.perf_counter()
    h = _highs(opts)
    h.passModel(_model(form, integer=True))
    if warm_start is not None:
        n = form.n_vars
        h.setSolution(n, np.arange(n, dtype=np.int32), np.asarray(warm_start, dtype=np.float64))
    if on_progress is not None:

        def _improved(event) -> None:
            d = event.data_out
            on_progress("mip", d.objective_function_value, d.mip_dual_bound, d.mip_gap)

        h.cbMipImprovingSolution.subscribe(_improved)
    handoff = time.perf_counter() - t0
    if on_start is not None:  # a racer may cancel this run from another thread
        on_start(h)
    t1 = time.perf_counter()
    _run(h)
    solve_s = time.perf_counter() - t1
    status, x = _outcome(h)
    # the objective of the point actually returned, not the solver's own report
    objective = float(form.cost @ x) if x is not None else float("inf")
    bound = float(h.getInfo().mip_dual_bound)
    if x is not None and _lost_warm_start(h, objective):
        bound, status = -float("inf"), "feasible"
    if (
        status == "time_limit"
        and x is not None
        and relative_gap(objective, bound) <= opts.mip_rel_gap
    ):
        status = "optimal"
    gap = relative_gap(objective, bound) if x is not None else float("inf")
    return SolveResult(status, x, objective, bound, gap, solve_s, handoff, "highs")


def _run(h: highspy.Highs) -> None:
    """`h.run()`, stopped early by a user's interrupt (Ctrl-C) as by a racer's cancel:
    HiGHS then returns its best point so far, like at its time limit."""
    with interrupt.cancelling(h.cancelSolve):
        h.run()


def _lost_warm_start(h: highspy.Highs, objective: float) -> bool:
    """True when HiGHS reports an objective the point it returned does not have.

    A work-around: HiGHS 1.16 can lose track of a warm start through presolve and
    report an objective (and a dual bound) that do not belong to its returned
    point; the caller then trusts neither (no bound, status "feasible").
    """
    reported = float(h.getInfo().objective_function_value)
    return abs(reported - objective) > 1e-6 * max(1.0, abs(objective))


def _highs(opts: HighsOptions) -> highspy.Highs:
    """A quiet `Highs` with the run's options set."""
    h = highspy.Highs()
    h.HandleUserInterrupt = True  # cancelSolve() works: racers and a user's interrupt
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(max(opts.time_limit_s, 0.01)))
    h.setOptionValue("mip_rel_gap", float(opts.mip_rel_gap))
    h.setOptionValue("threads", int(opts.threads))
    h.setOptionValue("random_seed", int(opts.seed))
    for key, value in opts.extra.items():
        h.setOptionValue(key, value)
    return h


def _model(form: Formulation, *, integer: bool) -> highspy.HighsLp:
    """The formulation's arrays as a column-wise HiGHS model on 0/1 bounds."""
    lp = highspy.HighsLp()
    n = form.n_vars
    csc = form.matrix.tocsc()
    lp.num_col_, lp.num_row_ = n, form.n_rows
    lp.col_cost_ = form.cost
    lp.col_lower_ = np.zeros(n)
    lp.col_upper_ = np.ones(n)
    lp.row_lower_ = form.row_lo
    lp.row_upper_ = form.row_hi
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = csc.indptr.astype(np.int32)
    lp.a_matrix_.index_ = csc.indices.astype(np.int32)
    lp.a_matrix_.value_ = csc.data
    if integer:
        lp.integrality_ = np.full(n, highspy.HighsVarType.kInteger)
    return lp


def _outcome(h: highspy.Highs) -> tuple[str, np.ndarray | None]:
    """The run's status word and its point (None when it has no feasible one)."""
    status = _STATUS.get(h.getModelStatus(), "error")
    has_x = h.getInfo().primal_solution_status == 2  # kSolutionStatusFeasible
    return status, np.asarray(h.getSolution().col_value) if has_x else None
