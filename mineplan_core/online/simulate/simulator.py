"""The shift simulator: executes the published plan step by step while things go wrong.

A seeded, time-stepped simulation (one tick = one time step). Each tick it

1. reveals what the dispatcher learns now (a late train at its departure time, a
   hold, a link closure when it starts);
2. completes and starts the booked movements due now;
3. books the published plan's movements that are due: a hop or a load is booked
   at its planned time, or as soon after as the train is ready and the
   interlocking (`interlocking.py`) finds everything it needs free. A train that
   cannot go safely is held where it stands, never sent into a conflict; the next
   cycle re-plans from where it really is.

Booking a hop into a full station or load-out loop first tries to book, ahead of
time, the departure the plan has for a train standing there (so a meet that the
plan times to the minute executes as planned). Physical effects (slow runs,
slow loading) are applied when a movement is booked; every booking is recorded
as executed schedule rows.
"""

from __future__ import annotations

import copy
from collections import deque
from dataclasses import dataclass, field

import pandas as pd

from ...model.network import steps
from ...model.scenario import Possession, Scenario, Train
from ...results.kpis import run_time_min
from ..state import (
    Action,
    Move,
    RailwayState,
    TrainState,
    close_at,
    ending_at,
    hold_points,
    rows_frame,
    to_steps,
)
from . import events as ev
from .interlocking import Conflict, Interlocking


@dataclass
class _Train:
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


