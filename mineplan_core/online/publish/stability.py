"""Plan stability: what changing the published plan costs, and what changed.

Dispatchers and drivers-less trains alike are served badly by a plan that jumps
about. Each cycle the model pays, on top of the paper's objective,

* `shift` per minute a departure from a hold point (or a loading) moves away
  from the time the last published plan gave it, and
* `route` per link a train enters that its last plan did not use on that leg
  (a meet moved to another siding, say),

so keeping the last plan is free and a change must earn its cost. After the
solve, `plan_changes` lists what changed between the two published plans.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ...model.network import LOAD, RUN
from ...model.timespace import MOVING, TimeSpace
from ..replan.cycle_model import CycleModel
from ..state import Action


@dataclass(frozen=True)
class Reference:
    """A train's last published movements still to come (absolute steps)."""

    departures: dict[tuple[int, str], int]  # (shift leg, node) -> step it leaves
    loads: dict[tuple[int, str], int]  # (shift leg, load-out) -> step loading starts
    links: dict[int, set[str]]  # shift leg -> links it uses


def reference(actions: list[Action]) -> Reference:
    """The stability reference of a train's planned actions."""
    dep, loads, links = {}, {}, {}
    for a in actions:
        if a.kind == "load":
            loads.setdefault((a.leg, a.node), a.start)
            continue
        dep.setdefault((a.leg, a.node), a.start)
        links.setdefault(a.leg, set()).update(m.resource for m in a.moves)
    return Reference(dep, loads, links)


def stability_costs(
    ts: TimeSpace,
    model: CycleModel,
    refs: dict[str, Reference],
    shift_weight: float,
    route_weight: float,
    until: int,
) -> np.ndarray:
    """Extra cost per candidate for deviating from `refs` (steps before `until`, absolute)."""
    c, net = ts.cand, ts.net
    extra = np.zeros(len(c))
    g = model.step_min
    if not refs or (shift_weight <= 0 and route_weight <= 0):
        return extra
    arc = np.maximum(c.arc, 0)
    kind = np.where(np.isin(c.kind, MOVING), net.arc_kind[arc], -1)  # cut moves leave too
    src_kind = np.array([p.kind for p in net.places] + [""])[c.src]
    src_node = np.array([p.node or "" for p in net.places] + [""])[c.src]
    link_id = np.array([*net.link_ids, ""])[np.where(kind >= 0, net.arc_link[arc], -1)]
    shift_leg = np.array([model.shift_leg(leg.train, leg.number) or 0 for leg in ts.legs])
    leg_train = np.array([leg.train for leg in ts.legs])
    t_abs = c.t0 + model.origin
    leaving = (kind == RUN) & np.isin(src_kind, ["station", "loadout_out"])
    entering = (kind == RUN) & ~np.isin(src_kind, ["siding", "dummy"]) & (t_abs < until)
    for train, ref in refs.items():
        mine = (leg_train[c.leg] == train) & (shift_leg[c.leg] > 0)
        if not mine.any():
            continue
        idx = np.flatnonzero(mine & (leaving | (kind == LOAD) | entering))
        for i in idx:
            key = (int(shift_leg[c.leg[i]]), str(src_node[i]))
            if kind[i] == LOAD:
                old = ref.loads.get(key)
            else:
                old = ref.departures.get(key) if leaving[i] else None
            if old is not None and old < until:
                extra[i] += shift_weight * g * abs(int(t_abs[i]) - old)
            used = ref.links.get(key[0])
            if entering[i] and used and link_id[i] not in used and not link_id[i].startswith("@"):
                extra[i] += route_weight
    return extra


def _departures(df: pd.DataFrame, holds: set[str], lo: float, hi: float) -> dict:
    runs = df[(df["activity"] == "run") & df["from_node"].isin(holds)]
    runs = runs.sort_values("start_min")
    out = {}
    for r in runs.itertuples(index=False):
        out.setdefault((r.train, int(r.leg), r.from_node), float(r.start_min))
    return {k: v for k, v in out.items() if lo <= v < hi}


def _routes(df: pd.DataFrame, ends: dict, lo: float, hi: float) -> dict:
    runs = df[(df["activity"] == "run") & (df["start_min"] >= lo) & (df["start_min"] < hi)]
    return {(r.train, int(r.leg), ends[r.resource]): r.resource for r in runs.itertuples()}


def plan_changes(
    scenario, old: pd.DataFrame | None, new: pd.DataFrame, lo: float, hi: float
) -> list[dict]:
    """Differences between two published plans over [lo, hi) minutes, one dict each."""
    if old is None:
        return []
    holds = {n.id for n in scenario.nodes if n.kind != "junction"}
    ends = {x.id: frozenset((x.from_, x.to)) for x in scenario.links}
    out = []
    d_old, d_new = _departures(old, holds, lo, hi), _departures(new, holds, lo, hi)
    for key in sorted(set(d_old) | set(d_new)):
        a, b = d_old.get(key), d_new.get(key)
        if a is not None and b is not None and abs(a - b) < 1e-9:
            continue
        train, leg, node = key
        if a is None or b is None:
            what = "now leaves" if a is None else "no longer leaves"
            when = b if a is None else a
            out.append(dict(train=train, kind="departure", detail=f"{what} {node} at {when:g} min"))
        else:
            out.append(
                dict(
                    train=train,
                    kind="departure",
                    detail=f"leaves {node} at {b:g} instead of {a:g} min ({b - a:+g})",
                )
            )
    r_old, r_new = _routes(old, ends, lo, hi), _routes(new, ends, lo, hi)
    for key in sorted(set(r_old) & set(r_new), key=str):
        if r_old[key] != r_new[key]:
            detail = f"uses {r_new[key]} instead of {r_old[key]}"
            out.append(dict(train=key[0], kind="route", detail=detail))
    return out
