"""Why it waits: for every wait in a plan, the train, possession or queue it waits for.

A wait is a `wait` row at a station or load-out loop, the part of a siding run
beyond its running time (standing in the loop), or a first departure later than
scheduled. For each, the running that follows is replayed as if the train had left
when the wait began (at nominal running times), and checked against the
plan up to where the plan next stops it: the obstruction that lasts longest names
the cause —

* `opposing`: a train coming the other way on a link ahead (a meet or a cross);
* `leader`: a train ahead in the same direction on a single-track link;
* `loadout_queue`: another train on the load-out's loader;
* `room`: the next station or loop is full;
* `possession`: a link ahead is closed;
* `hold`: the stop's hold (issue 21): the train may not leave it earlier
  (`earliest_min`) or must stand there longer (`dwell_min` from its arrival);
* `none`: nothing in the way, the plan holds the train by choice (its costs, the
  planning horizon, a pin).
"""

from __future__ import annotations

from collections import defaultdict

import pandas as pd

from ...model.network import steps
from ...model.scenario import Scenario, Train
from ...results.kpis import loading_time_min, run_time_min
from ..state import node_or_none

WAIT_COLUMNS = ["train", "leg", "place", "start_min", "end_min", "minutes", "cause", "other"]
WAIT_COLUMNS += ["message"]


def _onward(rows: list, i: int) -> list:
    """Run rows from index i until the plan next stops the train (a wait, a load, a leg end)."""
    out = []
    for r in rows[i:]:
        if r.activity != "run" or (out and r.leg != out[-1].leg):
            break
        out.append(r)
        if r.to_node is None:
            break
    return out


def _hold_cause(spec: Train | None, leg: int, place: str, rows: list) -> list:
    """The stop's hold as a cause of waiting there before leaving: (release, "hold", "",
    place), the release the later of `earliest_min` and the arrival (the leg's first
    row) plus `dwell_min`; none where the stop holds nothing."""
    if spec is None or not 2 <= leg <= len(spec.stops):
        return []
    rule = spec.stop_rules[leg - 2]  # leg k leaves stop k-1
    if rule.node != place or not rule.holds:
        return []
    arrive = next(float(r.start_min) for r in rows if r.leg == leg)
    release = max(rule.earliest_min or 0.0, arrive + rule.dwell_min if rule.dwell_min else 0.0)
    return [(release, "hold", "", place)]


def _visits(df: pd.DataFrame, holds: set[str]) -> dict:
    """Per hold point: (train, arrive, depart) of every stay, from the plan's rows."""
    out = defaultdict(list)
    for train, rows in df.groupby("train"):
        runs = list(rows[rows["activity"] == "run"].sort_values("start_min").itertuples())
        for a, b in zip(runs, [*runs[1:], None], strict=False):  # no runs: no stays
            if a.to_node in holds:
                out[a.to_node].append((train, a.end_min, a.end_min if b is None else b.start_min))
    return out


class _Explainer:
    def __init__(self, scenario: Scenario, df: pd.DataFrame):
        self.s = scenario
        self.df = df
        self.holds = {n.id for n in scenario.nodes if n.kind != "junction"}
        self.runs = defaultdict(list)
        for r in df[df["activity"] == "run"].itertuples(index=False):
            self.runs[r.resource].append(r)
        self.loads = defaultdict(list)
        for r in df[df["activity"] == "load"].itertuples(index=False):
            self.loads[r.resource].append(r)
        self.visits = _visits(df, self.holds)

    def link_causes(self, train: str, hop: list, leave: float, first_half: bool) -> list:
        """Obstructions of the hop replayed from `leave`: (until, cause, other, where)."""
        out, t = [], leave
        for k, r in enumerate(hop):
            link = self.s.link(r.resource)
            need = run_time_min(self.s, r.resource, r.from_node, train=train)
            if k == 0 and first_half and link.kind == "siding":  # from the loop's middle on
                need -= run_time_min(self.s, r.resource, r.from_node, to_middle=True, train=train)
            a, b = t, t + need
            for p in self.s.possessions:
                if p.link == link.id and a < p.end_min and b > p.start_min:
                    out.append((p.end_min, "possession", "", link.id))
            for o in self.runs[link.id]:
                if o.train == train or not (a < o.end_min and b > o.start_min):
                    continue
                if o.from_node != r.from_node:
                    out.append((o.end_min, "opposing", o.train, link.id))
                elif link.capacity == 1 or link.kind == "siding":
                    out.append((o.end_min, "leader", o.train, link.id))
            if r.to_node is not None and r.to_node not in self.holds:  # a junction, passed at b
                out += self.junction_causes(train, r, b)
            elif r.to_node is not None:
                out += self.room_causes(train, r.to_node, b)
            t = b
        return out

    def room_causes(self, train: str, node_id: str, at: float) -> list:
        """A station or loop that would be full when the train got there."""
        node = self.s.node(node_id)
        cap = node.tracks if node.kind == "station" else node.loop_capacity
        there = [v for v in self.visits[node_id] if v[0] != train and v[1] <= at <= v[2]]
        if len(there) < cap:
            return []
        return [(max(v[2] for v in there), "room", ",".join(v[0] for v in there), node_id)]

    def junction_causes(self, train: str, r, at: float) -> list:
        """Others at junction `r.to_node` at the instant `at` this train would pass it."""
        km = {n.id: n.km for n in self.s.nodes}
        way = km[r.to_node] - km[r.from_node]
        out = []
        for rows in self.runs.values():
            for o in rows:
                if o.train == train or not (
                    (o.to_node == r.to_node and o.end_min == at)
                    or (o.from_node == r.to_node and o.start_min == at)
                ):
                    continue
                theirs = km.get(o.to_node or "", 0) - km[o.from_node]
                kind = "opposing" if theirs * way < 0 else "leader"
                out.append((at + self.s.time_step_min, kind, o.train, r.to_node))
        return out

    def load_causes(self, train: str, node: str, leave: float) -> list:
        g = self.s.time_step_min
        need = steps(loading_time_min(self.s, train, node), g) * g  # its class's loading
        return [
            (o.end_min, "loadout_queue", o.train, node)
            for o in self.loads[node]
            if o.train != train and leave < o.end_min and leave + need > o.start_min
        ]


