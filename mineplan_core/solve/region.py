"""The trust region: a model that follows the plan, not the earliest possible times.

A delay band measured from each leg's earliest time must grow to hours on a
congested shift, where trains wait at the depot for hours, and every widening
doubles the model. Instead each leg keeps only the candidates near where the
current plan puts it: at place p, from departing `delta` steps earlier than the
plan and running straight there, to arriving `delta` steps later than the plan
having run straight from there,

    lo(p) = start - delta + d_from(p),     hi(p) = end + delta - d_to(p),

clipped to [earliest(p), n]. The plan itself always lies inside (it is never
at p before start + d_from(p) nor after end - d_to(p)), the window is as wide as
the leg's own waiting plus 2 delta, and it moves with the plan: the region is
rebuilt around every better plan, and `delta` doubles for a leg whose plan sat
on the region's edge.
"""

from __future__ import annotations

import numpy as np

from ..model.expansion import BIG, Expansion
from ..model.routes import Plan, Route
from ..model.timespace import CANCEL, CUT, HORIZON, SKIP


def end_step(exp: Expansion, r: Route) -> int:
    """The step a leg's route ends: its completion or cancellation, else the plan's end."""
    if r.start is None or r.end in (SKIP, HORIZON, CUT):
        return exp.n_steps
    return r.end_step


def region_windows(exp: Expansion, plan: Plan, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) per leg and place: `delta[leg]` steps either side of the plan.

    A leg the plan does not run (cancelled, or after a cancellation) keeps its
    whole reachable window, so the model can bring it back.
    """
    n = exp.n_steps
    lo = exp.earliest.copy()
    hi = np.where(exp.reach, n, -1)
    for r in plan:
        if r.start is None or r.end == CANCEL:
            continue
        li = r.leg
        k = int(delta[li])
        d_from = np.where(np.isfinite(exp.d_from[li]), exp.d_from[li], BIG)
        d_to = np.where(np.isfinite(exp.d_to[li]), exp.d_to[li], BIG)
        lo[li] = np.maximum(exp.earliest[li], r.start - k + d_from).astype(np.int64)
        if r.end in (HORIZON, CUT):  # unfinished: it may be anywhere ahead until the end
            continue
        hi[li] = np.where(exp.reach[li], np.minimum(n, end_step(exp, r) + k - d_to), -1)
    return lo, hi


def at_edge(exp: Expansion, plan: Plan, windows) -> np.ndarray:
    """Per leg: does its route start on its window's lower edge or end on its upper
    edge, where the region (not the railway) stopped it?"""
    lo, hi = windows
    edge = np.zeros(len(exp.legs), dtype=bool)
    for r in plan:
        if r.start is None:
            continue
        leg = exp.legs[r.leg]
        low = lo[r.leg, leg.origin]
        if r.start <= low and low > exp.earliest[r.leg, leg.origin]:
            edge[r.leg] = True
        end = end_step(exp, r)
        high = hi[r.leg, leg.dest]
        if end >= high and high < exp.n_steps:
            edge[r.leg] = True
    return edge
