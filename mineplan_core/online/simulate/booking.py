"""Booking the published plan's movements: a hop or a load is booked at its planned
time, or as soon after as the train is ready and the interlocking finds everything
it needs free; a train that cannot go safely is held where it stands.

Booking a hop into a full station or load-out loop first tries to book, ahead of
time, the departure the plan has for a train standing there (`_pull`), undoing it
all if the hop still cannot go; into one that fills up only after the train gets
there, it books the train's own stay through (`_through`: the hop, the loading and
the departure), kept only if the stay ends in time. Slow runs and slow loading apply
when booked.
"""

from __future__ import annotations

import copy
from collections import deque

from ...model.network import steps
from ...model.scenario import Scenario
from ...results.kpis import run_time_min
from ..state import Action, Move, to_steps
from .interlocking import Conflict, Interlocking
from .news import News
from .trains import SimTrain, ends_journey, position, progress


class Booking:
    """Books the trains' planned movements with the interlocking, in planned order.

    `held` keeps each train's last refusal (when, and the conflict), `log` the plans
    dropped because they start where the train is not."""

    def __init__(
        self,
        scenario: Scenario,
        lock: Interlocking,
        holds: set[str],
        trains: dict[str, SimTrain],
        news: News,
    ):
        self.s, self.g = scenario, scenario.time_step_min
        self.lock, self.holds, self.trains, self.news = lock, holds, trains, news
        self.log: list[str] = []
        self.held: dict[str, tuple[int, Conflict]] = {}

    def book_due(self, t: int, horizon: int) -> None:
        """Book, earliest planned first, every movement planned to start by `horizon`
        that can go, until none more can."""
        progressed = True
        while progressed:
            progressed = False
            order = sorted((tr.plan[0].start, tid) for tid, tr in self.trains.items() if tr.plan)
            for start, tid in order:
                if start <= horizon and self.book_next(self.trains[tid], t, depth=1):
                    progressed = True

    def book_next(self, tr: SimTrain, t: int, depth: int) -> bool:
        """Try to book the train's next planned action; True if booked."""
        if tr.status == "done" or not tr.plan:
            return False
        a = tr.plan[0]
        where, free_at = position(tr)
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
            # a refused pull restores every train from a copy: this one's is current
            return a.kind == "hop" and self._through(self.trains[tr.spec.id], a, s, t, depth)
        self._record(tr, a, booked, t)
        return True

    def _record(self, tr: SimTrain, a: Action, booked: Action, t: int) -> None:
        """The train's planned action `a`, booked as `booked`: off its plan, into its rows."""
        where, free_at = position(tr)
        tr.plan.pop(0)
        if free_at is not None and booked.start > free_at:
            tr.rows.append((a.leg, Move("wait", where, where, where, free_at, booked.start)))
        tr.rows.extend((a.leg, m) for m in booked.moves)
        tr.booked.append(booked)
        progress(tr, t, self.lock)

    def _through(self, tr: SimTrain, a: Action, s: int, t: int, depth: int) -> bool:
        """A hop refused because its destination is full at some time after the train
        gets there (its stay is open-ended until its departure is booked, and trains
        are booked to arrive later) may go if the stay there can be booked now to end
        in time: the hop, then the loading and the departure the plan has next, all
        undone if the stay still overlaps a full place. (Without this, a train meant
        to load and leave before the next one arrives waits until that one has been.)"""
        if depth <= 0:
            return False
        moves, used = self._timed(tr, a, s)
        last = moves[-1]
        first = tr.status == "pending" and not tr.booked
        # checked afresh (a refused pull may have left another reason as the train's
        # last refusal); the destination is checked last, so a "full" there means every
        # other rule of the hop holds
        conflict = self._hop_conflict(tr, moves, first)
        if (
            conflict is None
            or conflict.kind != "full"
            or conflict.resource != last.to_node
            or conflict.resource not in self.holds
            or ends_journey(tr, last.to_node)
        ):
            return False
        tid = tr.spec.id
        # it can help only if all in the way arrive after the train, and after the
        # departure the plan has for it there (else it would fail: not even tried)
        leave = next((b.start for b in tr.plan[1:] if b.kind == "hop"), None)
        arrivals = self.lock.arrivals(last.to_node, conflict.others)
        if leave is None or not arrivals or min(arrivals) <= max(last.end, leave):
            return False
        saved = self._snapshot()
        self._commit_hop(tr, a, moves, first)
        self.news.done.update(used)
        self._record(tr, a, Action("hop", a.leg, a.node, moves), t)
        for _ in range(2):  # the loading there (if any), then the departure
            nxt = tr.plan[0] if tr.plan else None
            if nxt is None or not self.book_next(tr, t, depth - 1) or nxt.kind == "hop":
                break
        lock = self.lock
        leaves = lock.visit_end(last.to_node, last.end, tid)
        if leaves is not None and lock.visit_conflict(last.to_node, last.end, leaves, tid) is None:
            self.held.pop(tid, None)
            return True
        self._restore(saved)
        self.held[tid] = (t, conflict)
        return False

    def _load(self, tr: SimTrain, a: Action, s: int) -> Action | None:
        """A loading from s (longer if a slow loading has begun), if the loader is free."""
        dur = steps(self.s.node(a.node).loading_min, self.g)
        extra, event = self.news.slow_loading(a.node, s + dur)
        dur += extra
        if (conflict := self.lock.load_conflict(a.node, s, s + dur, tr.spec.id)) is not None:
            self.held[tr.spec.id] = (s, conflict)
            return None
        if event is not None:
            self.news.done.add(event)
        self.lock.book_load(a.node, s, s + dur, tr.spec.id)
        return Action("load", a.leg, a.node, [Move("load", a.node, a.node, a.node, s, s + dur)])

    def _timed(self, tr: SimTrain, a: Action, s: int) -> tuple[list[Move], list[int]]:
        """The hop's runs as they would happen leaving at s (and slow-run events used)."""
        out: list[Move] = []
        used: list[int] = []
        cur = s
        for m in a.moves:
            need = round(run_time_min(self.s, m.resource, m.from_node) / self.g)
            need += self.news.slow_runs(tr.spec.id, m.resource, cur, used)
            end = cur + need
            if self.s.link(m.resource).kind == "siding":
                end = max(end, m.end)  # keep the planned exit of a siding where possible
            out.append(Move("run", m.resource, m.from_node, m.to_node, cur, end))
            cur = end
        return out, used

    def _hop_conflict(self, tr: SimTrain, moves: list[Move], first: bool) -> Conflict | None:
        """The first rule the hop's runs and visits would break, None if it can go."""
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
        final = ends_journey(tr, last.to_node)
        return lk.visit_conflict(last.to_node, last.end, last.end if final else None, tid)

    def _hop(self, tr: SimTrain, a: Action, s: int, t: int, depth: int) -> Action | None:
        """The hop leaving at s, booked if safe (after pulling forward the departures
        of trains filling its destination); None, and the train held, if not."""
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
        self._commit_hop(tr, a, moves, first)
        self.news.done.update(used)
        return Action("hop", a.leg, a.node, moves)

    def _commit_hop(self, tr: SimTrain, a: Action, moves: list[Move], first: bool) -> None:
        """Book the hop's runs and visits with the interlocking (it was found safe)."""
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
        final = ends_journey(tr, last.to_node)
        lk.open_visit(last.to_node, last.end, tid, last.end if final else None)

    def _pull(self, conflict: Conflict, arrive: int, t: int, depth: int) -> bool:
        """Book early the planned departures of trains standing where we want to arrive."""
        pulled = False
        for other in conflict.others:
            o = self.trains[other]
            for _ in range(2):  # a load and then the departure from a load-out
                if not o.plan or o.plan[0].start >= arrive:
                    break
                if not self.book_next(o, t, depth - 1):
                    break
                pulled = True
        return pulled

    def _snapshot(self):
        """Everything a tentative booking can change: the interlocking, the trains and
        the spent events."""
        trains = {
            tid: (copy.copy(tr), deque(tr.booked), list(tr.plan), list(tr.rows))
            for tid, tr in self.trains.items()
        }
        return copy.deepcopy(self.lock.__dict__), trains, set(self.news.done)

    def _restore(self, saved) -> None:
        """Back to a `_snapshot` (the trains' dict keeps its identity: others hold it)."""
        lock, trains, done = saved
        self.lock.__dict__.update(lock)
        for tid, (tr, booked, plan, rows) in trains.items():
            tr.booked, tr.plan, tr.rows = booked, plan, rows
            self.trains[tid] = tr
        self.news.done = done
