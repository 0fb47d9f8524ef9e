"""A simulated train and how it moves forward: its booked movements complete as the
clock passes their ends (arrivals, stops reached, journeys ended)."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from ...model.scenario import Stop, Train
from ..state import Action, Move, to_steps
from .interlocking import Interlocking


@dataclass
class SimTrain:
    """One train as the simulator knows it (the truth, not the dispatcher's view)."""

    spec: Train
    status: str = "pending"
    node: str | None = None
    since: int | None = None
    next_stop: int = 0
    ready: int = 0  # what the dispatcher knows
    late: int = 0  # hidden delay of the first departure
    hold_until: int = 0  # revealed hold: no movement starts before this
    booked: deque = field(default_factory=deque)
    plan: list[Action] = field(default_factory=list)
    load: tuple[int, int] | None = None
    finish: int | None = None
    rows: list[tuple[int, Move]] = field(default_factory=list)
    cancelled: bool = False  # the last plan published cancels it
    stop_since: int | None = None  # arrival at the stop it reached last (its dwell)


def progress(tr: SimTrain, t: int, lock: Interlocking) -> None:
    """Complete the train's booked movements that have ended by t (a journey that
    ends closes its last visit) and mark it moving or loading if one has begun."""
    while tr.booked and tr.booked[0].end <= t:
        a = tr.booked.popleft()
        if a.kind == "load":
            tr.status, tr.node, tr.since = "standing", a.node, a.end
            tr.load = (a.start, a.end)
            continue
        tr.node, tr.since, tr.status = a.dest, a.end, "standing"
        tr.load = None
        stops = tr.spec.stop_nodes
        if tr.next_stop < len(stops) and a.dest == stops[tr.next_stop]:
            tr.next_stop += 1
            tr.stop_since = a.end
            if tr.next_stop == len(stops):
                tr.status, tr.finish = "done", a.end
                tr.plan = []
                lock.close_visit(a.dest, a.end, tr.spec.id)
    if tr.booked and tr.booked[0].start <= t:
        tr.status = "moving" if tr.booked[0].kind == "hop" else "loading"


def position(tr: SimTrain) -> tuple[str | None, int | None]:
    """Where and from when the train is free after its booked movements."""
    if tr.booked:
        last = tr.booked[-1]
        return (last.dest if last.kind == "hop" else last.node), last.end
    return tr.node, (tr.since if tr.status != "pending" else None)


def ends_journey(tr: SimTrain, node: str | None) -> bool:
    """Would arriving at `node` after the booked movements end the train's journey?"""
    ns, stops = tr.next_stop, tr.spec.stop_nodes
    for b in tr.booked:
        if b.kind == "hop" and ns < len(stops) and b.dest == stops[ns]:
            ns += 1
    return ns == len(stops) - 1 and node == stops[-1]


def stop_hold(tr: SimTrain, g: float) -> int:
    """The first step the train may leave the place its booked movements leave it at,
    if that is one of its stops with a hold (issue 21): not before the stop's
    `earliest_min`, nor before `dwell_min` after it arrived there (a loading there
    counts towards it); 0 where it holds nothing."""
    if not any(isinstance(x, Stop) and x.holds for x in tr.spec.stops):
        return 0  # the common case, asked at every booking: no stop of it holds
    rules = tr.spec.stop_rules
    ns, arrived = tr.next_stop, tr.stop_since
    for b in tr.booked:
        if b.kind == "hop" and ns < len(rules) and b.dest == rules[ns].node:
            ns, arrived = ns + 1, b.end
    if not 1 <= ns < len(rules) or arrived is None or position(tr)[0] != rules[ns - 1].node:
        return 0
    rule = rules[ns - 1]
    floor = 0 if rule.earliest_min is None else to_steps(rule.earliest_min, g)
    if rule.dwell_min > 0:
        floor = max(floor, arrived + to_steps(rule.dwell_min, g))
    return floor
