"""A valid plan, published whole and executed by the shift simulator with no disturbance,
is executed exactly: the executed rows are the plan's rows, on any railway.

Solve (prioritised planning: quick and valid) -> execute without re-planning
(`online/simulate/execute.py`) -> the same rows as sets of (train, resource, from,
to, start, end, activity), the same statuses, nothing held back. Railways: the property
shapes of tests/shapes.py (also with train classes, priorities and holds at stops),
generated shifts (model/generate.py) in which some trains start at a load-out, the two
hand-made lines of issue 18 and the benchmark's congested shift. `make fuzz` runs the
properties with many more examples.
"""

from __future__ import annotations

import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.scenario import Scenario, ScenarioError, parse_scenario
from mineplan_core.online.simulate.execute import execute_plan
from mineplan_core.solve import plan_scenario
from tests.helpers import tiny
from tests.shapes import railways

SLOW = settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _node(value) -> str | None:
    return None if value is None or value == "" or pd.isna(value) else str(value)


def _rows(schedule: pd.DataFrame) -> set[tuple]:
    """A schedule as a set of (train, resource, from, to, start, end, activity)."""
    return {
        (r.train, r.resource, _node(r.from_node), _node(r.to_node), round(float(r.start_min), 6),
         round(float(r.end_min), 6), r.activity)
        for r in schedule.itertuples(index=False)
    }  # fmt: skip


def _solve_and_execute(scenario: Scenario, **solve) -> None:
    plan = plan_scenario(scenario, **solve)
    assert plan.validation.ok, plan.validation.summary()
    cancelled = plan.trains.loc[plan.trains["status"] == "cancelled", "train"]
    run = execute_plan(scenario, plan.schedule, cancelled=cancelled)
    assert run.validation.ok, run.validation.summary()
    assert _rows(run.executed) == _rows(plan.schedule), (
        sorted(_rows(plan.schedule) - _rows(run.executed)),
        sorted(_rows(run.executed) - _rows(plan.schedule)),
    )
    # a plan calls a train it has not moved by its end en route; executed, it is a
    # train that never got the authority to leave
    moved = set(plan.schedule["train"])
    planned = zip(plan.trains["train"], plan.trains["status"], strict=True)
    statuses = {t: "not_departed" if st == "en_route" and t not in moved else st
                for t, st in planned}  # fmt: skip
    assert dict(zip(run.trains["train"], run.trains["status"], strict=True)) == statuses
    assert run.held_back.empty, run.held_back.to_dict("records")


@SLOW
@given(railways())
def test_a_valid_plan_is_executed_exactly_on_any_railway(data):
    """Any railway of the property shapes: solved, executed undisturbed, the same rows."""
    _solve_and_execute(parse_scenario(data), method="heuristic")


@SLOW
@given(railways(classes=True))
def test_a_valid_plan_with_classes_and_holds_is_executed_exactly(data):
    """Trains of their own classes (faster or slower runs and loadings, a link of their
    own), priorities and holds (`tests.shapes.railways(classes=True)`): the simulator
    executes the plan in each train's times and releases it at its holds exactly as
    planned."""
    _solve_and_execute(parse_scenario(data), method="heuristic")


@st.composite
def shifts(draw) -> Scenario:
    """A generated shift (depot -> load-out -> depot cycles, congested or not, 1-, 2- or
    5-min steps) in which some trains start at a load-out and run from there to a depot."""
    gen = dict(
        trains=draw(st.integers(2, 8)),
        hours=draw(st.sampled_from([1.0, 1.5, 2.0])),
        step_min=draw(st.sampled_from([1, 2, 5])),
        loops=draw(st.integers(0, 4)),
        loadouts=draw(st.integers(1, 2)),
        seed=draw(st.integers(0, 10**6)),
        cycles=draw(st.integers(1, 2)),
        congestion=draw(st.sampled_from([None, 1.0, 2.0])),
    )
    try:
        scenario = generate_scenario(**gen)
    except ScenarioError:  # congested, departures can run past a short horizon
        assume(False)
    trains = list(scenario.trains)
    for i in draw(st.sets(st.integers(0, len(trains) - 1), max_size=len(trains) // 2)):
        t = trains[i]  # loaded at its load-out when the shift starts
        trains[i] = t.model_copy(update={"depart_node": t.stops[0], "stops": t.stops[1:]})
    return scenario.model_copy(update={"trains": trains})


@SLOW
@given(shifts())
def test_a_valid_plan_is_executed_exactly_on_generated_shifts(scenario):
    """Generated shifts, trains from both depots and from the load-outs: the same rows."""
    _solve_and_execute(scenario, method="heuristic")


@pytest.mark.parametrize("name", ["line_4_loops_loadout_starts", "line_6_loops_2_loadouts"])
def test_issue_lines_are_executed_exactly(name):
    """Issue 18's two hand-made lines (trains D -> G1 -> D every 13 min from the depot,
    others starting at a load-out and running to D; default weights): the offline plan
    executed undisturbed is the plan (4 of 10 trains used to never leave)."""
    _solve_and_execute(tiny(name), time_limit_s=5)


def test_a_one_step_siding_run_is_executed_in_its_one_step():
    """A siding run in one step (the model's direct one-step arc) executed undisturbed
    takes that one step, not the two the simulator once gave every siding (found by the
    property above once the direct arc was added: S0-J1-loop 0-1 planned, 0-2 run)."""
    _solve_and_execute(tiny("one_step_siding_execution"))


def test_the_congested_benchmark_shift_is_executed_exactly():
    """bench/replay.py --congested (30 trains, 12 h, 8 loops, departures twice as fast as
    the line clears): its plan executed undisturbed is the plan (hops into a load-out
    loop another train is booked to reach later, and chains of such, used to be held)."""
    scenario = generate_scenario(
        trains=30, hours=12, step_min=1, loops=8, loadouts=2, seed=3, congestion=2.0
    )
    _solve_and_execute(scenario, method="heuristic")
