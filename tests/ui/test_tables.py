"""Scenario <-> the dashboard's editable tables, problem locations, clock times."""

from __future__ import annotations

from datetime import datetime, time
from pathlib import Path

import pandas as pd
import pytest

from mineplan_core.model.scenario import ScenarioError, load_scenario, parse_scenario
from mineplan_core.ui import state
from mineplan_core.ui.fill import fill_shift, next_train_ids
from mineplan_core.ui.tables import (
    as_time,
    from_clock,
    join_scenario,
    locate_problems,
    minutes_of,
    split_scenario,
    split_stops,
    to_clock,
)

DATA = Path(__file__).resolve().parents[2] / "data"
SHIFT = datetime(2026, 3, 1, 22, 0)


def case(n: int = 2):
    return load_scenario(DATA / f"paper_case{n}.json")


def problems_of(meta, tables):
    data, rows = join_scenario(meta, tables)
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    return locate_problems(err.value.problems, tables, rows)


def test_tables_round_trip_to_the_same_scenario():
    """split then join gives back the very scenario (stops as text in between)."""
    s = case(3)
    meta, tables = split_scenario(s.model_dump(by_alias=True))
    assert tables["trains"]["stops"].tolist() == ["G", "B", "G"]
    assert list(tables["links"].columns) == [
        "id", "from", "to", "kind", "capacity", "run_min", "run_min_back"
    ]  # fmt: skip
    data, _ = join_scenario(meta, tables)
    assert parse_scenario(data) == s


def test_empty_cells_take_defaults_and_empty_rows_are_skipped():
    """A cleared optional cell falls back to its default; an all-empty added row is no
    item yet (no errors while the user is still typing it in)."""
    meta, tables = split_scenario(case(2).model_dump(by_alias=True))
    links = tables["links"].copy()
    links.loc[0, "run_min_back"] = None
    links.loc[len(links)] = [None] * len(links.columns)
    data, rows = join_scenario(meta, {**tables, "links": links})
    s = parse_scenario(data)
    assert s.link("A-B").run_min_back is None and len(s.links) == 3
    assert rows["links"] == [0, 1, 2]


def test_problems_name_the_table_row_item_and_column():
    """links[1].run_min -> 'Links row 2 (B-G), run (min): ...'; rows count table rows
    even when an empty row before was skipped."""
    meta, tables = split_scenario(case(2).model_dump(by_alias=True))
    links = tables["links"].copy()
    links.loc[1, "run_min"] = 0
    empty = pd.DataFrame([[None] * len(links.columns)], columns=links.columns)
    links = pd.concat([empty, links], ignore_index=True)  # an empty first row
    [p] = problems_of(meta, {**tables, "links": links})
    assert (p.table, p.row, p.field) == ("links", 2, "run_min")
    assert p.text == "Links row 3 (B-G), run (min): Input should be greater than 0"


def test_cross_check_problems_are_placed_too():
    """An unknown node and a duplicate id land on their row and their table."""
    meta, tables = split_scenario(case(2).model_dump(by_alias=True))
    links = tables["links"].copy()
    links.loc[2, "to"] = "Q"
    links.loc[1, "id"] = "A-B"
    texts = [p.text for p in problems_of(meta, {**tables, "links": links})]
    assert "Links: duplicate id 'A-B'" in texts
    assert "Links row 3 (B-G-loop), to: unknown node 'Q' (link 'B-G-loop')" in texts


def test_scenario_level_problems_stay_general():
    """A horizon shorter than a step is not a table's problem."""
    meta, tables = split_scenario(case(2).model_dump(by_alias=True))
    [p] = [p for p in problems_of({**meta, "horizon_min": 1}, tables) if p.table is None]
    assert p.field == "horizon_min" and "shorter than one time step" in p.text


