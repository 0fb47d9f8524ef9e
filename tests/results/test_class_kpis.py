"""KPIs per train class on a hand-made plan: every number below is counted by hand."""

from __future__ import annotations

import pandas as pd

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.results.columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from mineplan_core.results.kpis import NO_CLASS, class_kpis

COUNTS = ["trains", "completed", "loads", "wait_min", "late_departure_min"]


def line() -> dict:
    """Depot A, load-out L (10 min loading), one link A-L of 20 min; classes loaded
    (slower) and empty, and one train without a class."""
    return {
        "name": "kpi line",
        "time_step_min": 5,
        "horizon_min": 200,
        "nodes": [
            {"id": "A", "kind": "station", "tracks": 3},
            {"id": "L", "kind": "loadout", "loading_min": 10, "km": 5},
        ],
        "links": [{"id": "A-L", "from": "A", "to": "L", "run_min": 20}],
        "train_classes": [
            {"id": "loaded", "run_factor": 1.5},
            {"id": "empty"},
            {"id": "unused"},
        ],
        "trains": [
            {"id": "T1", "depart_node": "A", "depart_min": 0, "stops": ["L", "A"],
             "class": "loaded"},
            {"id": "T2", "depart_node": "A", "depart_min": 10, "stops": ["L", "A"],
             "class": "loaded", "priority": 2},
            {"id": "T3", "depart_node": "A", "depart_min": 0, "stops": ["L", "A"],
             "class": "empty"},
            {"id": "T4", "depart_node": "A", "depart_min": 0, "stops": ["L"]},
        ],
    }  # fmt: skip


def plan() -> tuple[pd.DataFrame, pd.DataFrame]:
    """T1: leaves on time, loads, waits 5 min at L, runs back: completed.
    T2: leaves 15 min late (at 25), loads, on its way back at the end: en route.
    T3: waits 10 min at A (a wait row, not a late departure), runs, loads: en route.
    T4: never moves: cancelled (no delay counted)."""
    rows = [
        ("T1", 0, 0, "A-L", "A", "L", 0, 30, "run"),
        ("T1", 0, 1, "L", "L", None, 30, 40, "load"),
        ("T1", 1, 0, "L", "L", None, 40, 45, "wait"),
        ("T1", 1, 1, "A-L", "L", "A", 45, 75, "run"),
        ("T2", 0, 0, "A-L", "A", "L", 25, 55, "run"),
        ("T2", 0, 1, "L", "L", None, 55, 65, "load"),
        ("T2", 1, 0, "A-L", "L", "A", 65, 95, "run"),
        ("T3", 0, 0, "A", "A", None, 0, 10, "wait"),
        ("T3", 0, 1, "A-L", "A", "L", 10, 30, "run"),
        ("T3", 0, 2, "L", "L", None, 40, 50, "load"),
    ]
    schedule = pd.DataFrame(rows, columns=SCHEDULE_COLUMNS)
    trains = pd.DataFrame(
        [("T1", "completed", 75.0), ("T2", "en_route", None), ("T3", "en_route", None),
         ("T4", "cancelled", None)],
        columns=TRAINS_COLUMNS,
    )  # fmt: skip
    return schedule, trains


def test_each_class_counts_its_own_trains_loads_waits_and_late_departures():
    s = parse_scenario(line())
    table = class_kpis(s, *plan()).set_index("class")
    assert list(table.index) == ["loaded", "empty", "unused", NO_CLASS]
    loaded, empty = table.loc["loaded"], table.loc["empty"]
    assert (loaded["trains"], loaded["completed"], loaded["loads"]) == (2, 1, 2)
    assert loaded["wait_min"] == 5.0  # T1 at L
    assert loaded["late_departure_min"] == 15.0  # T2: asked for 10, left at 25
    assert (empty["trains"], empty["completed"], empty["loads"]) == (1, 0, 1)
    assert empty["wait_min"] == 10.0 and empty["late_departure_min"] == 0.0
    assert table.loc["unused", COUNTS].tolist() == [0, 0, 0, 0.0, 0.0]
    # the cancelled train without a class: counted, nothing late
    assert table.loc[NO_CLASS, COUNTS].tolist() == [1, 0, 0, 0.0, 0.0]


def test_without_trains_of_no_class_there_is_no_such_row_and_an_empty_plan_is_zero():
    data = line()
    data["trains"] = data["trains"][:3]
    s = parse_scenario(data)
    schedule, trains = plan()
    held = trains.iloc[:3].assign(status="not_departed", finish_min=None)
    empty = class_kpis(s, schedule.iloc[0:0], held)
    assert list(empty["class"]) == ["loaded", "empty", "unused"]
    assert empty["loads"].sum() == 0 and empty["wait_min"].sum() == 0
    # a train not moved by the horizon's end is late until then (kpis.departure_delays)
    assert empty.set_index("class").loc["loaded", "late_departure_min"] == 200 + 190
