"""Never publish a wrong plan: the shapes and settings that broke the first round.

Each test builds the railway or the corrupted schedule the issue describes and
checks the planner's answer with the validator (and the validator's verdict on
corrupted plans), not just that something came back.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from mineplan_core.model.network import RUN
from mineplan_core.model.scenario import parse_scenario
from mineplan_core.model.timespace import MOVE, build_timespace
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario
from tests.helpers import DATA, paper_case, tiny


def _line(step: float, horizon: float, trains: list[dict], **link) -> dict:
    return {
        "time_step_min": step,
        "horizon_min": horizon,
        "nodes": [
            {"id": "A", "kind": "station", "tracks": 6},
            {"id": "B", "kind": "station", "tracks": 6},
        ],  # fmt: skip
        "links": [{"id": "A-B", "from": "A", "to": "B", "run_min": 10, **link}],
        "trains": trains,
    }


def _most_on(schedule: pd.DataFrame, link: str) -> int:
    """The most trains on `link` at once (half-open run intervals)."""
    runs = schedule[schedule["resource"] == link]
    times = sorted(set(runs["start_min"]))
    return max(((runs["start_min"] <= t) & (runs["end_min"] > t)).sum() for t in times)


def test_siding_beside_main_no_train_reverses():
    """On the railway where the first round ran trains into a siding and back out by the
    same end (main and siding between nodes 10 and 11, a crossover route), every plan
    validates, which now includes no reversal inside a leg."""
    s = tiny("siding_beside_main")
    for method in ("heuristic", "auto"):
        result = plan_scenario(s, method=method, time_limit_s=10)
        assert result.validation.ok, result.validation.summary()
        runs = result.schedule[result.schedule["activity"] == "run"]
        assert not (runs["from_node"] == runs["to_node"]).any()
        assert result.summary["trains_cancelled"] == 0


def test_every_leg_runs_each_link_one_way_only():
    """A leg's candidates never hold both directions of a link: the corridor is oriented,
    so no path can turn on a link, at a junction or at a dummy place."""
    ts = build_timespace(tiny("siding_beside_main"))
    net, c = ts.net, ts.cand
    for leg in ts.legs:
        arcs = np.unique(c.arc[(c.leg == leg.index) & (c.kind == MOVE)])
        arcs = arcs[net.arc_kind[arcs] == RUN]
        directions = {}
        for a in arcs:
            directions.setdefault(int(net.arc_link[a]), set()).add(int(net.arc_dir[a]))
        assert all(len(d) == 1 for d in directions.values()), (leg, directions)


@pytest.mark.parametrize(("capacity", "run_min"), [(3, 10), (3, 5), (2, 5), (4, 15), (5, 10)])
def test_link_capacity_holds_for_every_capacity_and_length(capacity, run_min):
    """A capacity-c link only a few steps long never holds more than c trains, even where it
    cannot be cut into c whole-step segments (capacity 3 on a 2-step link)."""
    trains = [{"id": f"T{k}", "depart_node": "A", "depart_min": 0, "stops": ["B"]}
              for k in range(capacity + 2)]  # fmt: skip
    s = parse_scenario(_line(5, 120, trains, capacity=capacity, run_min=run_min))
    result = plan_scenario(s, method="mip", time_limit_s=20)
    assert result.validation.ok, result.validation.summary()
    assert _most_on(result.schedule, "A-B") == capacity  # used to the full, never beyond
    assert result.summary["trains_completed"] == capacity + 2


def test_horizon_not_a_multiple_of_the_step():
    """Step 7, horizon 20: the plan ends at the last whole step (14 min) and the
    validator accepts the planner's own plan, a train cut off there included."""
    trains = [{"id": "T1", "depart_node": "A", "depart_min": 0, "stops": ["B"]},
              {"id": "T2", "depart_node": "A", "depart_min": 7, "stops": ["B"]}]  # fmt: skip
    s = parse_scenario(_line(7, 20, trains, capacity=2))
    assert s.plan_end_min == 14
    result = plan_scenario(s)
    assert result.validation.ok, result.validation.summary()
    assert result.schedule["end_min"].max() == 14
    assert set(result.trains["status"]) == {"completed", "en_route"}
    # on one track T2 cannot leave before T1 is through (14): it has not departed (issue
    # 17 item 6: it was reported en_route with no rows)
    result = plan_scenario(parse_scenario(_line(7, 20, trains)))
    assert result.validation.ok, result.validation.summary()
    status = dict(zip(result.trains["train"], result.trains["status"], strict=True))
    assert status == {"T1": "completed", "T2": "not_departed"}


