"""The simulator books a published plan (online/simulate/booking.py): a valid plan with
no disturbance is executed as planned, and a train is never sent where it could not
stand.

A load-out G (loop for one train, 5-min loading) between station A (10 min away) and
station Z (35 min away), 5-min steps. T1 leaves Z at 5 and reaches G at 40; T2 leaves
A at 10, reaches G at 20, loads until 25 and is back at A at 35, well before T1 comes.
T1's run to G is booked first (it starts first), so when T2 is due G already has a
train booked to arrive there, with no departure booked yet.
"""

from __future__ import annotations

import pandas as pd

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.online import parse_events
from mineplan_core.online.simulate.simulator import ShiftSimulator
from mineplan_core.online.state import actions_of, hold_points, moves_of
from mineplan_core.results.validate import validate
from tests.helpers import schedule_frame

SHIFT = parse_scenario({
    "name": "a load-out between two stations",
    "time_step_min": 5,
    "horizon_min": 90,
    "nodes": [
        {"id": "A", "kind": "station", "tracks": 2, "km": 0},
        {"id": "G", "kind": "loadout", "km": 1, "loading_min": 5, "loop_capacity": 1},
        {"id": "Z", "kind": "station", "tracks": 2, "km": 5},
    ],
    "links": [
        {"id": "A-G", "from": "A", "to": "G", "run_min": 10},
        {"id": "G-Z", "from": "G", "to": "Z", "run_min": 35},
    ],
    "trains": [
        {"id": "T1", "depart_node": "Z", "depart_min": 5, "stops": ["G", "Z"]},
        {"id": "T2", "depart_node": "A", "depart_min": 10, "stops": ["G", "A"]},
    ],
})  # fmt: skip

PLAN = schedule_frame([
    ("T1", 1, 1, "G-Z", "Z", "G", 5, 40, "run"),
    ("T1", 2, 1, "G", "G", "G", 40, 45, "load"),
    ("T1", 2, 2, "G-Z", "G", "Z", 45, 80, "run"),
    ("T2", 1, 1, "A-G", "A", "G", 10, 20, "run"),
    ("T2", 2, 1, "G", "G", "G", 20, 25, "load"),
    ("T2", 2, 2, "A-G", "G", "A", 25, 35, "run"),
])  # fmt: skip


def _execute(events: list) -> pd.DataFrame:
    sim = ShiftSimulator(SHIFT, parse_events(events))
    holds = hold_points(SHIFT)
    g = SHIFT.time_step_min
    sim.publish({t: actions_of(moves_of(rows, g), holds) for t, rows in PLAN.groupby("train")})
    sim.advance(SHIFT.n_steps + 1)
    executed = sim.executed()
    report = validate(sim.executed_scenario(), executed, sim.trains_table())
    assert report.ok, report.summary()
    return executed


def _times(rows: pd.DataFrame, train: str) -> list[tuple]:
    mine = rows[(rows["train"] == train) & (rows["activity"] != "wait")]
    mine = mine.sort_values("start_min")
    return list(zip(mine["resource"], mine["start_min"], mine["end_min"], strict=True))


def test_a_train_that_loads_and_leaves_before_the_next_arrives_goes_as_planned():
    """T2 goes to G at 10 although T1 is booked to arrive there at 40: its loading and
    its departure are booked with it, so its stay ends at 25, before T1 comes (it used
    to be held at A until T1 had loaded and left, at 45)."""
    assert validate(SHIFT, PLAN).ok
    executed = _execute([])
    for train in ("T1", "T2"):
        assert _times(executed, train) == _times(PLAN, train)


def test_a_train_whose_stay_would_meet_the_next_arrival_is_held():
    """With the next loading at G 20 min slower, T2 would stand at G until 45, when T1
    is there from 40: T2 is not sent at 10, it waits at A and reaches G only once T1
    has left it (T1, arriving first, then takes the slow loading); the shift is valid."""
    executed = _execute([{"type": "slow_loading", "node": "G", "at_min": 0, "extra_min": 20}])
    t1, t2 = _times(executed, "T1"), _times(executed, "T2")
    assert t2[0][0] == "A-G" and t2[0][1] > 10  # held at A
    assert t1[1] == ("G", 40, 65)  # T1 reaches G as planned, and loads slowly
    assert t2[0][2] >= t1[2][1]  # T2 arrives once T1 has left G
