"""Carry a plan from one model to another: the same arcs, found again by their keys.

Used when a model is rebuilt (a wider delay band, the next online cycle): every
chosen arc of the old plan is looked up in the new candidates by (train, leg
number, kind, places, steps); direction variables are derived from the arcs. The
result may be infeasible in the new model (the world changed); callers hand it
over as a warm start, which is checked before use.
"""

from __future__ import annotations

import numpy as np

from ..model.formulation import Formulation
from ..model.timespace import TimeSpace


def _keys(ts: TimeSpace, idx: np.ndarray, shift_steps: int = 0) -> list[tuple]:
    c = ts.cand
    legs = ts.legs
    place_id = [p.id for p in ts.net.places]
    out = []
    for i in idx:
        leg = legs[int(c.leg[i])]
        src = "source" if c.src[i] < 0 else place_id[int(c.src[i])]
        dst = "sink" if c.dst[i] < 0 else place_id[int(c.dst[i])]
        out.append(
            (leg.train, leg.number, int(c.kind[i]), src, dst, int(c.t0[i]) - shift_steps,
             int(c.t1[i]) - shift_steps)
        )  # fmt: skip
    return out


def map_solution(
    old: TimeSpace, x_old: np.ndarray, form: Formulation, shift_steps: int = 0
) -> np.ndarray:
    """The old plan's arcs (moved `shift_steps` earlier) as a 0/1 vector of `form`."""
    chosen = np.flatnonzero(x_old[: len(old.cand)] > 0.5)
    wanted = set(_keys(old, chosen, shift_steps))
    new = form.ts
    everything = np.arange(len(new.cand))
    x = np.zeros(form.n_vars)
    for i, key in zip(everything, _keys(new, everything), strict=True):
        if key in wanted:
            x[i] = 1.0
    x[form.n_x :] = directions_from_arcs(form, x)
    return x


def directions_from_arcs(form: Formulation, x: np.ndarray) -> np.ndarray:
    """y(l, q) = 1 where some train uses link l forwards at step q."""
    rows = form.family("direction").rows
    if rows.stop == rows.start:
        return np.zeros(0)
    xa = x.copy()
    xa[form.n_x :] = 0.0
    use = form.matrix[rows] @ xa
    return (use[0::2] > 0.5).astype(float)
