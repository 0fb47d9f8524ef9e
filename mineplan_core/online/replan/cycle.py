"""One cycle of the rolling horizon (paper Section 5): state -> plan -> publish.

`plan_cycle` turns the railway's state into the cycle scenario
(`cycle_model.py`), adjusts its candidates (committed movements, reservations,
pins, stability; `adjust.py`), solves it with `solve.plan_scenario` within the
budget, warm-started from the last published plan (`warm.py`), and publishes:
each train's actions from the end of its committed movements on, the published
timetable, what changed since the last plan, and the validation of everything
executed so far plus the new plan against the shift scenario.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from ...results.columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from ...results.plan import Plan
from ...results.validate import ValidationReport, validate
from ...solve import PlanResult, plan_scenario
from ..publish.stability import Reference, plan_changes, reference
from ..state import (
    Action,
    Move,
    RailwayState,
    actions_of,
    close_at,
    ending_at,
    hold_points,
    rows_frame,
    to_steps,
)
from .adjust import AdjustNotes, cycle_adjustment
from .cycle_model import CycleModel, build_cycle_model
from .lookahead import Lookahead, cycle_lookahead
from .pins import pin_trains
from .warm import repaired_warm_start


@dataclass
class OnlineSettings:
    """How the loop runs; minutes of shift time, except the budget (seconds of computing)."""

    cycle_min: float = 5.0
    lookahead_min: float = 120.0
    freeze_min: float | None = None  # committed ahead at each cycle; None: one cycle
    budget_s: float | None = None  # per cycle, all of it; None: 10 % of the cycle
    mip_gap: float = 0.01
    method: str = "auto"
    warm_start: bool = True
    stability_shift: float = 0.25  # per minute a departure or loading moves
    stability_route: float = 3.0  # per link a train's route changes to
    #: delay band of the cycle model; None: exact reachability (the lookahead is short)
    band_min: float | None = None

    @property
    def freeze(self) -> float:
        return self.cycle_min if self.freeze_min is None else self.freeze_min

    @property
    def budget(self) -> float:
        return 0.1 * self.cycle_min * 60 if self.budget_s is None else self.budget_s

    def lookahead(self, shift) -> Lookahead:
        """The lookahead the cycles of `shift` use: at least a train's next hop (`lookahead.py`)."""
        return cycle_lookahead(shift, self.lookahead_min, self.cycle_min, self.freeze)


@dataclass
class Published:
    """A published plan: every train's actions still to book, and the timetable."""

    now: int
    until: int  # end of the plan's horizon (absolute steps)
    actions: dict[str, list[Action]]
    schedule: pd.DataFrame  # what each train does from now on (minutes)
    future: pd.DataFrame  # the new plan's rows only (after committed movements)


@dataclass
class CycleOutcome:
    """Everything one cycle produced."""

    published: Published
    result: PlanResult
    model: CycleModel
    solve_s: float
    changes: list[dict]
    validation: ValidationReport
    notes: AdjustNotes
    warm_objective: float | None = None
    info: dict = field(default_factory=dict)


def publish_actions(model: CycleModel, schedule: pd.DataFrame, holds: set[str]) -> dict:
    """The solved cycle plan as each train's actions in shift legs and absolute steps."""
    g, out = model.step_min, {}
    for train, rows in schedule.groupby("train", sort=False):
        e = model.entries.get(train)
        if e is None:
            continue
        moves = []
        for r in rows.sort_values(["start_min", "leg", "seq"]).itertuples(index=False):
            leg = model.shift_leg(train, int(r.leg))
            start = round(float(r.start_min) / g)
            if leg is None or start < e.free_at:
                continue
            to = None if pd.isna(r.to_node) or r.to_node == "" else str(r.to_node)
            end = round(float(r.end_min) / g)
            m = Move(str(r.activity), str(r.resource), r.from_node, to, start, end)
            moves.append((leg, Move(m.activity, m.resource, m.from_node, m.to_node,
                                    m.start + model.origin, m.end + model.origin)))  # fmt: skip
        out[train] = actions_of(moves, holds)
    return out


def future_rows(state: RailwayState, actions: dict[str, list[Action]]):
    """(train, leg, Move) of the new plan: after each train's committed movements."""
    out = []
    for train, acts in actions.items():
        ts = state.trains[train]
        if ts.booked:
            last = ts.booked[-1]
            where, t = (last.dest if last.kind == "hop" else last.node), last.end
        else:
            where, t = ts.node, ts.since
        for a in acts:
            if t is not None and a.start > t:
                out.append((train, a.leg, Move("wait", where, where, where, t, a.start)))
            out += [(train, a.leg, m) for m in a.moves]
            where, t = (a.dest if a.kind == "hop" else a.node), a.end
    return out


