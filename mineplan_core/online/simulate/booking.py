"""Booking the published plan's movements: a hop or a load is booked at its planned
time, or as soon after as the train is ready and the interlocking finds everything
it needs free; a train that cannot go safely is held where it stands.

A train standing at a hold point has no authority to leave until its departure is
booked, so its stay there is open-ended. A movement that is safe only if trains
standing where it goes leave as the plan says (or if its own train leaves its
destination as planned) is booked together with those planned departures, and
theirs with the departures they in turn rely on, all or nothing (`_Tentative`):
what one train's authority relies on is authorised with it, at its planned time.
So a valid plan, published whole and undisturbed, is booked exactly as planned:
in time order, every movement meets only movements booked at their planned times
and stays that end as planned. Only a disturbance can make a relied-on departure
impossible, and then the movement that relied on it is held, the reason recorded
(`HeldBack`). Slow runs and slow loading apply when booked.
"""

from __future__ import annotations

import copy
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from ...model.network import steps
from ...model.scenario import Scenario
from ...results.kpis import run_time_min
from ..state import Action, Move, to_steps
from .interlocking import Conflict, Interlocking
from .news import News
from .trains import SimTrain, ends_journey, position, progress, stop_hold


@dataclass(frozen=True)
class HeldBack:
    """A movement that started later than the plan published for it, and why (steps)."""

    train: str
    node: str
    activity: str  # hop | load
    planned: int
    started: int
    cause: str


@dataclass
class _Tentative:
    """One booking and the departures it relies on, until kept or taken back: the
    interlocking's own undo, and what the bookings change in the trains and news."""

    booking: Booking
    saved: dict[str, dict] = field(default_factory=dict)
    done: set[int] = field(default_factory=set)
    #: (train, node): the train must be booked to leave `node` as planned
    queue: deque[tuple[str, str]] = field(default_factory=deque)
    visits: list[tuple[str, list]] = field(default_factory=list)  # (node, visit) booked
    held_back: list[HeldBack] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.booking.lock.begin()
        self.done = set(self.booking.news.done)

    def touch(self, tr: SimTrain) -> None:
        """Remember the train as it was before this booking first changes it."""
        if tr.spec.id not in self.saved:
            state = copy.copy(tr.__dict__)
            state.update(booked=deque(tr.booked), plan=list(tr.plan), rows=list(tr.rows))
            self.saved[tr.spec.id] = state

    def verify(self) -> Conflict | None:
        """Every visit booked is clear of every other, none assumed to end as planned."""
        lock = self.booking.lock
        for node, (train, s, e) in self.visits:
            if (c := lock.visit_conflict(node, s, e, train)) is not None:
                return c
        return None

    def keep(self) -> None:
        self.booking.lock.commit()
        self.booking.held_back.extend(self.held_back)

    def undo(self) -> None:
        self.booking.lock.undo()
        for tid, state in self.saved.items():
            self.booking.trains[tid].__dict__.update(state)
        self.booking.news.done = self.done


