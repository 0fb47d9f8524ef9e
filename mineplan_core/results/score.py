"""A score for any schedule: validate it, map it onto the model, price it by the objective.

`mineplan score SCENARIO SCHEDULE [--trains TRAINS]` answers "what would the model
charge for this plan?" for a plan made anywhere (a dispatcher's, another tool's,
MinePlan's own). Its rows are looked up in the whole time-space model (exact
reachability, every step) as the online warm start looks up a published plan
(`online/replan/pathmap.py`): run rows become the moves along their link, waits
the waiting arcs, loads the loading arc, and how each journey ends (completed,
standing or cut off at the plan's end, cancelled at a station, not run) its sink
arc. The routes found are priced by `model.routes.route_parts`, the same numbers
the solver minimises and `summary.json` reports as `objective_parts`.

A valid schedule the model cannot represent is a *model gap*: the score names the
first row it cannot map and why, instead of a number. The model's own readings
that a schedule from elsewhere may not share: times on the step grid, a train
never waits at its origin before its first run (the model starts it later
instead, so such a wait is priced as a late departure), and a cancelled train
stands at its station to the plan's end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..model.network import WAIT
from ..model.routes import ObjectiveParts, Plan, plan_parts, routes_from_vector
from ..model.scenario import Scenario
from ..model.timespace import CANCEL, SKIP, TimeSpace, build_timespace
from ..online.replan.pathmap import CandidateIndex, Mapped, map_rows
from ..online.state import Move
from .validate import ValidationReport, validate
from .validate.rows import TOL, Row, statuses, typed_rows

#: exit codes of `score` (README): 0 scored, 1 the schedule breaks a rule (as
#: `validate`), 2 bad input, 4 a valid schedule the model cannot represent
EXIT_MODEL_GAP = 5


@dataclass(frozen=True)
class Gap:
    """The first schedule row the model cannot represent, and why."""

    train: str
    leg: int
    seq: int
    reason: str

    def sentence(self) -> str:
        return f"model gap: train {self.train} leg {self.leg} row {self.seq}: {self.reason}"


@dataclass(frozen=True)
class Score:
    """A schedule's validation and, when the model can represent it, its objective."""

    validation: ValidationReport
    parts: ObjectiveParts | None = None
    gap: Gap | None = None
    routes: Plan | None = None


def score_schedule(
    scenario: Scenario, schedule: pd.DataFrame, trains: pd.DataFrame | None = None
) -> Score:
    """Validate `schedule` (with the statuses in `trains`) and price it in the model."""
    report = validate(scenario, schedule, trains)
    if not report.ok:
        return Score(report)
    ts = build_timespace(scenario, band_min=None)
    rows, _ = typed_rows(schedule)
    status = statuses(trains) or {}
    by_train: dict[str, list[Row]] = {}
    for r in sorted(rows, key=lambda r: (r.leg, r.seq)):
        by_train.setdefault(r.train, []).append(r)
    ix = CandidateIndex(ts)
    x = np.zeros(len(ts.cand))
    for train in scenario.trains:
        mine = by_train.get(train.id, [])
        chosen = _map_train(ts, ix, train.id, train.depart_node, mine, status.get(train.id))
        if isinstance(chosen, Gap):
            return Score(report, gap=chosen)
        x[chosen] = 1.0
    routes = routes_from_vector(ts, x)
    return Score(report, parts=plan_parts(ts.expansion, routes), routes=routes)


def _steps(ts: TimeSpace, minutes: float) -> int | None:
    """`minutes` as a whole step, None when it is not on the step grid."""
    g = ts.scenario.time_step_min
    k = round(minutes / g)
    return k if abs(k * g - minutes) <= TOL * max(1.0, abs(minutes)) else None


