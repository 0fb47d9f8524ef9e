"""The shift simulator: executes the published plan step by step while things go wrong.

A seeded, time-stepped simulation (one tick = one time step). Each tick it

1. reveals what the dispatcher learns now (a late train at its departure time, a
   hold, a link closure when it starts; `news.py`);
2. completes and starts the booked movements due now (`trains.py`);
3. books the published plan's movements that are due (`booking.py`): a hop or a
   load is booked at its planned time, or as soon after as the train is ready and
   the interlocking (`interlocking.py`) finds everything it needs free. A train that
   cannot go safely is held where it stands, never sent into a conflict; the next
   cycle re-plans from where it really is.

Every booking is recorded as executed schedule rows (`tables.py` turns them into
the executed schedule, the trains table and the executed scenario).
"""

from __future__ import annotations

import pandas as pd

from ...model.scenario import Scenario
from ..state import Action, RailwayState, hold_points, to_steps
from . import events as ev
from . import tables
from .booking import Booking
from .interlocking import Conflict, Interlocking
from .news import News
from .trains import SimTrain, progress


class ShiftSimulator:
    """Executes published plans on one shift scenario with a list of disturbances.

    The interface the rest of `online/` uses: the clock (`advance`, `settle`,
    `book_ahead`), `publish`, `close_now`, the views (`state`, `executed`,
    `trains_table`, `executed_scenario`) and `trains`, `events`, `closures`,
    `maintenance`."""

    def __init__(self, scenario: Scenario, events: list | None = None):
        self.s = scenario
        self.g = scenario.time_step_min
        self.lock = Interlocking(scenario)
        self.holds = hold_points(scenario)
        self.t = 0
        self.trains: dict[str, SimTrain] = {}
        for tr in scenario.trains:
            start = to_steps(tr.depart_min, self.g)
            self.trains[tr.id] = SimTrain(tr, node=tr.depart_node, ready=start)
        for p in scenario.possessions:
            li = p.link
            self.lock.closures[li].append((int(p.start_min // self.g), to_steps(p.end_min, self.g)))
        self.news = News(scenario, events)
        self.maintenance: list[tuple[str, float, float]] = []
        self.booking = Booking(scenario, self.lock, self.holds, self.trains, self.news)
        for e in self.events:
            if isinstance(e, ev.LateDeparture):
                self.trains[e.train].late += to_steps(e.minutes, self.g)

    @property
    def events(self) -> list:
        """The disturbances (append to add one: the Live page's buttons)."""
        return self.news.events

    @property
    def closures(self) -> list[tuple[str, float, float]]:
        """Link closures of the disturbances as they happened (minutes)."""
        return self.news.closures

    @property
    def log(self) -> list[str]:
        return self.booking.log

    @property
    def held(self) -> dict[str, tuple[int, Conflict]]:
        """Last refusal per train: when, and the conflict."""
        return self.booking.held

    # ---- the clock -----------------------------------------------------------------

    def advance(self, until: int) -> None:
        """Run ticks self.t .. until - 1."""
        for t in range(self.t, until):
            self.settle(t)
            self.booking.book_due(t, t)
        self.t = max(self.t, until)

    def settle(self, t: int) -> None:
        """What happens at t before any new booking: news, arrivals, departures."""
        self.news.reveal(t, self.trains, self.lock)
        for tr in self.trains.values():
            progress(tr, t, self.lock)

    def book_ahead(self, until: int) -> None:
        """Book (commit) the published movements due before `until` (the freeze window)."""
        self.booking.book_due(self.t, until - 1)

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

    # ---- views -----------------------------------------------------------------------

    def state(self) -> RailwayState:
        """The railway as the dispatcher sees it now."""
        return tables.railway_state(self.t, self.trains, self.closures, self.maintenance)

    def executed(self, upto: int | None = None) -> pd.DataFrame:
        """Everything booked (what happened, and what is committed), in minutes, up to
        step `upto` (default: the shift's end, past which nothing is recorded).

        Once the clock has reached `upto`, a train standing short of its journey's
        end is shown waiting where it stands until then (`model.close_at`)."""
        return tables.executed_rows(self.s, self.trains, self.t, upto)

    def trains_table(self) -> pd.DataFrame:
        """train, status (completed | en_route | cancelled | not_departed), finish_min."""
        return tables.trains_table(self.trains, self.g)

    def executed_scenario(self, upto: int | None = None) -> Scenario:
        """The shift scenario with the possessions that really happened, ending at step
        `upto` (default: the shift's own end)."""
        return tables.executed_scenario(self.s, self.closures + self.maintenance, upto)
