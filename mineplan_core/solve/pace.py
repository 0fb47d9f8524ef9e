"""How long a kind of work takes, learnt as the solve goes: work that would end past the
deadline is not started (issue 19: the whole solve, output written, ends within the
time limit + 0.5 s at any size).

A stage asks `fits(deadline, units)` before each piece of work (a search move, a
priority order, a validation) and `record`s what it took. The estimate per unit is the
largest of the last `WINDOW` samples: on a machine shared with other jobs a move's time
varies several-fold from one to the next, and an estimate that is too low is an
overrun while one too high only ends the stage a move early. Every decision is
"start it or stop here", never "skip this one and do another": a search cut short
is a prefix of the longer one, so a longer budget still never ends worse.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable

#: samples an estimate remembers
WINDOW = 8

Clock = Callable[[], float]


class Pace:
    """The time one unit of some work takes (e.g. re-planning one train, one
    neighbourhood MIP, one validation), from the last few times it was done."""

    def __init__(self, name: str, first_s: float = 0.0, clock: Clock = time.perf_counter):
        self.name, self.clock = name, clock
        self.samples: deque[float] = deque(maxlen=WINDOW)
        self.first_s = first_s  # the estimate before anything was measured
        self.refused = 0  # how often work was not started (for the stage records)

    @property
    def estimate_s(self) -> float:
        """Seconds one unit is expected to take."""
        return max(self.samples) if self.samples else self.first_s

    def fits(self, deadline: float, units: float = 1.0) -> bool:
        """Would `units` of this work, started now, end by `deadline`?"""
        ok = self.clock() + self.estimate_s * units <= deadline
        self.refused += not ok
        return ok

    def record(self, seconds: float, units: float = 1.0) -> None:
        """`units` of this work took `seconds`."""
        if units > 0:
            self.samples.append(max(0.0, seconds) / units)

    def timed(self, units: float = 1.0) -> _Timed:
        """`with pace.timed(n): ...` records the block's time as n units."""
        return _Timed(self, units)


class _Timed:
    def __init__(self, pace: Pace, units: float):
        self.pace, self.units = pace, units

    def __enter__(self) -> _Timed:
        self.t0 = self.pace.clock()
        return self

    def __exit__(self, *_exc) -> None:
        self.pace.record(self.pace.clock() - self.t0, self.units)
