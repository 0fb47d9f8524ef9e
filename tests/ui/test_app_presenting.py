"""The dashboard in AppTest: comparing plans and presentation mode."""

from __future__ import annotations

import json

import pytest
from streamlit.testing.v1 import AppTest

from tests.ui.apptest import (
    PAGES,
    charts,
    edit,
    go,
    load_case,
    metrics,
    shown,
    solve,
    texts,
    train_traces,
)


def test_compare_shows_what_changed_and_both_diagrams_on_the_same_axes(at):
    """Two plans, a siding edit between them: the diff, KPI deltas, equal axes."""
    load_case(at, 3)
    go(at, "Plan")
    solve(at)
    go(at, "Network")
    edit(at, "links", {2: {"capacity": 2}})
    go(at, "Plan")
    solve(at)
    assert "Changed since #1: Links B-G-loop · capacity: 1 → 2" in texts(at.caption)
    go(at, "Compare")
    assert "Links B-G-loop · capacity: 1 → 2" in texts(at.markdown)
    assert metrics(at)["Trains completed"] == "3"
    figs = charts(at)
    a, b = figs["compare_a"], figs["compare_b"]
    assert len(train_traces(a)) == len(train_traces(b)) == 3
    for axis in ("xaxis", "yaxis"):
        assert a["layout"][axis]["range"] == b["layout"][axis]["range"]


def test_compare_draws_plan_b_without_its_removed_siding_full_width_with_named_columns(at):
    """Plan B without the siding B-G-loop: B's chart has no trace, panel or label of it;
    both charts take the page's width (not two narrow columns); every column of the KPI
    table has a name and a value in every row."""
    load_case(at, 3)
    go(at, "Plan")
    solve(at)
    go(at, "Network")
    edit(at, "links", {}, deleted_rows=[2])
    go(at, "Plan")
    solve(at)
    go(at, "Compare")
    figs = charts(at)
    assert "B-G-loop" in json.dumps(figs["compare_a"])
    assert "B-G-loop" not in json.dumps(figs["compare_b"])
    assert not [c for c in at.columns if c.get("plotly_chart")]
    [table] = [d.value for d in at.dataframe if "KPI" in d.value.columns]
    assert all(str(c).strip() for c in table.columns)
    assert table.replace("", None).notna().all().all()
    assert "B better" in " ".join(table["Change B − A"]) or "A better" in " ".join(
        table["Change B − A"]
    )


def test_scenario_words_one_train_and_a_generated_name_said_once(at):
    """The sample's one train is '1 train'; a generated scenario is announced by its
    name once ('Loaded Generated: 1 train, …'), never 'Generated Generated'."""
    assert "· 1 train ·" in texts(at.sidebar.caption)
    at.number_input(key="gen_trains").set_value(1)
    [submit] = [b for b in at.button if b.label == "Generate"]
    submit.click().run()
    [flash] = [shown(s.value) for s in at.success]
    assert flash.startswith("Loaded Generated: 1 train, ") and "Generated Generated" not in flash


def test_compare_with_one_plan_explains_what_to_do(at):
    """With fewer than two plans the Compare page says how to make a what-if."""
    go(at, "Compare")
    assert "Solve at least two plans" in texts(at.info)


def test_presentation_mode_hides_editing_and_enlarges_figures(at):
    """Presentation mode: no editors, no Solve form, bigger figures; off again on Exit."""
    load_case(at, 2)
    go(at, "Plan")
    solve(at)
    normal = charts(at)["time_distance"]["layout"]["height"]
    at.sidebar.toggle[0].set_value(True).run()
    assert at.session_state["presentation"]
    assert not [b for b in at.button if b.label == "Solve"]
    assert charts(at)["time_distance"]["layout"]["height"] > normal
    go(at, "Network")
    assert not at.data_editor
    at.button(key="exit_presentation").click().run()
    assert not at.session_state["presentation"] and at.data_editor


SOLVER_WORDS = ("objective", "bound", "gap", "solve again", "heuristic", "mip", "solver")


def shown_words(at: AppTest) -> str:
    """Every text on the page a viewer reads (markdown, captions, boxes, metrics)."""
    kinds = ("markdown", "caption", "success", "warning", "error", "info")
    parts = [shown(e.value) for kind in kinds for e in getattr(at, kind)]
    parts += [f"{m.label} {m.value}" for m in at.metric]
    return "\n".join(parts).lower()


@pytest.mark.parametrize("page", ["Plan", "Compare"])
def test_presentation_mode_shows_no_solver_internals(at, page):
    """A manager's slides of Plan and Compare say nothing of objective, bound, gap,
    method or 'solve again', and Plan leaves the model's time-space view out."""
    load_case(at, 3)
    go(at, "Plan")
    solve(at)
    go(at, "Network")
    edit(at, "links", {2: {"capacity": 2}})  # plan 1 is now out of date: no "solve again"
    go(at, "Plan")
    solve(at)
    go(at, page)
    normal = shown_words(at)
    assert any(w in normal for w in SOLVER_WORDS)  # they are there when working
    at.session_state["presentation"] = True
    go(at, page)
    words = shown_words(at)
    for w in SOLVER_WORDS:
        assert w not in words, (w, words)
    if page == "Plan":
        assert set(charts(at)) == {"time_distance", "gantt"}
        assert "checked independently: no conflicts" in words
    else:
        [table] = [t.value for t in at.table]
        assert not {"Objective", "Bound", "Gap (%)", "Solve time (s)"} & set(table["KPI"])


@pytest.mark.parametrize("page", ["Scenario", *PAGES])
def test_every_page_loads_in_presentation_mode_without_editing_controls(at, page):
    """On a slide no page has an editor, an upload or a Solve button, and none fails."""
    load_case(at, 2)
    go(at, "Plan")
    solve(at)
    solve(at)
    at.session_state["presentation"] = True
    if page == "Scenario":
        at.switch_page("pages/0_Scenario.py").run()
    else:
        go(at, page)
    assert not at.exception and at.title
    assert not at.data_editor and not at.file_uploader
    assert not [b for b in at.button if b.label in ("Solve", "Load", "Generate")]
    assert [b.label for b in at.button] == ["Exit presentation"]
