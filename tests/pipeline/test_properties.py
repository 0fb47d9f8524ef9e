"""Property-based tests: railways of shapes nobody designed, plans checked by the validator.

`make test` runs a few dozen examples per property (the `default` profile in
conftest.py); `make fuzz` runs the `fuzz` profile for many more. A failing
example hypothesis finds becomes an ordinary regression test in tests/data/.
"""

from __future__ import annotations

import json

import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mineplan_core.model.scenario import ScenarioError, parse_scenario
from mineplan_core.model.timespace import ModelTooLarge
from mineplan_core.online import OnlineSettings
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario
from tests.helpers import replay_clean
from tests.shapes import disturbances, railways

SLOW = settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@SLOW
@given(railways())
def test_solved_plans_validate_on_any_railway(data):
    """Solving any generated railway gives a plan the validator accepts (which includes
    no reversal inside a leg and statuses that match the rows)."""
    result = plan_scenario(parse_scenario(data), time_limit_s=3)
    assert result.validation.ok, result.validation.summary()
    assert result.summary["rejected_plan"] is None  # the strategy's own answer was valid


@SLOW
@given(railways())
def test_heuristic_plans_validate_on_any_railway(data):
    """Prioritised planning alone gives a plan the validator accepts."""
    result = plan_scenario(parse_scenario(data), method="heuristic")
    assert result.validation.ok, result.validation.summary()
    assert result.summary["rejected_plan"] is None


def _rows_of_a_train(schedule: pd.DataFrame, draw, at_least: int) -> list | None:
    """The row labels of a drawn train with at least `at_least` rows (None: no such train)."""
    counts = schedule["train"].value_counts()
    many = counts[counts >= at_least].index.tolist()
    if not many:
        return None
    train = draw(st.sampled_from(sorted(many)))
    return list(schedule.index[schedule["train"] == train])


def _shift_row(schedule: pd.DataFrame, draw) -> pd.DataFrame | None:
    """One row of a train with several rows, moved later: a gap opens before it."""
    idx = _rows_of_a_train(schedule, draw, 2)
    if idx is None:
        return None
    i = draw(st.sampled_from(idx[1:]))
    out = schedule.copy()
    out.loc[i, ["start_min", "end_min"]] += draw(st.sampled_from([1.0, 2.5, 7.0]))
    return out


def _drop_row(schedule: pd.DataFrame, draw) -> pd.DataFrame | None:
    """A middle row of a train dropped: the rows around it no longer meet."""
    idx = _rows_of_a_train(schedule, draw, 3)
    if idx is None:
        return None
    return schedule.drop(index=draw(st.sampled_from(idx[1:-1])))


def _swap_direction(schedule: pd.DataFrame, draw) -> pd.DataFrame | None:
    """A run row driven the other way: it no longer continues where the train stands."""
    runs = schedule.index[(schedule["activity"] == "run") & (schedule["to_node"].fillna("") != "")]
    if len(runs) == 0:
        return None
    i = draw(st.sampled_from(list(runs)))
    out = schedule.copy()
    out.loc[i, ["from_node", "to_node"]] = [schedule.at[i, "to_node"], schedule.at[i, "from_node"]]
    return out


def _overlap(schedule: pd.DataFrame, draw, scenario) -> pd.DataFrame | None:
    """Train B moved in time so it is on a single-track link with train A, head-on or on a
    capacity-1 link, at the same time."""
    cap = {link.id: link.capacity for link in scenario.links}
    runs = schedule[(schedule["activity"] == "run") & (schedule["to_node"].fillna("") != "")]
    pairs = []
    for (i, a), (j, b) in ((x, y) for x in runs.iterrows() for y in runs.iterrows()):
        if a["train"] < b["train"] and a["resource"] == b["resource"]:
            opposite = a["from_node"] != b["from_node"]
            if opposite or cap[a["resource"]] == 1:
                pairs.append((i, j))
    if not pairs:
        return None
    i, j = draw(st.sampled_from(pairs))
    delta = schedule.at[i, "start_min"] - schedule.at[j, "start_min"]
    if delta == 0:
        return schedule  # already overlapping? then the plan was invalid: caught below
    out = schedule.copy()
    mine = out["train"] == schedule.at[j, "train"]
    out.loc[mine, ["start_min", "end_min"]] += delta
    return out


