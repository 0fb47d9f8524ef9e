"""The independent validator: replay a timetable against its scenario.

This is the planner's "second opinion". It reads a schedule (one row per
occupation, columns `SCHEDULE_COLUMNS`) and, where given, the trains' statuses
(`trains.csv`), and lists every rule they break, using nothing but the scenario
models and the contract's columns: no time-space network, no formulation, no
solver. Rules and the meaning of time follow the planner's model:

* the plan runs from 0 to the scenario's `plan_end_min` (the last whole step of
  the horizon); no row lies outside it;
* a run occupies its link during [start, end) (half-open); so does a load row
  the load-out's loader, and a possession its link;
* a train *visits* a node from arrival to departure, the closed interval
  [arrive, depart]; a pass-through is the single instant [t, t]. Its first visit
  starts at its first row's start, its last visit ends at its last row's end;
* legs depart_node -> stops[0] -> stops[1] ...; a leg arriving at a load-out
  ends on arrival, the next leg queues (`wait`), loads (`load`) and leaves;
  within a leg a train never comes back to a node (it turns only at its stops);
* every train runs and loads in its own class's times (`Scenario.run_min`,
  `Scenario.loading_min`), leaves no stop before its hold (`earliest_min`) and
  stands at each stop at least its `dwell_min`;
* a journey ends at its last stop (completed), at the plan's end (en route: a
  run cut off there has an empty `to_node`), or, cancelled, at a station.

Each family of rules is one checker, named `check_<family>` as the formulation's
constraint families are `add_<family>`: `single_rows.py` per row, `journeys.py`
and `ending.py` per train, `resources.py` over all trains; `replay.py` holds what
they share. A violation naming several trains joins their ids with commas.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import pandas as pd

from ...model.scenario import Scenario
from ..columns import SCHEDULE_COLUMNS
from . import ending, journeys, resources, single_rows
from .replay import Replay, gather_visits
from .report import ValidationReport, Violation
from .rows import Row, check_columns, read_schedule, read_trains, statuses, typed_rows

__all__ = [
    "SCHEDULE_COLUMNS",
    "ValidationReport",
    "Violation",
    "check_columns",
    "read_schedule",
    "read_trains",
    "validate",
    "validate_file",
]


def validate(
    scenario: Scenario,
    schedule: pd.DataFrame,
    trains: pd.DataFrame | None = None,
    *,
    runs_may_be_slow: bool = False,
) -> ValidationReport:
    """Replay `schedule` (and the statuses in `trains`, if given) against `scenario`.

    Without `trains`, a train whose rows stop short of its last stop before the
    plan's end is reported (`stops_short`), and so is one with no rows that could
    have departed: only a trains table can say it was cancelled (or not departed).
    With `trains`, every train of the scenario must have a status there
    (`missing_status`). `runs_may_be_slow`: an executed shift, whose disturbed runs
    really took longer than their run times.
    """
    v = Replay(scenario, runs_may_be_slow=runs_may_be_slow)
    rows, bad_times = typed_rows(schedule)
    v.out.extend(bad_times)
    by_train: dict[str, list[Row]] = defaultdict(list)
    for r in rows:
        by_train[r.train].append(r)
    status = statuses(trains)
    for train_id, mine in by_train.items():
        mine.sort(key=lambda r: (r.leg, r.seq))
        _check_train(v, train_id, mine, None if status is None else status.get(train_id))
    for train in scenario.trains:
        if train.id not in by_train and (status is None or train.id in status):
            st = None if status is None else status[train.id]
            ending.check_ending(v, train, [], st)
            ending.check_status(v, train, [], st)
    if status is not None:
        ending.check_listed(v, status)
    for check in RESOURCE_CHECKS:
        check(v)
    v.out.sort(key=lambda x: (x.start_min, x.end_min, x.kind, x.train, x.resource))
    return ValidationReport(v.out)


#: the families judged over all trains' occupations at once
RESOURCE_CHECKS = (
    resources.check_opposing,
    resources.check_link_capacity,
    resources.check_possessions,
    resources.check_node_capacity,
    resources.check_loader_capacity,
)


def _check_train(v: Replay, train_id: str, rows: list[Row], status) -> None:
    """One train's families in order; those following its legs only once its legs are
    numbered 1, 2, ..., then its node visits are gathered."""
    train = v.trains.get(train_id)
    if train is None:
        v.add("unknown_train", train_id, rows[0].resource, rows[0].start, rows[-1].end,
              f"Train {train_id} is in the schedule ({len(rows)} row(s)) but not in the "
              "scenario.")  # fmt: skip
    for r in rows:
        single_rows.check_row(v, r)
    journeys.check_sequence(v, train_id, rows)
    if train is not None:
        journeys.check_departure(v, train, rows)
        if journeys.check_leg_numbers(v, train, rows):
            journeys.check_start(v, train, rows)
            journeys.check_loading(v, train, rows)
            journeys.check_path(v, train, rows)
            journeys.check_holds(v, train, rows)
            ending.check_ending(v, train, rows, status)
            ending.check_status(v, train, rows, status)
    # a train cancelled at a station is taken out of the plan, not off the railway:
    # it stands on its track there to the plan's end
    stays = train is not None and status is not None and status[0] == "cancelled"
    gather_visits(v, train_id, rows, stays=stays)


def validate_file(
    scenario: Scenario, schedule_csv: str | Path, trains_csv: str | Path | None = None
) -> ValidationReport:
    """Validate a `schedule.csv` file (and a `trains.csv`, if given) against `scenario`."""
    trains = None if trains_csv is None else read_trains(trains_csv)
    return validate(scenario, read_schedule(schedule_csv), trains)
