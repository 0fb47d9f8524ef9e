"""What runs in a worker: one variant solved, its KPIs as a results row.

`run_variant` is a plain module-level function of picklable arguments, so local worker
processes and Dask workers run it alike. It never raises: any error is the variant's
outcome (`status` "failed" with the reason), and the sweep goes on.
"""

from __future__ import annotations

import math
import os
import resource
import socket
import time
from dataclasses import dataclass, field

import pandas as pd

from ..model.scenario import Scenario


@dataclass
class VariantTask:
    """One variant to solve: its index, the varied values and the scenario."""

    index: int
    values: dict[str, float | int]
    scenario: Scenario
    time_limit_s: float | None = None
    method: str | None = None
    #: the solver seeds to solve with, one after the other in this worker (empty: the
    #: scenario's own); a sweep gives every variant the same ones, so that each is
    #: solved with the same effort and differences are not down to the seed
    seeds: tuple[int, ...] = ()


@dataclass
class VariantOutcome:
    """A variant's result: status, reason, results row, and the plan if one was made."""

    index: int
    values: dict[str, float | int]
    status: str  # solver status (optimal | time_limit | feasible | infeasible | error),
    # or failed / timeout when there is no plan
    reason: str = ""
    row: dict = field(default_factory=dict)
    scenario: Scenario | None = None
    schedule: pd.DataFrame | None = None
    trains: pd.DataFrame | None = None
    summary: dict | None = None

    @property
    def ok(self) -> bool:
        return self.schedule is not None


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, in MB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def failed(task: VariantTask, status: str, reason: str, **extra) -> VariantOutcome:
    """An outcome without a plan (invalid variant, error, worker lost, timeout)."""
    row = {"variant": task.index, **task.values, "status": status, "reason": reason, **extra}
    return VariantOutcome(task.index, task.values, status, reason, row, task.scenario)


#: the KPI columns whose spread over several seeds a row reports (`*_lo`, `*_hi`)
SPREAD = (
    "objective", "loads_total", "trains_completed", "trains_cancelled", "total_wait_min",
    "departure_delay_min", "trains_departed_late", "mean_cycle_min",
)  # fmt: skip


def run_variant(task: VariantTask) -> VariantOutcome:
    """Solve one variant (with each of its seeds) and return its outcome (never raises).

    With several seeds the outcome is the seed whose plan costs least (lowest
    objective), its row adding the lowest and highest value over the seeds of the
    `SPREAD` columns (`objective_lo`, `objective_hi`, ...)."""
    seeds = task.seeds or (task.scenario.solver.seed,)
    outcomes = [_run_seed(task, seed) for seed in seeds]
    solved = [o for o in outcomes if o.ok]
    if not solved:
        return outcomes[0]
    best = min(solved, key=lambda o: _cost(o.row.get("objective")))
    if len(seeds) > 1:
        best.row["seeds"] = len(seeds)
        for column in SPREAD:
            values = [o.row[column] for o in solved if _finite(o.row.get(column))]
            best.row[f"{column}_lo"] = min(values) if values else None
            best.row[f"{column}_hi"] = max(values) if values else None
        if len(solved) < len(outcomes):
            best.row["reason"] = "; ".join(
                x for x in (best.row["reason"], f"{len(outcomes) - len(solved)} seed(s) failed")
                if x
            )  # fmt: skip
            best.reason = best.row["reason"]
    return best


def _finite(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _cost(objective) -> float:
    return objective if _finite(objective) else math.inf


def _run_seed(task: VariantTask, seed: int) -> VariantOutcome:
    """One solve of the variant with solver seed `seed`."""
    from ..results.kpis import plan_kpis
    from ..solve import plan_scenario

    t0, cpu0 = time.perf_counter(), time.process_time()
    scenario = task.scenario
    if seed != scenario.solver.seed:
        solver = scenario.solver.model_copy(update={"seed": seed})
        scenario = scenario.model_copy(update={"solver": solver})
    try:
        result = plan_scenario(scenario, time_limit_s=task.time_limit_s, method=task.method)
        kpis = plan_kpis(scenario, result.schedule, result.trains)
    except Exception as exc:  # the variant's outcome, not the sweep's
        wall = time.perf_counter() - t0
        return failed(
            task, "failed", f"{type(exc).__name__}: {exc}", worker=worker_name(), wall_s=wall
        )
    s = result.summary
    row = {
        "variant": task.index,
        **task.values,
        "status": s["status"],
        "reason": _reason(s, task),
        "loads_total": kpis["loads_total"],
        **{f"loads_{k}": v for k, v in kpis["loads_by_loadout"].items()},
        "trains_completed": kpis["trains_completed"],
        "trains_cancelled": kpis["trains_cancelled"],
        "trains_en_route": kpis["trains_en_route"],
        "mean_cycle_min": kpis["mean_cycle_min"],
        "total_wait_min": kpis["total_wait_min"],
        "objective": s["objective"],
        "gap": s["gap"],
        "solve_s": s["total_s"],
        "method": s["method"],
        "valid": bool(s["validation"]["ok"]),
        "worker": worker_name(),
        "peak_rss_mb": peak_rss_mb(),
        "wall_s": time.perf_counter() - t0,
        "cpu_s": time.process_time() - cpu0,  # all threads of the solve (LP, seed race)
        # added later: appended, so the earlier columns keep their places
        "departure_delay_min": kpis["total_departure_delay_min"],
        "trains_departed_late": kpis["trains_departed_late"],
        "bound": s.get("bound"),
        "seed": seed,
    }
    return VariantOutcome(
        task.index,
        task.values,
        s["status"],
        row["reason"],
        row,
        scenario,
        result.schedule,
        result.trains,
        s,
    )


def _reason(summary: dict, task: VariantTask) -> str:
    """Why a plan is less than proven optimal (empty when it is)."""
    status = summary["status"]
    if status == "optimal":
        reason = ""
    elif status == "time_limit":
        limit = task.time_limit_s or task.scenario.solver.time_limit_s
        gap = summary["gap"]
        shown = f"gap {100 * gap:.1f} %" if math.isfinite(gap) else "no bound"
        reason = f"time limit {limit:g} s reached; best plan kept ({shown})"
    elif status == "feasible":
        reason = f"feasible plan, not proven optimal (gap {100 * summary['gap']:.1f} %)"
    elif status == "infeasible":
        reason = "no feasible plan: every train cancelled"
    else:
        reason = f"solver ended with status {status}"
    if not summary["validation"]["ok"]:
        n = len(summary["validation"].get("violations", []))
        reason = "; ".join(x for x in (reason, f"{n} validation violation(s)") if x)
    return reason