class ShiftSimulator:
    """Executes published plans on one shift scenario with a list of disturbances."""

    def __init__(self, scenario: Scenario, events: list | None = None):
        self.s = scenario
        self.g = scenario.time_step_min
        self.lock = Interlocking(scenario)
        self.holds = hold_points(scenario)
        self.t = 0
        self.trains: dict[str, _Train] = {}
        for tr in scenario.trains:
            start = to_steps(tr.depart_min, self.g)
            self.trains[tr.id] = _Train(tr, node=tr.depart_node, ready=start)
        for p in scenario.possessions:
            li = p.link
            self.lock.closures[li].append((int(p.start_min // self.g), to_steps(p.end_min, self.g)))
        self.events = list(events or [])
        self.done_events: set[int] = set()
        self.closures: list[tuple[str, float, float]] = []  # as they happened (minutes)
        self.maintenance: list[tuple[str, float, float]] = []
        self.log: list[str] = []
        self.held: dict[str, tuple[int, Conflict]] = {}  # last refusal per train
        for e in self.events:
            if isinstance(e, ev.LateDeparture):
                self.trains[e.train].late += to_steps(e.minutes, self.g)

    # ---- the clock -----------------------------------------------------------------

    def advance(self, until: int) -> None:
        """Run ticks self.t .. until - 1."""
        for t in range(self.t, until):
            self.settle(t)
            self._book_due(t, t)
        self.t = max(self.t, until)

    def settle(self, t: int) -> None:
        """What happens at t before any new booking: news, arrivals, departures."""
        self._reveal(t)
        for tr in self.trains.values():
            self._progress(tr, t)

    def book_ahead(self, until: int) -> None:
        """Book (commit) the published movements due before `until` (the freeze window)."""
        self._book_due(self.t, until - 1)

    def publish(self, actions: dict[str, list[Action]]) -> None:
        """Replace every train's remaining plan (its booked movements stay)."""
        for tid, tr in self.trains.items():
            tr.plan = list(actions.get(tid, []))

    def close_now(self, link: str, start: int, end: int) -> tuple[int, int] | None:
        """A planned possession (maintenance) taking effect: the link closes from `start`."""
        got = self.lock.add_closure(link, start, end)
        if got is not None:
            self.maintenance.append((link, got[0] * self.g, got[1] * self.g))
        return got

    # ---- news ----------------------------------------------------------------------

    def _reveal(self, t: int) -> None:
        for tr in self.trains.values():
            if tr.status == "pending" and t >= to_steps(tr.spec.depart_min, self.g):
                tr.ready = max(tr.ready, to_steps(tr.spec.depart_min, self.g) + tr.late)
        for i, e in enumerate(self.events):
            if i in self.done_events:
                continue
            if isinstance(e, ev.CloseLink) and t >= int(e.start_min // self.g):
                self.done_events.add(i)
                got = self.lock.add_closure(e.link, t, to_steps(e.end_min, self.g))
                if got is not None:
                    self.closures.append((e.link, got[0] * self.g, got[1] * self.g))
            elif isinstance(e, ev.Hold) and t >= to_steps(e.at_min, self.g):
                self.done_events.add(i)
                tr = self.trains[e.train]
                tr.hold_until = max(tr.hold_until, t + to_steps(e.minutes, self.g))
                tr.ready = max(tr.ready, tr.hold_until)

    # ---- progress of booked movements ----------------------------------------------

    def _progress(self, tr: _Train, t: int) -> None:
        while tr.booked and tr.booked[0].end <= t:
            a = tr.booked.popleft()
            if a.kind == "load":
                tr.status, tr.node, tr.since = "standing", a.node, a.end
                tr.load = (a.start, a.end)
                continue
            tr.node, tr.since, tr.status = a.dest, a.end, "standing"
            tr.load = None
            stops = tr.spec.stops
            if tr.next_stop < len(stops) and a.dest == stops[tr.next_stop]:
                tr.next_stop += 1
                if tr.next_stop == len(stops):
                    tr.status, tr.finish = "done", a.end
                    tr.plan = []
                    self.lock.close_visit(a.dest, a.end, tr.spec.id)
        if tr.booked and tr.booked[0].start <= t:
            tr.status = "moving" if tr.booked[0].kind == "hop" else "loading"

    # ---- booking ---------------------------------------------------------------------

    def _position(self, tr: _Train) -> tuple[str | None, int | None]:
        """Where and from when the train is free after its booked movements."""
        if tr.booked:
            last = tr.booked[-1]
            return (last.dest if last.kind == "hop" else last.node), last.end
        return tr.node, (tr.since if tr.status != "pending" else None)

    def _book_due(self, t: int, horizon: int) -> None:
        progress = True
        while progress:
            progress = False
            order = sorted((tr.plan[0].start, tid) for tid, tr in self.trains.items() if tr.plan)
            for start, tid in order:
                if start <= horizon and self._book_next(self.trains[tid], t, depth=1):
                    progress = True

    def _book_next(self, tr: _Train, t: int, depth: int) -> bool:
        """Try to book the train's next planned action; True if booked."""
        if tr.status == "done" or not tr.plan:
            return False
        a = tr.plan[0]
        where, free_at = self._position(tr)
        if a.node != where or (a.kind == "hop" and not a.complete):
            if a.node != where:
                self.log.append(f"{t}: {tr.spec.id} plan starts at {a.node}, train at {where}")
                tr.plan = []
            return False
        s = max(a.start, t, free_at or 0, tr.hold_until)
        if free_at is None:  # first departure
            s = max(s, to_steps(tr.spec.depart_min, self.g) + tr.late)
        if s >= self.s.n_steps:  # nothing starts once the shift is over
            return False
        booked = self._load(tr, a, s) if a.kind == "load" else self._hop(tr, a, s, t, depth)
        if booked is None:
            return False
        tr.plan.pop(0)
        if free_at is not None and booked.start > free_at:
            tr.rows.append((a.leg, Move("wait", where, where, where, free_at, booked.start)))
        tr.rows.extend((a.leg, m) for m in booked.moves)
        tr.booked.append(booked)
        self._progress(tr, t)
        return True

    def _load(self, tr: _Train, a: Action, s: int) -> Action | None:
        node = self.s.node(a.node)
        dur = steps(node.loading_min, self.g)
        extra_event = None
        for i, e in enumerate(self.events):
            if (
                isinstance(e, ev.SlowLoading)
                and e.node == a.node
                and i not in self.done_events
                and (s + dur) * self.g > e.at_min
            ):
                extra_event = i
                dur += to_steps(e.extra_min, self.g)
                break
        if (conflict := self.lock.load_conflict(a.node, s, s + dur, tr.spec.id)) is not None:
            self.held[tr.spec.id] = (s, conflict)
            return None
        if extra_event is not None:
            self.done_events.add(extra_event)
        self.lock.book_load(a.node, s, s + dur, tr.spec.id)
        return Action("load", a.leg, a.node, [Move("load", a.node, a.node, a.node, s, s + dur)])

    def _timed(self, tr: _Train, a: Action, s: int) -> tuple[list[Move], list[int]]:
        """The hop's runs as they would happen leaving at s (and slow-run events used)."""
        out, used, cur = [], [], s
        for m in a.moves:
            need = round(run_time_min(self.s, m.resource, m.from_node) / self.g)
            for i, e in enumerate(self.events):
                if (
                    isinstance(e, ev.SlowRun)
                    and i not in self.done_events
                    and i not in used
                    and e.train == tr.spec.id
                    and e.link == m.resource
                    and cur * self.g >= e.at_min
                ):
                    need += to_steps(e.extra_min, self.g)
                    used.append(i)
            end = cur + need
            if self.s.link(m.resource).kind == "siding":
                end = max(end, m.end)  # keep the planned exit of a siding where possible
            out.append(Move("run", m.resource, m.from_node, m.to_node, cur, end))
            cur = end
        return out, used

    def _hop_conflict(self, tr: _Train, moves: list[Move], first: bool) -> Conflict | None:
        tid, lk = tr.spec.id, self.lock
        m0 = moves[0]
        if first and (c := lk.visit_conflict(m0.from_node, m0.start, m0.start, tid)):
            return c
        for m in moves:
            way = lk.direction(m.resource, m.from_node)
            if c := lk.run_conflict(m.resource, way, m.start, m.end, tid):
                return c
        for m in moves[:-1]:
            if c := lk.visit_conflict(m.to_node, m.end, m.end, tid):
                return c
        last = moves[-1]
        final = self._ends_journey(tr, last.to_node)
        return lk.visit_conflict(last.to_node, last.end, last.end if final else None, tid)

    def _ends_journey(self, tr: _Train, node: str | None) -> bool:
        """Would arriving at `node` after the booked movements end the train's journey?"""
        ns, stops = tr.next_stop, tr.spec.stops
        for b in tr.booked:
            if b.kind == "hop" and ns < len(stops) and b.dest == stops[ns]:
                ns += 1
        return ns == len(stops) - 1 and node == stops[-1]

    def _hop(self, tr: _Train, a: Action, s: int, t: int, depth: int) -> Action | None:
        moves, used = self._timed(tr, a, s)
        first = tr.status == "pending" and not tr.booked
        conflict = self._hop_conflict(tr, moves, first)
        if (
            conflict is not None
            and conflict.kind == "full"
            and conflict.resource in self.holds
            and depth > 0
        ):
            # book the departures of those in the way, assuming this train leaves as
            # planned; undo everything if it still cannot go
            saved = self._snapshot()
            if not first:
                self.lock.close_visit(a.node, moves[0].start, tr.spec.id)
            if self._pull(conflict, moves[-1].end, t, depth):
                conflict = self._hop_conflict(tr, moves, first)
            if conflict is not None:
                self._restore(saved)
        if conflict is not None:
            self.held[tr.spec.id] = (t, conflict)
            return None
        self.held.pop(tr.spec.id, None)
        tid, lk = tr.spec.id, self.lock
        if first:
            lk.open_visit(moves[0].from_node, moves[0].start, tid, moves[0].start)
        else:
            lk.close_visit(a.node, moves[0].start, tid)
        for m in moves:
            lk.book_run(m.resource, lk.direction(m.resource, m.from_node), m.start, m.end, tid)
        for m in moves[:-1]:
            lk.open_visit(m.to_node, m.end, tid, m.end)
        last = moves[-1]
        final = self._ends_journey(tr, last.to_node)
        lk.open_visit(last.to_node, last.end, tid, last.end if final else None)
        self.done_events.update(used)
        return Action("hop", a.leg, a.node, moves)

    def _pull(self, conflict: Conflict, arrive: int, t: int, depth: int) -> bool:
        """Book early the planned departures of trains standing where we want to arrive."""
        pulled = False
        for other in conflict.others:
            o = self.trains[other]
            for _ in range(2):  # a load and then the departure from a load-out
                if not o.plan or o.plan[0].start >= arrive:
                    break
                if not self._book_next(o, t, depth - 1):
                    break
                pulled = True
        return pulled

    def _snapshot(self):
        trains = {
            tid: (copy.copy(tr), deque(tr.booked), list(tr.plan), list(tr.rows))
            for tid, tr in self.trains.items()
        }
        return copy.deepcopy(self.lock.__dict__), trains, set(self.done_events)

    def _restore(self, saved) -> None:
        lock, trains, done = saved
        self.lock.__dict__.update(lock)
        for tid, (tr, booked, plan, rows) in trains.items():
            tr.booked, tr.plan, tr.rows = booked, plan, rows
            self.trains[tid] = tr
        self.done_events = done

    # ---- views -----------------------------------------------------------------------

    def state(self) -> RailwayState:
        """The railway as the dispatcher sees it now."""
        out = {}
        for tid, tr in self.trains.items():
            out[tid] = TrainState(
                train=tid,
                status=tr.status,
                node=tr.node,
                since=tr.since,
                next_stop=tr.next_stop,
                ready=max(tr.ready, tr.hold_until),
                load=tr.load,
                booked=list(tr.booked),
                finish=tr.finish,
            )
        return RailwayState(self.t, out, list(self.closures), list(self.maintenance))

    def executed(self, upto: int | None = None) -> pd.DataFrame:
        """Everything booked (what happened, and what is committed), in minutes, up to
        step `upto` (default: the shift's end, past which nothing is recorded).

        Once the clock has reached `upto`, a train standing short of its journey's
        end is shown waiting where it stands until then (`model.close_at`)."""
        upto = self.s.n_steps if upto is None else min(upto, self.s.n_steps)
        rows = [(tid, leg, m) for tid, tr in self.trains.items() for leg, m in tr.rows]
        frame = rows_frame(rows, self.g)
        if self.t < upto:  # the future is not a fact yet: only cut it there
            return close_at(self.s, frame, upto * self.g, stand=False)
        return close_at(self.s, frame, upto * self.g)

    def trains_table(self) -> pd.DataFrame:
        """train, status (completed | en_route | cancelled), finish_min."""
        out = []
        for tid, tr in self.trains.items():
            if tr.status == "done":
                out.append((tid, "completed", tr.finish * self.g))
            elif tr.rows:
                out.append((tid, "en_route", None))
            else:
                out.append((tid, "cancelled", None))
        return pd.DataFrame(out, columns=["train", "status", "finish_min"])

    def executed_scenario(self, upto: int | None = None) -> Scenario:
        """The shift scenario with the possessions that really happened, ending at step
        `upto` (default: the shift's own end)."""
        extra = [
            Possession(link=li, start_min=a, end_min=b)
            for li, a, b in self.closures + self.maintenance
        ]
        happened = self.s.model_copy(update={"possessions": [*self.s.possessions, *extra]})
        return happened if upto is None else ending_at(happened, upto)