def _map_train(ts: TimeSpace, ix: CandidateIndex, train: str, depart: str, rows: list[Row],
               status) -> list[int] | Gap:  # fmt: skip
    """The candidates reproducing one train's rows and its end, or the first gap."""
    c = ts.cand
    legs = ix.by_train[train]
    skip = np.flatnonzero(c.kind == SKIP)
    skips = {leg: int(skip[c.leg[skip] == leg][0]) for leg in legs}
    if not rows:
        given = status[0] if status else None
        if given == "not_departed" and ix.start.get((legs[0], ts.n_steps)) is not None:
            # held at its origin to the plan's end: a start at the end, standing there
            end = ix.horizon.get((legs[0], ts.legs[legs[0]].origin, ts.n_steps))
            if end is not None:
                return [ix.start[(legs[0], ts.n_steps)], end,
                        *(skips[leg] for leg in legs[1:])]  # fmt: skip
        return [skips[leg] for leg in legs]
    # waiting at its origin before the first run: the model starts the train later
    first = 0
    while first < len(rows) and rows[first].activity == "wait" and rows[first].leg == 1:
        first += 1
    if first == len(rows):  # it never leaves its origin: held there to the end
        return _map_train(ts, ix, train, depart, [], ("not_departed", None))
    moves: list[tuple[Row, Move]] = []
    for r in rows[first:]:
        t0, t1 = _steps(ts, r.start), _steps(ts, r.end)
        if t0 is None or t1 is None:
            g = ts.scenario.time_step_min
            return Gap(train, r.leg, r.seq, f"{r.activity} {r.when} is not on the model's "
                       f"{g:g}-min step grid")  # fmt: skip
        moves.append((r, Move(r.activity, r.resource, r.from_node, r.to_node or None, t0, t1)))
    start = moves[0][1].start
    i = ix.start.get((legs[0], start))
    if i is None:
        r = moves[0][0]
        return Gap(train, r.leg, r.seq, f"the model has no start of {train} at {depart} at "
                   f"{r.start:g} min")  # fmt: skip
    out = Mapped([i], 0, ix.place(depart, leaving=True), start)
    for r, m in moves:
        if m.activity == "run" and m.to_node is None and m.end == ts.n_steps:
            cut = _cheapest_to_the_end(ts, ix, legs[out.leg_pos], out, m)
            if cut is None:
                return Gap(train, r.leg, r.seq, _why(ts, r))
            return out.chosen + cut + [skips[leg] for leg in legs[out.leg_pos + 1 :]]
        out = map_rows(ix, train, out, [m])
        if not out.ok:
            return Gap(train, r.leg, r.seq, _why(ts, r))
    return _close(ts, ix, train, out, rows[-1], status, skips)


def _cheapest_to_the_end(
    ts: TimeSpace, ix: CandidateIndex, leg: int, out: Mapped, m: Move
) -> list[int] | None:
    """A run the plan's end cuts off, as the cheapest candidates that reproduce it: on a
    siding the row does not say whether the train stood in the loop at the end or was
    running its second half (a horizon arc there, or a cut move), and the two cost
    differently; the model would take the cheaper, and so does the score."""
    c, net, n = ts.cand, ts.net, ts.n_steps
    li = net.link_ids.index(m.resource) if m.resource in net.link_ids else -1
    best: dict[tuple[int, int], tuple[float, list[int]]] = {(out.place, m.start): (0.0, [])}
    done: list[tuple[float, list[int]]] = []
    for k in range(m.start, n + 1):  # every move takes >= 1 step: a DP over time
        for (p, t), (cost, path) in sorted(best.items()):
            if t != k or p < 0:
                continue
            if k == n:
                end = ix.horizon.get((leg, p, n))
                if end is not None and path:  # it moved onto the link before the end
                    done.append((cost + float(c.cost[end]), [*path, end]))
                continue
            for i in ix.moves.get((leg, p, k), []):
                if net.arc_link[c.arc[i]] != li:
                    continue
                total, way = cost + float(c.cost[i]), [*path, i]
                if int(c.dst[i]) < 0:  # a cut move: ends the leg at the plan's end
                    done.append((total, way))
                    continue
                key = (int(c.dst[i]), int(c.t1[i]))
                if key not in best or total < best[key][0]:
                    best[key] = (total, way)
    return min(done, key=lambda d: d[0])[1] if done else None


