"""KPIs, KPI differences and the display timetable on hand-checkable plans."""

from __future__ import annotations

import json
from datetime import datetime

import pandas as pd
import pytest

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.results.kpis import kpi_delta, plan_kpis, run_time_min, timetable, wait_per_row
from tests.helpers import CASE3_LOADED, ROOT_DATA, SCHEDULE_COLS, schedule_frame, trains_frame


def scenario4():
    """Paper case 3 plus a fourth train Mtest04 A -> G (cancelled in the plan below)."""
    data = json.loads((ROOT_DATA / "paper_case3.json").read_text())
    data["trains"].append({"id": "Mtest04", "depart_node": "A", "depart_min": 0, "stops": ["G"]})
    return parse_scenario(data)


def plan4() -> tuple[pd.DataFrame, pd.DataFrame]:
    """Mtest01 A->G and loads; Mtest02 waits 5 at G then 10 on the siding; Mtest03 cut
    off on the siding after reaching its middle at 10 (waits 10); Mtest04 cancelled."""
    schedule = schedule_frame(CASE3_LOADED)
    trains = trains_frame(
        [
            ("Mtest01", "completed", 20.0),
            ("Mtest02", "completed", 25.0),
            ("Mtest03", "en_route", None),
            ("Mtest04", "cancelled", None),
        ]
    )
    return schedule, trains


def test_counts_by_status_and_loads():
    """Status counts and loads per load-out are exactly the hand-counted ones."""
    schedule, trains = plan4()
    k = plan_kpis(scenario4(), schedule, trains)
    assert (k["trains_completed"], k["trains_cancelled"], k["trains_en_route"]) == (2, 1, 1)
    assert k["loads_by_loadout"] == {"G": 1}
    assert k["loads_total"] == 1


def test_waiting_counts_wait_rows_and_siding_excess():
    """Waiting = wait rows (5) + siding runs past their run time (10 + 10) = 25 min."""
    schedule, trains = plan4()
    k = plan_kpis(scenario4(), schedule, trains)
    assert k["total_wait_min"] == 25.0
    by_train = dict(zip(k["wait_by_train"]["train"], k["wait_by_train"]["wait_min"], strict=True))
    assert by_train == {"Mtest01": 0.0, "Mtest02": 15.0, "Mtest03": 10.0, "Mtest04": 0.0}
    assert list(wait_per_row(scenario4(), schedule)) == [0, 0, 0, 5, 10, 10]


def test_mean_cycle_over_completed_trains_only():
    """Mean cycle = mean(20 - 0, 25 - 0) over the two completed trains = 22.5 min."""
    schedule, trains = plan4()
    assert plan_kpis(scenario4(), schedule, trains)["mean_cycle_min"] == 22.5


def test_mean_cycle_is_none_without_completed_trains():
    """With no completed train there is no mean cycle time (None, not 0)."""
    schedule, trains = plan4()
    trains["status"] = "en_route"
    assert plan_kpis(scenario4(), schedule, trains)["mean_cycle_min"] is None


def test_run_time_follows_the_step_model():
    """Run times round up to whole steps; a siding takes >= 2 steps, half to its middle."""
    s = scenario4()
    assert run_time_min(s, "B-G-loop", "G") == 10
    assert run_time_min(s, "B-G-loop", "B", to_middle=True) == 5
    data = json.loads((ROOT_DATA / "paper_case3.json").read_text())
    data["links"][0]["run_min"] = 7
    assert run_time_min(parse_scenario(data), "A-B", "A") == 10


def test_empty_plan_gives_zero_kpis():
    """A plan with no rows and all trains cancelled gives zeros, no errors."""
    schedule = pd.DataFrame(columns=SCHEDULE_COLS)
    trains = pd.DataFrame({"train": ["Mtest01"], "status": ["cancelled"], "finish_min": [None]})
    k = plan_kpis(scenario4(), schedule, trains)
    assert k["trains_cancelled"] == 1 and k["loads_total"] == 0 and k["total_wait_min"] == 0


