"""The time-space network: one candidate variable per leg per time-space arc.

Paper Section 3.3 (arcs) with the pre-processing of Section 5.1: each leg gets
only the arcs of its corridor (`expansion.py`: no reversal, no branch it has no
business in) that fall inside its *time window* at each place, [lo, hi] steps:
never earlier than it can possibly be there, and no later than a limit — a delay
band past the earliest times (`band_windows`), or a trust region around a plan
(`solve/region.py`). Possessions remove the arcs that would occupy a closed link.

Every candidate is a row of parallel numpy arrays (`Candidates`); constraint rows
and solutions refer to candidates by position, never by name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .expansion import BIG, Expansion, expand
from .legs import Leg
from .network import PlaceNetwork
from .scenario import Scenario

MOVE, START, COMPLETE, HORIZON, CANCEL, SKIP, CUT = range(7)
#: candidates that occupy their space arc's resources over (t0, t1]
MOVING = (MOVE, CUT)
SOURCE = SINK = -1


@dataclass
class Candidates:
    """Time-space arcs per leg, as parallel arrays (one entry = one binary variable)."""

    leg: np.ndarray
    kind: np.ndarray  # MOVE, START, COMPLETE, HORIZON, CANCEL, SKIP, CUT
    arc: np.ndarray  # space arc for MOVE and CUT, else -1
    src: np.ndarray  # place left (SOURCE for START/SKIP)
    dst: np.ndarray  # place entered (SINK for sink arcs)
    t0: np.ndarray  # step the arc starts
    t1: np.ndarray  # step the arc ends
    cost: np.ndarray

    def __len__(self) -> int:
        return len(self.leg)

    def take(self, keep: np.ndarray) -> Candidates:
        """The candidates where `keep` is true, in the same order."""
        return Candidates(**{k: getattr(self, k)[keep] for k in Candidates.__dataclass_fields__})


@dataclass
class TimeSpace:
    """Everything the formulation and the heuristics need about one scenario."""

    scenario: Scenario
    net: PlaceNetwork
    legs: list[Leg]
    n_steps: int
    cand: Candidates
    earliest: np.ndarray  # (legs, places) first step kept at each place (BIG: none)
    latest: np.ndarray  # (legs, places) last step kept at each place (-1: none)
    n_unpruned: int  # candidates the unpruned model (paper Section 3.3 as is) has
    band_steps: int | None  # the delay band the windows came from (None: not a band)
    expansion: Expansion | None = None


@dataclass
class Adjustment:
    """Changes a caller (online re-planning, pins) makes to the candidates before the model.

    `extra_cost` is added per candidate (plan stability: a cost for deviating
    from the published plan); `forbid` removes candidates (pins, a frozen
    window). Skip arcs are never removed, so a plan always exists.
    """

    extra_cost: np.ndarray | None = None
    forbid: np.ndarray | None = None

    def apply(self, ts: TimeSpace) -> TimeSpace:
        """A new TimeSpace with the adjusted candidates; `ts` and its arrays stay as they
        were (a caller may still hold them: the unadjusted model, another cycle's)."""
        cand = ts.cand
        if self.extra_cost is not None:
            cand = replace(cand, cost=cand.cost + self.extra_cost)
        if self.forbid is not None:
            cand = cand.take(~(self.forbid & (cand.kind != SKIP)))
        return replace(ts, cand=cand)


class ModelTooLarge(ValueError):
    """The model a scenario asks for would not fit in memory; the message says why."""


def estimate_size(s: Scenario, band_min: float | None) -> tuple[float, int, int, float]:
    """(variables, legs, space arcs, steps per arc) of the model, estimated from above
    with arithmetic only: nothing of the size it estimates is built."""
    g = s.time_step_min
    n = s.horizon_min / g  # a float: a tiny step must not build a huge integer first
    legs = sum(len(t.stops) for t in s.trains)
    arcs = 0
    for link in s.links:
        ahead = min(link.run_min, link.back_min) / g
        arcs += 5 if link.kind == "siding" else 2 * max(1, min(link.capacity, ahead))
    stands = sum(2 if node.kind == "loadout" else 1 for node in s.nodes)
    arcs += 2 * stands  # waiting, loading
    window = n + 1 if band_min is None else min(n + 1, band_min / g * max(
        (len(t.stops) for t in s.trains), default=1) + 1)  # fmt: skip
    # per-step tables (possessions, reservations) are arcs x steps whatever the band
    return max(float(legs) * arcs * window, arcs * (n + 1)), legs, int(arcs), window


def check_size(s: Scenario, band_min: float | None) -> None:
    """Refuse, with the numbers and the settings to change, a model too large to build."""
    total, legs, arcs, window = estimate_size(s, band_min)
    limit = s.solver.max_model_vars
    if total <= limit:
        return
    band = "none" if band_min is None else f"{band_min:g}"
    raise ModelTooLarge(
        f"model: the time-space model would need about {total:.3g} variables ({legs} legs x "
        f"{arcs} arcs x {window:.3g} steps), more than solver.max_model_vars ({limit:,}); "
        f"raise time_step_min (now {s.time_step_min:g}), shorten horizon_min (now "
        f"{s.horizon_min:g}), narrow solver.delay_band_min (now {band}) or plan fewer trains"
    )


def band_windows(exp: Expansion, band_steps: int | None) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) per leg and place: from the earliest step to `band_steps` x the leg's
    number later (a train's delays add up over its legs); the whole rest of the
    horizon without a band."""
    n = exp.n_steps
    lo = exp.earliest
    numbers = np.array([leg.number for leg in exp.legs], dtype=np.int64)[:, None]
    slack = n if band_steps is None else band_steps * numbers
    hi = np.where(exp.reach, np.minimum(lo + slack, n), -1)
    if not exp.pruned:
        hi = np.full_like(lo, n)
    return lo, hi


def build_timespace(
    s: Scenario,
    band_min: float | None = None,
    prune: bool = True,
    *,
    expansion: Expansion | None = None,
    windows: tuple[np.ndarray, np.ndarray] | None = None,
    legs: list[int] | None = None,
) -> TimeSpace:
    """Candidate arcs per leg inside its windows.

    By default the windows are a delay band of `band_min` past the earliest times
    (None: no band, exact reachability only); `windows` = (lo, hi) per leg and
    place gives them explicitly (a trust region). `prune=False` is the raw model
    of the paper, every leg on every arc at every step. A prepared `expansion` of
    the same scenario is reused, so rebuilding around a new plan is cheap. With
    `legs`, only those legs get candidates (a neighbourhood of some trains).
    """
    band = None if band_min is None else math.ceil(band_min / s.time_step_min - 1e-9)
    if windows is None:
        check_size(s, band_min)
    exp = expansion if expansion is not None else expand(s, prune=prune)
    lo, hi = windows if windows is not None else band_windows(exp, band)
    lo = np.maximum(lo, exp.earliest)  # never earlier than a leg can be there
    chosen = exp.legs if legs is None else [exp.legs[i] for i in legs]
    parts = [_leg_candidates(exp, leg, lo[leg.index], hi[leg.index]) for leg in chosen]
    ts = TimeSpace(
        scenario=s,
        net=exp.net,
        legs=exp.legs,
        n_steps=exp.n_steps,
        cand=_concat(parts),
        earliest=lo,
        latest=hi,
        n_unpruned=unpruned_count(exp.net, exp.legs, exp.n_steps),
        band_steps=band if windows is None else None,
        expansion=exp,
    )
    # a caller's adjustment travels with the expansion (`solve.steer`): every model
    # built from it has the same candidates forbidden and the same extra costs
    return ts if exp.steer is None else exp.steer.apply(ts)


def _leg_candidates(exp: Expansion, leg: Leg, e: np.ndarray, lt: np.ndarray) -> tuple:
    """One leg's candidates with its window [e[p], lt[p]] at each place p.

    The leg's arcs take its class's steps; runs out of its origin stop start no
    earlier than its hold; a later leg with a dwell starts by standing it: its start
    arc at arrival step k reaches its origin at min(k + dwell, n) (docs/model.md)."""
    net, n, closed = exp.net, exp.n_steps, exp.closed_for(leg.cls)
    li, e_start = leg.index, int(exp.e_start[leg.index])
    arc_steps = net.steps_for(leg.cls)
    arcs = np.flatnonzero(exp.allowed[li])
    d = arc_steps[arcs]
    lo = e[net.arc_from[arcs]]
    held = exp.arc_lo(li, arcs)
    if held is not None:
        lo = np.maximum(lo, held)
    hi = np.minimum.reduce([lt[net.arc_from[arcs]], n - d, lt[net.arc_to[arcs]] - d])
    arc_rep, t0 = _spread(arcs, lo, hi, closed)
    t1 = t0 + arc_steps[arc_rep]
    out = [(MOVE, arc_rep, net.arc_from[arc_rep], net.arc_to[arc_rep], t0, t1,
            exp.move_cost(arc_rep, li))]  # fmt: skip
    # moves the plan's end cuts off: started by n - 1, they would end after n
    lo = np.maximum(e[net.arc_from[arcs]], n - d + 1)
    if held is not None:
        lo = np.maximum(lo, held)
    hi = np.minimum(lt[net.arc_from[arcs]], n - 1)
    arc_rep, t0 = _spread(arcs, lo, hi, closed)
    out.append((CUT, arc_rep, net.arc_from[arc_rep], np.full(len(t0), SINK), t0,
                np.full(len(t0), n), exp.cut_cost(li, arc_rep, t0)))  # fmt: skip

    def window(place: int, k_lo: int) -> np.ndarray:
        return np.arange(max(k_lo, e[place]), min(lt[place], n) + 1)

    ks = window(leg.origin, e_start)
    arrive = ks if leg.dwell_steps == 0 else np.minimum(ks + leg.dwell_steps, n)
    cost = exp.start_cost(li, ks) + exp.dwell_cost(li, ks)
    out.append((START, None, SOURCE, leg.origin, ks, arrive, cost))
    ks = window(leg.dest, 0)
    out.append((COMPLETE, None, leg.dest, SINK, ks, ks, np.zeros(len(ks))))
    # a train still standing somewhere at the plan's end leaves with rho x its
    # remaining travel time (paper: the k = |Q| case of the sink arcs); one still
    # moving leaves by a cut arc, so every unfinished train's rows reach the end
    for p in np.flatnonzero((e < BIG) & (lt >= 0)):
        if p == leg.dest:
            continue
        ks = window(p, n)
        out.append((HORIZON, None, p, SINK, ks, ks, exp.horizon_cost(li, np.full(len(ks), p))))
        if net.places[p].kind == "station":
            ks = window(p, 0)
            cancel = np.full(len(ks), exp.scenario.weights.cancel)
            out.append((CANCEL, None, p, SINK, ks, ks, cancel))
    skip = np.array([e_start])
    out.append((SKIP, None, SOURCE, SINK, skip, skip, np.array([exp.skip_cost(li)])))
    return leg.index, out


def _spread(arcs: np.ndarray, lo: np.ndarray, hi: np.ndarray, closed: np.ndarray):
    """(arc, start step) for every step in [lo, hi] of each arc, minus the closed ones."""
    counts = np.clip(hi - lo + 1, 0, None)
    arc_rep = np.repeat(arcs, counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    t0 = np.repeat(lo, counts) + offsets
    keep = ~closed[arc_rep, t0]
    return arc_rep[keep], t0[keep]


def _concat(parts) -> Candidates:
    cols: dict[str, list[np.ndarray]] = {k: [] for k in Candidates.__dataclass_fields__}
    for leg_index, blocks in parts:
        for kind, arc, src, dst, t0, t1, cost in blocks:
            m = len(t0)
            cols["leg"].append(np.full(m, leg_index, dtype=np.int64))
            cols["kind"].append(np.full(m, kind, dtype=np.int64))
            cols["arc"].append(np.full(m, -1, dtype=np.int64) if arc is None else arc)
            cols["src"].append(np.broadcast_to(np.asarray(src, dtype=np.int64), (m,)))
            cols["dst"].append(np.broadcast_to(np.asarray(dst, dtype=np.int64), (m,)))
            cols["t0"].append(np.asarray(t0, dtype=np.int64))
            cols["t1"].append(np.asarray(t1, dtype=np.int64))
            cols["cost"].append(np.asarray(cost, dtype=np.float64))

    def join(key: str, blocks: list[np.ndarray]) -> np.ndarray:
        if blocks:
            return np.concatenate(blocks)
        return np.zeros(0, dtype=np.float64 if key == "cost" else np.int64)  # no trains

    return Candidates(**{k: join(k, v) for k, v in cols.items()})


def unpruned_count(net: PlaceNetwork, legs: list[Leg], n: int) -> int:
    """Variables of the model without pre-processing: every leg on every arc at every time."""
    moves = int(np.clip(n + 1 - net.arc_steps, 0, None).sum())
    stations = sum(1 for p in net.places if p.kind == "station")
    sinks = (n + 1) * (1 + net.n_places + stations)  # complete, horizon, cancel
    return len(legs) * (moves + (n + 1) + sinks + 1)
