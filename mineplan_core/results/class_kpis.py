"""KPIs per train class (issue 21): how each class of trains fared in a plan.

A pure function of the scenario and the plan's tables (`schedule.csv`, `trains.csv`),
with the same definitions as `kpis.plan_kpis`, summed over the trains of each class:
loads are the plan's `load` rows, waiting is `kpis.wait_per_row` (waits, and time on a
siding beyond its run), late departure is `kpis.departure_delays`. Trains without a
class form the row `NO_CLASS`. Minutes are plain minutes, not weighted by the class's
`delay_weight` or the trains' priorities: a dispatcher reads what happened.
"""

from __future__ import annotations

import pandas as pd

from ..model.scenario import Scenario
from .kpis import departure_delays, wait_per_row

#: the row of the trains that name no class
NO_CLASS = "(no class)"
CLASS_KPI_COLUMNS = [
    "class",
    "trains",
    "completed",
    "loads",
    "wait_min",
    "late_departure_min",
]


def class_kpis(scenario: Scenario, schedule: pd.DataFrame, trains: pd.DataFrame) -> pd.DataFrame:
    """One row per train class (in the scenario's order, then `NO_CLASS` if any train
    has none): its trains, those completed, loads, waiting and late-departure minutes.

    A class no train uses still has its row (all zero): the dispatcher sees it ran none.
    """
    of_train = {t.id: (t.class_ or NO_CLASS) for t in scenario.trains}
    names = [c.id for c in scenario.train_classes]
    if any(t.class_ is None for t in scenario.trains):
        names.append(NO_CLASS)
    status = dict(zip(trains["train"], trains["status"], strict=True)) if len(trains) else {}
    rows = {n: dict.fromkeys(CLASS_KPI_COLUMNS[1:], 0) for n in names}
    for tid, cls in of_train.items():
        rows[cls]["trains"] += 1
        rows[cls]["completed"] += int(status.get(tid) == "completed")
    if len(schedule):
        # rows of trains the scenario does not know (a hand-edited plan) belong to no class
        cls_of_row = schedule["train"].map(lambda t: of_train.get(t))
        loads = (schedule["activity"] == "load").groupby(cls_of_row).sum()
        waits = wait_per_row(scenario, schedule).groupby(cls_of_row).sum()
        for cls in names:
            rows[cls]["loads"] = int(loads.get(cls, 0))
            rows[cls]["wait_min"] = float(waits.get(cls, 0.0))
    delays = departure_delays(scenario, schedule, trains)
    for tid, late in zip(delays["train"], delays["delay_min"], strict=True):
        if late is not None and not pd.isna(late):
            rows[of_train[tid]]["late_departure_min"] += float(late)
    out = [{"class": n, **r} for n, r in rows.items()]
    table = pd.DataFrame(out, columns=CLASS_KPI_COLUMNS)
    for col in ("wait_min", "late_departure_min"):
        table[col] = table[col].astype(float)
    return table
