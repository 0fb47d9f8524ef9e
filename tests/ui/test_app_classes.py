"""The dashboard in AppTest with train classes (issue 21): the Classes editors on
Network, a class, priority and hold on Trains, clock times in the hold, the table per
class on Plan."""

from __future__ import annotations

from mineplan_core.model.scenario import Stop
from tests.ui.apptest import edit, go, load_case, solve, texts


def test_classes_from_network_reach_the_trains_and_the_plan(at):
    load_case(at, 2)
    go(at, "Network")
    edit(at, "classes", {}, added_rows=[{"id": "loaded", "run_factor": "1.4"}])
    edit(at, "class_links", {}, added_rows=[{"class": "loaded", "link": "B-G", "run_min": "12"}])
    assert not at.error
    [cls] = at.session_state["scenario"].train_classes
    assert (cls.id, cls.run_factor, cls.links[0].run_min) == ("loaded", 1.4, 12)
    go(at, "Trains")
    # the sample's shift starts 06:00: the hold's clock time is minute 5 of the horizon
    edit(at, "trains", {0: {"stops": "B (after 06:05, dwell 5) → G", "class": "loaded",
                            "priority": "2"}})  # fmt: skip
    assert not at.error
    t = at.session_state["scenario"].trains[0]
    assert (t.class_, t.priority) == ("loaded", 2)
    assert t.stop_rules[0] == Stop(node="B", earliest_min=5, dwell_min=5)
    assert at.session_state["tables"]["trains"].loc[0, "stops"] == "B (after 5, dwell 5) → G"
    go(at, "Plan")
    solve(at)
    assert "By train class" in [h.value for h in at.subheader]
    [table] = [t for t in at.table if "Late departure (min)" in t.value.columns]
    assert table.value["Class"].tolist() == ["loaded", "(no class)"]


def test_a_bad_class_cell_is_named_on_network_and_the_plan_has_no_class_table(at):
    load_case(at, 2)
    go(at, "Network")
    edit(at, "classes", {}, added_rows=[{"id": "loaded", "delay_weight": "-1"}])
    assert "Classes row 1 (loaded), delay weight: Input should be greater than 0" in texts(at.error)
    go(at, "Plan")
    solve(at)  # refused: the scenario has problems
    assert "By train class" not in [h.value for h in at.subheader]
