"""The dashboard in Streamlit's AppTest: every page, edits, solving, comparing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from mineplan_core.model.generate import generate_scenario
from mineplan_core.ui.solving import solve_cached

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "app.py"
PAGES = {
    "Network": "pages/1_Network.py",
    "Trains": "pages/2_Trains.py",
    "Plan": "pages/3_Plan.py",
    "Compare": "pages/4_Compare.py",
}
NO_EDIT = {"edited_rows": {}, "added_rows": [], "deleted_rows": []}


@pytest.fixture
def at() -> AppTest:
    app = AppTest.from_file(str(APP), default_timeout=60).run()
    assert not app.exception
    return app


def go(at: AppTest, page: str) -> AppTest:
    at.switch_page(PAGES[page]).run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def load_case(at: AppTest, n: int) -> None:
    at.switch_page("pages/0_Scenario.py").run()
    at.selectbox(key="bundled_choice").set_value(f"Paper case {n}")
    at.button(key="load_bundled").click().run()
    assert at.session_state["scenario"].name.startswith(f"Paper test case {n}")


def editor_key(at: AppTest, table: str) -> str:
    keys = [e.key for e in at.data_editor if e.key and e.key.startswith(f"editor_{table}_")]
    assert len(keys) == 1, keys
    return keys[0]


def edit(at: AppTest, table: str, edited_rows: dict, **changes) -> AppTest:
    """Set a data editor's edit state, the way the browser sends it, and rerun."""
    at.session_state[editor_key(at, table)] = {**NO_EDIT, "edited_rows": edited_rows, **changes}
    at.run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def solve(at: AppTest) -> AppTest:
    [button] = [b for b in at.button if b.label == "Solve"]
    button.click().run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def charts(at: AppTest) -> dict[str, dict]:
    """Plotly figures on the page by key, as the JSON Streamlit sends the browser."""
    return {c.key: json.loads(c.proto.spec) for c in at.get("plotly_chart")}


def train_traces(fig: dict) -> list[str]:
    return [t["name"] for t in fig["data"] if t.get("meta") == "train"]


def metrics(at: AppTest) -> dict[str, str]:
    return {m.label: m.value for m in at.metric}


def texts(elements) -> str:
    return "\n".join(e.value for e in elements)


# --- every page ----------------------------------------------------------------------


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
    return {e.key.split("_")[1]: len(e.value) for e in at.data_editor}


@pytest.mark.parametrize("page", list(PAGES))
def test_every_page_loads_without_exception(at, page):
    """Each page renders, with the shared sidebar, what the bundled sample gives it: its
    tables on Network and Trains; on Plan and Compare, what to do first."""
    go(at, page)
    assert at.title[0].value == {"Compare": "Compare plans"}.get(page, page)
    assert any(t.label == "Presentation mode" for t in at.sidebar.toggle)
    if page == "Network":
        assert editor_rows(at) == {"nodes": 3, "links": 3, "possessions": 0}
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
        assert editor_rows(at) == {"nodes": 3, "links": 3, "possessions": 0}
    elif page == "Trains":
        assert editor_rows(at) == {"trains": 2}
    elif page == "Plan":
        [chooser] = [s for s in at.selectbox if s.label == "Show plan"]
        assert [o.split(" · ")[0] for o in chooser.options] == labels[::-1]
        assert at.subheader[0].value == labels[1]
        assert metrics(at)["Trains completed"] == "2"
    else:
        assert at.subheader[0].value == f"{labels[0]}  →  {labels[1]}"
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
    at.file_uploader(key="upload").set_value(("bad.json", bad.encode(), "application/json"))
    at.run()
    assert not at.exception
    error = texts(at.error)
    assert "bad.json" in error
    assert "links[0].run_min: Input should be greater than 0" in error
    assert "links[1].to: unknown node 'Q' (link 'L2')" in error
    assert at.session_state["scenario"].name == "Paper sample network"


def test_uploading_a_good_scenario_loads_it(at):
    """A valid upload becomes the current scenario."""
    s = generate_scenario(trains=3, hours=1, step_min=2, loops=1, loadouts=1, seed=2)
    upload = ("mine.json", s.to_json().encode(), "application/json")
    at.file_uploader(key="upload").set_value(upload).run()
    assert not at.error
    assert at.session_state["scenario"] == s
    assert at.session_state["source"] == "Uploaded: mine.json"


# --- editing -------------------------------------------------------------------------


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
    at.file_uploader(key="upload").set_value(("g.json", s.to_json().encode(), "text/json")).run()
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


# --- solving -------------------------------------------------------------------------


