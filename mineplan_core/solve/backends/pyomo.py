"""The same formulation as a Pyomo model, for any solver `SolverFactory` knows.

The readable reference and the portability path (Gurobi, CPLEX, Xpress, CBC, as
the paper names them, when installed). It is built row by row from the very same
sparse arrays as the HiGHS path, so both solve one model; it is slower to build
by an order of magnitude, which is why HiGHS is handed the arrays directly.
"""

from __future__ import annotations

import time

import numpy as np
import pyomo.environ as pyo

from ...model.formulation import Formulation
from . import SolveResult, relative_gap

#: our solver names -> Pyomo SolverFactory names, in order of preference
FACTORY_NAMES = {
    "pyomo-highs": ["appsi_highs"],
    "gurobi": ["gurobi_direct", "gurobi"],
    "cplex": ["cplex_direct", "cplex"],
    "xpress": ["xpress_direct", "xpress"],
    "cbc": ["cbc"],
}


def _factory(solver: str):
    for name in FACTORY_NAMES.get(solver, [solver]):
        try:
            opt = pyo.SolverFactory(name)
            if opt is not None and opt.available(exception_flag=False):
                return name, opt
        except Exception:  # a broken plugin is simply not available
            continue
    return None, None


def available_solvers() -> list[str]:
    """Our solver names usable on this machine ("highs" always is)."""
    return ["highs"] + [s for s in FACTORY_NAMES if _factory(s)[1] is not None]


def build_pyomo_model(form: Formulation) -> pyo.ConcreteModel:
    """x binaries, min c.x, lo <= A x <= hi, one Pyomo constraint per row."""
    m = pyo.ConcreteModel(name=form.ts.scenario.name)
    n = form.n_vars
    m.I = pyo.RangeSet(0, n - 1)
    m.x = pyo.Var(m.I, domain=pyo.Binary)
    cost = form.cost
    nz = np.flatnonzero(cost)
    m.obj = pyo.Objective(
        expr=pyo.quicksum(float(cost[i]) * m.x[int(i)] for i in nz), sense=pyo.minimize
    )
    a = form.matrix
    lo, hi = form.row_lo, form.row_hi
    m.R = pyo.RangeSet(0, form.n_rows - 1)

    def row(model, r):
        cols = a.indices[a.indptr[r] : a.indptr[r + 1]]
        vals = a.data[a.indptr[r] : a.indptr[r + 1]]
        body = pyo.quicksum(float(v) * model.x[int(j)] for j, v in zip(cols, vals, strict=True))
        lower = None if not np.isfinite(lo[r]) else float(lo[r])
        upper = None if not np.isfinite(hi[r]) else float(hi[r])
        if lower is not None and lower == upper:
            return body == lower
        return (lower, body, upper)

    m.rows = pyo.Constraint(m.R, rule=row)
    return m


def solve_pyomo(
    form: Formulation,
    *,
    solver: str = "pyomo-highs",
    time_limit_s: float = 60.0,
    mip_rel_gap: float = 0.0,
    warm_start: np.ndarray | None = None,
) -> SolveResult:
    """Build the Pyomo model and solve it with `solver`; warm start where supported.

    `time_limit_s` counts from the call: building the Pyomo model (slow, row by row)
    is part of it, so the solver gets what is left."""
    name, opt = _factory(solver)
    if opt is None:
        raise ValueError(f"solver {solver!r} is not installed (available: {available_solvers()})")
    t0 = time.perf_counter()
    m = build_pyomo_model(form)
    if warm_start is not None:
        for i, v in enumerate(warm_start):
            m.x[i].value = float(round(v))
    handoff = time.perf_counter() - t0
    left = max(0.1, time_limit_s - handoff)
    _set_limits(opt, name, left, mip_rel_gap)
    t1 = time.perf_counter()
    kwargs: dict = {"load_solutions": False}
    if name == "appsi_highs":
        # Pyomo's legacy solve() rebuilds the appsi config from its own keywords, so a
        # time limit set on opt.config beforehand is reset to none: pass it here
        kwargs["timelimit"] = left
    if warm_start is not None:
        kwargs["warmstart"] = True
    try:
        res = opt.solve(m, **kwargs)
    except TypeError:  # solver interface without warmstart / load_solutions keywords
        res = opt.solve(m)
    solve_s = time.perf_counter() - t1
    return _result(m, res, form.n_vars, solve_s, handoff, solver)


def _set_limits(opt, name: str, time_limit_s: float, gap: float) -> None:
    if name == "appsi_highs":
        opt.config.time_limit = time_limit_s
        opt.config.mip_gap = gap
        opt.highs_options.update({"output_flag": False})
        return
    keys = {
        "cbc": {"sec": time_limit_s, "ratio": gap},
        "gurobi": {"TimeLimit": time_limit_s, "MIPGap": gap},
        "gurobi_direct": {"TimeLimit": time_limit_s, "MIPGap": gap},
        "cplex": {"timelimit": time_limit_s, "mip_tolerances_mipgap": gap},
        "cplex_direct": {"timelimit": time_limit_s, "mip_tolerances_mipgap": gap},
        "xpress": {"maxtime": -int(time_limit_s), "miprelstop": gap},
        "xpress_direct": {"maxtime": -int(time_limit_s), "miprelstop": gap},
    }
    opt.options.update(keys.get(name, {}))


def _result(m, res, n: int, solve_s: float, handoff: float, solver: str) -> SolveResult:
    tc = res.solver.termination_condition
    status = {
        pyo.TerminationCondition.optimal: "optimal",
        pyo.TerminationCondition.maxTimeLimit: "time_limit",
        pyo.TerminationCondition.infeasible: "infeasible",
    }.get(tc, "feasible")
    try:
        m.solutions.load_from(res)
        x = np.array([pyo.value(m.x[i], exception=False) or 0.0 for i in range(n)])
    except Exception:  # nothing to load: no feasible point was found
        x = None
    objective = float(pyo.value(m.obj)) if x is not None else float("inf")
    bound = getattr(res.problem, "lower_bound", None)
    bound = float(bound) if bound is not None and np.isfinite(float(bound)) else -float("inf")
    if status == "optimal" and not np.isfinite(bound):
        bound = objective
    return SolveResult(
        status, x, objective, bound, relative_gap(objective, bound), solve_s, handoff, solver
    )