def _why(ts: TimeSpace, r: Row) -> str:
    """Why the model has no candidates for row `r`: a run faster than the model runs
    that link, else a move the leg's corridor (no reversal) or windows leave out."""
    what = (f"the model has no {r.activity} on {r.resource} from {r.from_node} to "
            f"{r.to_node or '(cut off)'} {r.when}")  # fmt: skip
    took = r.end - r.start
    if r.activity == "run" and r.to_node:
        fastest = _model_run_min(ts, r.resource, r.from_node, r.to_node)
        if fastest is not None and took < fastest - TOL:
            return (f"{what}: the model runs it in {fastest:g} min at the fastest (whole "
                    f"steps, a siding at least two), the row takes {took:g}")  # fmt: skip
    return (f"{what} for leg {r.leg} from where the rows before leave it (a move its "
            "corridor leaves out: no reversal within a leg)")  # fmt: skip


def _model_run_min(ts: TimeSpace, link: str, a: str, z: str) -> float | None:
    """The model's shortest run over `link` from node a to node z, in minutes."""
    net = ts.net
    if link not in net.link_ids:
        return None
    li = net.link_ids.index(link)
    targets = {net.arrival_place(z), net.departure_place(z)}
    best: dict[int, int] = {net.departure_place(a): 0}
    frontier = [net.departure_place(a)]
    while frontier:  # a link's pieces form a short chain: no priority queue needed
        p = frontier.pop()
        for arc in np.flatnonzero((net.arc_from == p) & (net.arc_link == li)
                                  & (net.arc_kind != WAIT)):  # fmt: skip
            q, d = int(net.arc_to[arc]), best[p] + int(net.arc_steps[arc])
            if d < best.get(q, 1 << 60):
                best[q] = d
                frontier.append(q)
    found = [best[t] for t in targets if t in best]
    return min(found) * ts.scenario.time_step_min if found else None


def _close(ts: TimeSpace, ix: CandidateIndex, train: str, out: Mapped, last: Row, status,
           skips: dict[int, int]) -> list[int] | Gap:  # fmt: skip
    """How the journey ends: completed (done already), cut off, standing at the plan's
    end, or cancelled at a station; the legs not reached are not run."""
    c, n = ts.cand, ts.n_steps
    legs = ix.by_train[train]
    chosen = list(out.chosen)
    if not out.finished and out.place >= 0:  # not completed, not cut off
        leg = legs[out.leg_pos]
        given = status[0] if status else None
        if given == "cancelled" and out.t < n:
            hit = np.flatnonzero((c.kind == CANCEL) & (c.leg == leg) & (c.src == out.place)
                                 & (c.t0 == out.t))  # fmt: skip
            end = int(hit[0]) if len(hit) else None
        else:
            end = ix.horizon.get((leg, out.place, n)) if out.t == n else None
        if end is None:
            return Gap(train, last.leg, last.seq, f"the model cannot end the journey at "
                       f"{ts.net.places[out.place].id} at {out.t * ts.scenario.time_step_min:g}"
                       " min")  # fmt: skip
        chosen.append(end)
    reached = {int(c.leg[i]) for i in chosen}
    chosen += [skips[leg] for leg in legs if leg not in reached]
    return chosen


__all__ = ["EXIT_MODEL_GAP", "Gap", "Score", "score_schedule"]


def score_command(scenario_path: str, schedule_path: str, trains_path: str | None) -> int:
    """`mineplan score`: print the validation and the objective by its parts, or the
    model gap; the exit code says which (see EXIT_MODEL_GAP)."""
    from pathlib import Path

    from ..model.scenario import load_scenario
    from .validate import read_schedule, read_trains

    if trains_path is None and Path(schedule_path).with_name("trains.csv").is_file():
        trains_path = str(Path(schedule_path).with_name("trains.csv"))
    scenario = load_scenario(scenario_path)
    trains = None if trains_path is None else read_trains(trains_path)
    result = score_schedule(scenario, read_schedule(schedule_path), trains)
    print(result.validation.summary())
    if not result.validation.ok:
        return 1
    if result.gap is not None:
        print(result.gap.sentence())
        return EXIT_MODEL_GAP
    p = result.parts
    print(f"objective {p.total:.1f} = running {p.running:.1f} + waiting {p.waiting:.1f} + "
          f"late departure {p.late_departure:.1f} + still to run at the end "
          f"{p.still_to_run:.1f} + cancellations {p.cancellations:.1f}")  # fmt: skip
    return 0
