"""The output files' columns: one place for the contract the writers and the validator share.

`schedule.csv` and `trains.csv` are read by other tools; their names and columns
stay (extend, don't rename). The plan writer and the independent validator both
import them from here, and this module imports nothing of MinePlan, so the
validator stays free of the model.
"""

from __future__ import annotations

#: one row per occupation of a train (minutes from the plan's start)
SCHEDULE_COLUMNS = [
    "train",
    "leg",
    "seq",
    "resource",
    "from_node",
    "to_node",
    "start_min",
    "end_min",
    "activity",
]
#: what a schedule row does: run on a link, wait at a node, load at a load-out
ACTIVITIES = ("run", "wait", "load")
#: one row per train: how it ended and when it finished (completed trains only)
TRAINS_COLUMNS = ["train", "status", "finish_min"]
#: completed: reached its last stop; en_route: on its way at the plan's end (it has
#: rows); cancelled: taken out of the plan (no rows: never departed, or its rows end
#: at a station, where it stands to the plan's end); not_departed (an extension of
#: the contract): no rows, it has not left its departure node by the plan's end
#: (held there, or departing after the plan's end, which the plan cannot reach)
TRAIN_STATUSES = ("completed", "en_route", "cancelled", "not_departed")
