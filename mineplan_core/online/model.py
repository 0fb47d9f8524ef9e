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

from ..columns import SCHEDULE_COLUMNS
from ..scenario import Scenario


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


def _text(value) -> str | None:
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
            _text(r.from_node),
            _text(r.to_node),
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
