"""What the Plan page shows of a solved plan, as plain data (it draws nothing).

The page lays these out: which plans to offer and how they are named, the notes
above a plan, its metric rows, the validator's findings in words, and the names
of the tables' columns.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from datetime import datetime

import pandas as pd

from ..model.scenario import Scenario
from ..results.kpis import class_kpis, fmt_time
from .changes import scenario_diff
from .describe import plan_metrics
from .solving import scenario_of
from .text import md

#: the per-train table's columns as the page names them
TRAIN_COLUMNS = {
    "train": "Train",
    "status": "Status",
    "departs": "Departs",
    "late_min": "Late (min)",
    "finishes": "Finishes",
    "waiting_min": "Waiting (min)",
}
#: the KPIs per train class as the page names them
CLASS_COLUMNS = {
    "class": "Class",
    "trains": "Trains",
    "completed": "Completed",
    "loads": "Loads",
    "wait_min": "Waiting (min)",
    "late_departure_min": "Late departure (min)",
    "mean_delay_min": "Mean delay (min)",
}
#: the timetable's columns, in order, as the page names them
TIMETABLE_COLUMNS = {
    "train": "Train",
    "activity": "Activity",
    "resource": "On",
    "from_node": "From",
    "to_node": "To",
    "start": "Start",
    "end": "End",
    "duration_min": "Minutes",
}
#: metrics in one row of the page
PER_ROW = 7
#: on a slide the numbers are bigger (presentation CSS): fewer per row, so that a value
#: such as "1,468 min" is never cut off
PER_ROW_PRESENTED = 4
#: at most this many scenario changes are named above a plan
MAX_CHANGES = 8
ALL_TRAINS = "All trains"


def plan_label(plan: Mapping) -> str:
    """How a plan of this session is offered in a choice: its label and when it was solved."""
    return f"{plan['label']} · {plan['solved_at']}"


def violations_of(plan: Mapping) -> list[dict]:
    """The validator's findings on a plan (none for a clean plan)."""
    return (plan["summary"].get("validation") or {}).get("violations") or []


def plan_notes(
    plans: Sequence[Mapping], plan: Mapping, current_json: str, shift: datetime, present: bool
) -> list[str]:
    """The captions above a plan: what changed since the plan before it, and whether the
    scenario was edited since (not on a slide)."""
    notes = []
    earlier = [p for p in plans if p["id"] < plan["id"]]
    if earlier:
        diff = scenario_diff(
            scenario_of(earlier[-1]["scenario_json"]).model_dump(by_alias=True),
            scenario_of(plan["scenario_json"]).model_dump(by_alias=True),
            shift,
        )
        if diff:
            more = len(diff) - MAX_CHANGES
            notes.append(
                f"Changed since {earlier[-1]['label'].split(' ')[0]}: "
                + "; ".join(diff[:MAX_CHANGES])
                + (f"; … ({more} more)" if more > 0 else "")
            )
    if plan["scenario_json"] != current_json and not present:
        notes.append("The scenario has been edited since this plan was solved: solve again.")
    return notes


def per_row(present: bool) -> int:
    """How many metrics a row holds (fewer on a slide)."""
    return PER_ROW_PRESENTED if present else PER_ROW


def metric_rows(kpis: dict, summary: dict, present: bool) -> list[list[tuple[str, str, str]]]:
    """(label, value, hint) metrics in rows of `per_row(present)`: the operation, then the
    solver's account (not on a manager's slide)."""
    operation, solver = plan_metrics(kpis, summary)
    n = per_row(present)
    rows = []
    for group in (operation,) if present else (operation, solver):
        rows += [group[i : i + n] for i in range(0, len(group), n)]
    return rows


def finding_lines(violations: Sequence[Mapping], shift: datetime) -> list[str]:
    """Each validator finding as a markdown list line: kind, clock time and message."""
    return [
        f"- **{md(v['kind'])}** {fmt_time(v['start_min'], shift)}: {md(v['message'])}"
        for v in violations
    ]


def longest_minutes(per_train: pd.DataFrame) -> float:
    """The longest wait or delay in the per-train table (at least 1): its bars' full length."""
    return max(1.0, float(per_train[["waiting_min", "late_min"]].max().max() or 0))


def timetable_for(table: pd.DataFrame, pick: str | None) -> pd.DataFrame:
    """The timetable's columns, of one train or (`ALL_TRAINS`, None) of all."""
    if pick and pick != ALL_TRAINS:
        table = table[table["train"] == pick]
    return table[list(TIMETABLE_COLUMNS)]


def class_table(scenario: Scenario, schedule: pd.DataFrame, trains: pd.DataFrame):
    """The plan's KPIs per train class (`results.kpis.class_kpis`), None when the
    scenario has no classes (the table would repeat the plan's totals)."""
    if not scenario.train_classes:
        return None
    return class_kpis(scenario, schedule, trains)[list(CLASS_COLUMNS)]
