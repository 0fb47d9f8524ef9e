"""The warm start of a cycle: the last published plan, shifted and repaired.

Each train's committed movements and then its last published plan (already in
absolute time, so "shifting" is only re-reading it on the new cycle's clock) are
looked up arc by arc in the new model (`pathmap.py`) as far as they still fit.
Trains are laid down committed-furthest-ahead first, then those waiting to leave a
load-out (each needs a free loop track at the step it leaves), then those whose old plan
survives, each completed by prioritised planning (`solve.greedy.plan_train`) around the
others, its old prefix kept: the repair re-routes only where reality diverged.
A train left with no way but cancelling is moved to the front and the pass
repeated (twice at most). The vector is feasible by construction;
`plan_scenario` checks it again and uses it only if it beats a plan from scratch.
"""

from __future__ import annotations

import numpy as np

from ...model.formulation import Formulation
from ...model.timespace import CANCEL, SINK, SKIP, START
from ...solve.greedy import Reservations, plan_train
from ..state import Action, Move
from .adjust import begin, forced_path
from .cycle_model import CycleModel
from .pathmap import CandidateIndex, Mapped, map_rows, stand


def _rows(model: CycleModel, train: str, actions: list[Action]) -> list[Move]:
    e = model.entries[train]
    out = [m for _, m in sorted(e.forced, key=lambda x: x[1].start)]
    d = model.origin
    for a in actions:
        if a.start - d >= e.free_at:
            out += [Move(m.activity, m.resource, m.from_node, m.to_node, m.start - d, m.end - d)
                     for m in a.moves]  # fmt: skip
    return out


def _constrained(form: Formulation, legs: list[int], res: Reservations, prefix: Mapped):
    """Cheapest path for the train that keeps `prefix` (its candidates up to prefix.t)."""
    c = form.ts.cand
    keep = np.zeros(len(c), dtype=bool)
    keep[prefix.chosen] = True
    mine = np.isin(c.leg, legs)
    block = mine & ~keep & (c.t0 < prefix.t)
    starts = [i for i in prefix.chosen if c.kind[i] == START and c.leg[i] == legs[0]]
    if starts:
        block |= (c.leg == legs[0]) & (c.kind == START) & (c.t0 != c.t0[starts[0]])
    saved = res.blocked.copy()
    res.blocked |= block
    path = plan_train(form, legs, res)
    res.blocked = saved
    return path


def repaired_warm_start(
    form: Formulation, model: CycleModel, previous: dict[str, list[Action]]
) -> np.ndarray:
    """A full 0/1 vector: every train's old plan where it still fits, repaired elsewhere."""
    ix = CandidateIndex(form.ts)
    prefixes: dict[str, Mapped] = {}
    for train, e in model.entries.items():
        if train not in ix.by_train:
            continue
        start = begin(ix, e)
        if not start.ok:
            continue
        rows = _rows(model, train, previous.get(train, []))
        prefixes[train] = map_rows(ix, train, start, rows)

    # trains committed furthest ahead first: nobody planned before them can then take
    # what their committed movements hold (those of others end before they are free);
    # then the trains waiting to leave a load-out: such a train needs a free loop track
    # at the step it starts, and laid after the others it found the loop taken by their
    # loadings at every step of a busy cycle, leaving it nothing but being skipped
    loadouts = {n.id for n in model.scenario.nodes if n.kind == "loadout"}

    def key(t: str) -> tuple:
        e = model.entries[t]
        at_loadout = e.kind == "pending" and e.node in loadouts
        return (-e.free_at if e.forced else 0, not at_loadout, not prefixes[t].ok, e.arrive, t)

    order = sorted(prefixes, key=key)
    order += [t for t in ix.by_train if t not in prefixes]
    best, best_cost = None, np.inf
    standing: dict[str, np.ndarray] = {}
    present = [t for t, e in model.entries.items() if e.on_railway]
    first: set[str] = set()  # the trains some pass has already laid first
    for _ in range(3 + len(present)):  # a train left without a plan goes first next time
        x, lost = _lay(form, ix, order, prefixes, standing)
        cost = float(form.cost @ x)  # dropping a train on the line costs most (adjust.py)
        if cost < best_cost:
            best, best_cost = x, cost
        if not lost:
            break
        # a train on the railway cannot vanish: once the greedy loses one, it keeps its
        # committed movements and stands where they leave it (always possible, the
        # railway being as it is), and the others are planned around it
        gone = [t for t in lost if t in present and t not in standing]
        for t in gone:
            path = _standing(form, model, ix, t)
            if path is not None:
                standing[t] = path
        if not gone and set(lost) <= first:
            # every train lost was laid first before and lost all the same (a train not
            # yet departed with no room in the cycle): another pass would lay the same
            # (the loop allows 3 + trains on the line passes, each 0.1-0.25 s when busy)
            break
        first |= set(lost)
        order = lost + [t for t in order if t not in lost]
    return best


def _standing(form: Formulation, model: CycleModel, ix: CandidateIndex, train: str):
    """The train's committed movements, then standing where they leave it until the
    plan's end (None if the model cannot reproduce that)."""
    c, n = form.ts.cand, form.ts.n_steps
    path = forced_path(ix, model.entries[train])
    if not path.ok:
        return None
    legs = ix.by_train[train]
    chosen = list(path.chosen)
    if not path.finished and path.place != SINK:  # not home, not cut off by the end
        leg = legs[path.leg_pos]
        waits = stand(ix, leg, path.place, path.t, n)
        end = ix.horizon.get((leg, path.place, n))
        if waits is None or end is None:
            return None
        chosen += [*waits, end]
    reached = set(c.leg[chosen].tolist())
    chosen += [int(np.flatnonzero((c.leg == leg) & (c.kind == SKIP))[0])
               for leg in legs if leg not in reached]  # fmt: skip
    return np.array(chosen, dtype=np.int64)


def _lay(form: Formulation, ix: CandidateIndex, order: list[str], prefixes: dict, standing):
    """One pass of prioritised planning in `order`, the `standing` trains' paths laid
    first; (vector, trains cancelled)."""
    c = form.ts.cand
    res = Reservations.empty(form)
    x = np.zeros(form.n_vars)
    lost_trains = []
    for path in standing.values():
        x[path] = 1.0
        res.reserve(path)
    for train in order:
        if train in standing:
            continue
        legs = ix.by_train[train]
        prefix = prefixes.get(train)
        path = None
        if prefix is not None and not res.blocked[prefix.chosen].any():
            path = _constrained(form, legs, res, prefix)
            if _lost(c, path, legs):
                path = None
        if path is None:
            path = plan_train(form, legs, res)
        if _lost(c, path, legs):
            lost_trains.append(train)
        x[path] = 1.0
        res.reserve(path)
    x[form.n_x :] = res.y_values()
    return x, lost_trains


def _lost(c, path: np.ndarray, legs: list[int]) -> bool:
    """Is the train cancelled or not run on this path?"""
    skipped = (c.kind[path] == SKIP) & (c.leg[path] == legs[0])
    return bool(skipped.any() or (c.kind[path] == CANCEL).any())
