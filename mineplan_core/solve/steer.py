"""A caller's adjustment of the candidates, carried through the route-based search.

Online re-planning adjusts the candidates of a cycle (`online/replan/adjust.py`):
committed movements forced, reserved resources kept clear, pins, the stability
costs, the terminal charge. The model path applied that to its one model. The
route-based search (issue 18: one engine for offline and online) never builds one
model: prioritised planning searches each train's own graph, and the
neighbourhoods solve small models around the plan. `Steer` gives all of them the
same adjustment, by candidate key ((leg, kind, arc or place, start step),
`routes.candidate_keys`): made once from the whole model (exact reachability, no
band) and the caller's `Adjustment` of it, it is looked up

* by every model built from the same expansion (`build_timespace` applies it),
* by prioritised planning's graph (extra costs added, forbidden edges left out),
* by a route's cost (`routes.route_cost`), so that the incumbent, the search's
  acceptance and the uncoupled bound price the plan as the adjusted model does.

A movement the whole model has no candidate for is forbidden: the search never
plans what the model of record could not.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..model.formulation import Formulation, build_formulation
from ..model.routes import candidate_keys, key_of, route_keys, routes_from_vector
from ..model.timespace import SKIP, Adjustment, TimeSpace, build_timespace, check_size
from .model_path import feasible


class Steer:
    """Extra cost and forbidden flag per candidate key of one expansion's whole model."""

    def __init__(self, whole: TimeSpace, adjustment: Adjustment):
        self.whole = whole
        n = len(whole.cand)
        extra = np.zeros(n) if adjustment.extra_cost is None else adjustment.extra_cost
        forbid = np.zeros(n, dtype=bool) if adjustment.forbid is None else adjustment.forbid
        forbid = forbid & (whole.cand.kind != SKIP)  # a plan always exists (`Adjustment`)
        keys = candidate_keys(whole)
        order = np.argsort(keys, kind="stable")
        self._sorted = keys[order]
        self._extra = np.asarray(extra, dtype=float)[order]
        self._forbid = forbid[order]

    def keys(self, leg, kind, where, t0) -> np.ndarray:
        """Candidate keys of (leg, kind, arc or place, start step) (broadcast; in int64
        whatever the callers' arrays are: a key outgrows int32 on a big day)."""
        return key_of(self.whole, *(np.asarray(x, dtype=np.int64) for x in (leg, kind, where, t0)))

    def look_up(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(extra cost, forbidden) per key; a key of no candidate is forbidden."""
        keys = np.asarray(keys, dtype=np.int64)
        if len(self._sorted) == 0:
            return np.zeros(len(keys)), np.ones(len(keys), dtype=bool)
        pos = np.minimum(np.searchsorted(self._sorted, keys), len(self._sorted) - 1)
        hit = self._sorted[pos] == keys
        return np.where(hit, self._extra[pos], 0.0), ~hit | self._forbid[pos]

    def route_extra(self, route) -> float:
        """What the adjustment adds to a route's cost; inf if it is forbidden."""
        extra, forbidden = self.look_up(route_keys(self.whole, route))
        return float("inf") if forbidden.any() else float(extra.sum())

    def apply(self, ts: TimeSpace) -> TimeSpace:
        """`ts` with the adjustment: extra costs added, forbidden candidates removed."""
        extra, forbidden = self.look_up(candidate_keys(ts))
        return Adjustment(extra_cost=extra, forbid=forbidden).apply(ts)


def steered_start(
    ctx,
    inc,
    adjust: Callable[[TimeSpace], Adjustment] | None,
    warm_start: np.ndarray | Callable[[Formulation], np.ndarray] | None,
) -> None:
    """Before the stages: the whole model with the caller's adjustment, its `Steer` on
    the expansion, and the caller's warm start (a 0/1 vector over that model, or a
    function making one from it) offered as the first plan when it is feasible.

    The whole model is what the search's models are cut from and what a small
    shift's MIP beside the search solves (`ctx.whole`, built once)."""
    exp = ctx.exp
    check_size(exp.scenario, None)
    whole = build_timespace(exp.scenario, band_min=None, expansion=exp)
    if adjust is not None:
        adjustment = adjust(whole)
        exp.steer = Steer(whole, adjustment)
        whole = adjustment.apply(whole)  # every key is its own: no look-up needed
    form = build_formulation(whole)
    ctx.whole = (whole, form)
    ctx.model = ctx.whole
    x = warm_start(form) if callable(warm_start) else warm_start
    if x is None:
        return
    x = np.asarray(x, dtype=float)
    if len(x) == form.n_vars and feasible(form, x):  # a bad warm start is not used
        inc.offer(routes_from_vector(whole, x), "warm start (the caller's plan)")


__all__ = ["Steer", "steered_start"]
