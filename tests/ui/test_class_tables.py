"""Train classes, priorities and stop holds in the dashboard's tables (issue 21): the
round trip scenario <-> tables, the stops cell's hold text, and field-named problems."""

from __future__ import annotations

from datetime import datetime

import pandas as pd
import pytest

from mineplan_core.model.scenario import Stop, parse_scenario
from mineplan_core.ui import state
from mineplan_core.ui.stops import parse_stops, split_segments
from mineplan_core.ui.tables import (
    as_text,
    from_clock,
    join_scenario,
    join_tables,
    locate_problems,
    split_scenario,
    to_clock,
)

SHIFT = datetime(2026, 3, 1, 6, 0)


def line() -> dict:
    """A (depot) - B (crossing station) - G (load-out); two classes, T1 loaded with a
    hold at B, T2 without a class."""
    return {
        "name": "classes",
        "time_step_min": 5,
        "horizon_min": 120,
        "nodes": [
            {"id": "A", "kind": "station", "tracks": 2},
            {"id": "B", "kind": "station", "km": 3},
            {"id": "G", "kind": "loadout", "loading_min": 5, "km": 9},
        ],
        "links": [
            {"id": "A-B", "from": "A", "to": "B", "run_min": 5},
            {"id": "B-G", "from": "B", "to": "G", "run_min": 10, "run_min_back": 5},
        ],
        "train_classes": [
            {"id": "loaded", "run_factor": 1.4, "delay_weight": 2,
             "links": [{"link": "B-G", "run_min": 15, "run_min_back": 7}]},
            {"id": "empty", "loading_factor": 0.5},
        ],
        "trains": [
            {"id": "T1", "depart_node": "A", "class": "loaded", "priority": 3,
             "stops": [{"node": "B", "earliest_min": 30, "dwell_min": 5}, "G", "A"]},
            {"id": "T2", "depart_node": "G", "depart_min": 10, "stops": ["B", "A"]},
        ],
    }  # fmt: skip


def tables_of(data: dict) -> tuple[dict, dict[str, pd.DataFrame]]:
    return split_scenario(parse_scenario(data).model_dump(by_alias=True))


def test_classes_priorities_and_holds_round_trip_through_the_tables():
    """scenario -> tables -> scenario is the same scenario, and tables -> scenario ->
    tables the same tables."""
    s = parse_scenario(line())
    meta, tables = split_scenario(s.model_dump(by_alias=True))
    trains = tables["trains"]
    assert trains["stops"].tolist() == ["B (after 30, dwell 5) → G → A", "B → A"]
    assert trains["class"].tolist() == ["loaded", None]
    assert trains["priority"].tolist() == [3.0, 1.0]
    assert tables["classes"].to_dict("records") == [
        {"id": "loaded", "run_factor": 1.4, "loading_factor": 1.0, "delay_weight": 2.0},
        {"id": "empty", "run_factor": 1.0, "loading_factor": 0.5, "delay_weight": 1.0},
    ]
    assert tables["class_links"].to_dict("records") == [
        {"class": "loaded", "link": "B-G", "run_min": 15.0, "run_min_back": 7.0}
    ]
    assert "train_classes" not in meta  # the tables carry them, not the settings
    data, _ = join_scenario(meta, tables)
    back = parse_scenario(data)
    assert back == s
    assert back.trains[0].stop_rules[0] == Stop(node="B", earliest_min=30, dwell_min=5)
    _, again = split_scenario(back.model_dump(by_alias=True))
    for name, table in tables.items():
        pd.testing.assert_frame_equal(again[name], table)


def test_a_scenario_without_classes_gives_empty_class_tables_and_the_same_scenario():
    data = line()
    del data["train_classes"]
    for t in data["trains"]:
        t.pop("class", None), t.pop("priority", None)
        t["stops"] = [x if isinstance(x, str) else x["node"] for x in t["stops"]]
    s = parse_scenario(data)
    meta, tables = split_scenario(s.model_dump(by_alias=True))
    assert tables["classes"].empty and tables["class_links"].empty
    joined, _ = join_scenario(meta, tables)
    assert parse_scenario(joined) == s and not parse_scenario(joined).has_classes


def test_the_stops_cell_reads_holds_in_brackets_and_names_in_brackets_stay_names():
    stops, problems = parse_stops("Yard (north) → G1 (dwell 5 min; after 90), A")
    assert problems == []
    assert stops == ["Yard (north)", {"node": "G1", "dwell_min": 5.0, "earliest_min": 90.0}, "A"]
    # a comma inside the brackets separates the hold's terms, not stops
    assert split_segments("A → G1 (after 90, dwell 5) → A") == ["A", "G1 (after 90, dwell 5)", "A"]
    stops, problems = parse_stops("A → G1 (after 90, wait 5) → A")
    assert problems == [(1, "'wait 5' is not a hold: write e.g. 'G1 (after 09:30, dwell 5)'")]
    _, twice = parse_stops("G1 (dwell 5, dwell 6)")
    assert twice == [(0, "'dwell' is given twice")]


