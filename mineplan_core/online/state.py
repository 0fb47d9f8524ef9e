"""Shared vocabulary of the online loop: moves, actions, train states, the railway state.

All times here are whole *time steps* of the scenario (a step is
`scenario.time_step_min` minutes); they become minutes only in the tables that
leave the package (`schedule.csv` columns, see `plan.SCHEDULE_COLUMNS`).

A train's life is a sequence of *actions*: a **hop** runs from one hold point (a
station or a load-out, where a train may stand) to the next one, through
junctions and passing sidings; a **load** fills it at a load-out. Between actions
the train stands at its hold point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pandas as pd

from ..model.scenario import Scenario
from ..results.columns import SCHEDULE_COLUMNS


@dataclass(frozen=True)
class Move:
    """One schedule row in steps: a run on a link, a wait or a load at a node."""

    activity: str  # run | wait | load
    resource: str
    from_node: str | None
    to_node: str | None
    start: int
    end: int


@dataclass
class Action:
    """A hop (run rows, hold point to hold point) or a load, belonging to one leg."""

    kind: str  # hop | load
    leg: int  # the train's leg number in the shift scenario (1-based)
    node: str  # where it starts: the hop's origin or the load-out
    moves: list[Move]
    complete: bool = True  # False: a hop cut off by the end of the plan

    @property
    def start(self) -> int:
        return self.moves[0].start

    @property
    def end(self) -> int:
        return self.moves[-1].end

    @property
    def dest(self) -> str | None:
        return self.moves[-1].to_node


@dataclass
class TrainState:
    """Where one train is at `now`, and what it has been authorised to do next.

    `status`: pending (not departed), standing (at hold point `node` since
    `since`), moving (on its first booked hop), loading (first booked action is a
    load), done. `booked` are the committed movements with their actual times,
    the one in progress first; `load` is the loading of the current load-out
    visit, once it is done.
    """

    train: str
    status: str
    node: str | None
    since: int | None
    next_stop: int
    ready: int
    load: tuple[int, int] | None = None
    booked: list[Action] = field(default_factory=list)
    finish: int | None = None
    #: arrival at the stop it reached last (where a dwell there counts from)
    stop_since: int | None = None


@dataclass
class RailwayState:
    """The railway at `now`: every train, and the link closures in force or announced."""

    now: int
    trains: dict[str, TrainState]
    closures: list[tuple[str, float, float]]  # (link, start_min, end_min) as they happen
    extra_possessions: list[tuple[str, float, float]] = field(default_factory=list)


def to_steps(minutes: float, step_min: float) -> int:
    """Minutes rounded up to whole steps (a disturbance never gets shorter)."""
    return max(0, math.ceil(minutes / step_min - 1e-9))


def hold_points(scenario: Scenario) -> set[str]:
    """Nodes where a train may stand: stations and load-outs (not junctions)."""
    return {n.id for n in scenario.nodes if n.kind != "junction"}


def node_or_none(value) -> str | None:
    """A node cell as a node id, or None where it is empty (None, NaN or "")."""
    if value is None or (isinstance(value, float) and math.isnan(value)) or value == "":
        return None
    return str(value)


def moves_of(rows: pd.DataFrame, step_min: float) -> list[tuple[int, Move]]:
    """(leg, Move) per schedule row (times in minutes) of one train, in time order."""
    rows = rows.sort_values(["start_min", "leg", "seq"], kind="stable")
    out = []
    for r in rows.itertuples(index=False):
        move = Move(
            str(r.activity),
            str(r.resource),
            node_or_none(r.from_node),
            node_or_none(r.to_node),
            round(float(r.start_min) / step_min),
            round(float(r.end_min) / step_min),
        )
        out.append((int(r.leg), move))
    return out


def actions_of(moves: list[tuple[int, Move]], holds: set[str]) -> list[Action]:
    """Group a train's moves into hops and loads; waits are the standing in between."""
    out: list[Action] = []
    hop: Action | None = None
    for leg, m in moves:
        if m.activity == "run":
            if hop is None:
                hop = Action("hop", leg, m.from_node or "", [])
                out.append(hop)
            hop.moves.append(m)
            if m.to_node is None:
                hop.complete = False
                hop = None
            elif m.to_node in holds:
                hop = None
        elif m.activity == "load":
            hop = None
            out.append(Action("load", leg, m.resource, [m]))
        else:
            hop = None
    if hop is not None:
        hop.complete = False  # the plan ends before the hop reaches a hold point
    return out