def test_solve_shows_kpis_and_one_trace_per_train(at):
    """Solve on case 2: KPIs, verdict, and all three diagrams with a trace per train."""
    load_case(at, 2)
    go(at, "Plan")
    assert "No plan yet" in texts(at.info)
    solve(at)
    m = metrics(at)
    assert (m["Trains completed"], m["Cancelled"], m["Validator"]) == ("2", "0", "OK")
    assert m["Objective"] == "25.0" and m["Gap"] == "0.00 %"
    assert "Optimal plan" in texts(at.success)
    figs = charts(at)
    assert set(figs) == {"time_distance", "time_space", "gantt"}
    for key in ("time_distance", "time_space", "gantt"):
        assert sorted(train_traces(figs[key])) == ["Mtest01", "Mtest02"], key
    labels = [b.label for b in at.download_button]
    assert labels[:2] == ["Schedule (CSV)", "Timetable (Excel)"]
    assert labels.count("HTML") == 4


def test_three_trains_three_traces(at):
    """Case 3 has three trains and the time-distance chart draws three."""
    load_case(at, 3)
    go(at, "Plan")
    solve(at)
    assert sorted(train_traces(charts(at)["time_distance"])) == ["Mtest01", "Mtest02", "Mtest03"]


def test_live_status_reports_and_same_solve_comes_from_cache(at):
    """The status box ends with the result; solving again unchanged is a cache hit."""
    solve_cached.clear()
    load_case(at, 4)
    go(at, "Plan")
    solve(at)
    assert at.status[0].label.startswith("Solved in")
    solve(at)
    assert at.status[0].label.startswith("Served from cache")
    first, second = at.session_state["plans"][-2:]
    assert (first["from_cache"], second["from_cache"]) == (False, True)
    assert first["schedule"].equals(second["schedule"])


def test_settings_reach_the_solver(at):
    """Method 'heuristic' and a time step chosen in the form are what gets solved."""
    load_case(at, 2)
    go(at, "Plan")
    at.selectbox[1].set_value("heuristic")
    solve(at)
    summary = at.session_state["plans"][-1]["summary"]
    assert summary["method"].startswith("heuristic")
    assert at.session_state["scenario"].solver.method == "heuristic"


def test_a_blocked_line_says_so_and_still_shows_the_plan(at):
    """A possession on the only way out for the whole horizon: the plan cancels or holds
    the train, the verdict says it is not all well, and the diagram is still drawn."""
    load_case(at, 1)
    go(at, "Network")
    edit(at, "possessions", {}, added_rows=[{"link": "A-B", "start_min": "06:00:00",
                                             "end_min": "06:20:00"}])  # fmt: skip
    assert not at.error
    go(at, "Plan")
    solve(at)
    m = metrics(at)
    assert m["Trains completed"] == "0"
    fig = charts(at)["time_distance"]
    assert any(t.get("meta") == "possession" for t in fig["data"])


def test_time_limited_solve_says_so_and_shows_the_best_plan(at):
    """A big scenario with a tiny time limit: 'time limit' in the verdict, plan drawn."""
    s = generate_scenario(trains=8, hours=4, step_min=1, loops=2, loadouts=2, seed=1)
    at.file_uploader(key="upload").set_value(("big.json", s.to_json().encode(), "text/json"))
    at.run()
    go(at, "Plan")
    at.number_input[2].set_value(0.05)  # time limit (s)
    solve(at)
    summary = at.session_state["plans"][-1]["summary"]
    assert summary["status"] in ("time_limit", "feasible")
    assert "Time limit reached" in texts(at.warning) or "not proven" in texts(at.warning)
    assert len(train_traces(charts(at)["time_distance"])) == 8


def test_late_departures_show_in_the_kpis_the_train_table_and_compare(at):
    """Case 4 with B-G closed 06:10-06:30: trains leave late though none waits on the
    way; the Plan page counts those minutes and never says nobody waits; Compare too."""
    load_case(at, 4)
    go(at, "Plan")
    solve(at)
    go(at, "Network")
    added = [{"link": "B-G", "start_min": "06:10:00", "end_min": "06:30:00"}]
    edit(at, "possessions", {}, added_rows=added)
    go(at, "Plan")
    at.number_input[1].set_value(60.0)  # horizon (min): room for every trip
    solve(at)
    plan = at.session_state["plans"][-1]
    sched = plan["schedule"]
    first = sched.groupby("train")["start_min"].min()
    asked = {t.id: t.depart_min for t in at.session_state["scenario"].trains}
    late = sum(max(0.0, first[t] - asked[t]) for t in first.index)
    assert late > 0  # the closure holds trains at their depots
    assert metrics(at)["Late departures"] == f"{late:g} min"
    shown = texts(at.markdown)
    assert "No train waits anywhere" not in shown and "Late departures: **" in shown
    table = at.dataframe[0].value
    assert table["late_min"].sum() == late
    go(at, "Compare")
    [row] = [r for r in at.dataframe if "KPI" in r.value.columns]
    kpis = row.value.set_index("KPI")
    assert kpis.loc["Late departures (min)", "Plan B"] == f"{late:g}"


# --- compare and presentation ----------------------------------------------------------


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
    [flash] = [s.value for s in at.success]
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
    parts = [e.value for kind in ("markdown", "caption", "success", "warning", "error", "info")
             for e in getattr(at, kind)]  # fmt: skip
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
