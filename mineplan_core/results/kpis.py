"""Key figures of a plan, differences between two plans, and a display timetable.

Everything here reads the plan tables only (`schedule`: one row per occupation,
`trains`: status per train), so it works for any plan, however it was made.
"""

from __future__ import annotations

import math
from datetime import datetime, timedelta
from numbers import Real

import pandas as pd

from ..model.network import split_steps, steps
from ..model.scenario import Scenario


def run_time_min(
    scenario: Scenario, link_id: str, from_node: str | None, *, to_middle: bool = False
) -> float:
    """Shortest time a train occupies `link_id` leaving from `from_node`, in the step model.

    Runs are rounded up to whole time steps, exactly as the time-space network does
    (a siding's two halves around its siding node take a step each at least; a siding
    run in one step has a direct one-step move).
    `to_middle`: only the first half, up to a siding's node (where a run cut off by
    the horizon stands).
    """
    link = scenario.link(link_id)
    forward = from_node in (None, link.from_)
    n = steps(link.run_min if forward else link.back_min, scenario.time_step_min)
    # a whole siding run takes its own steps (one of them: model/network._add_siding has a
    # direct arc for a one-step siding); its halves, up to where a run cut off by the
    # horizon stands, take a step each at least
    if link.kind == "siding" and to_middle:
        n = split_steps(max(2, n), 2)[0 if forward else 1]
    return n * scenario.time_step_min


def fmt_time(minutes: float, shift_start: datetime | None = None) -> str:
    """'06:35' clock time with a shift start, else 'T+0:35' elapsed from the horizon start."""
    if shift_start is None:
        m = round(float(minutes))
        return f"T+{m // 60}:{m % 60:02d}"
    t = shift_start + timedelta(minutes=float(minutes))
    days = (t.date() - shift_start.date()).days
    return t.strftime("%H:%M") + (f" (+{days}d)" if days else "")


def _durations(rows: pd.DataFrame) -> pd.Series:
    return (rows["end_min"] - rows["start_min"]).astype(float)


def wait_per_row(scenario: Scenario, schedule: pd.DataFrame) -> pd.Series:
    """Minutes of waiting in each schedule row: whole wait rows, and a siding run's excess
    over its run time (`run_time_min`; up to the siding node for a run the horizon cut)."""
    out = pd.Series(0.0, index=schedule.index)
    if schedule.empty:
        return out
    waits = schedule["activity"] == "wait"
    out[waits] = _durations(schedule[waits])
    sidings = {link.id for link in scenario.links if link.kind == "siding"}
    on_siding = (schedule["activity"] == "run") & schedule["resource"].isin(sidings)
    for i, row in schedule[on_siding].iterrows():
        cut = row["to_node"] is None or pd.isna(row["to_node"])  # stands on it at the horizon
        nominal = run_time_min(scenario, row["resource"], row["from_node"], to_middle=cut)
        out[i] = max(0.0, float(row["end_min"] - row["start_min"]) - nominal)
    return out


DELAY_COLUMNS = ["train", "requested_min", "departs_min", "delay_min"]


def departure_delays(
    scenario: Scenario, schedule: pd.DataFrame, trains: pd.DataFrame | None = None
) -> pd.DataFrame:
    """Per train of the scenario: requested departure, its first movement in the plan
    and how late that is (never negative).

    The first movement is the train's first schedule row: a plan that holds a train
    at its depot with a `wait` row counts that as waiting, not again as a delay. A
    train the plan has not moved by the horizon's end (not cancelled) is late by at
    least the time from its requested departure to the horizon's end (`departs_min`
    None); a cancelled one has no delay (None): cancelling is counted on its own, and
    neither has one departing after the plan's end (the plan cannot reach it).
    """
    first = schedule.groupby("train")["start_min"].min() if len(schedule) else pd.Series()
    status = {} if trains is None else dict(zip(trains["train"], trains["status"], strict=True))
    rows = []
    for t in scenario.trains:
        departs = first.get(t.id)
        if departs is not None:
            late = max(0.0, float(departs) - t.depart_min)
        elif (status.get(t.id, "cancelled") != "cancelled"
              and t.depart_min < scenario.plan_end_min):  # fmt: skip
            late = float(scenario.horizon_min - t.depart_min)
        else:
            late = None
        rows.append((t.id, float(t.depart_min), None if departs is None else float(departs), late))
    return pd.DataFrame(rows, columns=DELAY_COLUMNS)