@SLOW
@given(railways(), st.data())
def test_the_validator_rejects_a_corrupted_plan(data, draw):
    """Shift a row, drop a row, swap a run's direction or overlap two trains in a valid
    plan: the validator rejects the result."""
    scenario = parse_scenario(data)
    result = plan_scenario(scenario, method="heuristic")
    assert result.validation.ok
    how = draw.draw(st.sampled_from(["shift", "drop", "swap", "overlap"]))
    schedule = result.schedule.reset_index(drop=True)
    if how == "overlap":
        corrupted = _overlap(schedule, draw.draw, scenario)
    else:
        corrupted = {"shift": _shift_row, "drop": _drop_row, "swap": _swap_direction}[how](
            schedule, draw.draw
        )
    assume(corrupted is not None)
    assert not validate(scenario, corrupted, result.trains).ok, how


_MUTATIONS = ("wrong_type", "negative", "missing_key", "unknown_reference", "huge", "empty_id")


def _mutate(data: dict, how: str, draw) -> dict:
    """A copy of a valid scenario dict with one mistake a person could make."""
    d = json.loads(json.dumps(data))
    section = draw(st.sampled_from(["nodes", "links", "trains"]))
    item = draw(st.sampled_from(d[section]))
    keys = sorted(item)
    key = draw(st.sampled_from(keys))
    if how == "wrong_type":
        item[key] = draw(st.sampled_from(["abc", [], {}, None, True]))
    elif how == "negative":
        numeric = [k for k in keys if isinstance(item[k], int | float) and not isinstance(
            item[k], bool)]  # fmt: skip
        if numeric:
            item[draw(st.sampled_from(numeric))] = -draw(st.integers(1, 100))
    elif how == "missing_key":
        del item[key]
    elif how == "unknown_reference":
        for ref in ("from", "to", "depart_node"):
            if ref in item:
                item[ref] = "NOWHERE"
    elif how == "huge":
        d[draw(st.sampled_from(["horizon_min", "time_step_min"]))] = draw(
            st.sampled_from([1e300, 1e-9, 10**12]))  # fmt: skip
    else:
        item["id"] = draw(st.sampled_from(["", " ", "A\n"]))
    return d


@SLOW
@given(railways(max_trains=3), st.sampled_from(_MUTATIONS), st.data())
def test_a_mutated_scenario_plans_or_names_its_field(data, how, draw):
    """One mistake in a valid file gives a valid plan or a field-named error, never a
    traceback: every problem reads `field: problem`."""
    mutated = _mutate(data, how, draw.draw)
    try:
        scenario = parse_scenario(mutated)
    except ScenarioError as err:
        assert err.problems
        for problem in err.problems:
            field, _, what = problem.partition(": ")
            assert field and what, problem
            assert field.split("[")[0].split(".")[0] in {
                "file", "name", "time_step_min", "horizon_min", "nodes", "links", "trains",
                "possessions", "weights", "solver"}, problem  # fmt: skip
        return
    try:
        result = plan_scenario(scenario, method="heuristic")
    except ModelTooLarge as err:
        assert "model:" in str(err)
        return
    assert result.validation.ok, result.validation.summary()


# a replay is many solves: a third of the profile's examples, half a second per cycle
REPLAY = settings(SLOW, max_examples=max(4, settings.default.max_examples // 3))


@REPLAY
@given(st.data())
def test_replay_with_random_disturbances_executes_a_clean_shift(draw):
    """Any generated railway replayed with random disturbances and random cycle settings:
    every published plan and the executed shift validate clean, outputs never crash."""
    data = draw.draw(railways())
    events = draw.draw(disturbances(data))
    step = data["time_step_min"]
    online = OnlineSettings(
        cycle_min=step * draw.draw(st.integers(1, 4)),
        lookahead_min=float(draw.draw(st.sampled_from([10, 30, 60]))),
        freeze_min=draw.draw(st.sampled_from([None, 0.0, 2 * step])),
        budget_s=0.5,
    )
    session = replay_clean(parse_scenario(data), events, draw.draw(st.integers(0, 9)), online)
    assert session.done  # validated cycle by cycle (replay_clean) to the shift's end


@pytest.mark.parametrize("name", ["siding_beside_main", "siding_capacity2_opposing"])
def test_regressions_found_by_search_stay_fixed(name):
    """Railways found to break the first round (tests/data) plan validly by every method."""
    from tests.helpers import tiny

    for method in ("heuristic", "mip", "auto"):
        assert plan_scenario(tiny(name), method=method, time_limit_s=5).validation.ok