def test_zero_trains_is_an_empty_plan():
    """A scenario without trains solves to an empty, valid plan."""
    data = json.loads((DATA.parent.parent / "data" / "paper_case1.json").read_text())
    data["trains"] = []
    result = plan_scenario(parse_scenario(data))
    assert result.validation.ok and result.schedule.empty and result.trains.empty
    assert result.summary["objective"] == 0


def _corrupt_first(monkeypatch, module, name):
    """The first timetable `module.name` makes has a row 100 min too long."""
    real = getattr(module, name)
    calls = {"n": 0}

    def corrupt_first(*args):
        plan = real(*args)
        calls["n"] += 1
        if calls["n"] == 1:
            plan.schedule.loc[plan.schedule.index[0], "end_min"] += 100.0
        return plan

    monkeypatch.setattr(module, name, corrupt_first)
    return calls


def test_a_plan_that_fails_validation_is_never_published_by_the_model_path(monkeypatch):
    """When the MIP's plan breaks a rule the answer is the best plan that validates, and
    the summary names the rejected plan and what was wrong with it."""
    import mineplan_core.solve.pipeline as pipeline

    _corrupt_first(monkeypatch, pipeline, "extract_plan")
    result = pipeline.plan_scenario(paper_case(4), method="mip")
    assert result.validation.ok
    rejected = result.summary["rejected_plan"]
    assert rejected is not None and rejected["violations"]
    assert "fallback" in result.summary["method"]


@pytest.mark.parametrize("method", ["heuristic", "auto"])
def test_a_plan_that_fails_validation_is_never_published_by_the_search(monkeypatch, method):
    """The search path publishes the tables its incumbent validated when it took the plan:
    a timetable that breaks a rule is turned down there, and a plan that validates (checked
    here again, independently) is published instead."""
    import mineplan_core.solve.incumbent as incumbent

    calls = _corrupt_first(monkeypatch, incumbent, "plan_tables")
    s = paper_case(4)
    result = plan_scenario(s, method=method)
    assert calls["n"] >= 1  # the corrupted timetable was offered
    assert validate(s, result.schedule, result.trains).ok
    if result.summary["rejected_plan"] is not None:  # nothing else was offered: fallback
        assert result.summary["rejected_plan"]["violations"]
        assert "fallback" in result.summary["method"]
    else:  # a later plan of the search was taken
        assert "fallback" not in result.summary["method"]


# ---- the validator as a second opinion: each corruption a named kind -------------------


def _valid_line_plan():
    s = tiny("loadout_queue")
    result = plan_scenario(s, method="mip")
    assert result.validation.ok
    return s, result.schedule.copy(), result.trains.copy()


def test_rows_outside_the_horizon_are_rejected():
    """Every row shifted by +100 min on a 60-min plan is outside the horizon."""
    s, schedule, trains = _valid_line_plan()
    schedule[["start_min", "end_min"]] += 100
    assert "outside_horizon" in validate(s, schedule, trains).kinds()


def test_infinite_end_is_a_bad_time():
    """end_min = inf is named, not silently accepted as a long row."""
    s, schedule, trains = _valid_line_plan()
    schedule.loc[schedule.index[0], "end_min"] = float("inf")
    assert "bad_time" in validate(s, schedule, trains).kinds()


def test_train_going_on_after_its_last_stop():
    """A train that reaches its last stop and keeps running is rejected."""
    s, schedule, trains = _valid_line_plan()
    last = schedule[schedule["train"] == "T1"].iloc[-1]
    extra = last.copy()
    extra["seq"] += 1
    extra["from_node"], extra["to_node"] = last["to_node"], "G"
    extra["start_min"], extra["end_min"] = last["end_min"], last["end_min"] + 10
    schedule = pd.concat([schedule, extra.to_frame().T], ignore_index=True)
    assert "after_last_stop" in validate(s, schedule, trains).kinds()


