"""Hand the formulation's arrays straight to highspy (the default, fast path)."""

from __future__ import annotations

import ctypes
import os
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import highspy
import numpy as np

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


def solve_highs(
    form: Formulation,
    *,
    time_limit_s: float = 60.0,
    mip_rel_gap: float = 0.0,
    threads: int = 1,
    seed: int = 0,
    relax: bool = False,
    warm_start: np.ndarray | None = None,
    fix_zero: np.ndarray | None = None,
    fix_values: np.ndarray | None = None,
    options: dict | None = None,
    on_progress: Progress | None = None,
    on_start=None,
) -> SolveResult:
    """Solve the MIP (or its LP relaxation with `relax`) with HiGHS.

    `warm_start` is a full 0/1 vector handed over with setSolution; `fix_zero`
    is a boolean mask of variables fixed (to 0, or to `fix_values` where given:
    LP-guided improvement and window re-optimisation).
    Fixed variables are left out of the model handed over rather than bounded at
    0: smaller, and HiGHS 1.16 mis-maps a warm start through presolve when
    fixed columns are present (it reported an objective below the LP bound).
    """
    if fix_zero is not None and fix_zero.any():
        keep = np.flatnonzero(~fix_zero)
        values = np.zeros(form.n_vars) if fix_values is None else fix_values
        sub = solve_highs(
            form.restricted(keep, values),
            time_limit_s=time_limit_s,
            mip_rel_gap=mip_rel_gap,
            threads=threads,
            seed=seed,
            relax=relax,
            warm_start=None if warm_start is None else warm_start[keep],
            options=options,
            on_progress=on_progress,
            on_start=on_start,
        )
        if sub.x is not None:
            full = values.astype(float).copy()
            full[keep] = sub.x
            sub.x = full
            sub.objective = float(form.cost @ full)
            sub.bound = sub.bound + float(form.cost[fix_zero] @ values[fix_zero])
            sub.gap = relative_gap(sub.objective, sub.bound)
        return sub
    t0 = time.perf_counter()
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(max(time_limit_s, 0.01)))
    h.setOptionValue("mip_rel_gap", float(mip_rel_gap))
    h.setOptionValue("threads", int(threads))
    h.setOptionValue("random_seed", int(seed))
    for key, value in (options or {}).items():
        h.setOptionValue(key, value)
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
    if not relax:
        lp.integrality_ = np.full(n, highspy.HighsVarType.kInteger)
    h.passModel(lp)
    if warm_start is not None and not relax:
        idx = np.arange(n, dtype=np.int32)
        h.setSolution(n, idx, np.asarray(warm_start, dtype=np.float64))
    if on_progress is not None and not relax:

        def _improved(event) -> None:
            d = event.data_out
            on_progress("mip", d.objective_function_value, d.mip_dual_bound, d.mip_gap)

        h.cbMipImprovingSolution.subscribe(_improved)
    handoff = time.perf_counter() - t0
    if on_start is not None:  # a racer may cancel this run from another thread
        h.HandleUserInterrupt = True
        on_start(h)
    t1 = time.perf_counter()
    h.run()
    solve_s = time.perf_counter() - t1
    model_status = h.getModelStatus()
    info = h.getInfo()
    status = _STATUS.get(model_status, "error")
    has_x = info.primal_solution_status == 2  # kSolutionStatusFeasible
    solution = h.getSolution()
    x = np.asarray(solution.col_value) if has_x else None
    reduced = np.asarray(solution.col_dual) if relax and solution.dual_valid else None
    # the objective of the point actually returned, not the solver's own report
    objective = float(form.cost @ x) if has_x else float("inf")
    if relax:
        bound = objective if status == "optimal" else -float("inf")
    else:
        bound = float(info.mip_dual_bound)
        reported = float(info.objective_function_value)
        if has_x and abs(reported - objective) > 1e-6 * max(1.0, abs(objective)):
            # HiGHS 1.16 can lose track of a warm start through presolve and report an
            # objective (and a bound) its returned point does not have: trust neither
            bound, status = -float("inf"), "feasible"
    if status == "time_limit" and has_x and relative_gap(objective, bound) <= mip_rel_gap:
        status = "optimal"
    return SolveResult(
        status=status,
        x=x,
        objective=objective,
        bound=bound,
        gap=relative_gap(objective, bound) if has_x else float("inf"),
        solve_s=solve_s,
        handoff_s=handoff,
        backend="highs-lp" if relax else "highs",
        reduced_costs=reduced,
    )


def race_highs(form: Formulation, variants: list[dict], **kwargs) -> SolveResult:
    """A portfolio: differently seeded / tuned MIP runs in parallel threads; the first
    to prove optimality stops the rest.

    HiGHS' run-to-run spread on this model is large (+-25 %), and highspy releases
    the GIL while it solves, so a race on two cores often halves the time to an
    optimal plan. Every bound found is valid, so the best one is kept. `variants`
    holds per-run keyword overrides (seed, options) of `solve_highs`.
    """
    finished = threading.Event()
    handles: list = []
    lock = threading.Lock()

    def register(h) -> None:
        with lock:
            handles.append(h)
            if finished.is_set():
                h.cancelSolve()

    def run(variant: dict) -> SolveResult:
        res = solve_highs(form, on_start=register, **{**kwargs, **variant})
        if res.status == "optimal":
            with lock:
                finished.set()
                for h in handles:
                    h.cancelSolve()
        return res

    with ThreadPoolExecutor(max_workers=len(variants)) as pool:
        results = list(pool.map(run, variants))
    found = [r for r in results if r.has_solution]
    best = min(found, key=lambda r: r.objective) if found else results[0]
    bound = max(r.bound for r in results)
    best.bound = min(bound, best.objective) if best.has_solution else bound
    best.gap = relative_gap(best.objective, best.bound) if best.has_solution else float("inf")
    if best.has_solution and best.gap <= kwargs.get("mip_rel_gap", 0.0) + 1e-9:
        best.status = "optimal"
    best.solve_s = max(r.solve_s for r in results)
    best.backend = f"highs portfolio of {len(variants)}"
    return best