def plan_kpis(scenario: Scenario, schedule: pd.DataFrame, trains: pd.DataFrame) -> dict:
    """Counts by status, loads per load-out (and loads delivered: loadings that ran their
    whole time within the plan), waiting (total and per train), departure delays,
    mean cycle time.

    `mean_cycle_min` is the mean over completed trains of (last end - first start)
    of their schedule rows; None when no train completed. `total_delay_min` is all
    the time trains lose: waiting on the way plus leaving after the requested time.
    """
    status = trains["status"].value_counts() if len(trains) else pd.Series(dtype=int)
    loadouts = [n.id for n in scenario.nodes if n.kind == "loadout"]
    loads = schedule[schedule["activity"] == "load"] if len(schedule) else schedule
    loads_by = {lo: int((loads["resource"] == lo).sum()) for lo in loadouts}
    for extra in sorted(set(loads["resource"]) - set(loadouts)) if len(loads) else []:
        loads_by[extra] = int((loads["resource"] == extra).sum())
    # a loading counts as delivered when it ran its whole loading time (not cut off)
    loading = {n.id: n.loading_min for n in scenario.nodes if n.kind == "loadout"}
    delivered = 0
    if len(loads):
        took = pd.to_numeric(loads["end_min"]) - pd.to_numeric(loads["start_min"])
        delivered = int((took >= loads["resource"].map(loading) - 1e-6).sum())
    wait = wait_per_row(scenario, schedule)
    ids = list(dict.fromkeys([*trains["train"], *schedule["train"]]))
    per_train = wait.groupby(schedule["train"]).sum() if len(schedule) else pd.Series()
    wait_by_train = pd.DataFrame(
        {"train": ids, "wait_min": [float(per_train.get(t, 0.0)) for t in ids]}
    )
    completed = set(trains.loc[trains["status"] == "completed", "train"])
    cycles = [
        float(g["end_min"].max() - g["start_min"].min())
        for t, g in schedule.groupby("train")
        if t in completed
    ]
    delays = departure_delays(scenario, schedule, trains)
    late = delays["delay_min"].fillna(0.0).astype(float)
    return {
        "trains_completed": int(status.get("completed", 0)),
        "trains_cancelled": int(status.get("cancelled", 0)),
        "trains_en_route": int(status.get("en_route", 0)),
        "trains_not_departed": int(status.get("not_departed", 0)),
        "loads_by_loadout": loads_by,
        "loads_total": int(sum(loads_by.values())),
        "loads_delivered": delivered,
        "total_wait_min": float(wait.sum()),
        "wait_by_train": wait_by_train,
        "total_departure_delay_min": float(late.sum()),
        "trains_departed_late": int((late > 1e-9).sum()),
        "max_departure_delay_min": float(late.max()) if len(late) else 0.0,
        "departure_delay_by_train": delays,
        "total_delay_min": float(wait.sum()) + float(late.sum()),
        "mean_cycle_min": sum(cycles) / len(cycles) if cycles else None,
    }


def _is_number(v) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool) and not math.isnan(float(v))


def kpi_delta(a: dict, b: dict) -> dict:
    """Numeric differences b - a for every key both have as a number (nested dicts too).

    Non-numeric values (tables, text, None) are left out; a key present in only one
    nested dict counts as 0 in the other.
    """
    out: dict = {}
    for key in a.keys() & b.keys():
        va, vb = a[key], b[key]
        if isinstance(va, dict) and isinstance(vb, dict):
            sub = {
                k: vb.get(k, 0) - va.get(k, 0)
                for k in va.keys() | vb.keys()
                if _is_number(va.get(k, 0)) and _is_number(vb.get(k, 0))
            }
            out[key] = dict(sorted(sub.items()))
        elif _is_number(va) and _is_number(vb):
            out[key] = vb - va
    return {k: out[k] for k in a if k in out}


def timetable(schedule: pd.DataFrame, shift_start: datetime | None = None) -> pd.DataFrame:
    """The schedule for people: one row per occupation with start/end as clock times.

    Columns: train, leg, seq, activity, resource, from_node, to_node, start, end,
    duration_min, start_min, end_min. `start`/`end` are 'HH:MM' with a shift start,
    else 'T+H:MM' from the horizon start.
    """
    cols = ["train", "leg", "seq", "activity", "resource", "from_node", "to_node"]
    out = schedule.sort_values(["train", "start_min", "leg", "seq"], kind="stable")[
        [*cols, "start_min", "end_min"]
    ].reset_index(drop=True)
    out.insert(7, "start", [fmt_time(m, shift_start) for m in out["start_min"]])
    out.insert(8, "end", [fmt_time(m, shift_start) for m in out["end_min"]])
    out.insert(9, "duration_min", (out["end_min"] - out["start_min"]).astype(float))
    return out
