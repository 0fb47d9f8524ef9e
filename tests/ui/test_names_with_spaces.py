"""A node called `North Yard` is one name end to end: the Trains table's stops, the
solve, the plan (checked by the validator) and the exports."""

from __future__ import annotations

import io
import json

import openpyxl
import pandas as pd

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.results.validate import validate
from mineplan_core.results.writers import schedule_csv_bytes, timetable_excel_bytes
from mineplan_core.ui.tables import join_scenario, split_scenario, split_stops
from tests.helpers import ROOT_DATA
from tests.ui.apptest import edit, go, solve, texts, upload

YARD = "North Yard"


def spaced_case() -> dict:
    """Paper case 2 with its load-out G called `North Yard` and station B `Pit B 2`."""
    text = (ROOT_DATA / "paper_case2.json").read_text()
    data = json.loads(text)
    rename = {"G": YARD, "B": "Pit B 2"}
    for node in data["nodes"]:
        node["id"] = rename.get(node["id"], node["id"])
    for link in data["links"]:
        link["from"], link["to"] = (
            rename.get(link["from"], link["from"]),
            rename.get(link["to"], link["to"]),
        )
    for train in data["trains"]:
        train["depart_node"] = rename.get(train["depart_node"], train["depart_node"])
        train["stops"] = [rename.get(s, s) for s in train["stops"]]
    data["name"] = "Spaced names"
    return data


def test_stops_split_on_arrows_and_commas_only():
    """Spaces are part of a name; arrows and commas separate, spaces around them go."""
    assert split_stops("North Yard → A") == split_stops("North Yard,A") == [YARD, "A"]
    assert split_stops(" Pit B 2 ,  North Yard → A ") == ["Pit B 2", YARD, "A"]
    assert split_stops("B-G-loop → X") == ["B-G-loop", "X"]
    data = spaced_case()
    meta, tables = split_scenario(parse_scenario(data).model_dump(by_alias=True))
    back, _ = join_scenario(meta, tables)
    assert parse_scenario(back) == parse_scenario(data)


def test_a_stop_with_spaces_is_edited_solved_and_exported(at):
    """Upload the spaced scenario, type `Pit B 2 → North Yard` into a train's stops, solve: no
    problem, the validator passes the plan, and the schedule CSV and the Excel timetable
    carry `North Yard` whole."""
    upload(at, "spaced.json", json.dumps(spaced_case()).encode())
    assert at.session_state["scenario"].name == "Spaced names"
    go(at, "Trains")
    edit(at, "trains", {0: {"stops": "Pit B 2 → North Yard"}, 1: {"stops": "Pit B 2, A"}})
    assert not at.error, texts(at.error)
    scenario = at.session_state["scenario"]
    assert [t.stops for t in scenario.trains] == [["Pit B 2", YARD], ["Pit B 2", "A"]]
    go(at, "Plan")
    solve(at)
    assert not at.error, texts(at.error)
    plan = at.session_state["plans"][-1]
    assert plan["summary"]["status"] in ("optimal", "feasible", "time_limit")
    report = validate(parse_scenario(plan["scenario_json"]), plan["schedule"], plan["trains"])
    assert report.ok, report
    places = set(plan["schedule"]["from_node"]) | set(plan["schedule"]["to_node"])
    assert {YARD, "Pit B 2"} <= places
    csv = pd.read_csv(io.BytesIO(schedule_csv_bytes(plan["schedule"])))
    assert {YARD, "Pit B 2"} <= set(csv["from_node"]) | set(csv["to_node"])
    book = openpyxl.load_workbook(
        io.BytesIO(
            timetable_excel_bytes(
                parse_scenario(plan["scenario_json"]), plan["schedule"], plan["trains"],
                plan["summary"],
            )
        )
    )  # fmt: skip
    cells = {str(c.value) for ws in book for row in ws.iter_rows() for c in row if c.value}
    assert any(YARD in c for c in cells)


def test_a_node_id_with_a_separator_is_named_on_the_nodes_table(at):
    """A node renamed `Pit, North` could not be written as a stop: the Nodes table's row
    says why, and the last valid scenario stays."""
    upload(at, "spaced.json", json.dumps(spaced_case()).encode())
    go(at, "Network")
    edit(at, "nodes", {0: {"id": "Pit, North"}})
    assert (
        "Nodes row 1 (Pit, North), id: must not contain '→' or ',' (they separate the "
        "stops in the Trains table)"
    ) in texts(at.error)
    assert at.session_state["scenario"].nodes[0].id == "A"