def test_leaving_a_loadout_stop_without_loading():
    """A train that leaves its load-out stop without its load row is rejected."""
    s, schedule, trains = _valid_line_plan()
    schedule = schedule[~((schedule["train"] == "T1") & (schedule["activity"] == "load"))]
    kinds = validate(s, schedule, trains).kinds()
    assert "missing_load" in kinds


def test_train_ending_at_a_junction():
    """A journey whose rows end at a junction (nowhere a train can stand) is rejected."""
    s = tiny("siding_beside_main")
    result = plan_scenario(s, method="heuristic")
    first_leg = result.schedule[result.schedule["train"] == "T1"].iloc[:1]
    assert first_leg.iloc[0]["to_node"] in {"10", "X"}  # leaves S0 towards a junction
    kinds = validate(s, first_leg, result.trains).kinds()
    assert "ends_at_junction" in kinds


def _through_b():
    """A - B - C, all stations; T1 runs A -> C through B (a plan and its trains table)."""
    s = parse_scenario({
        "time_step_min": 5, "horizon_min": 60,
        "nodes": [{"id": n, "kind": "station"} for n in "ABC"],
        "links": [{"id": "A-B", "from": "A", "to": "B", "run_min": 10},
                  {"id": "B-C", "from": "B", "to": "C", "run_min": 10}],
        "trains": [{"id": "T1", "depart_node": "A", "stops": ["C"]}],
    })  # fmt: skip
    result = plan_scenario(s)
    assert result.validation.ok
    return s, result.schedule.copy(), result.trains.copy()


def test_train_stopping_short_without_being_cancelled():
    """A train whose rows stop at B, short of its stop C, is rejected unless the trains
    table says it was cancelled (at a station, where a train can be taken off the line);
    a load-out stop reached with more stops to go counts the same way."""
    s, schedule, trains = _through_b()
    short = schedule.iloc[:1]  # A -> B only
    assert "stops_short" in validate(s, short).kinds()  # nobody says it was cancelled
    assert "status_mismatch" in validate(s, short, trains).kinds()  # "completed" at B?
    trains["status"], trains["finish_min"] = "cancelled", None
    assert validate(s, short, trains).ok
    s, schedule, trains = _valid_line_plan()
    at_loadout = schedule[~((schedule["train"] == "T1") & (schedule["leg"] == 2))]
    assert "stops_short" in validate(s, at_loadout).kinds()


def test_a_status_the_trains_table_cannot_have_is_named():
    """A trains table with a status outside completed / en_route / cancelled (a typo, a
    tool's own word) is a status_mismatch that lists the statuses a table may use."""
    s, schedule, trains = _through_b()
    trains["status"] = "arrived"
    report = validate(s, schedule, trains)
    assert report.kinds() == {"status_mismatch"}
    assert "'arrived'" in report.summary()
    assert "expected one of completed, en_route, cancelled" in report.summary()


def test_solver_plan_statuses_agree_with_rows():
    """The planner's trains table passes the validator's status checks on every paper case."""
    for k in (1, 2, 3, 4):
        result = plan_scenario(paper_case(k))
        assert validate(paper_case(k), result.schedule, result.trains).ok


def test_cli_validate_reads_trains_beside_the_schedule(tmp_path):
    """`validate` picks up trains.csv next to schedule.csv, so a cancellation it records
    is not reported as a train stopping short (and `--trains` names another file)."""
    from mineplan_core.cli import main

    s, schedule, trains = _through_b()
    (tmp_path / "s.json").write_text(s.to_json())
    schedule.iloc[:1].to_csv(tmp_path / "schedule.csv", index=False)
    args = ["validate", str(tmp_path / "s.json"), str(tmp_path / "schedule.csv")]
    assert main(args) == 1
    trains["status"], trains["finish_min"] = "cancelled", None
    trains.to_csv(tmp_path / "elsewhere.csv", index=False)
    assert main([*args, "--trains", str(tmp_path / "elsewhere.csv")]) == 0
    trains.to_csv(tmp_path / "trains.csv", index=False)
    assert main(args) == 0
