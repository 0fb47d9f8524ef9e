"""A plan executed by the shift simulator without re-planning: what the railway does
with one published plan (an offline plan, say) and the disturbances.

With no disturbance, a valid plan is executed exactly (`booking.py`): the executed
rows are the plan's rows.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import pandas as pd

from ...model.scenario import Scenario
from ...results.validate import ValidationReport, validate
from ..state import actions_of, hold_points, moves_of
from .simulator import ShiftSimulator


@dataclass(frozen=True)
class Execution:
    """The executed shift: its schedule, the trains' outcome, its validation against
    the scenario with the possessions that happened, and the movements held back."""

    executed: pd.DataFrame
    trains: pd.DataFrame
    validation: ValidationReport
    held_back: pd.DataFrame


def execute_plan(
    scenario: Scenario,
    schedule: pd.DataFrame,
    events: list | None = None,
    cancelled: Iterable[str] = (),
) -> Execution:
    """Publish `schedule` (schedule columns, minutes; `cancelled`: the trains the plan
    cancels) once and run the whole shift."""
    sim = ShiftSimulator(scenario, events)
    holds, g = hold_points(scenario), scenario.time_step_min
    actions = {t: actions_of(moves_of(rows, g), holds) for t, rows in schedule.groupby("train")}
    sim.publish(actions, cancelled)
    sim.advance(scenario.n_steps + 1)
    executed, trains = sim.executed(), sim.trains_table()
    report = validate(sim.executed_scenario(), executed, trains)
    return Execution(executed, trains, report, sim.held_back())
