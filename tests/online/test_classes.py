"""The simulator and the cycle model read each train's own times (issue 21): its
class's run and loading times, the holds and dwells at its stops, slow runs relative
to its class's time; the cycle's scenario carries class, priority and holds.

A (2 tracks) -10- B (1 track) -10- G (load-out, loading 5), 5-min steps, 2 h. L
(class `loaded`: 1.5x slower, loads 2x longer) runs A -> B, may not leave B before
30 min, -> G (loads) -> A; E (no class, priority 2) runs G -> A from 90 min.
"""

from __future__ import annotations

import json

import pandas as pd
import pytest

from mineplan_core.model.scenario import Scenario, Stop, parse_scenario
from mineplan_core.online import OnlineSettings, run_replay
from mineplan_core.online.publish.explain import why_waits
from mineplan_core.online.publish.outputs import write_replay
from mineplan_core.online.replan.cycle_model import build_cycle_model
from mineplan_core.online.replan.lookahead import cycle_lookahead, longest_hop_min
from mineplan_core.online.simulate.events import SlowRun, parse_events
from mineplan_core.online.simulate.execute import execute_plan
from mineplan_core.online.simulate.inputs import InputFileError
from mineplan_core.online.simulate.simulator import ShiftSimulator
from mineplan_core.online.state import actions_of, hold_points, moves_of
from mineplan_core.results.columns import SCHEDULE_COLUMNS
from tests.helpers import abg_line, tiny


def scenario(hold: dict | None = None) -> Scenario:
    b = {"node": "B", **(hold if hold is not None else {"earliest_min": 30})}
    return parse_scenario(abg_line(**{
        "train_classes": [{"id": "loaded", "run_factor": 1.5, "loading_factor": 2}],
        "trains": [{"id": "L", "class": "loaded", "depart_node": "A",
                    "stops": [b, "G", "A"]},
                   {"id": "E", "priority": 2, "depart_node": "G", "depart_min": 90,
                    "stops": ["A"]}],
    }))  # fmt: skip


def schedule(leave_b: float = 30) -> pd.DataFrame:
    """L in its class's times, leaving B at `leave_b`; E at the links' own times."""
    t = leave_b
    rows = [("L", 1, 1, "A-B", "A", "B", 0, 15, "run"),
            ("L", 2, 1, "B", "B", "B", 15, t, "wait"),
            ("L", 2, 2, "B-G", "B", "G", t, t + 15, "run"),
            ("L", 3, 1, "G", "G", "G", t + 15, t + 25, "load"),
            ("L", 3, 2, "B-G", "G", "B", t + 25, t + 40, "run"),
            ("L", 3, 3, "A-B", "B", "A", t + 40, t + 55, "run"),
            ("E", 1, 1, "B-G", "G", "B", 90, 100, "run"),
            ("E", 1, 2, "A-B", "B", "A", 100, 110, "run")]  # fmt: skip
    return pd.DataFrame(rows, columns=SCHEDULE_COLUMNS).astype(
        {"start_min": float, "end_min": float}
    )


def _rows(df: pd.DataFrame) -> set[tuple]:
    return {(r.train, r.resource, r.from_node, r.to_node, float(r.start_min),
             float(r.end_min), r.activity) for r in df.itertuples(index=False)}  # fmt: skip


def test_a_class_plan_with_a_hold_is_executed_exactly():
    run = execute_plan(scenario(), schedule())
    assert run.validation.ok, run.validation.summary()
    assert _rows(run.executed) == _rows(schedule())
    assert run.held_back.empty
    assert set(run.trains["status"]) == {"completed"}


def test_the_simulator_does_not_release_a_train_before_its_hold():
    """A plan leaving B at 20 (before the hold at 30) is executed leaving at 30: the
    executed shift is the plan that honours the hold, and the delay is explained."""
    run = execute_plan(scenario(), schedule(leave_b=20))
    assert run.validation.ok, run.validation.summary()
    assert _rows(run.executed) == _rows(schedule(leave_b=30))
    held = run.held_back.to_dict("records")
    assert [(h["train"], h["node"]) for h in held][:1] == [("L", "B")]
    assert "hold" in held[0]["cause"]


def test_the_simulator_keeps_a_train_its_dwell():
    """A dwell of 20 min at B (arrival at 15): released at 35, not at the planned 20."""
    run = execute_plan(scenario({"dwell_min": 20}), schedule(leave_b=20))
    assert run.validation.ok, run.validation.summary()
    assert _rows(run.executed) == _rows(schedule(leave_b=35))


def test_a_slow_run_is_relative_to_the_class_time():
    """A slow run of factor 2: L takes 2 x its class's 15 min on B-G (30, not 20); E,
    with no class, 2 x the link's 10 min."""
    events = [SlowRun(train="L", link="B-G", factor=2),
              SlowRun(train="E", link="B-G", factor=2)]  # fmt: skip
    run = execute_plan(scenario(), schedule(), events)
    got = run.executed.set_index(["train", "resource", "from_node"])
    assert got.loc[("L", "B-G", "B"), ["start_min", "end_min"]].tolist() == [30, 60]
    assert got.loc[("E", "B-G", "G"), ["start_min", "end_min"]].tolist() == [90, 110]
    added = [SlowRun(train="L", link="B-G", factor=2, extra_min=5)]
    later = execute_plan(scenario(), schedule(), added).executed
    mine = later[(later["train"] == "L") & (later["resource"] == "B-G")]
    assert mine[["start_min", "end_min"]].values.tolist()[0] == [30, 65]