def _message(train, place, s, e, cause, other, where) -> str:
    span = f"at {place} {s:g}–{e:g} min"
    return {
        "opposing": f"{train} waits {span} for {other}, coming the other way via {where}",
        "leader": f"{train} waits {span} behind {other}, ahead of it on {where}",
        "loadout_queue": f"{train} queues {span} while {other} loads",
        "room": f"{train} waits {span}: no room at {where} ({other} there)",
        "possession": f"{train} waits {span}: {where} is closed",
        "hold": f"{train} waits {span}: its hold at {where} (it may not leave earlier)",
        "none": f"{train} waits {span}: nothing in the way (the plan's choice)",
    }[cause]


def why_waits(scenario: Scenario, schedule: pd.DataFrame, min_wait: float = 0.0) -> pd.DataFrame:
    """One row per wait of `schedule` with its cause (see the module docstring)."""
    # a run cut off by the plan's end has no to_node: empty in a CSV, NaN or None here
    to = pd.Series([node_or_none(v) for v in schedule["to_node"]], schedule.index, object)
    schedule = schedule.assign(to_node=to)
    ex = _Explainer(scenario, schedule)
    out = []
    departs = {t.id: (t.depart_min, t.depart_node) for t in scenario.trains}
    specs = {t.id: t for t in scenario.trains}
    for train, rows in schedule.groupby("train", sort=False):
        rows = list(rows.sort_values(["start_min", "leg", "seq"]).itertuples(index=False))
        for i, r in enumerate(rows):
            waits = []
            dep_min, dep_node = departs.get(train, (0.0, None))
            first = i == 0 and r.leg == 1 and r.from_node == dep_node and r.activity == "run"
            if first and r.start_min > dep_min + 1e-9:  # a late first departure
                waits.append((r.leg, r.from_node, dep_min, r.start_min, i, False))
            if r.activity == "wait" and r.end_min > r.start_min:
                waits.append((r.leg, r.resource, r.start_min, r.end_min, i + 1, False))
            if r.activity == "run" and scenario.link(r.resource).kind == "siding" and r.to_node:
                need = run_time_min(scenario, r.resource, r.from_node, train=train)
                if r.end_min - r.start_min > need + 1e-9:
                    half = run_time_min(scenario, r.resource, r.from_node, to_middle=True,
                                        train=train)  # fmt: skip
                    waits.append((r.leg, r.resource, r.start_min + half,
                                  r.end_min - (need - half), i, True))  # fmt: skip
            for leg, place, s, e, j, on_siding in waits:
                if e - s <= min_wait + 1e-9 or j >= len(rows):
                    continue
                nxt = rows[j]
                if nxt.activity == "load":
                    causes = ex.load_causes(train, nxt.resource, s)
                else:
                    hop = _onward(rows, j)
                    causes = ex.link_causes(train, hop, s, on_siding) if hop else []
                    if hop and not on_siding:  # leaving a stop: its hold may keep it
                        causes += _hold_cause(specs.get(train), int(leg), place, rows)
                until, cause, other, where = max(causes, default=(e, "none", "", place))
                msg = _message(train, place, s, e, cause, other, where)
                out.append((train, int(leg), place, s, e, e - s, cause, other, msg))
    return pd.DataFrame(out, columns=WAIT_COLUMNS)
