"""Property tests of train classes, holds and priorities (issue 21) on railways nobody designed.

`tests/shapes.railways(classes=True)` draws one or two classes (faster or slower than
the links' own times, sometimes a link of their own, a loading factor, a delay
weight), a class and a priority per train, and holds (an earliest departure, a
dwell) at intermediate stops. Each property checks the plan twice: with the
validator, and with the few lines below that read the rows against the train's own
times, so neither can agree with the planner by sharing its mistake.
"""

from __future__ import annotations

import math

import pandas as pd
from hypothesis import HealthCheck, given, settings

from mineplan_core.model.scenario import Scenario, parse_scenario
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario
from tests.shapes import railways

SLOW = settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _whole_steps(minutes: float, step: float) -> float:
    """Minutes rounded up to whole steps, as every run and loading is planned."""
    return max(1, math.ceil(minutes / step - 1e-9)) * step


def _class_time_problems(s: Scenario, schedule: pd.DataFrame) -> list[str]:
    """Every run from one end of a link to the other shorter than the train's class
    time, every loading shorter than its class's loading time, every departure from a
    stop before its hold and every stay at a stop shorter than its dwell."""
    problems = []
    g, end = s.time_step_min, s.plan_end_min
    ends = {x.id: (x.from_, x.to) for x in s.links}
    for row in schedule.itertuples():
        took = row.end_min - row.start_min
        if row.activity == "run" and row.resource in ends and row.end_min < end:
            a, z = ends[row.resource]
            if {row.from_node, row.to_node} == {a, z}:
                need = _whole_steps(s.run_min(row.train, row.resource, row.from_node == a), g)
                if took < need - 1e-6:
                    problems.append(f"{row.train} ran {row.resource} in {took:g} < {need:g}")
        elif row.activity == "load" and row.end_min < end:
            need = _whole_steps(s.loading_min(row.train, row.from_node), g)
            if took < need - 1e-6:
                problems.append(f"{row.train} loaded at {row.from_node} in {took:g} < {need:g}")
    for t in s.trains:
        rows = schedule[schedule["train"] == t.id]
        for k, stop in enumerate(t.stop_rules[:-1]):
            arrived = rows[rows["leg"] == k + 1]
            leaving = rows[(rows["leg"] == k + 2) & (rows["activity"] == "run")]
            if arrived.empty or leaving.empty:
                continue
            left = float(leaving["start_min"].min())
            if stop.earliest_min is not None and left < stop.earliest_min - 1e-6:
                problems.append(f"{t.id} left {stop.node} at {left:g} < {stop.earliest_min:g}")
            stay = left - float(arrived["end_min"].max())
            if stay < stop.dwell_min - 1e-6:
                problems.append(f"{t.id} stood {stay:g} at {stop.node} < {stop.dwell_min:g}")
    return problems


@SLOW
@given(railways(classes=True))
def test_class_plans_validate_and_keep_each_trains_own_times(data):
    """A plan of a railway with classes and holds validates, and every run, loading,
    departure and stay in it keeps the train's own times."""
    s = parse_scenario(data)
    result = plan_scenario(s, time_limit_s=3)
    assert result.validation.ok, result.validation.summary()
    assert _class_time_problems(s, result.schedule) == []


@SLOW
@given(railways(classes=True))
def test_heuristic_class_plans_keep_each_trains_own_times(data):
    """Prioritised planning alone keeps every train's own times and holds."""
    s = parse_scenario(data)
    result = plan_scenario(s, method="heuristic")
    assert result.validation.ok, result.validation.summary()
    assert _class_time_problems(s, result.schedule) == []


@SLOW
@given(railways(max_trains=3))
def test_the_validator_holds_a_slow_class_to_its_own_times(data):
    """A plan made at the links' own times is rejected once its trains are made a class
    twice as slow, whenever one of them runs a whole link faster than that before the
    plan's end (the validator reads the train's class, not the planner's)."""
    plain = parse_scenario(data)
    result = plan_scenario(plain, method="heuristic")
    slow = parse_scenario(
        {
            **data,
            "train_classes": [{"id": "slow", "run_factor": 2.0}],
            "trains": [{**t, "class": "slow"} for t in data["trains"]],
        }
    )
    too_fast = _class_time_problems(slow, result.schedule)
    if too_fast:
        assert not validate(slow, result.schedule, result.trains).ok, too_fast
