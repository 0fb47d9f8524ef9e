"""Dispatcher pins: a train's departure, or the section where two trains meet.

A pin is a hard rule for the next solves, applied by forbidding the candidates
that contradict it (`timespace.Adjustment`); everything else is planned around
it. A pin the railway can no longer meet (the train cannot be there by then)
leaves the model no plan for that train but cancelling it; for a train already on
the line the cycle sets the pin aside instead (`cycle.plan_cycle`), and says so.
Pins in the past are dropped.

* `PinDeparture(train, node, at_min)`: the train leaves `node` at `at_min` (on its
  next pass, or on leg `leg`);
* `PinMeet(train_a, train_b, link, at_min)`: during the minute from `at_min` both
  trains are on the section of `link` (its main line or passing siding), so they
  cross there.

`find_meets` lists the crossings of a plan, which is where pins are set from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ...model.network import WAIT
from ...model.scenario import Scenario
from ...model.timespace import (
    CANCEL,
    COMPLETE,
    CUT,
    HORIZON,
    MOVE,
    MOVING,
    START,
    TimeSpace,
)
from .cycle_model import CycleModel
from .pathmap import CandidateIndex


@dataclass(frozen=True)
class PinDeparture:
    """Train `train` leaves `node` at minute `at_min` (shift time)."""

    train: str
    node: str
    at_min: float
    leg: int | None = None


@dataclass(frozen=True)
class PinMeet:
    """Trains `train_a` and `train_b` are both on `link`'s section at minute `at_min`."""

    train_a: str
    train_b: str
    link: str
    at_min: float


def pin_trains(pin) -> tuple[str, ...]:
    """The trains a pin binds."""
    return (pin.train,) if isinstance(pin, PinDeparture) else (pin.train_a, pin.train_b)


def section_links(scenario: Scenario, link: str) -> list[str]:
    """The links joining the same two nodes as `link` (main line and sidings)."""
    x = scenario.link(link)
    ends = {x.from_, x.to}
    return [y.id for y in scenario.links if {y.from_, y.to} == ends]


def _real_legs(model: CycleModel, ix: CandidateIndex, train: str) -> list[int]:
    legs = ix.by_train.get(train, [])
    return legs[1:] if model.entries[train].kind == "portal" else legs


def _departure(ts, model, ix, pin: PinDeparture, forbid, notes) -> None:
    c, net = ts.cand, ts.net
    t = round(pin.at_min / model.step_min) - model.origin
    e = model.entries.get(pin.train)
    if e is None or t < e.free_at:
        notes.append(f"pin {pin.train} at {pin.node}: not plannable in this cycle")
        return
    p = net.departure_place(pin.node)
    kind_of = np.where(c.arc >= 0, net.arc_kind[np.maximum(c.arc, 0)], -1)
    legs = _real_legs(model, ix, pin.train)
    if pin.leg is not None:
        legs = [k for k in legs if model.shift_leg(pin.train, ts.legs[k].number) == pin.leg]
    for leg in legs:
        mine = c.leg == leg
        leaving = mine & np.isin(c.kind, MOVING) & (c.src == p) & (kind_of != WAIT)
        if not leaving.any():
            continue
        forbid |= leaving & (c.t0 != t)
        forbid |= mine & (c.kind == MOVE) & (c.src == p) & (kind_of == WAIT) & (c.t0 >= t)
        forbid |= mine & np.isin(c.kind, [HORIZON, CANCEL, CUT]) & (c.src == p) & (c.t0 > t)
        return
    notes.append(f"pin {pin.train} at {pin.node}: the train does not pass there")


def _meet(ts, model, ix, pin: PinMeet, forbid, notes) -> None:
    c, net = ts.cand, ts.net
    tau = round(pin.at_min / model.step_min) - model.origin
    links = [net.link_ids.index(x) for x in section_links(model.scenario, pin.link)]
    link_of = np.where(c.arc >= 0, net.arc_link[np.maximum(c.arc, 0)], -1)
    for train in (pin.train_a, pin.train_b):
        e = model.entries.get(train)
        if e is None or tau <= e.free_at:
            notes.append(f"meet pin {pin.train_a}/{pin.train_b}: {train} not plannable")
            return
    for train in (pin.train_a, pin.train_b):
        legs = _real_legs(model, ix, train)
        mine = np.isin(c.leg, legs)
        # on the section during [tau, tau + 1): the schedule's half-open reading
        covers = np.isin(c.kind, MOVING) & (c.t0 <= tau) & (c.t1 > tau)
        forbid |= mine & covers & ~np.isin(link_of, links)
        forbid |= mine & (c.kind == START) & (c.leg == legs[0]) & (c.t0 > tau)
        sinks = np.isin(c.kind, [HORIZON, CANCEL, CUT]) | (
            (c.kind == COMPLETE) & (c.leg == legs[-1])
        )
        forbid |= mine & sinks & (c.t0 <= tau)


def pin_forbids(ts: TimeSpace, model: CycleModel, ix: CandidateIndex, pins: list) -> tuple:
    """(forbid mask, notes) for the pins that apply to this cycle."""
    forbid = np.zeros(len(ts.cand), dtype=bool)
    notes: list[str] = []
    for pin in pins:
        if isinstance(pin, PinDeparture):
            _departure(ts, model, ix, pin, forbid, notes)
        else:
            _meet(ts, model, ix, pin, forbid, notes)
    return forbid, notes


def find_meets(scenario: Scenario, schedule: pd.DataFrame) -> pd.DataFrame:
    """Crossings of opposing trains on a section (one on its siding), and at stations."""
    runs = schedule[schedule["activity"] == "run"]
    cols = ["train_a", "train_b", "place", "kind", "start_min", "end_min"]
    out = []
    ends = {x.id: frozenset((x.from_, x.to)) for x in scenario.links}
    rows = list(runs.itertuples(index=False))
    for i, a in enumerate(rows):
        for b in rows[i + 1 :]:
            if a.train == b.train or ends.get(a.resource) != ends.get(b.resource):
                continue
            lo, hi = max(a.start_min, b.start_min), min(a.end_min, b.end_min)
            if lo < hi and a.from_node != b.from_node:
                siding = a.resource if scenario.link(a.resource).kind == "siding" else b.resource
                out.append((*sorted((a.train, b.train)), siding, "section", lo, hi))
    waits = schedule[(schedule["activity"] == "wait")]
    for w in waits.itertuples(index=False):
        mine = runs[(runs["train"] == w.train) & (runs["start_min"] >= w.end_min)]
        if mine.empty:
            continue
        nxt = mine.sort_values("start_min").iloc[0]
        came = runs[
            (runs["train"] != w.train)
            & (runs["to_node"] == w.resource)
            & (runs["end_min"] >= w.start_min)
            & (runs["end_min"] <= w.end_min)
        ]
        for b in came.itertuples(index=False):
            if ends.get(b.resource) == ends.get(nxt["resource"]):
                out.append((w.train, b.train, w.resource, "station", b.end_min, w.end_min))
    return pd.DataFrame(out, columns=cols).drop_duplicates().reset_index(drop=True)
