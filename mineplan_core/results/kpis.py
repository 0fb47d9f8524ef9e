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
    scenario: Scenario,
    link_id: str,
    from_node: str | None,
    *,
    to_middle: bool = False,
    train: str | None = None,
) -> float:
    """Shortest time a train occupies `link_id` leaving from `from_node`, in the step model.

    `train`: whose run it is; it runs in its class's time (`Scenario.run_min`). Without
    one, or for a train the scenario lacks, the link's own time.

    Runs are rounded up to whole time steps, exactly as the time-space network does
    (a siding's two halves around its siding node take a step each at least; a siding
    run in one step has a direct one-step move).
    `to_middle`: only the first half, up to a siding's node (where a run cut off by
    the horizon stands).
    """
    link = scenario.link(link_id)
    forward = from_node in (None, link.from_)
    n = steps(_run_min(scenario, link_id, forward, train), scenario.time_step_min)
    # a whole siding run takes its own steps (one of them: model/network._add_siding has a
    # direct arc for a one-step siding); its halves, up to where a run cut off by the
    # horizon stands, take a step each at least
    if link.kind == "siding" and to_middle:
        n = split_steps(max(2, n), 2)[0 if forward else 1]
    return n * scenario.time_step_min


def _run_min(scenario: Scenario, link_id: str, forward: bool, train: str | None) -> float:
    if train is not None:
        try:
            return scenario.run_min(train, link_id, forward)
        except KeyError:  # a train the scenario lacks: the link's own time
            pass
    return scenario.class_run_min(None, link_id, forward)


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
        nominal = run_time_min(
            scenario, row["resource"], row["from_node"], to_middle=cut, train=row["train"]
        )
        out[i] = max(0.0, float(row["end_min"] - row["start_min"]) - nominal)
    return out


def loading_time_min(scenario: Scenario, train: str, node: str) -> float:
    """Minutes `train` loads at `node` (its class's; a train the scenario lacks: the
    node's own; nan for a node that is no load-out)."""
    if not any(n.id == node and n.kind == "loadout" for n in scenario.nodes):
        return math.nan
    if any(t.id == train for t in scenario.trains):
        return scenario.loading_min(train, node)
    return scenario.classloading_time_min(None, node)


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
    # a loading counts as delivered when it ran its whole loading time (the train's class's;
    # not cut off)
    delivered = 0
    if len(loads):
        took = pd.to_numeric(loads["end_min"]) - pd.to_numeric(loads["start_min"])
        need = [loading_time_min(scenario, t, n) for t, n in zip(loads["train"], loads["resource"],
                                                             strict=True)]  # fmt: skip
        delivered = int((took.to_numpy() >= pd.Series(need, dtype=float).to_numpy() - 1e-6).sum())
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


def never_departed(schedule: pd.DataFrame, trains: pd.DataFrame) -> set[str]:
    """Trains with no run in the timetable (whatever their status is called)."""
    ran = set(schedule.loc[schedule["activity"] == "run", "train"]) if len(schedule) else set()
    return {str(t) for t in trains["train"] if t not in ran}


def timetable_objective(scenario: Scenario, schedule: pd.DataFrame, trains: pd.DataFrame) -> float:
    """The paper's weights on a timetable (Section 4.1), per train: gamma per minute
    running or loading, delay_factor x (alpha per minute waiting (`wait_per_row`) + beta
    per minute of late departure), and M per train that never departed (cancelled,
    not_departed, or no run at all: an executed shift and a plan are scored alike).

    `Scenario.delay_factor` (priority x the class's delay_weight) weights only the
    delay terms; running and the cancellation penalty count the same for every
    train. The model's own objective also charges rho (weighted alike) for what is
    left at the horizon, which an executed shift does not have."""
    w = scenario.weights
    known = {t.id for t in scenario.trains}
    factor = {t.id: scenario.delay_factor(t.id) for t in scenario.trains}
    wait = wait_per_row(scenario, schedule)
    total = 0.0
    if len(schedule):
        busy = schedule["activity"].isin(["run", "load"])
        minutes = (schedule["end_min"] - schedule["start_min"]).astype(float)
        total += w.gamma * float((minutes[busy] - wait[busy]).sum())
        f = schedule["train"].map(lambda t: factor.get(t, 1.0)).astype(float)
        total += w.alpha * float((wait * f).sum())
    delays = departure_delays(scenario, schedule, trains)
    late = delays["delay_min"].fillna(0.0).astype(float)
    f = delays["train"].map(lambda t: factor[t] if t in known else 1.0).astype(float)
    total += w.beta * float((late * f).sum())
    return total + w.cancel * len(never_departed(schedule, trains))


#: the row of `class_kpis` for trains without a class
NO_CLASS = "(no class)"
CLASS_COLUMNS = ["class", "trains", "loads", "completed", "wait_min",
                 "late_departure_min", "mean_delay_min"]  # fmt: skip


def class_kpis(scenario: Scenario, plan, trains: pd.DataFrame | None = None) -> pd.DataFrame:
    """Key figures per train class: one row per class of the scenario (in its order),
    then `NO_CLASS` when some train has none. `plan`: a `results.plan.Plan` (or anything
    with `schedule` and `trains`), or a schedule with `trains` beside it.

    Columns: trains (of the class), loads (load rows), completed, wait_min (waiting on
    the way, `wait_per_row`), late_departure_min (`departure_delays`) and
    mean_delay_min ((wait + late departure) per train of the class; NaN for a class
    without trains, null in summary.json): loaded against empty trains at a glance."""
    schedule = plan.schedule if hasattr(plan, "schedule") else plan
    trains = plan.trains if hasattr(plan, "trains") else trains
    cls = {t.id: t.class_ or NO_CLASS for t in scenario.trains}
    names = [c.id for c in scenario.train_classes]
    if NO_CLASS in cls.values() or not names:
        names.append(NO_CLASS)
    of = pd.Series(0.0, index=pd.Index(names, name="class"))
    wait = wait_per_row(scenario, schedule)
    in_rows = schedule["train"].map(cls) if len(schedule) else pd.Series(dtype=object)
    waits = wait.groupby(in_rows).sum() if len(schedule) else of
    loads = (schedule["activity"] == "load").groupby(in_rows).sum() if len(schedule) else of
    delays = departure_delays(scenario, schedule, trains)
    late = delays["delay_min"].fillna(0.0).astype(float).groupby(delays["train"].map(cls)).sum()
    count = pd.Series(list(cls.values()), dtype=object).value_counts()
    done = set() if trains is None else set(trains.loc[trains["status"] == "completed", "train"])
    rows = []
    for name in names:
        n = int(count.get(name, 0))
        w, d = float(waits.get(name, 0.0)), float(late.get(name, 0.0))
        finished = sum(1 for t, c in cls.items() if c == name and t in done)
        rows.append((name, n, int(loads.get(name, 0)), finished, w, d,
                     (w + d) / n if n else None))  # fmt: skip
    return pd.DataFrame(rows, columns=CLASS_COLUMNS)


def with_classes(scenario: Scenario, summary: dict, schedule: pd.DataFrame,
                 trains: pd.DataFrame) -> dict:  # fmt: skip
    """`summary` with a `classes` key (`class_kpis`, one record per class) when the
    scenario has train classes; unchanged otherwise (old files keep their keys)."""
    if not scenario.train_classes:
        return summary
    table = class_kpis(scenario, schedule, trains)
    records = table.astype(object).where(table.notna(), None).to_dict("records")
    return {**summary, "classes": records}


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