def plan_cycle(
    shift,
    state: RailwayState,
    settings: OnlineSettings,
    *,
    executed: pd.DataFrame,
    executed_scenario=None,
    previous: Published | None = None,
    pins: list = (),
    possessions: list[tuple[str, float, float]] = (),
) -> CycleOutcome:
    """Plan the cycle at `state.now` and publish it."""
    t0 = time.perf_counter()
    g = shift.time_step_min
    budget = settings.budget
    solver = {"time_limit_s": budget, "mip_rel_gap": settings.mip_gap, "method": settings.method}
    lookahead = settings.lookahead(shift)
    model = build_cycle_model(
        shift, state, to_steps(lookahead.used_min, g), possessions=possessions, solver=solver
    )
    old = previous.actions if previous is not None else {}
    refs = _unprotected(model, {t: reference(a) for t, a in old.items() if a})
    notes = AdjustNotes()
    weights = (settings.stability_shift, settings.stability_route)
    until = previous.until if previous is not None else 0
    seen: dict[str, float] = {}

    use_warm = settings.warm_start and previous is not None

    def warm(form):
        # from scratch (no last plan) it is still the commitments-aware start that
        # never lets a train on the railway vanish from the plan
        x = repaired_warm_start(form, model, old if use_warm else {})
        seen["objective"] = float(form.cost @ x)
        return x

    def solve(active_pins: list) -> PlanResult:
        if not model.scenario.trains:  # nothing to plan
            return _nothing_to_plan(model)
        # the budget is the whole cycle's: what is left after building the model, less
        # a reserve for extracting, validating and publishing the plan, and for the solve
        # running past its own deadline (its plan is extracted and validated after it:
        # measured 0.3-0.8 s at a 2-s budget on a loaded 2-core machine)
        reserve = min(1.0, 0.25 * budget)
        return plan_scenario(
            model.scenario,
            time_limit_s=max(0.2, budget - reserve - (time.perf_counter() - t0)),
            band_min=settings.band_min,
            adjust=cycle_adjustment(model, active_pins, refs, weights, until, notes),
            warm_start=warm,
        )

    pins = list(pins)
    result = solve(pins)
    # a pin the railway can no longer meet must not take a train off the line: it is
    # set aside for this cycle (and said so) rather than the train dropped
    dropped = {t for t, st in zip(result.trains["train"], result.trains["status"], strict=True)
               if st == "cancelled" and model.entries[t].on_railway}  # fmt: skip
    stuck = [p for p in pins if set(pin_trains(p)) & dropped]
    if stuck:
        result = solve([p for p in pins if p not in stuck])
        notes.pins += [f"{p}: cannot be met without taking a train off the line; set aside"
                       for p in stuck]  # fmt: skip
    holds = hold_points(shift)
    actions = publish_actions(model, result.schedule, holds)
    fut = future_rows(state, actions)
    ongoing = executed[executed["end_min"] > state.now * g]
    schedule = pd.concat([ongoing, rows_frame(fut, g)], ignore_index=True)
    horizon_end = model.origin + model.scenario.n_steps
    published = Published(state.now, horizon_end, actions, schedule, rows_frame(fut, g))
    report = _judge(shift, executed_scenario, state, result, executed, published)
    solve_s = time.perf_counter() - t0
    lo, hi = state.now * g, until * g
    changes = plan_changes(shift, previous.schedule if previous else None, schedule, lo, hi)
    info = {"back": model.back, "n_trains": len(model.entries),
            "lookahead_min": lookahead.used_min}  # fmt: skip
    return CycleOutcome(
        published, result, model, solve_s, changes, report, notes, seen.get("objective"), info
    )


def _unprotected(model: CycleModel, refs: dict[str, Reference]) -> dict[str, Reference]:
    """The stability references without the first departure of a train overdue at its
    origin: a departure the last plan pushed past its time is not protected (moving it
    earlier is what the shift wants; later, beta charges every minute already)."""
    out = dict(refs)
    for t, ref in refs.items():
        e = model.entries.get(t)
        if e is None or e.kind != "pending" or e.forced or e.due > model.back:
            continue
        first = model.shift_leg(t, 1)
        deps = {k: v for k, v in ref.departures.items() if k != (first, e.node)}
        out[t] = replace(ref, departures=deps)
    return out


def _nothing_to_plan(model: CycleModel) -> PlanResult:
    empty = pd.DataFrame(columns=SCHEDULE_COLUMNS)
    legs = pd.DataFrame(columns=["train", "leg", "status", "start_min", "end_min"])
    plan = Plan(empty, legs, pd.DataFrame(columns=TRAINS_COLUMNS))
    summary = {"status": "optimal", "method": "nothing to plan", "objective": 0.0,
               "bound": 0.0, "gap": 0.0, "n_vars": 0, "total_s": 0.0}  # fmt: skip
    return PlanResult(model.scenario, plan, ValidationReport(), summary, np.zeros(0), None)


def _judge(shift, happened, state, result, executed, published: Published) -> ValidationReport:
    """Everything executed so far plus the published plan, up to the plan's end, against
    the shift with the possessions that happened, and with each train's status as the
    cycle plan has it (trains standing at the plan's end wait there: `close_at`)."""
    end = min(published.until, shift.n_steps)
    end_min = end * shift.time_step_min
    rows = pd.concat([executed, published.future], ignore_index=True)
    planned = dict(zip(result.trains["train"], result.trains["status"], strict=True))
    # committed past the plan's end: en route at it, whatever the model made of it
    beyond = {t for t, ts in state.trains.items() if ts.booked and ts.booked[-1].end > end}
    rows = close_at(shift, rows, end_min)
    moved = set(rows["train"])
    status = []  # a train this cycle does not plan (committed past its end) has none
    for t in shift.trains:
        if state.trains[t.id].status == "done":
            status.append((t.id, "completed", None))
        elif t.id in beyond:
            status.append((t.id, "en_route", None))
        elif t.id in planned:
            status.append((t.id, planned[t.id], None))
        elif t.id not in moved:  # neither planned nor booked: it has not left
            status.append((t.id, "not_departed", None))
    trains = pd.DataFrame(status, columns=TRAINS_COLUMNS)
    # executed rows are facts: a disturbed train really ran slower than its run time
    return validate(ending_at(happened or shift, end), rows, trains, runs_may_be_slow=True)
