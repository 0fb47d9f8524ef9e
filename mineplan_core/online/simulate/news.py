"""The disturbances as the simulation meets them: which have happened (revealed at
their time, or used up by a booked movement) and the closures they caused."""

from __future__ import annotations

from ...model.network import steps
from ...model.scenario import Scenario
from ..state import to_steps
from . import events as ev
from .interlocking import Interlocking
from .trains import SimTrain


class News:
    """The shift's disturbances; `done` holds the indices of those already spent."""

    def __init__(self, scenario: Scenario, events: list | None):
        self.g = scenario.time_step_min
        self.events = list(events or [])
        self.done: set[int] = set()
        self.closures: list[tuple[str, float, float]] = []  # as they happened (minutes)

    def reveal(self, t: int, trains: dict[str, SimTrain], lock: Interlocking) -> None:
        """What the dispatcher learns at t: late departures at the departure time, holds
        and link closures when they start."""
        for tr in trains.values():
            if tr.status == "pending" and t >= to_steps(tr.spec.depart_min, self.g):
                tr.ready = max(tr.ready, to_steps(tr.spec.depart_min, self.g) + tr.late)
        for i, e in enumerate(self.events):
            if i in self.done:
                continue
            if isinstance(e, ev.CloseLink) and t >= int(e.start_min // self.g):
                self.done.add(i)
                got = lock.add_closure(e.link, t, to_steps(e.end_min, self.g))
                if got is not None:
                    self.closures.append((e.link, got[0] * self.g, got[1] * self.g))
            elif isinstance(e, ev.Hold) and t >= to_steps(e.at_min, self.g):
                self.done.add(i)
                tr = trains[e.train]
                tr.hold_until = max(tr.hold_until, t + to_steps(e.minutes, self.g))
                tr.ready = max(tr.ready, tr.hold_until)

    def slow_loading(self, node: str, end: int) -> tuple[int, int | None]:
        """Extra steps of the first unspent slow loading at `node` that has begun before
        a loading ending at step `end`, and its index (None: no such event)."""
        for i, e in enumerate(self.events):
            if (
                isinstance(e, ev.SlowLoading)
                and e.node == node
                and i not in self.done
                and end * self.g > e.at_min
            ):
                return to_steps(e.extra_min, self.g), i
        return 0, None

    def slow_runs(
        self, train: str, link: str, at: int, used: list[int], own_min: float = 0.0
    ) -> int:
        """Extra steps of the unspent slow runs of `train` on `link` begun by step `at`
        (and not in `used`, to which their indices are added). `own_min`: the train's
        own run time there (its class's, in minutes): a slow run's `factor` stretches
        it (factor x own_min, in whole steps, instead of own_min in whole steps), its
        `extra_min` adds to it."""
        extra = 0
        for i, e in enumerate(self.events):
            if (
                isinstance(e, ev.SlowRun)
                and i not in self.done
                and i not in used
                and e.train == train
                and e.link == link
                and at * self.g >= e.at_min
            ):
                extra += to_steps(e.extra_min, self.g)
                if e.factor != 1:
                    extra += to_steps(own_min * e.factor, self.g) - steps(own_min, self.g)
                used.append(i)
        return extra