def test_kpi_delta_is_b_minus_a_for_numbers_only():
    """kpi_delta gives b - a per numeric key (nested dicts too) and drops tables and None."""
    schedule, trains = plan4()
    a = plan_kpis(scenario4(), schedule, trains)
    b = dict(a, trains_completed=3, total_wait_min=10.0, loads_by_loadout={"G": 3})
    d = kpi_delta(a, b)
    assert d["trains_completed"] == 1
    assert d["total_wait_min"] == pytest.approx(-15.0)
    assert d["loads_by_loadout"] == {"G": 2}
    assert d["trains_cancelled"] == 0
    assert "wait_by_train" not in d
    assert "mean_cycle_min" in d and d["mean_cycle_min"] == 0
    assert "mean_cycle_min" not in kpi_delta(a, dict(a, mean_cycle_min=None))


def test_timetable_formats_clock_and_elapsed_times():
    """timetable shows HH:MM from a shift start, else T+H:MM, with durations."""
    schedule, _ = plan4()
    clock = timetable(schedule, datetime(2024, 5, 1, 23, 50))
    first = clock.iloc[0]
    assert (first["train"], first["start"], first["end"]) == ("Mtest01", "23:50", "23:55")
    assert clock[clock["activity"] == "load"].iloc[0]["end"] == "00:10 (+1d)"
    elapsed = timetable(schedule)
    assert elapsed.iloc[1]["start"] == "T+0:05" and elapsed.iloc[1]["duration_min"] == 10
    assert len(elapsed) == len(schedule)


def case4_held():
    """Paper case 4 with B-G closed 10-30 and a 60-min horizon: Mtest03 leaves A at 10
    (10 min late), Mtest02 leaves G at 25 (15 min late); nobody waits on the way."""
    data = json.loads((ROOT_DATA / "paper_case4.json").read_text())
    data |= {"horizon_min": 60, "possessions": [{"link": "B-G", "start_min": 10, "end_min": 30}]}
    rows = [
        ("Mtest01", 1, 1, "A-B", "A", "B", 0, 5, "run"),
        ("Mtest01", 1, 2, "B-G-loop", "B", "G", 5, 15, "run"),
        ("Mtest02", 1, 1, "B-G-loop", "G", "B", 25, 35, "run"),
        ("Mtest03", 1, 1, "A-B", "A", "B", 10, 15, "run"),
        ("Mtest03", 1, 2, "B-G-loop", "B", "G", 15, 25, "run"),
    ]
    trains = trains_frame(
        [("Mtest01", "completed", 15.0), ("Mtest02", "completed", 35.0),
         ("Mtest03", "completed", 25.0)]
    )  # fmt: skip
    return parse_scenario(data), schedule_frame(rows), trains


def test_late_departures_are_counted_against_the_requested_time():
    """Departure delay per train = first movement - requested departure: 0, 15, 10;
    25 min in all, 2 trains late, and in the total delay though no train waits."""
    s, schedule, trains = case4_held()
    k = plan_kpis(s, schedule, trains)
    delays = k["departure_delay_by_train"].set_index("train")["delay_min"].to_dict()
    assert delays == {"Mtest01": 0.0, "Mtest02": 15.0, "Mtest03": 10.0}
    assert k["total_wait_min"] == 0.0
    assert (k["total_departure_delay_min"], k["trains_departed_late"]) == (25.0, 2)
    assert k["max_departure_delay_min"] == 15.0 and k["total_delay_min"] == 25.0


def test_a_train_not_moved_by_the_horizon_end_is_late_until_then():
    """A train the plan has not moved by the horizon end is late by at least the time
    from its requested departure to then; a cancelled one is not counted as late."""
    s, schedule, trains = case4_held()
    s = s.model_copy(update={"horizon_min": 20.0})
    schedule = schedule[schedule["train"] != "Mtest02"]
    held = trains.assign(status=["completed", "en_route", "completed"])
    k = plan_kpis(s, schedule, held)
    row = k["departure_delay_by_train"].set_index("train").loc["Mtest02"]
    assert row["delay_min"] == 10.0 and pd.isna(row["departs_min"])
    cancelled = trains.assign(status=["completed", "cancelled", "completed"])
    k = plan_kpis(s, schedule, cancelled)
    assert pd.isna(k["departure_delay_by_train"].set_index("train").loc["Mtest02", "delay_min"])
    assert k["total_departure_delay_min"] == 10.0
