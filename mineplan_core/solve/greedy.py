"""Prioritised planning: trains one at a time, each on its cheapest path around the others.

Paper Section 5.2 asks for warm-start hints; this is the constructive heuristic
that provides them and the answer of last resort. Each train, in priority order,
takes a cheapest path through its own time-space candidates (all its legs
chained, a dynamic programme over time since every move takes >= 1 step), using
only candidates whose capacity rows still have room; its rows are then reserved.
The plan is feasible for the formulation by construction: the capacity rows it
respects are the formulation's own rows, so the result is always a valid warm start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.formulation import Formulation
from ..model.timespace import CANCEL, COMPLETE, CUT, HORIZON, MOVE, SKIP, START


@dataclass
class Reservations:
    """Residual capacity of the formulation's capacity rows, and which candidates they block."""

    form: Formulation
    residual: np.ndarray
    blocked: np.ndarray
    direction: np.ndarray  # per direction-variable: 0 unused, +1 forward, -1 backward

    @classmethod
    def empty(cls, form: Formulation) -> Reservations:
        residual = np.full(form.n_rows, np.inf)
        for name in ("node_capacity", "track_capacity"):
            rows = form.family(name).rows
            residual[rows] = form.row_hi[rows]
        return cls(
            form,
            residual,
            np.zeros(form.n_x, dtype=bool),
            np.zeros(len(form.y_link), dtype=np.int8),
        )

    def reserve(self, chosen: np.ndarray) -> None:
        """Take the rows of `chosen` candidates; block whatever no longer fits."""
        form = self.form
        csc, csr = form.by_column, form.matrix
        dir_rows = form.family("direction").rows
        for j in chosen:
            for r in csc.indices[csc.indptr[j] : csc.indptr[j + 1]]:
                if dir_rows.start <= r < dir_rows.stop:
                    self._set_direction(r - dir_rows.start, dir_rows.start)
                elif np.isfinite(self.residual[r]):
                    self.residual[r] -= 1
                    if self.residual[r] < 1:
                        self.blocked[csr.indices[csr.indptr[r] : csr.indptr[r + 1]]] = True

    def _set_direction(self, k: int, start: int) -> None:
        pair, side = divmod(k, 2)  # rows come as (forward, backward) per (link, step)
        self.direction[pair] = 1 if side == 0 else -1
        csr = self.form.matrix
        other = start + 2 * pair + (1 - side)
        cols = csr.indices[csr.indptr[other] : csr.indptr[other + 1]]
        self.blocked[cols[cols < self.form.n_x]] = True

    def y_values(self) -> np.ndarray:
        return (self.direction > 0).astype(float)


def plan_train(
    form: Formulation, legs: list[int], res: Reservations, cost: np.ndarray | None = None
) -> np.ndarray:
    """Cheapest chained path for one train's legs that fits the reservations.

    `cost` replaces the candidates' own costs for the path search (LP guidance).
    """
    ts, c = form.ts, form.ts.cand
    idx = np.flatnonzero(np.isin(c.leg, legs))
    idx = idx[~res.blocked[idx]]
    kind = c.kind[idx]
    leg_no = np.array([ts.legs[leg].number for leg in c.leg[idx]])
    rank = np.select([kind == START, kind == COMPLETE, kind == MOVE], [0, 1, 3], 2)
    idx = idx[np.lexsort((rank, leg_no, c.t0[idx]))]
    first_leg = legs[0]
    # later legs' starts by the step they begin (the arrival: a dwell's start arc
    # reaches its origin at t1, after the dwell)
    start_of = {
        (int(c.leg[i]), int(c.t0[i])): int(i)
        for i in idx
        if c.kind[i] == START and c.leg[i] != first_leg
    }
    succ = {leg: nxt for leg, nxt in zip(legs, legs[1:], strict=False)}
    best: dict[tuple[int, int, int], tuple[float, int]] = {}
    end_cost, end_at = np.inf, -1
    cost = c.cost if cost is None else cost
    kinds, legs_of = c.kind, c.leg
    srcs, dsts, t0s, t1s = c.src, c.dst, c.t0, c.t1
    for i in idx.tolist():
        k, leg = kinds[i], legs_of[i]
        if k == START:
            if leg == first_leg:
                state = (leg, dsts[i], t1s[i])
                if cost[i] < best.get(state, (np.inf,))[0]:
                    best[state] = (cost[i], i)
            continue
        if k == SKIP:
            if leg == first_leg and cost[i] < end_cost:
                end_cost, end_at = cost[i], i
            continue
        here = best.get((leg, srcs[i], t0s[i]))
        if here is None:
            continue
        value = here[0] + cost[i]
        if k == MOVE:
            state = (leg, dsts[i], t1s[i])
            if value < best.get(state, (np.inf,))[0]:
                best[state] = (value, i)
        elif k == COMPLETE and leg in succ:
            nxt = start_of.get((succ[leg], t0s[i]))
            if nxt is not None:
                state = (succ[leg], dsts[nxt], t1s[nxt])
                if value < best.get(state, (np.inf,))[0]:
                    best[state] = (value, -i - 1)  # negative: via this completion
        elif (k == COMPLETE or k in (HORIZON, CANCEL, CUT)) and value < end_cost:
            end_cost, end_at = value, i
    path = _backtrack(form, best, end_at, start_of)
    # legs the train never reached leave by their skip arc (source row = 1)
    reached = set(c.leg[path].tolist())
    skips = [
        int(np.flatnonzero((c.leg == leg) & (c.kind == SKIP))[0])
        for leg in legs
        if leg not in reached
    ]
    return np.concatenate([path, np.array(skips, dtype=np.int64)])


