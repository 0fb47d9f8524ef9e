"""The mixed-integer program of paper Section 4, as sparse arrays.

Variables: x[c] in {0, 1} for every candidate time-space arc c of `TimeSpace`
(one per leg per arc), then y[l, q] in {0, 1} for the direction of each link of
capacity > 1 at each step where opposing trains could meet on it.

The model is the list of `add_<family>` calls in `build_formulation`; each adds
rows lo <= A x <= hi and documents the formula it implements. No solver is called
here: `backends/` hand the same arrays to highspy or Pyomo.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.sparse import coo_matrix, csc_matrix, csr_matrix

from .network import LOAD
from .timespace import CANCEL, COMPLETE, MOVE, MOVING, SINK, SKIP, SOURCE, START, TimeSpace


@dataclass
class Family:
    name: str
    rows: slice
    paper: str


@dataclass
class LinearProgram:
    """min cost.x subject to row_lo <= matrix x <= row_hi, 0 <= x <= 1: what a backend needs."""

    matrix: csr_matrix
    cost: np.ndarray
    row_lo: np.ndarray
    row_hi: np.ndarray

    @property
    def n_vars(self) -> int:
        return self.matrix.shape[1]

    @property
    def n_rows(self) -> int:
        return self.matrix.shape[0]

    @property
    def nnz(self) -> int:
        return self.matrix.nnz

    @cached_property
    def by_column(self) -> csc_matrix:
        """The matrix in column order (the rows each variable is in), built on first use.

        The matrix is never changed after the model is built, so one copy serves
        every caller (prioritised planning asks for it once per train)."""
        return self.matrix.tocsc()

    def restricted(self, keep: np.ndarray, values: np.ndarray) -> LinearProgram:
        """The same rows over only the columns `keep`, the others fixed at `values`."""
        fixed = np.ones(self.n_vars, dtype=bool)
        fixed[keep] = False
        shift = self.matrix[:, fixed] @ values[fixed]
        return LinearProgram(
            self.matrix[:, keep], self.cost[keep], self.row_lo - shift, self.row_hi - shift
        )


@dataclass
class Formulation(LinearProgram):
    """The model of one time-space network, with the index objects to read it back."""

    ts: TimeSpace | None = None
    n_x: int = 0  # x[c] for the first n_x columns, direction variables y after them
    y_link: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    y_step: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    families: list[Family] = field(default_factory=list)

    def family(self, name: str) -> Family:
        """The row family called `name` (its rows are `family(name).rows`)."""
        for f in self.families:
            if f.name == name:
                return f
        known = ", ".join(f.name for f in self.families)
        raise LookupError(f"the model has no row family called {name!r}; it has {known}")


class _Rows:
    """Accumulates COO triplets row family by row family."""

    def __init__(self) -> None:
        self.r: list[np.ndarray] = []
        self.c: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.lo: list[np.ndarray] = []
        self.hi: list[np.ndarray] = []
        self.n = 0
        self.families: list[Family] = []

    def add(self, name: str, paper: str, keys, cols, vals, lo, hi) -> np.ndarray:
        """Rows numbered by unique `keys`; lo/hi are scalars or per-unique-key arrays."""
        uniq, rows = np.unique(np.asarray(keys, dtype=np.int64), return_inverse=True)
        m = len(uniq)
        self.r.append(rows + self.n)
        self.c.append(np.asarray(cols, dtype=np.int64))
        self.v.append(np.asarray(vals, dtype=np.float64))
        self.lo.append(np.broadcast_to(np.asarray(lo, dtype=np.float64), (m,)))
        self.hi.append(np.broadcast_to(np.asarray(hi, dtype=np.float64), (m,)))
        self.families.append(Family(name, slice(self.n, self.n + m), paper))
        self.n += m
        return uniq


@dataclass(frozen=True)
class Taken:
    """Capacity other trains already hold, per step (a model of only some trains, the
    rest fixed: a neighbourhood of the search). Counts as the capacity rows count."""

    groups: np.ndarray  # (place groups, steps) trains standing in each group
    resources: np.ndarray  # (resources, steps) trains holding each resource


def build_formulation(ts: TimeSpace, taken: Taken | None = None) -> Formulation:
    """Assemble every constraint family of the model (paper Section 4.4).

    With `taken`, the node and track capacities are what the other trains leave
    (candidates those trains block outright are the caller's to remove first).
    """
    rows = _Rows()
    add_leg_source(rows, ts)
    add_flow_conservation(rows, ts)
    add_node_capacity(rows, ts, None if taken is None else taken.groups)
    add_track_capacity(rows, ts, None if taken is None else taken.resources)
    y_link, y_step = add_direction_exclusion(rows, ts)
    add_leg_chaining(rows, ts)
    n = len(ts.cand) + len(y_link)
    matrix = coo_matrix(
        (np.concatenate(rows.v), (np.concatenate(rows.r), np.concatenate(rows.c))),
        shape=(rows.n, n),
    ).tocsr()
    cost = np.concatenate([ts.cand.cost, np.zeros(len(y_link))])
    return Formulation(
        ts=ts,
        n_x=len(ts.cand),
        y_link=y_link,
        y_step=y_step,
        cost=cost,
        matrix=matrix,
        row_lo=np.concatenate(rows.lo),
        row_hi=np.concatenate(rows.hi),
        families=rows.families,
    )


def add_leg_source(rows: _Rows, ts: TimeSpace) -> None:
    """sum_{(s0^t, j) in Outb(s0^t)} x^t = 1 for every leg t.

    Paper: the source half of flow conservation. The source's outbound arcs are
    the start arcs (one per allowed departure step) and the skip arc, which
    takes the leg straight to the sink (cancelled, or its predecessor never
    arrived), so cancelling everyone is always a feasible plan. The sink half
    (sum into s1 = 1) follows from this row and conservation, so it is omitted.
    """
    c = ts.cand
    idx = np.flatnonzero(c.src == SOURCE)
    rows.add(
        "leg_source", "4.4 flow conservation (source)", c.leg[idx], idx, np.ones(len(idx)), 1, 1
    )


def _state_key(ts: TimeSpace, leg, place, step) -> np.ndarray:
    return (leg * ts.net.n_places + place) * (ts.n_steps + 1) + step


def add_flow_conservation(rows: _Rows, ts: TimeSpace) -> None:
    """sum_{Outb(i)} x^t - sum_{Inb(i)} x^t = 0 for every leg t and node i = (place, step).

    Only (leg, place, step) states that some candidate touches get a row; a state
    reached by an arc but left by none therefore forces that arc to zero.
    """
    c = ts.cand
    out = np.flatnonzero(c.src != SOURCE)
    inn = np.flatnonzero(c.dst != SINK)
    keys = np.concatenate(
        [
            _state_key(ts, c.leg[out], c.src[out], c.t0[out]),
            _state_key(ts, c.leg[inn], c.dst[inn], c.t1[inn]),
        ]
    )
    cols = np.concatenate([out, inn])
    vals = np.concatenate([np.ones(len(out)), -np.ones(len(inn))])
    rows.add("flow_conservation", "4.4 flow conservation", keys, cols, vals, 0, 0)


def _capacity_rows(rows: _Rows, ts, name, paper, keys, cols, cap_of_key) -> None:
    """Add sum <= capacity rows, dropping those no more legs than capacity can reach.

    Each leg carries one unit of flow along one path, so it contributes at most 1
    to any occupancy row; a row reachable by <= capacity legs can never bind.
    """
    if len(keys) == 0:
        rows.add(name, paper, [], [], [], 0, 0)
        return
    legs = ts.cand.leg[cols]
    # distinct (key, leg) pairs as one integer each (`np.unique(axis=1)` on the stacked
    # pair sorted rows of a structured view: most of a cycle model's build)
    n = len(ts.legs) + 1
    pair = np.unique(np.asarray(keys, dtype=np.int64) * n + legs)
    uk, n_legs = np.unique(pair // n, return_counts=True)
    cap = cap_of_key(uk)
    binding = uk[n_legs > cap]
    keep = np.isin(keys, binding)
    rows.add(name, paper, keys[keep], cols[keep], np.ones(keep.sum()), -np.inf, cap_of_key(binding))


def add_node_capacity(rows: _Rows, ts: TimeSpace, taken: np.ndarray | None = None) -> None:
    """sum_t sum_{(j, i) in Inb(i)} x^t <= cap(i) for every node i = (place, step).

    Paper: node capacity, with capacity 1. Here places are grouped (a station's
    tracks, a load-out's entry + exit = its loop) and the group's capacity is the
    node's `tracks` or `loop_capacity`. Inbound arcs are arrivals and waits into
    the step; a load-out also counts the trains mid-loading (t0 < q < t1), so the
    row is the number of trains standing there at q (a loading the plan's end cuts
    off, up to and including the end), and a station counts a train cancelled there
    at every step after, to the plan's end (it is taken out of the plan, not off
    the railway: it stands on its track). Start arcs of later legs are the same
    train continuing, so only first legs' starts count — except a later leg's start
    that stands its dwell (t0 < t1, docs/model.md): it counts over (t0, t1], the
    steps it stands at its origin before its own moves begin.
    """
    c, net = ts.cand, ts.net
    n1 = ts.n_steps + 1
    group_of = np.array([p.group for p in net.places], dtype=np.int64)
    group_cap = np.array([g.capacity for g in net.groups], dtype=np.float64)
    first = np.array([leg.is_first for leg in ts.legs], dtype=bool)
    inflow = np.flatnonzero(((c.kind == MOVE) | ((c.kind == START) & first[c.leg])) & (c.dst >= 0))
    keys = [group_of[c.dst[inflow]] * n1 + c.t1[inflow]]
    cols = [inflow]
    load = np.flatnonzero(
        np.isin(c.kind, MOVING) & (np.where(c.arc >= 0, net.arc_kind[c.arc], -1) == LOAD)
    )
    inner = c.t1[load] - c.t0[load] - (c.kind[load] == MOVE)
    if inner.sum() > 0:
        rep = np.repeat(load, inner)
        off = np.arange(inner.sum()) - np.repeat(np.cumsum(inner) - inner, inner) + 1
        keys.append(group_of[c.src[rep]] * n1 + c.t0[rep] + off)
        cols.append(rep)
    dwell = np.flatnonzero((c.kind == START) & ~first[c.leg] & (c.t1 > c.t0))
    if len(dwell):
        span = c.t1[dwell] - c.t0[dwell]
        rep = np.repeat(dwell, span)
        off = np.arange(span.sum()) - np.repeat(np.cumsum(span) - span, span) + 1
        keys.append(group_of[c.dst[rep]] * n1 + c.t0[rep] + off)
        cols.append(rep)
    # a train cancelled at a station stands there, on its track, to the plan's end
    cancel = np.flatnonzero(c.kind == CANCEL)
    after = ts.n_steps - c.t0[cancel]
    if after.sum() > 0:
        rep = np.repeat(cancel, after)
        off = np.arange(after.sum()) - np.repeat(np.cumsum(after) - after, after) + 1
        keys.append(group_of[c.src[rep]] * n1 + c.t0[rep] + off)
        cols.append(rep)
    _capacity_rows(
        rows,
        ts,
        "node_capacity",
        "4.4 node capacity",
        np.concatenate(keys),
        np.concatenate(cols),
        lambda k: group_cap[k // n1] - (0 if taken is None else taken[k // n1, k % n1]),
    )


def _occupancy(ts: TimeSpace, movers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(candidate, step q) for every step q in (t0, t1] a moving candidate occupies."""
    c = ts.cand
    dur = c.t1[movers] - c.t0[movers]
    rep = np.repeat(movers, dur)
    q = c.t0[rep] + 1 + np.arange(dur.sum()) - np.repeat(np.cumsum(dur) - dur, dur)
    return rep, q


def add_track_capacity(rows: _Rows, ts: TimeSpace, taken: np.ndarray | None = None) -> None:
    """sum_t sum_{(i'^k, j'^l) in Iden(r), k <= q-1, l >= q} x^t <= cap(r), all q, r.

    Paper: arc capacity over each link's identical-arc set, both directions in one
    set, which keeps opposing trains apart on capacity-1 track. Resources are the
    segments of a line (between dummy nodes), a whole siding (its halves and its
    waiting), a load-out's loader, and a whole line where its segments alone would
    hold more trains than its capacity (a capacity-3 link only 2 steps long).
    """
    c, net = ts.cand, ts.net
    n1 = ts.n_steps + 1
    res_cap = np.array([r.capacity for r in net.resources], dtype=np.float64)
    pair_arc = np.array([a for a, res in enumerate(net.arc_resources) for _ in res], dtype=int)
    pair_res = np.array([r for res in net.arc_resources for r in res], dtype=np.int64)
    n_res_of_arc = np.bincount(pair_arc, minlength=net.n_arcs)
    movers = np.flatnonzero(np.isin(c.kind, MOVING) & (c.arc >= 0))
    movers = movers[n_res_of_arc[c.arc[movers]] > 0]
    rep, q = _occupancy(ts, movers)
    # one (candidate, step) per resource its arc uses: arcs' pairs are contiguous
    first = np.searchsorted(pair_arc, c.arc[rep])
    k = n_res_of_arc[c.arc[rep]]
    rep2 = np.repeat(rep, k)
    q2 = np.repeat(q, k)
    offs = np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)
    res = pair_res[np.repeat(first, k) + offs]
    keys = res * n1 + q2
    _capacity_rows(
        rows,
        ts,
        "track_capacity",
        "4.4 arc capacity",
        keys,
        rep2,
        lambda k: res_cap[k // n1] - (0 if taken is None else taken[k // n1, k % n1]),
    )


def add_direction_exclusion(rows: _Rows, ts: TimeSpace) -> tuple[np.ndarray, np.ndarray]:
    """n+(l, q) <= d_l y(l, q) and n-(l, q) <= d_l (1 - y(l, q)) for links of capacity d_l > 1.

    Not in the paper, which splits such links into capacity-1 arcs: there the
    identical-arc set of each piece keeps opposing trains apart piece by piece,
    but two opposing trains could still be on the same link on different pieces.
    y(l, q) = 1 lets only the link's forward direction be used at step q.
    """
    c, net = ts.cand, ts.net
    n1 = ts.n_steps + 1
    links = np.array(net.direction_links, dtype=np.int64)
    if len(links) == 0:
        rows.add("direction", "extension", [], [], [], 0, 0)
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    arc_ok = np.isin(net.arc_link, links) & (net.arc_dir != 0)
    movers = np.flatnonzero(np.isin(c.kind, MOVING) & (c.arc >= 0) & arc_ok[np.maximum(c.arc, 0)])
    rep, q = _occupancy(ts, movers)
    link = net.arc_link[c.arc[rep]]
    fwd = net.arc_dir[c.arc[rep]] > 0
    key = link * n1 + q
    both = np.intersect1d(key[fwd], key[~fwd])  # steps where opposing trains could meet
    pick = np.isin(key, both)
    rep, key, fwd = rep[pick], key[pick], fwd[pick]
    y_link, y_step = both // n1, both % n1
    y_col = len(c) + np.arange(len(both))
    cap = np.array([ts.scenario.links[i].capacity for i in range(len(net.link_ids))], dtype=float)
    d = cap[y_link]
    # forward row: sum fwd - d*y <= 0 ; backward row: sum bwd + d*y <= d
    keys = np.concatenate([2 * key[fwd], 2 * key[~fwd] + 1, 2 * both, 2 * both + 1])
    cols = np.concatenate([rep[fwd], rep[~fwd], y_col, y_col])
    vals = np.concatenate([np.ones(fwd.sum()), np.ones((~fwd).sum()), -d, d])
    hi = np.ravel(np.column_stack([np.zeros(len(both)), d]))  # keys sort as (2k, 2k+1)
    rows.add(
        "direction",
        "extension: opposing trains on links of capacity > 1",
        keys,
        cols,
        vals,
        -np.inf,
        hi,
    )
    return y_link, y_step


def add_leg_chaining(rows: _Rows, ts: TimeSpace) -> None:
    """x^t_{s0^t, dep_t^q} - x^{t_pre}_{dest^q, s1} = 0 for every q and leg t with a predecessor.

    Paper: train departure constraint. A leg departs exactly at the step its
    predecessor completes; where only one side exists at a step, it is fixed to 0.
    A start is matched by the step it begins at (t0: the arrival; a dwell's start arc
    reaches the origin later, at t1).
    """
    c = ts.cand
    pred = np.array([leg.pred for leg in ts.legs], dtype=np.int64)
    n1 = ts.n_steps + 1
    starts = np.flatnonzero((c.kind == START) & (pred[c.leg] >= 0))
    has_succ = np.zeros(len(ts.legs), dtype=bool)
    has_succ[pred[pred >= 0]] = True
    ends = np.flatnonzero((c.kind == COMPLETE) & has_succ[c.leg])
    succ_of = np.full(len(ts.legs), -1, dtype=np.int64)
    succ_of[pred[pred >= 0]] = np.flatnonzero(pred >= 0)
    keys = np.concatenate(
        [c.leg[starts] * n1 + c.t0[starts], succ_of[c.leg[ends]] * n1 + c.t0[ends]]
    )
    cols = np.concatenate([starts, ends])
    vals = np.concatenate([np.ones(len(starts)), -np.ones(len(ends))])
    rows.add("leg_chaining", "4.4 train departure", keys, cols, vals, 0, 0)


__all__ = ["Formulation", "build_formulation", "SKIP"]
