"""The warm start of a cycle (online/replan/warm.py) keeps an old plan where it fits.

tests/data/online_line.json: 1-min steps, A - B (junction) - C, each section single
track with a passing siding beside it (A-B 10 min, A-B-loop 12 min). At step 5 only
T1 (A -> C) is left to run; the last published plan sent it through the siding, which
prioritised planning from scratch would not (the main line is quicker).
"""

from __future__ import annotations

import numpy as np
import pytest

from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.timespace import build_timespace
from mineplan_core.online.replan.cycle_model import build_cycle_model
from mineplan_core.online.replan.warm import repaired_warm_start
from mineplan_core.online.state import Action, Move, RailwayState, TrainState
from mineplan_core.results.plan import extract_plan
from mineplan_core.results.validate import validate
from mineplan_core.solve.greedy import greedy_plan
from tests.helpers import tiny

OLD = {
    "T1": [
        Action("hop", 1, "A", [
            Move("run", "A-B-loop", "A", "B", 5, 17), Move("run", "B-C", "B", "C", 17, 27),
        ]),
    ]
}  # fmt: skip


def _warm(closures: list[tuple[str, float, float]]):
    """(cycle model, formulation, warm-start vector) at step 5 with these closures."""
    state = RailwayState(
        5,
        {
            "T1": TrainState("T1", "pending", "A", None, 0, 5),
            "T2": TrainState("T2", "done", "A", 0, 1, 0, finish=0),
        },
        closures,
    )
    model = build_cycle_model(tiny("online_line"), state, 40)
    form = build_formulation(build_timespace(model.scenario))
    return model, form, repaired_warm_start(form, model, OLD)


def _check(model, form, x) -> list:
    """The vector satisfies every row and its plan validates; T1's links in order."""
    ax = form.matrix @ x
    assert np.all(ax <= form.row_hi + 1e-9) and np.all(ax >= form.row_lo - 1e-9)
    plan = extract_plan(form.ts, x)
    report = validate(model.scenario, plan.schedule, plan.trains)
    assert report.ok, report.summary()
    assert plan.trains["status"].tolist() == ["completed"]
    return plan.schedule[["resource", "start_min", "end_min"]].values.tolist()


def test_the_old_plan_is_kept_where_it_still_fits():
    """T1 keeps the siding and the old times (cycle clock: 4 min earlier), where the
    plan from scratch takes the main line."""
    model, form, x = _warm([])
    assert model.origin == 4
    assert _check(model, form, x) == [["A-B-loop", 1.0, 13.0], ["B-C", 13.0, 23.0]]
    scratch = extract_plan(form.ts, greedy_plan(form)).schedule
    assert scratch["resource"].tolist() == ["A-B", "B-C"]


@pytest.mark.parametrize("closed", [(10.0, 20.0), (0.0, 90.0)])
def test_where_the_old_plan_no_longer_fits_the_train_is_replanned(closed):
    """The siding closed while T1 would be in it: T1 is re-planned on the main line,
    leaving now, and the vector is still a valid plan."""
    model, form, x = _warm([("A-B-loop", *closed)])
    assert _check(model, form, x) == [["A-B", 1.0, 11.0], ["B-C", 11.0, 21.0]]


def test_trains_waiting_at_a_load_out_are_laid_before_the_loop_fills_up():
    """A dense shift (36 trains, x2), one train in three waiting at its load-out to run home
    loaded, planned at the shift's start: such a train needs a free loop track at the
    step it leaves. Laid after the depot trains, it found the loops taken by their
    loadings at every step and was skipped (once cycles plan whole hops only: no hop cut
    off at the plan's end to leave by); laid first, no train is skipped."""
    from mineplan_core.model.generate import generate_scenario
    from mineplan_core.online.replan.adjust import AdjustNotes, cycle_adjustment

    shift = generate_scenario(trains=36, hours=8, step_min=2, loops=8, loadouts=2, seed=1,
                              congestion=2.0)  # fmt: skip
    trains = [
        t.model_copy(update={"depart_node": t.stops[0], "stops": [t.stops[-1]]})
        if k % 3 == 2
        else t
        for k, t in enumerate(shift.trains)
    ]
    shift = shift.model_copy(update={"trains": trains})
    state = RailwayState(
        0,
        {t.id: TrainState(t.id, "pending", t.depart_node, None, 0, round(t.depart_min / 2))
         for t in trains},
        [],
    )  # fmt: skip
    model = build_cycle_model(shift, state, 66)
    ts = build_timespace(model.scenario)
    adjust = cycle_adjustment(model, [], {}, (0.25, 3.0), 0, AdjustNotes())
    form = build_formulation(adjust(ts).apply(ts))
    x = repaired_warm_start(form, model, {})
    plan = extract_plan(form.ts, x)
    assert "cancelled" not in set(plan.trains["status"])
    assert validate(model.scenario, plan.schedule, plan.trains).ok