def test_a_slow_run_stretches_the_class_time_not_its_steps():
    """Class `odd` runs B-G in 12 min (3 steps); a slow run of factor 2 takes 24 min, 5
    steps (25 min), not 2 x 3 steps."""
    data = json.loads(scenario().to_json())
    data["train_classes"].append({"id": "odd", "links": [{"link": "B-G", "run_min": 12}]})
    data["trains"] = [{"id": "O", "class": "odd", "depart_node": "G", "stops": ["B"]}]
    plan = pd.DataFrame([("O", 1, 1, "B-G", "G", "B", 0.0, 15.0, "run")], columns=SCHEDULE_COLUMNS)
    s = parse_scenario(data)
    assert _rows(execute_plan(s, plan).executed) == _rows(plan)
    slow = execute_plan(s, plan, [SlowRun(train="O", link="B-G", factor=2)]).executed
    assert slow[["start_min", "end_min"]].values.tolist() == [[0, 25]]


def _state_at(s: Scenario, step: int):
    sim = ShiftSimulator(s, [])
    holds, g = hold_points(s), s.time_step_min
    plan = schedule()
    sim.publish({t: actions_of(moves_of(r, g), holds) for t, r in plan.groupby("train")})
    sim.advance(step)
    return sim.state()


def test_the_cycle_scenario_carries_class_priority_and_holds():
    """At 20 min L stands at B (arrived at 15, hold to 30): in the cycle from 15 min it
    is a portal into B whose first stop keeps the hold (15 min into the cycle), of its
    class, whose portal link takes one step; E keeps its priority."""
    s = scenario()
    cycle = build_cycle_model(s, _state_at(s, 4), 20)
    origin = cycle.origin * s.time_step_min
    assert origin == 15
    c = cycle.scenario
    l_train = next(t for t in c.trains if t.id == "L")
    assert l_train.class_ == "loaded" and l_train.depart_node == "@L"
    assert l_train.stops[0] == Stop(node="B", earliest_min=30 - origin)
    assert l_train.stop_nodes == ["B", "G", "A"]
    assert c.run_min("L", "@L>B", True) == s.time_step_min
    assert c.run_min("L", "B-G", True) == 15
    e_train = next(t for t in c.trains if t.id == "E")
    assert e_train.priority == 2 and e_train.class_ is None


def test_a_dwell_in_the_cycle_counts_from_the_real_arrival():
    """A dwell of 20 min at B, arrived at 15: in the cycle L may leave B from 35 min
    (the portal itself arrives only at the cycle's start)."""
    s = scenario({"dwell_min": 20})
    cycle = build_cycle_model(s, _state_at(s, 4), 20)
    origin = cycle.origin * s.time_step_min
    first = next(t for t in cycle.scenario.trains if t.id == "L").stops[0]
    assert first == Stop(node="B", earliest_min=35 - origin)


def test_the_lookahead_fits_the_slowest_class_hop_and_loading():
    """L's class runs each link in 15 min and loads in 10: the longest hop and loading
    the cycle's lookahead must hold are L's, not the links' own 10 and 5."""
    s = scenario()
    assert longest_hop_min(s) == 15
    data = json.loads(s.to_json())
    for t in data["trains"]:
        t.pop("class")
    plain = parse_scenario(data)  # not model_copy: Scenario caches its lookups by train
    assert longest_hop_min(plain) == 10
    assert cycle_lookahead(s, 0, 10, 0).used_min == 10 + 2 * 15 + 10


def test_a_slow_run_factor_below_one_is_refused_by_field():
    bad = [{"type": "slow_run", "train": "L", "link": "B-G", "factor": 0.5}]
    with pytest.raises(InputFileError) as err:
        parse_events(bad, scenario())
    assert any(p.startswith("events[0].factor") for p in err.value.problems)


def test_the_replay_summary_has_the_executed_shift_per_class(tmp_path):
    """A replay of a scenario with train classes (the links' own times: planned as they
    are before the model honours classes) writes `classes` into its summary.json."""
    data = json.loads(tiny("online_line").to_json())
    data["train_classes"] = [{"id": "loaded", "delay_weight": 2}]
    data["trains"][1]["class"] = "loaded"
    s = parse_scenario(data)
    session = run_replay(s, OnlineSettings(budget_s=2, lookahead_min=60, mip_gap=0.0))
    write_replay(session, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = {c["class"]: c for c in summary["classes"]}
    assert set(rows) == {"loaded", "(no class)"}
    assert rows["loaded"]["trains"] == 1 and rows["(no class)"]["trains"] == len(s.trains) - 1
    done = (session.sim.trains_table()["status"] == "completed").sum()
    assert sum(c["completed"] for c in rows.values()) == done
    assert summary["executed_validation"]["ok"]


def test_a_wait_at_a_held_stop_is_explained_by_the_hold():
    """L waits at B 15-30 min: with the hold there the cause is the hold; on the same
    rows without it, nothing is in the way (the plan's choice)."""
    held = why_waits(scenario(), schedule()).set_index("train").loc["L"]
    assert (held["place"], held["cause"]) == ("B", "hold")
    assert "its hold at B" in held["message"]
    plain = why_waits(scenario({}), schedule()).set_index("train").loc["L"]
    assert plain["cause"] == "none"
    dwell = why_waits(scenario({"dwell_min": 15}), schedule()).set_index("train").loc["L"]
    assert dwell["cause"] == "hold"
