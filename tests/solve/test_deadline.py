"""The deadline holds (issue 19): no stage begins work it cannot finish in time, and the
second core is told to stop and is not waited for past the deadline.

The decisions are tested on a clock of the test's own (each fake move advances it by
a known amount), so nothing here depends on how fast or loaded the machine is; the real
overrun is measured by `bench/deadline.py`.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from mineplan_core.model.expansion import expand
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.routes import plan_cost
from mineplan_core.solve import plan_scenario, stages
from mineplan_core.solve.elsewhere import Elsewhere, routes_json
from mineplan_core.solve.incumbent import Incumbent
from mineplan_core.solve.lns import Local
from mineplan_core.solve.pace import Pace
from mineplan_core.solve.params import BoundKind, SolveParams
from mineplan_core.solve.prioritised import prioritised_plan


class FakeClock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture(scope="module")
def congested():
    return generate_scenario(trains=16, hours=8, step_min=1, loops=6, loadouts=2, seed=3,
                             congestion=2.0)  # fmt: skip


def _search(scenario, clock: FakeClock, **params):
    exp = expand(scenario)
    p = SolveParams.from_scenario(scenario, time_limit_s=60).replace(parallel=False, **params)
    ctx = stages.Context(exp, p, lambda *_a: None, clock(), clock=clock)
    inc = Incumbent(exp, lambda *_a: None, clock())
    inc.validation.clock = clock
    assert inc.offer(prioritised_plan(exp), "first plan")
    return ctx, inc


def _replan(clock: FakeClock, per_train_s: float, placed: list[float]):
    """`Local.replan` as it behaves in time: a train takes `per_train_s`, and no train is
    begun once `deadline` has passed (the move is then given up)."""

    def replan(self, chosen, order, accept, deadline=None):
        for _ in order:
            if deadline is not None and clock.now >= deadline:
                return False  # given up: the old routes stay
            clock.now += per_train_s
            placed.append(clock.now)
        return False

    return replan


def test_pace_expects_the_slowest_recent_unit_and_refuses_what_would_end_late():
    clock = FakeClock()
    pace = Pace("move", first_s=0.5, clock=clock)
    assert pace.estimate_s == 0.5  # nothing timed yet
    pace.record(3.0, units=3)  # 1 s a unit
    pace.record(0.2)
    assert pace.estimate_s == 1.0
    deadline = clock.now + 2.5
    assert pace.fits(deadline, units=2) and not pace.fits(deadline, units=3)
    assert pace.refused == 1
    with pace.timed(units=2):
        clock.now += 5.0
    assert pace.estimate_s == 2.5


def test_the_search_begins_no_train_it_cannot_place_by_the_deadline(congested, monkeypatch):
    """Every train re-planned takes 0.3 s on the test's clock: the search stops short of
    the deadline (a move's trains are placed only while one more still fits), where
    checking only "is the deadline past?" ends up to one train's time after it."""
    clock = FakeClock()
    ctx, inc = _search(congested, clock, lns_mip_rate=0.0)
    placed: list[float] = []
    monkeypatch.setattr(Local, "replan", _replan(clock, 0.3, placed))
    ctx.pace("train").record(0.3)  # as the first plan would have timed it
    deadline = clock.now + 2.0
    stages.neighbourhoods(ctx, inc, deadline)
    assert placed, "the search did some work"
    assert clock.now <= deadline
    assert max(placed) <= deadline


def test_a_neighbourhood_mip_is_not_begun_without_the_time_the_last_one_took(
    congested, monkeypatch
):
    """A neighbourhood MIP takes 0.7 s on the test's clock: once one was timed, none is
    begun with less than 0.7 s left, and the search ends by its deadline."""
    clock = FakeClock()
    ctx, inc = _search(congested, clock, lns_mip_rate=1.0)
    began: list[float] = []

    def mip(local, chosen, delta, params, time_s):
        began.append(clock.now)
        clock.now += 0.7
        return False

    monkeypatch.setattr(stages, "neighbourhood_mip", mip)
    monkeypatch.setattr(Local, "replan", _replan(clock, 0.01, []))
    deadline = clock.now + 3.0
    stages.neighbourhoods(ctx, inc, deadline)
    assert len(began) >= 2
    assert clock.now <= deadline
    assert all(t + 0.7 <= deadline for t in began)


def test_a_better_plan_is_not_validated_past_the_deadline(congested, monkeypatch):
    """The search found a better plan, but validating one took 1 s and 0.5 s are left:
    the search ends with the plan validated before (never one unvalidated)."""
    clock = FakeClock()
    ctx, inc = _search(congested, clock, lns_mip_rate=0.0)
    before = inc.objective
    inc.validation.samples.clear()
    inc.validation.record(1.0)

    def replan(self, chosen, order, accept, deadline=None):
        self.cost -= 1.0  # "better": nothing is re-planned, so the plan itself is valid
        clock.now += 0.01
        return True

    monkeypatch.setattr(Local, "replan", replan)
    stages.neighbourhoods(ctx, inc, clock.now + 0.5)
    assert inc.objective == before and inc.validation.refused == 1


def test_the_uncoupled_bound_is_left_out_when_its_trains_do_not_fit(congested):
    """Each train alone is timed like the first plan's trains: with time for none, no
    bound is claimed (a partial sum is no bound), and the plan stands."""
    clock = FakeClock()
    ctx, inc = _search(congested, clock)
    ctx.pace("train").record(10.0)  # each train takes 10 s on the test's clock
    stages._uncoupled(ctx, inc, clock.now + 5.0, stages.trains_of(ctx.exp))
    assert not np.isfinite(inc.bound) and not ctx.alone.any()
    stages._uncoupled(ctx, inc, clock.now + 1e6, stages.trains_of(ctx.exp))
    assert np.isfinite(inc.bound) and inc.bound_kind == BoundKind.UNCOUPLED


def _child(script: str, out: Path) -> Elsewhere:
    """An `Elsewhere` around a stand-in child process (what a real one does on SIGTERM
    is tested below)."""
    child = object.__new__(Elsewhere)
    child.dir = tempfile.TemporaryDirectory(prefix="mineplan-test-child-")
    child.out = out
    child.proc = subprocess.Popen([sys.executable, "-c", script])
    child.cancel = contextlib.ExitStack()
    return child


def test_a_child_told_to_stop_hands_back_what_it_has(tmp_path):
    out = tmp_path / "routes.json"
    script = (
        "import json, signal, sys, time\n"
        "def stop(*_):\n"
        f"    open({str(out)!r}, 'w').write(json.dumps({{'routes': []}}))\n"
        "    sys.exit(0)\n"
        "signal.signal(signal.SIGTERM, stop)\n"
        f"open({str(tmp_path / 'ready')!r}, 'w').close()\n"
        "time.sleep(600)\n"
    )
    child = _child(script, out)
    for _ in range(600):  # until its handler is in place (the interpreter started)
        if (tmp_path / "ready").exists():
            break
        time.sleep(0.1)
    assert child.result(timeout=0.0, grace=60.0) == []
    assert child.proc.returncode == 0


def test_a_child_that_does_not_stop_is_ended_and_its_plan_dropped(tmp_path):
    script = "import signal, time\nsignal.signal(signal.SIGTERM, signal.SIG_IGN)\ntime.sleep(600)\n"
    child = _child(script, tmp_path / "routes.json")
    assert child.result(timeout=0.0, grace=0.0) is None
    assert child.proc.returncode is not None  # ended, not left running


def test_the_second_search_writes_its_best_plan_when_told_to_stop(congested):
    """The real child: asked for a 10-minute search, told to stop (SIGTERM), it ends
    its search at the next check and writes its best plan, which validates."""
    p = SolveParams.from_scenario(congested, time_limit_s=600).replace(parallel=False)
    child = Elsewhere(congested.to_json(), p, time.time() + 600)
    # time to start (imports) and make a first plan; still far from its own deadline
    routes = child.result(timeout=20.0, grace=60.0)
    assert routes is not None and child.proc.returncode == 0
    exp = expand(congested)
    inc = Incumbent(exp, lambda *_a: None, time.perf_counter())
    assert inc.offer(routes, "second core") and inc.report.ok
    assert routes_json(routes)  # a whole plan: every leg has a route


#: the product's promise (README): output within the limit plus this
PROMISE_S = 0.5
#: on top, for a machine shared with other jobs (the test must not fail on wall time)
MARGIN_S = 1.5


def test_a_day_too_big_for_its_limit_returns_the_plan_it_has_on_time():
    """100 trains over 24 h in half a second: not even the first plan can be finished.
    The solve returns what it has (the trains placed so far, the rest not run), valid,
    and reports a runtime within the promise (with a margin for a loaded machine)."""
    s = generate_scenario(trains=100, hours=24, step_min=1, loops=12, loadouts=3, seed=5,
                          congestion=2.0)  # fmt: skip
    limit = 0.5
    r = plan_scenario(s, time_limit_s=limit)
    assert r.validation.ok
    assert r.summary["total_s"] <= limit + PROMISE_S + MARGIN_S
    assert len(r.trains) == 100
    last = r.summary["stages"][-1]["end_s"]
    assert last <= r.summary["total_s"]


def test_the_trust_region_child_hands_back_a_valid_plan_and_its_bound():
    """HiGHS on the trust region runs in a child process (it can be ended at the
    deadline): on an easy shift it hands back a plan no worse than the one it started
    from, valid, with the region's bound below it."""
    s = generate_scenario(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1,
                          interval_min=5)  # fmt: skip
    exp = expand(s)
    start = prioritised_plan(exp)
    p = SolveParams.from_scenario(s, time_limit_s=60).replace(parallel=False)
    child = Elsewhere(s.to_json(), p, time.time() + 120, region=start)
    routes = child.result(timeout=120.0, grace=10.0)
    assert routes is not None and child.proc.returncode == 0
    inc = Incumbent(exp, lambda *_a: None, time.perf_counter())
    assert inc.offer(routes, "trust region") and inc.report.ok
    assert inc.objective <= plan_cost(exp, start) + 1e-6
    assert child.answer["region_bound"] <= inc.objective + 1e-6