def ending_at(scenario: Scenario, step: int) -> Scenario:
    """The scenario with its plan ending at `step` (for judging a shift so far)."""
    if step >= scenario.n_steps:
        return scenario
    return scenario.model_copy(update={"horizon_min": step * scenario.time_step_min})


def renumber(df: pd.DataFrame) -> pd.DataFrame:
    """seq 1, 2, ... per train and leg in time order (rows come from several sources)."""
    df = df.sort_values(["train", "start_min", "leg", "end_min"], kind="stable").copy()
    df["seq"] = df.groupby(["train", "leg"]).cumcount() + 1
    return df.reset_index(drop=True)


def close_at(
    scenario: Scenario, rows: pd.DataFrame, end_min: float, stand: bool = True
) -> pd.DataFrame:
    """The railway as `rows` leave it at `end_min`, in the validator's terms.

    Rows are cut at `end_min` (a run cut there enters no node, `to_node` empty;
    rows starting at or after it are gone), and every train whose rows stop at a
    hold point before `end_min`, short of its last stop, waits there until
    `end_min`: a train on the line does not vanish when its rows stop, it stands
    where it is (and keeps its track). Trains without rows stay without rows.
    `stand=False` only cuts.
    """
    tol = 1e-9
    df = rows[rows["start_min"] < end_min - tol].copy()
    over = df["end_min"] > end_min + tol
    df.loc[over, "end_min"] = end_min
    df["to_node"] = df["to_node"].astype(object)
    df.loc[over & (df["activity"] == "run"), "to_node"] = None
    df = renumber(df)
    if not stand:
        return df[SCHEDULE_COLUMNS]
    stops = {t.id: t.stop_nodes for t in scenario.trains}
    extra = []
    for train, mine in df.groupby("train", sort=False):
        last = mine.iloc[-1]
        if last["end_min"] >= end_min - tol or train not in stops:
            continue
        leg, mine_stops = int(last["leg"]), stops[train]
        if last["activity"] == "run":
            where = node_or_none(last["to_node"])
            if leg == len(mine_stops) and where == mine_stops[-1]:
                continue  # its journey is over
            # arriving at its stop ends the leg: it stands there at the start of the next
            if where is not None and leg < len(mine_stops) and where == mine_stops[leg - 1]:
                leg += 1
        else:
            where = str(last["resource"])
        if where is None:
            continue
        extra.append((train, leg, 0, where, where, where, last["end_min"], end_min, "wait"))
    if extra:
        df = pd.concat([df, pd.DataFrame(extra, columns=SCHEDULE_COLUMNS)], ignore_index=True)
    return renumber(df)[SCHEDULE_COLUMNS]


def rows_frame(rows: list[tuple[str, int, Move]], step_min: float) -> pd.DataFrame:
    """(train, leg, Move) tuples -> a schedule table in minutes, seq numbered per leg."""
    data = []
    seq: dict[tuple[str, int], int] = {}
    for train, leg, m in sorted(rows, key=lambda r: (r[0], r[2].start, r[1], r[2].end)):
        seq[(train, leg)] = seq.get((train, leg), 0) + 1
        data.append(
            (
                train,
                leg,
                seq[(train, leg)],
                m.resource,
                m.from_node,
                m.to_node,
                m.start * step_min,
                m.end * step_min,
                m.activity,
            )
        )
    return pd.DataFrame(data, columns=SCHEDULE_COLUMNS)
