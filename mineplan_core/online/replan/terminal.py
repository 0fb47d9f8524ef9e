"""What a train held at its origin to the plan's end still costs the shift.

The core model charges a train standing at its origin when the plan ends what
the shift solve charges at that instant: beta for its late departure up to the
plan's end and rho for its whole journey (`expansion.horizon_cost`). In a
cycle that undercharges it: the train still has to leave, and its late
departure goes on accruing after the plan's end; a train never departed by the
shift's end is scored M (the cancellation penalty, `bench/replay_rows.py`'s
`timetable_objective`, the replay summary's `never_departed`). Charged only
per minute of the lookahead, holding an overdue train costs what holding a
newly due one does, and on a dense shift cycle after cycle pushes the same
trains past its end until the shift is over (docs/online.md, "the terminal
cost").
"""

from __future__ import annotations

import numpy as np

from ...model.timespace import HORIZON, TimeSpace
from .cycle_model import CycleModel
from .pathmap import CandidateIndex


def held_costs(ts: TimeSpace, ix: CandidateIndex, model: CycleModel) -> np.ndarray:
    """Extra cost per candidate: a pending train standing at its origin at the plan's end.

    With n the plan's end, T the shift's end (absolute steps), d the train's
    departure in the cycle (when it is ready, not before now), g the step:

        n < T:  beta * (T - n) * g      its late departure accrues to the shift's end
        n = T:  M - 1 - rho * J - max(alpha, beta) * (n - d) * g   (at least 0)

    so that at the shift's end holding it costs just under M, whatever it did
    before, and still less than cancelling it (SKIP, M): a train the plan leaves
    at its origin then is one the shift scores as never departed.
    """
    c = ts.cand
    extra = np.zeros(len(c))
    w, g = model.scenario.weights, model.step_min
    n = ts.n_steps
    end_abs = model.origin + n
    for e in model.entries.values():
        if e.kind != "pending" or e.forced or e.train not in ix.by_train:
            continue
        first = ix.by_train[e.train][0]
        hold = (c.leg == first) & (c.kind == HORIZON) & (c.src == ts.legs[first].origin)
        if not hold.any():
            continue
        if end_abs < model.shift_end:
            extra[hold] += w.beta * (model.shift_end - end_abs) * g
        else:
            waiting = max(w.alpha, w.beta) * max(0, n - e.arrive) * g
            extra[hold] += np.maximum(0.0, w.cancel - 1 - c.cost[hold] - waiting)
    return extra
