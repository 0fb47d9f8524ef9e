"""The Plan page's pieces without Streamlit: settings read from the scenario models,
notes above a plan, metric rows, findings in words; a session plan saved to the store."""

from __future__ import annotations

from datetime import datetime

import pandas as pd
import pytest
from pydantic import BaseModel, Field

from mineplan_core.model.scenario import Scenario, SolverSettings, Weights, load_scenario
from mineplan_core.ui import state
from mineplan_core.ui.fields import ABOVE, choices, defaults, number_field
from mineplan_core.ui.plan_view import (
    ALL_TRAINS,
    PER_ROW,
    TIMETABLE_COLUMNS,
    finding_lines,
    longest_minutes,
    metric_rows,
    plan_label,
    plan_notes,
    timetable_for,
)
from mineplan_core.ui.settings import METHODS, WEIGHTS
from mineplan_core.ui.solving import solve_cached

SHIFT = datetime(2024, 1, 1, 6, 0)


class Knob(BaseModel):
    """A model of one's own: the helper reads whatever the model says."""

    speed: float = Field(default=7.5, gt=2, description="How fast.")
    share: float = Field(default=0.25, ge=0)


def test_a_number_field_takes_default_bound_and_help_from_its_model():
    """Default, lower bound and description come from the field; a value overrides the
    default; `gt` is offered just above its bound; a scale applies to both numbers."""
    assert number_field(Knob, "speed") == {
        "min_value": 2 + ABOVE,
        "value": 7.5,
        "help": "How fast.",
    }
    assert number_field(Knob, "speed", 9, help="page words")["value"] == 9.0
    assert number_field(Knob, "share", scale=100, help="page words") == {
        "min_value": 0.0, "value": 25.0, "help": "page words",
    }  # fmt: skip


def test_the_plan_settings_follow_the_scenario_models():
    """The settings form's defaults, bounds and choices are the models' own: the method
    box offers exactly the model's methods, and every weight has a label."""
    assert number_field(Scenario, "time_step_min")["value"] == 5.0
    assert number_field(Scenario, "horizon_min")["min_value"] == pytest.approx(ABOVE)
    assert number_field(SolverSettings, "mip_rel_gap", scale=100)["min_value"] == 0.0
    assert choices(SolverSettings, "method") == list(METHODS)
    assert list(WEIGHTS) == list(defaults(Weights))
    assert defaults(Weights)["cancel"] == Weights().cancel
    assert number_field(Weights, "gamma")["help"] == Weights.model_fields["gamma"].description


def _plan(sc: Scenario, n: int, label: str) -> dict:
    ss: dict = {"plan_seq": n - 1}
    return state.add_plan(ss, sc, solve_cached(sc.to_json()), label=label)


@pytest.fixture(scope="module")
def two_plans() -> list[dict]:
    base = load_scenario(state.DATA / "paper_case2.json")
    changed = base.model_copy(update={"horizon_min": base.horizon_min + 30})
    return [_plan(base, 1, "before"), _plan(changed, 2, "after")]


def test_notes_name_what_changed_since_the_plan_before_and_a_later_edit(two_plans):
    """The newer plan's note names the horizon change since #1; a scenario edited since
    the plan says to solve again, except on a slide."""
    first, second = two_plans
    [changed] = plan_notes(two_plans, second, second["scenario_json"], SHIFT, present=False)
    assert changed.startswith("Changed since #1: ") and "horizon" in changed.lower()
    notes = plan_notes(two_plans, first, second["scenario_json"], SHIFT, present=False)
    assert notes == ["The scenario has been edited since this plan was solved: solve again."]
    assert plan_notes(two_plans, first, second["scenario_json"], SHIFT, present=True) == []
    assert plan_label(first) == f"#1 before · {first['solved_at']}"


def test_metric_rows_leave_the_solver_out_on_a_slide(two_plans):
    """Working: the operation's seven numbers, then the solver's; on a slide only the
    operation's, four to a row (bigger numbers; seven to a row cut "1,468 min" off)."""
    plan = two_plans[0]
    kpis = {"trains_completed": 2, "trains_cancelled": 0, "trains_en_route": 1,
            "loads_total": 2, "total_wait_min": 4.0, "mean_cycle_min": 30.0}  # fmt: skip
    working = metric_rows(kpis, plan["summary"], present=False)
    slide = metric_rows(kpis, plan["summary"], present=True)
    assert [len(r) for r in slide] == [4, PER_ROW - 4]
    assert slide[0][0] == ("Trains completed", "2", None)
    assert working[0] == slide[0] + slide[1] and "Objective" in [m[0] for m in working[1]]


def test_findings_and_timetable_and_bars():
    """A finding reads kind, clock time and message; the timetable keeps its columns for
    one train or all; the bars' scale is the longest minutes, at least one."""
    [line] = finding_lines([{"kind": "headway", "start_min": 30, "message": "too close"}], SHIFT)
    assert line == "- **headway** 06:30: too close"
    table = pd.DataFrame({c: ["a", "b"] for c in [*TIMETABLE_COLUMNS, "extra"]})
    table["train"] = ["T1", "T2"]
    assert timetable_for(table, "T2")["train"].tolist() == ["T2"]
    assert list(timetable_for(table, ALL_TRAINS).columns) == list(TIMETABLE_COLUMNS)
    assert longest_minutes(pd.DataFrame({"waiting_min": [0.0], "late_min": [0.0]})) == 1.0
    assert longest_minutes(pd.DataFrame({"waiting_min": [3.0], "late_min": [12.0]})) == 12.0


def test_a_session_plan_is_saved_with_its_scenario(two_plans, tmp_path):
    """A plan as the session keeps it is saved with its scenario version; saved again
    against that version it is the same version with a second plan."""
    from mineplan_core.store import Store
    from mineplan_core.ui.library import save_session_plan

    store = Store(f"sqlite:///{tmp_path / 'mineplan.db'}")
    plan = two_plans[0]
    ref = save_session_plan(store, plan, None)
    assert ref.version == 1 and ref.name == load_scenario(state.DATA / "paper_case2.json").name
    again = save_session_plan(store, plan, {"id": ref.id, "version": ref.version})
    assert again.version == 1
    saved = store.list_plans()
    assert [p.name for p in saved] == ["#1 before", "#1 before"]
    assert store.load_plan(saved[0].id).schedule.shape == plan["schedule"].shape
