"""A whole day of a big mine (issue 19): on time, whatever the size, and no work wasted."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd

import mineplan_core.solve.prioritised as prioritised
from mineplan_core.model.expansion import expand
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.routes import Route, plan_cost
from mineplan_core.results.plan import plan_tables
from mineplan_core.results.validate import validate
from mineplan_core.solve.lns import DESTROY, Local, neighbourhood
from mineplan_core.solve.occupancy import Occupancy
from mineplan_core.solve.prioritised import plan_train, prioritised_plan, trains_of

#: the product's promise: the solve, output written, ends within the limit plus this
PROMISE_S = 0.5
#: what the test allows on top: a machine shared by many jobs stretches the little
#: work left after the deadline several times over; the code before this fix did about
#: 5 s of work past a 1-s limit here
MARGIN_S = 1.5


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mineplan_core", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def test_a_day_too_big_for_its_limit_is_answered_on_time(tmp_path):
    """100 trains over 24 h with one second: too little to finish even the first plan
    on a loaded machine. `solve` still answers on time, from its first progress line
    (the scenario is read, the solve begins) to its "wrote" line (the files are
    written), with a valid plan of what it had."""
    gen = _cli("generate", "--trains", "100", "--hours", "24", "--loops", "12", "--loadouts",
               "3", "--congestion", "2", "--seed", "5", cwd=tmp_path)  # fmt: skip
    assert gen.returncode == 0, gen.stderr
    (tmp_path / "day.json").write_text(gen.stdout)
    limit = 1.0
    proc = subprocess.Popen(
        [sys.executable, "-m", "mineplan_core", "solve", "day.json", "--out", "out",
         "--time-limit", str(limit)],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},  # each line as it is printed
    )  # fmt: skip
    began: list[float] = []
    errors: list[str] = []

    def read_progress() -> None:
        for line in proc.stderr:
            began.append(time.monotonic())
            errors.append(line)

    reader = threading.Thread(target=read_progress, daemon=True)
    reader.start()
    wrote = None
    for line in proc.stdout:
        if line.startswith("wrote "):
            wrote = time.monotonic()
    proc.wait(timeout=300)
    reader.join(timeout=60)
    assert proc.returncode == 0, "".join(errors)
    assert "build" in errors[0] and wrote is not None
    took = wrote - began[0]
    assert took <= limit + PROMISE_S + MARGIN_S, took
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["validation"]["ok"]
    assert summary["total_s"] <= limit + PROMISE_S + MARGIN_S
    trains = pd.read_csv(tmp_path / "out" / "trains.csv")
    assert len(trains) == 100
    check = _cli("validate", "day.json", "out/schedule.csv", cwd=tmp_path)
    assert check.returncode == 0, check.stdout + check.stderr


def test_prioritised_planning_stops_at_its_deadline_with_a_valid_plan():
    """Past the deadline no further train is placed: the plan holds the trains placed
    so far, the rest stay off it, and it validates."""
    s = generate_scenario(trains=30, hours=24, step_min=1, loops=12, loadouts=3, seed=5,
                          congestion=2.0)  # fmt: skip
    exp = expand(s)
    whole = prioritised_plan(exp)
    none = prioritised_plan(exp, deadline=time.perf_counter())
    assert all(r.start is None for r in none)
    assert sum(r.start is not None for r in whole) == len(exp.legs)
    tables = plan_tables(exp, none)
    assert validate(s, tables.schedule, tables.trains).ok


def test_a_late_train_plans_as_fast_as_an_early_one(monkeypatch):
    """A train's search spans its own look-out, not the day before it: the same train
    requested 10 hours later searches a graph of the same size and gets the same route,
    10 hours later, at the same cost (from step 0 the graph grew with the departure)."""
    s = generate_scenario(trains=2, hours=24, step_min=1, loops=12, loadouts=3, seed=5)
    first = s.trains[0]
    shift = 600 - int(first.depart_min)
    sizes: list[int] = []
    real = prioritised._shortest_routes

    def counted(exp, legs, edges, source, sink, n_nodes):
        sizes.append(n_nodes)
        return real(exp, legs, edges, source, sink, n_nodes)

    monkeypatch.setattr(prioritised, "_shortest_routes", counted)
    planned = []
    for depart in (first.depart_min, first.depart_min + shift):
        sc = s.model_copy(update={"trains": [first.model_copy(update={"depart_min": depart})]})
        exp = expand(sc)
        legs = list(range(len(exp.legs)))
        planned.append((exp, plan_train(exp, legs, Occupancy(exp))))
    (e1, r1), (e2, r2) = planned
    assert sizes[0] == sizes[-1] and len(sizes) == 2
    assert plan_cost(e1, r1) == plan_cost(e2, r2)
    for a, b in zip(r1, r2, strict=True):
        assert b.start == a.start + shift
        assert np.array_equal(b.t0, a.t0 + shift) and np.array_equal(b.arcs, a.arcs)


def _with_one_cancelled(s, k: int):
    exp = expand(s)
    plan = prioritised_plan(exp)
    legs = trains_of(exp)[k]
    for li in legs:
        plan[li] = Route.skipped(li)
    return exp, plan, legs


def test_every_neighbourhood_starts_from_a_cancelled_train():
    """While the plan cancels a train, each destroy operator's neighbourhood is built
    around it (a cancellation is the costliest term: it comes off first)."""
    s = generate_scenario(trains=16, hours=8, step_min=1, loops=6, loadouts=2, seed=3,
                          congestion=2.0)  # fmt: skip
    exp, plan, _ = _with_one_cancelled(s, 9)
    local = Local(exp, plan)
    rng = np.random.default_rng(0)
    alone = np.zeros(len(local.trains))
    for kind in DESTROY:
        chosen = neighbourhood(local, rng, 3, alone, kind)
        assert chosen[0] == 9 and len(chosen) == 3, (kind, chosen)


def test_a_move_past_the_deadline_is_given_up_and_the_plan_kept():
    """A ruin-and-recreate move freeing every train is a whole prioritised pass: past
    the deadline it stops, puts the old routes back and keeps nothing."""
    s = generate_scenario(trains=16, hours=8, step_min=1, loops=6, loadouts=2, seed=3,
                          congestion=2.0)  # fmt: skip
    exp = expand(s)
    local = Local(exp, prioritised_plan(exp))
    before, counts = list(local.plan), local.occ.res.copy()
    everybody = list(range(len(local.trains)))
    kept = local.replan(everybody, everybody[::-1], lambda _total: True, time.perf_counter())
    assert not kept
    assert local.plan == before and np.array_equal(local.occ.res, counts)
    assert local.replan(everybody, everybody, lambda _total: True)  # no deadline: it runs
