"""A movement that relies on others leaving as planned is booked with their departures
(online/simulate/booking.py), however long the chain; a disturbance that makes a
relied-on departure impossible holds the movement back, and the executed shift says
why.

Stations A - B - C - D in a row on single track (1-min steps), one track at B and at
C, two at D. Three trains run A -> D, one after the other:

    T3: A 0 -> B 10 -> C 18, stands at C until 30, C 30 -> D 35
    T2: A 11 -> B 21, stands at B until 32, B 32 -> C 40 -> D 45
    T1: A 23 -> B 33, waits at B (B-C is T2's) until 40, B 40 -> C 48 -> D 53

When T1 is due to leave A (23), B holds T2 and C holds T3, neither yet authorised to
leave: T1's run into B is safe only if T2 leaves B at 32, which is safe only if T3
leaves C at 30. Booking one level of such departures held T1 at A until 30.
"""

from __future__ import annotations

import pandas as pd

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.online import parse_events
from mineplan_core.online.simulate.execute import Execution, execute_plan
from mineplan_core.results.validate import validate
from tests.helpers import schedule_frame

LINE = parse_scenario({
    "name": "four stations in a row, one track at B and C",
    "time_step_min": 1,
    "horizon_min": 60,
    "nodes": [
        {"id": "A", "kind": "station", "tracks": 3, "km": 0},
        {"id": "B", "kind": "station", "tracks": 1, "km": 1},
        {"id": "C", "kind": "station", "tracks": 1, "km": 2},
        {"id": "D", "kind": "station", "tracks": 2, "km": 3},
    ],
    "links": [
        {"id": "A-B", "from": "A", "to": "B", "run_min": 10},
        {"id": "B-C", "from": "B", "to": "C", "run_min": 8},
        {"id": "C-D", "from": "C", "to": "D", "run_min": 5},
    ],
    "trains": [
        {"id": "T1", "depart_node": "A", "depart_min": 23, "stops": ["D"]},
        {"id": "T2", "depart_node": "A", "depart_min": 11, "stops": ["D"]},
        {"id": "T3", "depart_node": "A", "depart_min": 0, "stops": ["D"]},
    ],
})  # fmt: skip

PLAN = schedule_frame([
    ("T3", 1, 1, "A-B", "A", "B", 0, 10, "run"),
    ("T3", 1, 2, "B-C", "B", "C", 10, 18, "run"),
    ("T3", 1, 3, "C", "C", "C", 18, 30, "wait"),
    ("T3", 1, 4, "C-D", "C", "D", 30, 35, "run"),
    ("T2", 1, 1, "A-B", "A", "B", 11, 21, "run"),
    ("T2", 1, 2, "B", "B", "B", 21, 32, "wait"),
    ("T2", 1, 3, "B-C", "B", "C", 32, 40, "run"),
    ("T2", 1, 4, "C-D", "C", "D", 40, 45, "run"),
    ("T1", 1, 1, "A-B", "A", "B", 23, 33, "run"),
    ("T1", 1, 2, "B", "B", "B", 33, 40, "wait"),
    ("T1", 1, 3, "B-C", "B", "C", 40, 48, "run"),
    ("T1", 1, 4, "C-D", "C", "D", 48, 53, "run"),
])  # fmt: skip


def _run(events: list) -> Execution:
    run = execute_plan(LINE, PLAN, parse_events(events))
    assert run.validation.ok, run.validation.summary()
    return run


def _leaves(rows: pd.DataFrame, train: str, link: str) -> float:
    mine = rows[(rows["train"] == train) & (rows["resource"] == link)]
    return float(mine["start_min"].iloc[0])


def test_a_run_relying_on_a_chain_of_planned_departures_goes_as_planned():
    """Undisturbed, the plan is executed exactly: T1 leaves A at 23 (booked together with
    T2's departure from B at 32 and T3's from C at 30), nothing is held back."""
    assert validate(LINE, PLAN).ok
    run = _run([])
    key = ["train", "resource", "start_min", "end_min", "activity"]
    got = run.executed[key].sort_values(key).reset_index(drop=True)
    want = PLAN[key].sort_values(key).reset_index(drop=True)
    pd.testing.assert_frame_equal(got, want, check_dtype=False)
    assert run.held_back.empty


def test_a_relied_on_departure_that_cannot_go_holds_the_trains_behind_and_says_why():
    """T3 is held at C until 45 (a hold learnt at 15): T2 cannot reach C before T3 has
    left it, so neither T2 nor T1 is sent at its time; they follow once there is room,
    the shift is valid, and every late movement is listed with its cause."""
    run = _run([{"type": "hold", "train": "T3", "at_min": 15, "minutes": 30}])
    rows = run.executed
    assert _leaves(rows, "T3", "C-D") == 45  # the hold
    t2_in_c = _leaves(rows, "T2", "B-C") + 8
    assert _leaves(rows, "T2", "B-C") > 32 and t2_in_c > 45  # room at C only after T3
    assert _leaves(rows, "T1", "A-B") > 23  # B would have been T2's still
    held = run.held_back.set_index(["train", "node"])
    assert set(held.index.get_level_values("train")) == {"T1", "T2", "T3"}
    assert held.loc[("T3", "C"), "cause"] == "held until 45 min"
    assert held.loc[("T3", "C"), "held_min"] == 15  # planned at 30
    assert held.loc[("T2", "B"), "cause"] == "full C (T3)"
    assert held.loc[("T2", "B"), "started_min"] == _leaves(rows, "T2", "B-C")
    assert held.loc[("T1", "A"), "cause"] == "full C (T3)"  # at the far end of the chain


def test_a_train_never_authorised_to_leave_is_not_departed_and_a_cancelled_one_cancelled():
    """A-B closed from 20 to the shift's end: T1 (planned to leave A at 23) never gets an
    authority to leave, so it has not departed; a train the plan cancels is cancelled."""
    closed = [{"type": "close_link", "link": "A-B", "start_min": 20, "end_min": 60}]
    plan = PLAN[PLAN["train"] != "T2"]
    run = execute_plan(LINE, plan, parse_events(closed), cancelled=["T2"])
    assert run.validation.ok, run.validation.summary()
    status = dict(zip(run.trains["train"], run.trains["status"], strict=True))
    assert status == {"T1": "not_departed", "T2": "cancelled", "T3": "completed"}
    assert run.held_back.empty  # T1 never started: nothing started late


def test_a_run_cut_off_by_the_shift_end_is_started_as_planned():
    """A plan ending at 50 has T1 on C-D from 48 when the shift ends: it is authorised
    and shown running there until the end (it used to stand at C, never sent)."""
    short = LINE.model_copy(update={"horizon_min": 50.0})
    plan = PLAN.copy()
    plan = plan[plan["start_min"] < 50]
    plan.loc[(plan["train"] == "T1") & (plan["resource"] == "C-D"), ["to_node", "end_min"]] = [
        None,
        50,
    ]
    assert validate(short, plan).ok
    run = execute_plan(short, plan)
    assert run.validation.ok, run.validation.summary()
    last = run.executed[run.executed["train"] == "T1"].sort_values("start_min").iloc[-1]
    assert (last["resource"], last["start_min"], last["end_min"]) == ("C-D", 48, 50)
    assert pd.isna(last["to_node"]) or last["to_node"] in ("", None)
    status = dict(zip(run.trains["train"], run.trains["status"], strict=True))
    assert status["T1"] == "en_route"
