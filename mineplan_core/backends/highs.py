"""Hand the formulation's arrays straight to highspy (the default, fast path)."""

from __future__ import annotations

import time

import highspy
import numpy as np

from ..formulation import Formulation
from . import Progress, SolveResult, relative_gap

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
    options: dict | None = None,
    on_progress: Progress | None = None,
) -> SolveResult:
    """Solve the MIP (or its LP relaxation with `relax`) with HiGHS.

    `warm_start` is a full 0/1 vector handed over with setSolution; `fix_zero`
    is a boolean mask of variables fixed to 0 (used by LP-guided improvement).
    """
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
    upper = np.ones(n)
    if fix_zero is not None:
        upper[fix_zero] = 0.0
    lp.col_upper_ = upper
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
    t1 = time.perf_counter()
    h.run()
    solve_s = time.perf_counter() - t1
    model_status = h.getModelStatus()
    info = h.getInfo()
    status = _STATUS.get(model_status, "error")
    has_x = info.primal_solution_status == 2  # kSolutionStatusFeasible
    x = np.asarray(h.getSolution().col_value) if has_x else None
    objective = float(info.objective_function_value) if has_x else float("inf")
    if relax:
        bound = objective if status == "optimal" else -float("inf")
    else:
        bound = float(info.mip_dual_bound)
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
    )
