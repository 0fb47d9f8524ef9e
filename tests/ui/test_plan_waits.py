"""The Plan page explains its waits, as Live does (online.publish.explain on the plan)."""

from __future__ import annotations

from mineplan_core.model.generate import generate_scenario
from tests.ui.apptest import go, solve


def test_the_plan_page_says_why_each_train_waits(at):
    """A busy generated shift: a 'Why trains wait' table of every wait, in clock times
    and words."""
    shift = generate_scenario(trains=8, hours=3, step_min=1, loops=2, loadouts=2, seed=1,
                              interval_min=10)  # fmt: skip
    quick = shift.solver.model_copy(update={"method": "heuristic", "time_limit_s": 10})
    shift = shift.model_copy(update={"solver": quick})
    from mineplan_core.ui import state

    state.load(at.session_state, shift, "test")
    go(at, "Plan")
    solve(at)
    assert "Why trains wait" in [h.value for h in at.subheader]
    [table] = [d.value for d in at.dataframe if "Because of" in d.value.columns]
    assert len(table) > 0
    assert {"Train", "Waits at", "From", "Until", "Minutes", "Because of"} <= set(table.columns)
    assert table["From"].str.match(r"^\d\d:\d\d").all()
    assert "a train coming the other way" in set(table["Because of"])
