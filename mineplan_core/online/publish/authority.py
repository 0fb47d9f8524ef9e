"""Movement authorities: what a published plan sends to each driver-less train.

Per train, the ordered list of resources it may use, each with the earliest
minute it may enter and the latest minute by which it must have left (format
`FORMAT`, documented in docs/online.md):

    train, seq, resource, kind (link | node), from_node, to_node, activity
    (run | wait | load), earliest_entry_min, latest_exit_min

A train's list starts with what it is doing now and ends where it can stand (a
station or load-out): a movement the plan's horizon cuts off is not authorised.

`publish_authorities` issues them: a dispatcher's act (the acting user's role is
checked first), recorded in the store with the plan, who and when.
"""

from __future__ import annotations

import pandas as pd

from ...model.scenario import Scenario
from ...results.plan import SCHEDULE_COLUMNS
from ...store.access import User, require

FORMAT = "mineplan-movement-authority/1"
AUTHORITY_COLUMNS = ["train", "seq", "resource", "kind", "from_node", "to_node", "activity"]
AUTHORITY_COLUMNS += ["earliest_entry_min", "latest_exit_min"]


def movement_authorities(
    scenario: Scenario, schedule: pd.DataFrame, now_min: float
) -> pd.DataFrame:
    """The authorities of a published schedule from `now_min` on, one row per resource."""
    holds = {n.id for n in scenario.nodes if n.kind != "junction"}
    out = []
    live = schedule[schedule["end_min"] > now_min]
    for train, rows in live.groupby("train", sort=True):
        rows = rows.sort_values(["start_min", "leg", "seq"])
        entries, safe = [], 0
        for r in rows.itertuples(index=False):
            to = None if pd.isna(r.to_node) or r.to_node == "" else r.to_node
            kind = "link" if r.activity == "run" else "node"
            entries.append((train, r.resource, kind, r.from_node, to, r.activity,
                            float(r.start_min), float(r.end_min)))  # fmt: skip
            if r.activity != "run" or to in holds:
                safe = len(entries)
        for k, e in enumerate(entries[:safe], start=1):
            out.append((e[0], k, *e[1:]))
    return pd.DataFrame(out, columns=AUTHORITY_COLUMNS)


def authorities_document(table: pd.DataFrame, now_min: float) -> dict:
    """The JSON form: {"format", "issued_min", "trains": [{"train", "authorities": [...]}]}."""
    trains = []
    for train, rows in table.groupby("train", sort=True):
        items = rows.drop(columns=["train"]).to_dict(orient="records")
        trains.append({"train": train, "authorities": items})
    return {"format": FORMAT, "issued_min": now_min, "trains": trains}


def publish_authorities(
    store,
    scenario: Scenario,
    schedule: pd.DataFrame,
    now_min: float,
    *,
    user: User | None = None,
    version_id: int | None = None,
) -> int:
    """Issue the authorities of `schedule` from `now_min` on; the publication id.

    Needs the dispatcher role (`access.AccessDenied` before anything is computed or
    written); the store records the document, the plan, who and when (`store` is a
    `mineplan_core.store.Store`; `user` defaults to the one it acts as).
    """
    require(store.acting(user), "publish")
    table = movement_authorities(scenario, schedule, now_min)
    columns = [c for c in SCHEDULE_COLUMNS if c in schedule.columns]
    return store.publish_authorities(
        scenario_name=scenario.name,
        document=authorities_document(table, now_min),
        schedule=schedule[columns],
        issued_min=now_min,
        version_id=version_id,
        user=user,
    )