def test_hold_times_are_clock_times_in_the_editor_and_minutes_in_the_table():
    _, tables = tables_of(line())
    shown = to_clock("trains", tables["trains"], SHIFT)
    assert shown["stops"].tolist() == ["B (after 06:30, dwell 5) → G → A", "B → A"]
    edited = shown.copy()
    edited.loc[0, "stops"] = "B (after 07:15:30, dwell 5) → G → A"
    back = from_clock("trains", edited, SHIFT)
    assert back["stops"].tolist() == ["B (after 75.5, dwell 5) → G → A", "B → A"]
    pd.testing.assert_frame_equal(from_clock("trains", shown, SHIFT), tables["trains"])


def problems_after(edit) -> tuple[dict, list[str]]:
    """Edit the tables of `line()` in a session; (session, problem texts)."""
    ss: dict = {}
    state.load(ss, parse_scenario(line()), "test")
    # as the editors hold them: number cells as text (`as_text`)
    tables = {k: as_text(k, v) for k, v in ss["tables"].items()}
    edit(tables)
    for name, table in tables.items():
        state.set_table(ss, name, table)
    return ss, [p.text for p in ss["problems"]]


def test_a_negative_dwell_and_a_class_that_does_not_exist_name_their_cells():
    def edit(t):
        t["trains"].loc[0, "stops"] = "B (after 30, dwell -5) → G → A"
        t["trains"].loc[1, "class"] = "fast"
        t["trains"].loc[1, "priority"] = "2.5"  # a valid edit beside the bad ones

    ss, texts = problems_after(edit)
    assert texts == [
        "Trains row 1 (T1), stops (stop 1, dwell): Input should be greater than or equal to 0",
        "Trains row 2 (T2), class: unknown train class 'fast' (train 'T2')",
    ]
    # the last valid scenario stays in use; the edits stay in the table
    assert ss["scenario"] == parse_scenario(line())
    assert ss["tables"]["trains"]["priority"].tolist() == [3.0, 2.5]
    assert ss["tables"]["trains"].loc[1, "class"] == "fast"


def test_a_hold_that_is_none_and_one_on_the_last_stop_are_named():
    def edit(t):
        t["trains"].loc[0, "stops"] = "B (after 30, wait 5) → G → A (dwell 5)"

    _, texts = problems_after(edit)
    assert texts[0] == (
        "Trains row 1 (T1), stops (stop 1): 'wait 5' is not a hold: write e.g. "
        "'G1 (after 09:30, dwell 5)'"
    )
    assert texts[1].startswith("Trains row 1 (T1), stops (stop 3): a hold (earliest_min")


def test_deleting_a_class_a_train_uses_is_a_named_problem_not_a_crash():
    def edit(t):
        t["classes"] = t["classes"].iloc[1:].reset_index(drop=True)

    ss, texts = problems_after(edit)
    assert texts == [
        "Class run times row 1 (loaded), class: no class 'loaded' in the Classes table",
        "Trains row 1 (T1), class: unknown train class 'loaded' (train 'T1')",
    ]
    assert [p.table for p in ss["problems"]] == ["class_links", "trains"]


@pytest.mark.parametrize(
    ("table", "field", "value", "text"),
    [
        ("classes", "run_factor", "0", "Classes row 1 (loaded), run factor: Input should be "
         "greater than 0"),
        ("classes", "delay_weight", "heavy", "Classes row 1 (loaded), delay weight: Input "
         "should be a valid number, unable to parse string as a number"),
        ("class_links", "run_min", "-1", "Class run times row 1 (loaded), run (min): Input "
         "should be greater than 0"),
        ("class_links", "link", "A-G", "Class run times row 1 (loaded), link: unknown link "
         "'A-G'"),
    ],
)  # fmt: skip
def test_bad_cells_of_the_class_tables_name_table_row_and_column(table, field, value, text):
    def edit(t):
        t[table].loc[0, field] = value

    _, texts = problems_after(edit)
    assert texts == [text]


def test_run_times_of_a_second_class_row_land_in_their_own_row():
    """Two run-times rows of two classes: a problem of the second names row 2."""
    meta, tables = tables_of(line())
    links = pd.concat(
        [tables["class_links"], pd.DataFrame([{"class": "empty", "link": "A-B", "run_min": 0}])],
        ignore_index=True,
    )
    data, rows, cells = join_tables(meta, {**tables, "class_links": links})
    assert cells == [] and data["train_classes"][1]["links"] == [{"link": "A-B", "run_min": 0.0}]
    with pytest.raises(ValueError) as err:
        parse_scenario(data)
    found = locate_problems(err.value.problems, {**tables, "class_links": links}, rows)
    assert [(p.table, p.row, p.field) for p in found] == [("class_links", 1, "run_min")]


def test_the_plan_page_table_per_class_is_there_only_with_classes():
    from mineplan_core.results.columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
    from mineplan_core.ui.plan_view import CLASS_COLUMNS, class_table

    empty = pd.DataFrame(columns=SCHEDULE_COLUMNS)
    trains = pd.DataFrame([("T1", "cancelled", None), ("T2", "cancelled", None)],
                          columns=TRAINS_COLUMNS)  # fmt: skip
    table = class_table(parse_scenario(line()), empty, trains)
    assert list(table.columns) == list(CLASS_COLUMNS)
    assert table["class"].tolist() == ["loaded", "empty", "(no class)"]
    data = line()
    del data["train_classes"]
    data["trains"][0].pop("class")
    assert class_table(parse_scenario(data), empty, trains) is None
