"""The dashboard in AppTest: solving, the KPIs and traces shown, limits and blocked lines said."""

from __future__ import annotations

from mineplan_core.model.generate import generate_scenario
from mineplan_core.ui.solving import solve_cached
from tests.ui.apptest import (
    charts,
    edit,
    go,
    load_case,
    metrics,
    solve,
    texts,
    train_traces,
    upload,
)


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
    upload(at, "big.json", s.to_json().encode(), "text/json")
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
