"""The dashboard in AppTest: every page, with and without plans; loading, generating and
uploading scenarios."""

from __future__ import annotations

import json

import pytest
from streamlit.testing.v1 import AppTest

from mineplan_core.model.generate import generate_scenario
from tests.ui.apptest import PAGES, charts, go, load_case, metrics, shown, solve, texts, upload


def test_home_page_shows_the_bundled_sample_and_its_map(at):
    """The app opens on the Scenario page with the sample: its size and network map."""
    assert at.title[0].value == "Plan the next shift"
    m = metrics(at)
    assert (m["Nodes"], m["Links"], m["Trains"], m["Time steps"]) == ("3", "3", "1", "4")
    [fig] = charts(at).values()
    assert {t.get("meta") for t in fig["data"]} >= {"main", "siding", "station", "loadout"}
    assert [b.label for b in at.download_button] == ["Download scenario JSON"]


def editor_rows(at: AppTest) -> dict[str, int]:
    """Rows of each data editor on the page, by table."""
    # keys are editor_<table>_<version>_<rev>_<tag>; a table's name may hold "_"
    return {e.key.removeprefix("editor_").rsplit("_", 3)[0]: len(e.value) for e in at.data_editor}


@pytest.mark.parametrize("page", list(PAGES))
def test_every_page_loads_without_exception(at, page):
    """Each page renders, with the shared sidebar, what the bundled sample gives it: its
    tables on Network and Trains; on Plan and Compare, what to do first."""
    go(at, page)
    assert at.title[0].value == {"Compare": "Compare plans"}.get(page, page)
    assert any(t.label == "Presentation mode" for t in at.sidebar.toggle)
    if page == "Network":
        assert editor_rows(at) == {
            "nodes": 3, "links": 3, "classes": 0, "class_links": 0, "possessions": 0
        }  # fmt: skip
    elif page == "Trains":
        assert editor_rows(at) == {"trains": 1}
    elif page == "Plan":
        assert "No plan yet" in texts(at.info)
        assert [b.label for b in at.button if b.label == "Solve"] == ["Solve"]
    else:
        assert "Solve at least two plans" in texts(at.info)


@pytest.mark.parametrize("page", ["Network", "Trains", "Plan", "Compare"])
def test_every_page_loads_with_solved_plans(at, page):
    """With two solved plans of paper case 2 each page shows them: its two trains, the
    plan chooser newest first with the plan's KPIs, and Compare's #1 -> #2 table."""
    load_case(at, 2)
    go(at, "Plan")
    solve(at)
    solve(at)
    go(at, page)
    labels = [p["label"] for p in at.session_state["plans"]]
    assert labels == ["#1 Paper test case 2 (Table 3)", "#2 Paper test case 2 (Table 3)"]
    if page == "Network":
        assert editor_rows(at) == {
            "nodes": 3, "links": 3, "classes": 0, "class_links": 0, "possessions": 0
        }  # fmt: skip
    elif page == "Trains":
        assert editor_rows(at) == {"trains": 2}
    elif page == "Plan":
        [chooser] = [s for s in at.selectbox if s.label == "Show plan"]
        assert [o.split(" · ")[0] for o in chooser.options] == labels[::-1]
        assert shown(at.subheader[0].value) == labels[1]
        assert metrics(at)["Trains completed"] == "2"
    else:
        assert shown(at.subheader[0].value) == f"{labels[0]}  →  {labels[1]}"
        assert "Same scenario and settings in A and B." in texts(at.markdown)
        assert {"Trains completed", "Objective"} <= set(at.dataframe[0].value["KPI"])


def test_loading_paper_case_2(at):
    """Load switches the scenario; the sidebar and the train list follow."""
    load_case(at, 2)
    assert "Paper test case 2" in texts(at.sidebar.markdown)
    assert "Mtest02: G → B" in texts(at.markdown)


def test_generate_a_scenario(at):
    """The generator form builds a scenario with the chosen number of trains."""
    at.number_input(key="gen_trains").set_value(4)
    at.number_input(key="gen_hours").set_value(2.0)
    [submit] = [b for b in at.button if b.label == "Generate"]
    submit.click().run()
    assert not at.exception
    s = at.session_state["scenario"]
    assert len(s.trains) == 4 and s.horizon_min == 120


def test_uploading_a_broken_scenario_lists_its_problems_and_keeps_the_current_one(at):
    """A bad upload is an error naming each field, never a traceback; nothing changes."""
    links = [
        {"id": "L1", "from": "A", "to": "A2", "run_min": -1},
        {"id": "L2", "from": "A", "to": "Q", "run_min": 3},
    ]
    nodes = [{"id": "A", "kind": "station"}, {"id": "A2", "kind": "station"}]
    bad = json.dumps({"nodes": nodes, "links": links})
    upload(at, "bad.json", bad.encode())
    assert not at.exception
    error = texts(at.error)
    assert "bad.json" in error
    assert "links[0].run_min: Input should be greater than 0" in error
    assert "links[1].to: unknown node 'Q' (link 'L2')" in error
    assert at.session_state["scenario"].name == "Paper sample network"


def test_uploading_a_good_scenario_loads_it(at):
    """A valid upload becomes the current scenario."""
    s = generate_scenario(trains=3, hours=1, step_min=2, loops=1, loadouts=1, seed=2)
    upload(at, "mine.json", s.to_json().encode())
    assert not at.error
    assert at.session_state["scenario"] == s
    assert at.session_state["source"] == "Uploaded: mine.json"