def test_stop_problems_name_the_stop():
    """trains[0].stops[1] is the train's second stop."""
    meta, tables = split_scenario(case(2).model_dump(by_alias=True))
    trains = tables["trains"].copy()
    trains.loc[0, "stops"] = "G, Q"
    [p] = problems_of(meta, {**tables, "trains": trains})
    assert p.text == "Trains row 1 (Mtest01), stops (stop 2): unknown node 'Q' (train 'Mtest01')"


def test_stops_text_forms():
    """Commas and arrows separate stops; spaces belong to a name (tests/ui/
    test_names_with_spaces.py takes one through the solve)."""
    assert split_stops("G, A") == split_stops("G → A") == split_stops(" G  ,A ") == ["G", "A"]
    assert split_stops("B-G-loop,X") == ["B-G-loop", "X"]
    assert split_stops("G A") == ["G A"]


def test_clock_times_wrap_past_midnight():
    """From a 22:00 shift start, 01:30 is 210 minutes on; and back again."""
    assert minutes_of(time(1, 30), SHIFT) == 210
    assert minutes_of(time(22, 0), SHIFT) == 0
    meta, tables = split_scenario(case(3).model_dump(by_alias=True))
    shown = to_clock("trains", tables["trains"], SHIFT)
    assert shown["depart_min"].tolist() == [time(22, 0), time(22, 10), time(22, 0)]
    back = from_clock("trains", shown, SHIFT)
    assert back["depart_min"].tolist() == tables["trains"]["depart_min"].tolist()


def test_clock_text_as_the_browser_sends_it():
    """'06:05', '06:05:00' and ISO date-times read as clock times; other text does not."""
    assert as_time("06:05") == as_time("06:05:00") == time(6, 5)
    assert as_time("2026-03-01T06:05:00.000") == time(6, 5)
    assert as_time("25:00") is None and as_time("30") is None


def test_fill_shift_alternates_depots_and_loadouts():
    """N trains every interval, depots in turn, load-outs in turn, cycles repeated."""
    df = fill_shift(4, 15, 30, ["A", "Z"], ["G1", "G2"], cycles=2, existing_ids=["T01"])
    assert df["id"].tolist() == ["T02", "T03", "T04", "T05"]
    assert df["depart_min"].tolist() == [30, 45, 60, 75]
    assert df["depart_node"].tolist() == ["A", "Z", "A", "Z"]
    assert df["stops"].tolist()[:2] == ["G1 → A → G2 → A", "G2 → Z → G1 → Z"]
    with pytest.raises(ValueError):
        fill_shift(2, 10, 0, [], ["G"])
    assert next_train_ids(["T01", "T03"], 2) == ["T02", "T04"]


def test_session_state_keeps_invalid_edits_and_the_last_valid_scenario():
    """set_table stores any edit; only a valid one replaces the scenario."""
    ss: dict = {}
    state.load(ss, case(2), "test")
    links = ss["tables"]["links"].copy()
    links.loc[0, "capacity"] = 0
    assert not state.set_table(ss, "links", links)
    assert ss["scenario"].link("A-B").capacity == 2
    assert ss["tables"]["links"].loc[0, "capacity"] == 0
    assert [p.field for p in state.problems_for(ss, "links")] == ["capacity"]
    links.loc[0, "capacity"] = 4
    assert state.set_table(ss, "links", links)
    assert ss["scenario"].link("A-B").capacity == 4 and not ss["problems"]


def test_editor_base_is_fixed_while_its_key_lives():
    """The editor's input table changes only when its key is new or was dropped."""
    ss: dict = {}
    state.load(ss, case(2), "test")
    key, base = state.editor_base(ss, "links", lambda df: df)
    ss[key] = {"edited_rows": {}}  # Streamlit registers the widget
    edited = base.copy()
    edited.loc[0, "capacity"] = 5
    state.set_table(ss, "links", edited)
    again_key, again = state.editor_base(ss, "links", lambda df: df)
    assert again_key == key and again["capacity"].tolist()[0] == 2  # not re-based
    del ss[key]  # the user went to another page
    _, rebased = state.editor_base(ss, "links", lambda df: df)
    assert rebased["capacity"].tolist()[0] == 5