class Booking:
    """Books the trains' planned movements with the interlocking, in planned order.

    `held` keeps each train's last refusal (when, and the conflict), `held_back` every
    movement started later than planned and why, `log` the plans dropped because they
    start where the train is not."""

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
        self.held_back: list[HeldBack] = []

    def book_due(self, t: int, horizon: int) -> None:
        """Book, earliest planned first, every movement planned to start by `horizon`
        that can go, until none more can."""
        progressed = True
        while progressed:
            progressed = False
            order = sorted((tr.plan[0].start, tid) for tid, tr in self.trains.items() if tr.plan)
            for _, tid in order:
                tr = self.trains[tid]  # a booking may have booked its next action already
                if tr.plan and tr.plan[0].start <= horizon and self.book_next(tr, t):
                    progressed = True

    def book_next(self, tr: SimTrain, t: int) -> bool:
        """Try to book the train's next planned action, with the planned departures it
        relies on (all or nothing); True if booked."""
        if tr.status == "done" or not tr.plan:
            return False
        a = tr.plan[0]
        where, _ = position(tr)
        if a.node != where:
            self.log.append(f"{t}: {tr.spec.id} plan starts at {a.node}, train at {where}")
            tr.plan = []
            return False
        if (s := self._start(tr, a, t)) is None:
            return False
        tentative = _Tentative(self)
        conflict = self._book(tr, a, s, t, tentative)
        while conflict is None and tentative.queue:
            other, node = tentative.queue.popleft()
            conflict = self._leave(self.trains[other], node, t, tentative)
        if conflict is None:
            conflict = tentative.verify()
        if conflict is not None:
            tentative.undo()
            self.held[tr.spec.id] = (t, conflict)
            return False
        tentative.keep()
        self.held.pop(tr.spec.id, None)
        return True

    # ---- one movement --------------------------------------------------------------

    def _bookable(self, a: Action) -> bool:
        """A hop the plan's end cuts off is authorised only if that end is the shift's
        (the train is on its way when the shift ends); a cycle's plan end is not."""
        return a.kind == "load" or a.complete or a.end >= self.s.n_steps

    def _authorisable(self, a: Action) -> bool:
        """Can the action be authorised at its planned time (before the shift's end)?"""
        return self._bookable(a) and a.start < self.s.n_steps

    def _start(self, tr: SimTrain, a: Action, t: int) -> int | None:
        """When the action can start at the earliest (None: not now)."""
        if not self._bookable(a):
            return None
        _, free_at = position(tr)
        s = max(a.start, t, free_at or 0, tr.hold_until)
        if a.kind == "hop":  # a hold at the stop it leaves: not released before it
            s = max(s, stop_hold(tr, self.g))
        if free_at is None:  # first departure
            s = max(s, to_steps(tr.spec.depart_min, self.g) + tr.late)
        return s if s < self.s.n_steps else None  # nothing starts once the shift is over

    def _book(
        self, tr: SimTrain, a: Action, s: int, t: int, tentative: _Tentative
    ) -> Conflict | None:
        """Book the action from s (its `_start`), tentatively; the conflict if it cannot."""
        if a.kind == "load":
            booked, conflict = self._load(a, s, tr.spec.id)
        else:
            booked, conflict = self._hop(tr, a, s, tentative)
        if conflict is not None:
            return conflict
        self._record(tr, a, booked, t, tentative)
        return None

    def _leave(self, tr: SimTrain, node: str, t: int, tentative: _Tentative) -> Conflict | None:
        """Book the train's planned actions at `node` up to its departure from there."""
        while tr.plan and position(tr)[0] == node:
            a = tr.plan[0]
            if a.node != node or (s := self._start(tr, a, t)) is None:
                return None  # it stays: the verification names it in the way
            if (conflict := self._book(tr, a, s, t, tentative)) is not None:
                return conflict
            if a.kind == "hop":
                break
        return None

    def _record(
        self, tr: SimTrain, a: Action, booked: Action, t: int, tentative: _Tentative
    ) -> None:
        """The train's planned action `a`, booked as `booked`: off its plan, into its rows."""
        tentative.touch(tr)
        where, free_at = position(tr)
        if booked.start > a.start:
            tentative.held_back.append(
                HeldBack(
                    tr.spec.id,
                    a.node,
                    a.kind,
                    a.start,
                    booked.start,
                    self._why(tr, a, booked.start),
                )
            )
        tr.plan.pop(0)
        if free_at is not None and booked.start > free_at:
            tr.rows.append((a.leg, Move("wait", where, where, where, free_at, booked.start)))
        tr.rows.extend((a.leg, m) for m in booked.moves)
        tr.booked.append(self._on_its_way(booked))
        progress(tr, t, self.lock)

    def _on_its_way(self, a: Action) -> Action:
        """A hop the shift's end cuts off at a junction (its rows end there, at the end)
        is booked with a step onwards past the shift's end, on another link there: the
        train is on its way then (nowhere to stand), and holds the junction at the end."""
        if a.kind != "hop" or a.dest in self.holds or a.end > self.s.n_steps:
            return a
        last = a.moves[-1]
        ways = [x.id for x in self.s.links if last.to_node in (x.from_, x.to)]
        on = min([x for x in ways if x != last.resource] or [last.resource])
        link = self.s.link(on)
        to = link.to if link.from_ == last.to_node else link.from_
        onwards = Move("run", on, last.to_node, to, last.end, self.s.n_steps + 1)
        return Action(a.kind, a.leg, a.node, [*a.moves, onwards], a.complete)

    def _why(self, tr: SimTrain, a: Action, started: int) -> str:
        """Why the action starts later than planned: the train was not ready (late
        departure, a hold, its movement before ended late), and what was in the way
        after that (the last refusal of a booking)."""
        g = self.g
        _, free_at = position(tr)
        ready, why = a.start, []
        if free_at is not None and free_at > a.start:
            ready, why = free_at, [f"its movement before ended late (at {free_at * g:g} min)"]
        if tr.hold_until > ready:
            ready, why = tr.hold_until, [f"held until {tr.hold_until * g:g} min"]
        if a.kind == "hop" and (hold := stop_hold(tr, g)) > ready:
            ready, why = hold, [f"its stop's hold (not before {hold * g:g} min)"]
        late = to_steps(tr.spec.depart_min, g) + tr.late
        if free_at is None and late > ready:
            ready, why = late, [f"late departure (ready at {late * g:g} min)"]
        if started > ready:
            c = self.held[tr.spec.id][1] if tr.spec.id in self.held else None
            who = f" ({', '.join(c.others)})" if c is not None and c.others else ""
            why.append("booked after its time" if c is None else f"{c.kind} {c.resource}{who}")
        return "; then ".join(why)

    def _load(self, a: Action, s: int, tid: str) -> tuple[Action | None, Conflict | None]:
        """A loading from s (longer if a slow loading has begun), if the loader is free."""
        dur = steps(self.s.loading_min(tid, a.node), self.g)  # its class's loading time
        extra, event = self.news.slow_loading(a.node, s + dur)
        dur += extra
        if (conflict := self.lock.load_conflict(a.node, s, s + dur, tid)) is not None:
            return None, conflict
        if event is not None:
            self.news.done.add(event)
        self.lock.book_load(a.node, s, s + dur, tid)
        load = Move("load", a.node, a.node, a.node, s, s + dur)
        return Action("load", a.leg, a.node, [load]), None

    def _timed(self, tr: SimTrain, a: Action, s: int) -> tuple[list[Move], list[int]]:
        """The hop's runs as they would happen leaving at s (and slow-run events used)."""
        out: list[Move] = []
        used: list[int] = []
        cur = s
        for m in a.moves:
            # the train's own (class's) run time; a slow run is relative to it
            link = self.s.link(m.resource)
            need = round(run_time_min(self.s, m.resource, m.from_node, train=tr.spec.id) / self.g)
            own = self.s.run_min(tr.spec.id, m.resource, m.from_node == link.from_)
            need += self.news.slow_runs(tr.spec.id, m.resource, cur, used, own)
            end = cur + need
            if link.kind == "siding":
                end = max(end, m.end)  # keep the planned exit of a siding where possible
            to = m.to_node
            if to is None:  # cut off by the shift's end: still on the link then
                to = link.to if m.from_node == link.from_ else link.from_
                end = max(end, self.s.n_steps + 1)
            out.append(Move("run", m.resource, m.from_node, to, cur, end))
            cur = end
        return out, used

    # ---- hops ----------------------------------------------------------------------

    def _hop(
        self, tr: SimTrain, a: Action, s: int, tentative: _Tentative
    ) -> tuple[Action | None, Conflict | None]:
        """The hop leaving at s, booked if safe (trusting the planned departures it
        relies on, which are queued to be booked with it); the conflict if not."""
        moves, used = self._timed(tr, a, s)
        first = tr.status == "pending" and not tr.booked
        relied: list[tuple[str, str]] = []
        if (conflict := self._hop_conflict(tr, moves, first, relied)) is not None:
            return None, conflict
        tentative.queue.extend(relied)
        self._commit_hop(tr, a, moves, first, tentative)
        self.news.done.update(used)
        return Action("hop", a.leg, a.node, moves), None

    def _hop_conflict(
        self, tr: SimTrain, moves: list[Move], first: bool, relied: list[tuple[str, str]]
    ) -> Conflict | None:
        """The first rule the hop's runs and visits would break, None if it can go (with
        the departures that relies on added to `relied`)."""
        tid, lk = tr.spec.id, self.lock
        m0 = moves[0]
        if first and (c := self._visit(m0.from_node, m0.start, m0.start, tid, None, relied)):
            return c
        for m in moves:
            way = lk.direction(m.resource, m.from_node)
            if c := lk.run_conflict(m.resource, way, m.start, m.end, tid):
                return c
        for m in moves[:-1]:
            if c := self._visit(m.to_node, m.end, m.end, tid, None, relied):
                return c
        last = moves[-1]
        if ends_journey(tr, last.to_node):
            return self._visit(last.to_node, last.end, last.end, tid, None, relied)
        # its stay there ends when the plan has it leave (after loading, if it loads)
        own = _departure(tr.plan[1:], last.to_node, self._authorisable)
        return self._visit(last.to_node, last.end, None, tid, own, relied)

    def _visit(
        self,
        node: str,
        s: int,
        e: int | None,
        tid: str,
        own: int | None,
        relied: list[tuple[str, str]],
    ) -> Conflict | None:
        """Can the train be at `node` over [s, e] (e None: it stays, `own` its planned
        departure)? If only some standing trains leaving as planned (and, for a stay,
        the train itself) make it so, they go into `relied`."""
        lk = self.lock
        if lk.visit_conflict(node, s, e, tid) is None:
            return None
        conflict = lk.visit_conflict(node, s, e, tid, self._planned_end)
        if conflict is not None and (e is not None or own is None):
            return conflict
        if conflict is not None:  # only if the train itself leaves as planned
            if lk.visit_conflict(node, s, own, tid, self._planned_end) is not None:
                return conflict
            relied.append((tid, node))
            e = own
        # of the trains standing there, rely on as few as it takes: each stays
        # open-ended unless the visit then no longer fits
        stay: set[str] = set()
        for other in sorted(lk.open_stays(node, s, e, tid)):
            if self._planned_end(other) is None:
                continue

            def planned(x: str, also: str = other) -> int | None:
                return None if x in stay or x == also else self._planned_end(x)

            if lk.visit_conflict(node, s, e, tid, planned) is None:
                stay.add(other)
            else:
                relied.append((other, node))
        return None

    def _planned_end(self, train: str) -> int | None:
        """When a train standing without authority to leave is planned to leave (None:
        it is not, or not in a way that can be authorised)."""
        tr = self.trains[train]
        return _departure(tr.plan, position(tr)[0], self._authorisable)

    def _commit_hop(
        self, tr: SimTrain, a: Action, moves: list[Move], first: bool, tentative: _Tentative
    ) -> None:
        """Book the hop's runs and visits with the interlocking (it was found safe)."""
        tid, lk = tr.spec.id, self.lock

        def visit(node: str, s: int, e: int | None) -> None:
            if (v := lk.open_visit(node, s, tid, e)) is not None:
                tentative.visits.append((node, v))

        if first:
            visit(moves[0].from_node, moves[0].start, moves[0].start)
        else:
            lk.close_visit(a.node, moves[0].start, tid)
        for m in moves:
            lk.book_run(m.resource, lk.direction(m.resource, m.from_node), m.start, m.end, tid)
        for m in moves[:-1]:
            visit(m.to_node, m.end, m.end)
        last = moves[-1]
        final = ends_journey(tr, last.to_node)
        visit(last.to_node, last.end, last.end if final else None)


def _departure(
    plan: list[Action], where: str | None, bookable: Callable[[Action], bool]
) -> int | None:
    """The planned start of the first hop of `plan` leaving `where` (after loading
    there), None if the plan has no such departure that can be authorised."""
    for a in plan:
        if a.node != where:
            return None
        if a.kind == "hop":
            return a.start if bookable(a) else None
    return None
