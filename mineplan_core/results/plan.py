"""Arc solution -> per-train timetables (paper Section 5.3, post-processing).

Each leg's chosen candidates form one path source -> ... -> sink; the legs of a
train are joined in order (t_m1, t_m2, ... -> train m) and the path is written as
occupations: runs on links (consecutive pieces of one link merged, waits on a
siding included), waits at stations and load-out loops, loading at load-outs.
Candidates are mapped back by their index arrays, never by parsing names.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..model.expansion import Expansion
from ..model.network import LOAD, RUN, WAIT, PlaceNetwork
from ..model.routes import Route, routes_from_vector
from ..model.timespace import CANCEL, COMPLETE, CUT, HORIZON, SKIP, TimeSpace
from .columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS

LEG_END = {
    COMPLETE: "completed",
    HORIZON: "en_route",
    CUT: "en_route",
    CANCEL: "cancelled",
    SKIP: "not_run",
}


@dataclass
class Plan:
    """A timetable: occupations per train, and how each leg and train ended."""

    schedule: pd.DataFrame
    legs: pd.DataFrame  # train, leg, status, start_min, end_min
    trains: pd.DataFrame  # train, status, finish_min


def extract_plan(ts: TimeSpace, x: np.ndarray) -> Plan:
    """Turn a 0/1 solution vector into schedule, legs and trains tables."""
    return plan_tables(ts.expansion, routes_from_vector(ts, x))


def plan_tables(exp: Expansion, routes: list[Route]) -> Plan:
    """Each leg's route as schedule rows, and how each leg and train ended."""
    g, n = exp.scenario.time_step_min, exp.n_steps
    rows: list[tuple] = []
    leg_rows: list[tuple] = []
    for leg, r in zip(exp.legs, routes, strict=True):
        end_kind = r.end if r.start is not None else SKIP
        start = None if r.start is None else float(r.start * g)
        end = None
        if end_kind != SKIP:
            end = float((n if end_kind in (CUT, HORIZON) else r.end_step) * g)
        leg_rows.append((leg.train, leg.number, LEG_END[end_kind], start, end))
        arc_steps = exp.steps_of(leg.index)  # the leg's train class's durations
        moves = [(a, t0, t0 + int(arc_steps[a]), False)
                 for a, t0 in zip(r.arcs.tolist(), r.t0.tolist(), strict=True)]  # fmt: skip
        if end_kind == CUT:
            moves.append((r.end_arc, r.end_step, n, True))
        for seq, block in enumerate(_blocks(exp.net, moves), start=1):
            rows.append((leg.train, leg.number, seq, *block))
    schedule = pd.DataFrame(rows, columns=SCHEDULE_COLUMNS)
    schedule["start_min"] = schedule["start_min"] * g
    schedule["end_min"] = schedule["end_min"] * g
    legs = pd.DataFrame(leg_rows, columns=["train", "leg", "status", "start_min", "end_min"])
    moved = set(schedule["train"])
    return Plan(schedule=schedule, legs=legs, trains=_train_status(exp, legs, moved))


def _blocks(net: PlaceNetwork, moves: list[tuple[int, int, int, bool]]):
    """Merge a leg's moves (arc, t0, t1, cut off) into occupations
    (resource, from, to, t0, t1, activity)."""
    current: list | None = None
    for a, t0, t1, cut in moves:
        kind, link = int(net.arc_kind[a]), int(net.arc_link[a])
        src = net.places[int(net.arc_from[a])]
        # a cut move (the plan ends on it) enters no place: to_node is left empty
        to = None if cut else net.places[int(net.arc_to[a])].node
        if kind == LOAD:
            block = [src.node, src.node, src.node, t0, t1, "load"]
        elif link >= 0:  # a piece of a link, or waiting on a siding
            block = [net.link_ids[link], src.node, to, t0, t1, "run"]
        else:  # waiting at a station or in a load-out loop
            block = [src.node, src.node, src.node, t0, t1, "wait"]
        if current is not None and _continues(current, block, kind):
            current[2], current[4] = block[2] or current[2], block[4]
            continue
        if current is not None:
            yield tuple(current)
        current = block
    if current is not None:
        yield tuple(current)


def _continues(current: list, block: list, kind: int) -> bool:
    """Does `block` extend `current` (same link still being run, same wait going on)?"""
    if current[0] != block[0] or current[5] != block[5] or current[4] != block[3]:
        return False
    if block[5] == "run":
        # a new run of the same link starts only where the previous one reached a node
        return current[2] is None
    return kind in (WAIT, RUN)


def _train_status(exp: Expansion, legs: pd.DataFrame, moved: set[str]) -> pd.DataFrame:
    """Each train's status; `moved`: the trains with schedule rows."""
    out = []
    first_leg = {leg.train: leg.index for leg in reversed(exp.legs)}
    # each train's legs in order, read as lists (filtering the table once per train was
    # most of reading out a 100-train day's plan, which is on its first plan's clock)
    status, end_min = legs["status"].tolist(), legs["end_min"].to_numpy()
    rows_of: dict[str, list[int]] = {}
    for i, t in enumerate(legs["train"].tolist()):
        rows_of.setdefault(t, []).append(i)
    for train in exp.scenario.trains:
        mine = rows_of.get(train.id, [])
        statuses = {status[i] for i in mine}
        first = status[mine[0]] if mine else "not_run"
        unreachable = train.id in first_leg and exp.unreachable(first_leg[train.id])
        if first == "not_run" and unreachable:  # departs after the plan's end
            state, finish = "not_departed", None
        elif "cancelled" in statuses or first == "not_run":
            state, finish = "cancelled", None
        elif "en_route" in statuses and train.id not in moved:  # held at its origin
            state, finish = "not_departed", None
        elif "en_route" in statuses:
            state, finish = "en_route", None
        else:
            state, finish = "completed", end_min[mine[-1]]
        out.append((train.id, state, finish))
    return pd.DataFrame(out, columns=TRAINS_COLUMNS)