def _backtrack(form: Formulation, best: dict, end_at: int, start_of: dict) -> np.ndarray:
    c = form.ts.cand
    path = [end_at]
    i = end_at
    while c.kind[i] not in (START, SKIP):
        _, pred = best[(c.leg[i], c.src[i], c.t0[i])]
        if pred < 0:  # reached a later leg's start through its predecessor's completion
            done = -pred - 1
            path.append(start_of[(int(c.leg[i]), int(c.t0[done]))])
            path.append(done)
            i = done
        else:
            path.append(pred)
            i = pred
    return np.array(path[::-1], dtype=np.int64)


def train_order(form: Formulation, seed: int | None = None) -> list[list[int]]:
    """Trains as lists of their leg indices, by scheduled departure; ties by delay weight
    (the heavier first), then shuffled by seed."""
    by_train: dict[str, list[int]] = {}
    for leg in form.ts.legs:
        by_train.setdefault(leg.train, []).append(leg.index)
    trains = list(by_train.values())
    rng = np.random.default_rng(seed)
    keys = [
        (
            form.ts.legs[t[0]].start_step,
            -form.ts.legs[t[0]].weight,
            rng.random() if seed is not None else 0.0,
        )
        for t in trains
    ]
    return [trains[i] for i in sorted(range(len(trains)), key=keys.__getitem__)]


def greedy_plan(
    form: Formulation,
    order: list[list[int]] | None = None,
    fixed: dict[int, np.ndarray] | None = None,
    cost: np.ndarray | None = None,
) -> np.ndarray:
    """Prioritised planning; returns a full 0/1 vector (arcs and direction variables).

    `fixed` maps leg index -> candidate indices already decided (kept as they are,
    reserved first): the repair step of online re-planning. `cost` is the cost
    the path search uses instead of the model's (see `lp_guided_greedy`).
    """
    res = Reservations.empty(form)
    x = np.zeros(form.n_vars)
    fixed = fixed or {}
    for path in fixed.values():
        x[path] = 1.0
        res.reserve(path)
    for legs in order or train_order(form):
        if all(leg in fixed for leg in legs):
            continue
        path = plan_train(form, legs, res, cost)
        x[path] = 1.0
        res.reserve(path)
    x[form.n_x :] = res.y_values()
    return x


def lp_guided_greedy(form: Formulation, x_lp: np.ndarray, weight: float) -> np.ndarray:
    """Prioritised planning that prefers the arcs the LP relaxation uses.

    Each candidate's search cost is its cost minus `weight` x its LP value, so a
    train follows its LP path wherever the trains before it left room; trains
    whose LP path is most fractional go last.
    """
    c = form.ts.cand
    guided = c.cost - weight * x_lp[: form.n_x]
    frac = np.minimum(x_lp[: form.n_x], 1 - x_lp[: form.n_x]).clip(0)
    per_leg = np.bincount(c.leg, weights=frac, minlength=len(form.ts.legs))
    order = train_order(form)
    order.sort(key=lambda legs: float(per_leg[legs].sum()))
    return greedy_plan(form, order=order, cost=guided)


def uncoupled_bound(form: Formulation) -> float:
    """A lower bound: every train on its cheapest path as if it were alone.

    Dropping all capacity rows leaves independent shortest-path problems, so the
    sum of their optima bounds the model from below. Weaker than the LP's bound,
    but ready in milliseconds, so a solve stopped before the LP finished still
    reports an honest gap.
    """
    empty = Reservations.empty(form)
    cost = form.ts.cand.cost
    return float(sum(cost[plan_train(form, legs, empty)].sum() for legs in train_order(form)))
