"""The dashboard in AppTest: editing tables, named problems, edits kept and reaching the solver."""

from __future__ import annotations

import json

from mineplan_core.model.generate import generate_scenario
from tests.ui.apptest import edit, editor_key, go, load_case, solve, texts, upload


def test_a_bad_cell_names_its_row_and_field_and_other_edits_stay(at):
    """An invalid edit is reported by table row and column; the valid scenario stays the
    last good one, and the user's other edit is kept until the bad cell is fixed."""
    load_case(at, 2)
    go(at, "Network")
    edit(at, "links", {0: {"capacity": 3}, 1: {"run_min": 0}})
    error = texts(at.error)
    assert "Links row 2 (B-G), run (min): Input should be greater than 0" in error
    assert at.session_state["scenario"].link("A-B").capacity == 2  # last valid version
    assert at.session_state["tables"]["links"]["capacity"].tolist()[0] == 3  # edit kept
    assert "problem" in texts(at.sidebar.warning)
    edit(at, "links", {0: {"capacity": 3}, 1: {"run_min": 12}})
    assert not at.error
    s = at.session_state["scenario"]
    assert (s.link("A-B").capacity, s.link("B-G").run_min) == (3, 12)


def test_text_in_a_number_cell_is_a_named_problem_and_the_last_value_stays(at):
    """'abc' typed as B-G's capacity is named by row and column; the scenario keeps
    capacity 2 (no silent default of 1) and the typed text stays in the table."""
    load_case(at, 4)
    go(at, "Network")
    edit(at, "links", {1: {"capacity": "abc"}})
    assert "Links row 2 (B-G), capacity:" in texts(at.error)
    assert at.session_state["scenario"].link("B-G").capacity == 2
    assert at.session_state["tables"]["links"]["capacity"].tolist()[1] == "abc"
    edit(at, "links", {1: {"capacity": "3"}})
    assert not at.error and at.session_state["scenario"].link("B-G").capacity == 3


def listed(elements) -> int:
    """Problem lines ("- ...") in the page's error and warning boxes."""
    return sum(line.startswith("- ") for e in elements for line in e.value.splitlines())


def test_the_sidebar_counts_the_problems_each_editing_page_lists(at):
    """Problems on two pages: the sidebar's count is the number of problems the Network
    page and the Trains page each list (their own and the other page's)."""
    load_case(at, 2)
    go(at, "Network")
    edit(at, "links", {1: {"run_min": 0}})
    go(at, "Trains")
    edit(at, "trains", {0: {"stops": "Q"}})
    [warning] = [w.value for w in at.sidebar.warning]
    count = int(warning.split()[0])
    assert count == 2 == len(at.session_state["problems"])
    assert listed([*at.error, *at.warning]) == count
    go(at, "Network")
    assert listed([*at.error, *at.warning]) == count
    assert "On the **Trains** page" in texts(at.warning)


def test_a_problem_found_twice_is_counted_once(at, monkeypatch):
    """The same sentence from two checks is one problem in the session's list (which
    the sidebar counts and the pages show); different ones all stay."""
    from mineplan_core.model.scenario import ScenarioError
    from mineplan_core.ui import state

    said = ["trains[0].stops[0]: 'Q' is not reachable from 'A'"] * 2
    said.append("links[1].run_min: Input should be greater than 0")

    def parse(_data):
        raise ScenarioError(said)

    monkeypatch.setattr(state, "parse_scenario", parse)
    ss = {"meta": at.session_state["meta"], "tables": at.session_state["tables"]}
    assert not state.rebuild(ss)
    assert [p.table for p in ss["problems"]] == ["trains", "links"]


def test_edits_survive_a_visit_to_another_page(at):
    """Streamlit forgets an editor's state off its page; the edited table does not."""
    load_case(at, 2)
    go(at, "Network")
    edit(at, "links", {2: {"capacity": 2}})
    go(at, "Trains")
    go(at, "Network")
    assert at.session_state["scenario"].link("B-G-loop").capacity == 2
    shown = at.data_editor(key=editor_key(at, "links")).value["capacity"].tolist()
    assert shown == ["2", "2", "2"]  # number cells are text cells (a non-number is named)


def test_a_link_edit_reaches_the_solver(at):
    """A slower A-B (10 min instead of 5) is what the next Solve plans with."""
    load_case(at, 2)
    go(at, "Network")
    edit(at, "links", {0: {"run_min": 10}})
    go(at, "Plan")
    solve(at)
    plan = at.session_state["plans"][-1]
    ab = plan["schedule"].query("train == 'Mtest01' and resource == 'A-B'")
    assert (ab["end_min"] - ab["start_min"]).tolist() == [10]
    assert json.loads(plan["scenario_json"])["links"][0]["run_min"] == 10


def test_a_train_edit_reaches_the_solver(at):
    """Sending Mtest02 on to A (stops 'A' instead of 'B') puts it on link A-B."""
    load_case(at, 2)
    go(at, "Trains")
    edit(at, "trains", {1: {"stops": "A"}})
    assert not at.error
    go(at, "Plan")
    solve(at)
    schedule = at.session_state["plans"][-1]["schedule"]
    assert "A-B" in set(schedule.query("train == 'Mtest02'")["resource"])


def test_an_unknown_stop_is_reported_on_its_train_row(at):
    """A stop that is no node names the train's row and stop, as a message."""
    load_case(at, 2)
    go(at, "Trains")
    edit(at, "trains", {0: {"stops": "Q"}})
    assert "Trains row 1 (Mtest01), stops (stop 1): unknown node 'Q'" in texts(at.error)


def test_added_and_deleted_train_rows(at):
    """Rows added in the editor become trains; deleted rows go."""
    load_case(at, 2)
    go(at, "Trains")
    added = [{"id": "X9", "depart_node": "A", "depart_min": "06:05:00", "stops": "G"}]
    edit(at, "trains", {}, added_rows=added, deleted_rows=[0])
    assert not at.error
    trains = at.session_state["scenario"].trains
    assert [t.id for t in trains] == ["Mtest02", "X9"]
    assert trains[1].depart_min == 5  # 06:05 with the shift starting 06:00


def test_fill_a_shift_creates_cycling_trains(at):
    """The helper makes N trains at the interval, alternating depots and load-outs."""
    s = generate_scenario(trains=1, hours=3, step_min=1, loops=1, loadouts=2, seed=0)
    upload(at, "g.json", s.to_json().encode(), "text/json")
    go(at, "Trains")
    at.number_input(key="fill_n").set_value(5)
    at.number_input(key="fill_interval").set_value(20.0)
    at.number_input(key="fill_cycles").set_value(2)
    at.multiselect(key="fill_depots").set_value(["A", "Z"])
    [submit] = [b for b in at.button if b.label == "Create trains"]
    submit.click().run()
    assert not at.exception and not at.error
    trains = at.session_state["scenario"].trains
    assert [t.depart_min for t in trains] == [0, 20, 40, 60, 80]
    assert [t.depart_node for t in trains] == ["A", "Z", "A", "Z", "A"]
    assert trains[0].stops == ["G1", "A", "G2", "A"]
