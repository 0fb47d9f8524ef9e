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

from .columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from .network import LOAD, RUN, WAIT
from .timespace import CANCEL, COMPLETE, CUT, HORIZON, MOVE, MOVING, SKIP, START, TimeSpace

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


def leg_paths(ts: TimeSpace, x: np.ndarray) -> list[np.ndarray]:
    """Candidate indices chosen for each leg, in path order (start ... sink)."""
    chosen = np.flatnonzero(x[: len(ts.cand)] > 0.5)
    c = ts.cand
    # zero-length arcs (start, sinks) sort around the moves that share their step
    rank = np.select([c.kind[chosen] == START, c.kind[chosen] == MOVE], [0, 1], 2)
    # (a cut move ends its leg: it sorts with the sinks, after the moves into its place)
    order = np.lexsort((c.t1[chosen], rank, c.t0[chosen], c.leg[chosen]))
    chosen = chosen[order]
    bounds = np.searchsorted(c.leg[chosen], np.arange(len(ts.legs) + 1))
    return [chosen[bounds[i] : bounds[i + 1]] for i in range(len(ts.legs))]


def extract_plan(ts: TimeSpace, x: np.ndarray) -> Plan:
    """Turn a 0/1 solution vector into schedule, legs and trains tables."""
    g = ts.scenario.time_step_min
    c = ts.cand
    rows: list[tuple] = []
    leg_rows: list[tuple] = []
    for leg, path in zip(ts.legs, leg_paths(ts, x), strict=True):
        moves = path[np.isin(c.kind[path], MOVING)]
        sinks = path[np.isin(c.kind[path], list(LEG_END))]
        end_kind = int(c.kind[sinks[0]]) if len(sinks) else SKIP
        start = float(c.t1[path[0]] * g) if len(path) and c.kind[path[0]] == START else None
        end = float(c.t1[sinks[0]] * g) if len(sinks) and end_kind != SKIP else None
        leg_rows.append((leg.train, leg.number, LEG_END[end_kind], start, end))
        for seq, block in enumerate(_blocks(ts, moves), start=1):
            rows.append((leg.train, leg.number, seq, *block))
    schedule = pd.DataFrame(rows, columns=SCHEDULE_COLUMNS)
    schedule["start_min"] = schedule["start_min"] * g
    schedule["end_min"] = schedule["end_min"] * g
    legs = pd.DataFrame(leg_rows, columns=["train", "leg", "status", "start_min", "end_min"])
    return Plan(schedule=schedule, legs=legs, trains=_train_status(ts, legs))


def _blocks(ts: TimeSpace, moves: np.ndarray):
    """Merge a leg's moves into occupations (resource, from, to, t0, t1, activity)."""
    c, net = ts.cand, ts.net
    current: list | None = None
    for i in moves:
        a = int(c.arc[i])
        kind, link = int(net.arc_kind[a]), int(net.arc_link[a])
        src = net.places[int(c.src[i])]
        # a cut move (the plan ends on it) enters no place: to_node is left empty
        to = net.places[int(c.dst[i])].node if c.kind[i] == MOVE else None
        if kind == LOAD:
            block = [src.node, src.node, src.node, c.t0[i], c.t1[i], "load"]
        elif link >= 0:  # a piece of a link, or waiting on a siding
            block = [net.link_ids[link], src.node, to, c.t0[i], c.t1[i], "run"]
        else:  # waiting at a station or in a load-out loop
            block = [src.node, src.node, src.node, c.t0[i], c.t1[i], "wait"]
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


def _train_status(ts: TimeSpace, legs: pd.DataFrame) -> pd.DataFrame:
    out = []
    for train in ts.scenario.trains:
        mine = legs[legs["train"] == train.id]
        statuses = set(mine["status"])
        first = mine.iloc[0]["status"] if len(mine) else "not_run"
        if "cancelled" in statuses or first == "not_run":
            status, finish = "cancelled", None
        elif "en_route" in statuses:
            status, finish = "en_route", None
        else:
            status, finish = "completed", mine.iloc[-1]["end_min"]
        out.append((train.id, status, finish))
    return pd.DataFrame(out, columns=TRAINS_COLUMNS)


def plan_to_vector(ts: TimeSpace, paths: list[np.ndarray], n_vars: int) -> np.ndarray:
    """0/1 vector of length n_vars with the candidates of `paths` set (a warm start)."""
    x = np.zeros(n_vars)
    if paths:
        x[np.concatenate(paths)] = 1.0
    return x
