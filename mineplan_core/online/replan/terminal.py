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

    With n the plan's end, T the shift's end, u the train's due time (its departure,
    later once reported late), d = max(u, now) its departure in the cycle (the cycle's
    start cost charges beta from d), g the step (steps absolute, costs in minutes):

        n < T:  beta * (T - n) * g + beta * (now - u)^+ * g
        n = T:  max(0, M - 1 - rho * J - max(alpha, beta) * (n - d) * g - L + l)

    with J its whole journey, L = beta * T * g and l = min(L, beta * (now - u)^+ * g).
    Before the shift's end a train held past n is charged as leaving at the shift's end:
    its whole late departure from u (the cycle sinks the part before now, which would
    make holding an overdue train cost what holding a newly due one does). At the
    shift's end it is charged just under M (a train never departed is scored M), still
    less than cancelling it (SKIP, M), and the more overdue, the dearer to hold.
    beta and alpha are the train's own (x its delay weight: priority x class weight).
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
        weight = ts.legs[first].weight  # the train's priority x its class's delay weight
        beta, alpha = w.beta * weight, w.alpha * weight
        overdue = beta * max(0, model.back - e.due) * g  # now - u, in minutes x beta
        if end_abs < model.shift_end:
            extra[hold] += beta * (model.shift_end - end_abs) * g + overdue
        else:
            waiting = max(alpha, beta) * max(0, n - e.arrive) * g
            span = beta * model.shift_end * g
            rank = min(span, overdue) - span  # <= 0: the most overdue holds dearest
            extra[hold] += np.maximum(0.0, w.cancel - 1 - c.cost[hold] - waiting + rank)
    return extra
