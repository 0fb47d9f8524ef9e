"""A what-if experiment: every combination of the varied values, solved in parallel.

`run_sweep` builds the variants from a base scenario and its parameters, hands them
to an engine (local processes, or Dask when `MINEPLAN_DASK_SCHEDULER` is set) and
collects one outcome per variant. A variant that is invalid, fails, or overruns its
hard timeout is recorded with its reason and the sweep goes on. The sweep keeps at
most as many variants in flight as the engine has worker slots, so a variant's
timeout clock starts when it starts running, not while it waits in a queue.
"""

from __future__ import annotations

import copy
import itertools
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import pandas as pd

from .. import interrupt
from ..model.scenario import Scenario, ScenarioError, parse_scenario, save_scenario
from .engines import make_engine
from .params import Parameter, scenario_dict
from .runner import VariantOutcome, VariantTask, failed, run_variant

#: called after each variant: (outcome, variants done, variants in total)
OnResult = Callable[[VariantOutcome, int, int], None]


@dataclass
class SweepResult:
    """All outcomes of a sweep (by variant index) and how it ran."""

    base: Scenario
    params: list[Parameter]
    outcomes: list[VariantOutcome]
    engine: str
    wall_s: float
    settings: dict

    def table(self) -> pd.DataFrame:
        """One row per variant: varied values, status, reason, KPIs, solve time, worker."""
        return pd.DataFrame([o.row for o in self.outcomes])

    def outcome(self, index: int) -> VariantOutcome:
        return next(o for o in self.outcomes if o.index == index)


def build_tasks(
    base: Scenario, params: list[Parameter], time_limit_s=None, method=None, seeds=()
) -> tuple[list[VariantTask], list[VariantOutcome]]:
    """Every combination of values, numbered from 1, as tasks (or as failed outcomes);
    each task solved with the same `seeds` (empty: the base scenario's seed)."""
    data = scenario_dict(base)
    tasks, invalid = [], []
    combos = itertools.product(*(p.values for p in params))
    for index, combo in enumerate(combos, start=1):
        values = {p.label: v for p, v in zip(params, combo, strict=True)}
        variant = copy.deepcopy(data)
        try:
            for p, v in zip(params, combo, strict=True):
                p.apply(variant, v)
            scenario = parse_scenario(variant)
        except ScenarioError as exc:
            stub = VariantTask(index, values, base)
            outcome = failed(stub, "failed", f"invalid variant: {exc}")
            outcome.scenario = None
            invalid.append(outcome)
            continue
        tasks.append(VariantTask(index, values, scenario, time_limit_s, method, tuple(seeds)))
    return tasks, invalid


def run_sweep(
    base: Scenario,
    params: list[Parameter],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    time_limit_s: float | None = None,
    method: str | None = None,
    timeout_s: float | None = None,
    seeds: int = 1,
    on_result: OnResult | None = None,
    runner: Callable[[VariantTask], VariantOutcome] = run_variant,
) -> SweepResult:
    """Solve every variant; local processes (`workers`, default one per core) or Dask.

    Every variant gets the same effort: the same time limit (`time_limit_s`, default
    the base scenario's, also for a variant whose parameter is the time step) and the
    same solver seeds, the base scenario's seed and the `seeds - 1` after it; with
    several seeds, a variant's row says the spread of its KPIs over them
    (`runner.SPREAD`). `timeout_s` is a hard wall-clock limit per variant (default
    each seed's time limit twice, plus 30 s), after which the variant is recorded as
    "timeout" and its worker given up on.
    """
    if seeds < 1:
        raise ValueError(f"seeds: must be at least 1, not {seeds}")
    t0 = time.perf_counter()
    first = base.solver.seed
    seed_list = tuple(range(first, first + seeds))
    tasks, outcomes = build_tasks(base, params, time_limit_s, method, seed_list)
    total = len(tasks) + len(outcomes)
    limit = time_limit_s if time_limit_s is not None else base.solver.time_limit_s
    hard = timeout_s if timeout_s is not None else seeds * 2 * limit + 30
    settings = {
        "time_limit_s": limit,
        "timeout_s": hard,
        "method": method,
        "seeds": list(seed_list),
    }
    report = on_result or (lambda *_: None)
    for done, o in enumerate(outcomes, start=1):
        report(o, done, total)
    engine = make_engine(workers, scheduler, len(tasks))
    described = engine.describe()
    try:
        for o in _drive(engine, runner, tasks, hard):
            outcomes.append(o)
            report(o, len(outcomes), total)
    except BaseException:  # interrupted (or broken): no worker may outlive the sweep
        engine.kill()
        raise
    engine.close()
    outcomes.sort(key=lambda o: o.index)
    settings["engine"] = described
    return SweepResult(base, params, outcomes, described, time.perf_counter() - t0, settings)


def _drive(engine, runner, tasks: list[VariantTask], hard: float):
    """Yield outcomes as variants finish, keeping the engine's slots busy."""
    queue, running = deque(tasks), {}
    while queue or running:
        interrupt.check()  # Ctrl-C / SIGTERM: stop here (the caller kills the workers)
        while queue and len(running) < engine.slots():
            task = queue.popleft()
            running[engine.submit(runner, task)] = (task, time.monotonic())
        if not running:  # no free slot yet (cannot normally happen): look again soon
            time.sleep(0.1)
            continue
        oldest = min(started for _, started in running.values())
        wait = max(0.05, min(1.0, oldest + hard - time.monotonic()))
        for future in engine.wait(running, timeout=wait):
            task, _ = running.pop(future)
            try:
                yield future.result()
            except Exception as exc:  # worker died, result lost in transport, ...
                yield failed(task, "failed", f"worker error: {type(exc).__name__}: {exc}")
        now = time.monotonic()
        for future, (task, started) in list(running.items()):
            if now - started > hard:
                del running[future]
                engine.abandon(future)
                yield failed(task, "timeout", f"no result within the {hard:g} s timeout")


def write_sweep(result: SweepResult, out_dir: str | Path) -> Path:
    """DIR/results.csv (one row per variant) and DIR/variants/NNN/ with each plan.

    A variant folder holds scenario.json plus, when it was solved, the solve
    command's schedule.csv, trains.csv and summary.json.
    """
    from ..results.writers import atomic_folder, write_csv, write_plan_files

    with atomic_folder(out_dir, "sweep") as out:
        write_csv(result.table(), out / "results.csv")
        for o in result.outcomes:
            folder = out / "variants" / f"{o.index:03d}"
            folder.mkdir(parents=True, exist_ok=True)
            if o.scenario is not None:
                save_scenario(o.scenario, folder / "scenario.json")
            if o.ok:
                plan = SimpleNamespace(schedule=o.schedule, trains=o.trains, summary=o.summary)
                write_plan_files(plan, folder)
    return Path(out_dir)
