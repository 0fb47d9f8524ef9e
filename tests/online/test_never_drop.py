"""A cycle never takes a train off the line: on a railway state where prioritised
planning loses a train in every order (tests/data/replay_states/), and in the rules
the cycle adds to the model."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.scenario import parse_scenario
from mineplan_core.model.timespace import CANCEL, SKIP, build_timespace
from mineplan_core.online import OnlineSettings, plan_cycle
from mineplan_core.online.publish.stability import reference
from mineplan_core.online.replan.adjust import AdjustNotes, cycle_adjustment
from mineplan_core.online.replan.cycle import Published
from mineplan_core.online.replan.cycle_model import build_cycle_model
from mineplan_core.online.replan.pathmap import CandidateIndex
from mineplan_core.online.replan.warm import repaired_warm_start
from mineplan_core.online.state import Action, Move, RailwayState, TrainState, to_steps
from tests.helpers import DATA

CASE = json.loads((DATA / "replay_states" / "every_order_loses_a_train.json").read_text())


def _action(d: dict) -> Action:
    return Action(d["kind"], d["leg"], d["node"], [Move(**m) for m in d["moves"]], d["complete"])


def _state() -> RailwayState:
    trains = {}
    for tid, t in CASE["trains"].items():
        t = dict(t)
        booked = [_action(a) for a in t.pop("booked")]
        load = t.pop("load")
        trains[tid] = TrainState(**t, load=None if load is None else tuple(load), booked=booked)
    closures = [tuple(c) for c in CASE["closures"]]
    extra = [tuple(c) for c in CASE["extra_possessions"]]
    return RailwayState(CASE["now"], trains, closures, extra)


def _previous() -> Published:
    actions = {t: [_action(a) for a in acts] for t, acts in CASE["previous"]["actions"].items()}
    schedule = pd.DataFrame(CASE["previous_schedule"])
    return Published(CASE["previous_now"], CASE["previous"]["until"], actions, schedule,
                     schedule.iloc[0:0])  # fmt: skip


@pytest.fixture(scope="module")
def cycle():
    """The state's cycle model, its adjusted formulation and the trains on the line."""
    shift = parse_scenario(CASE["scenario"])
    state = _state()
    model = build_cycle_model(shift, state, to_steps(CASE["lookahead_min"], shift.time_step_min))
    previous = _previous()
    refs = {t: reference(a) for t, a in previous.actions.items() if a}
    adjust = cycle_adjustment(model, [], refs, (0.25, 3.0), previous.until, AdjustNotes())
    ts = build_timespace(model.scenario, None)
    adjustment = adjust(build_timespace(model.scenario, None))
    form = build_formulation(adjust(ts).apply(ts))
    on_line = [t for t, e in model.entries.items() if e.on_railway]
    return shift, state, model, previous, form, adjustment, on_line


def test_the_warm_start_keeps_every_train_on_the_line(cycle):
    """Where every order of prioritised planning loses one of T01, T03, T05, the warm
    start is feasible and skips none of the trains on the line."""
    _, _, model, previous, form, _, on_line = cycle
    assert {"T01", "T03", "T05"} <= set(on_line)
    x = repaired_warm_start(form, model, previous.actions)
    ax = form.matrix @ x
    assert np.all(ax <= form.row_hi + 1e-6) and np.all(ax >= form.row_lo - 1e-6)
    c, ix = form.ts.cand, CandidateIndex(form.ts)
    chosen = np.flatnonzero(x[: len(c)] > 0.5)
    for train in on_line:
        first = ix.by_train[train][0]
        assert not ((c.kind[chosen] == SKIP) & (c.leg[chosen] == first)).any(), train


def test_the_cycle_on_that_state_publishes_a_valid_plan(cycle):
    """The whole cycle (prioritised planning only, so the greedy's answer is what is
    judged) publishes a plan that, with what was executed, validates clean, and in which
    every train on the line has a status (none was dropped)."""
    shift, state, _, previous, _, _, on_line = cycle
    executed = pd.DataFrame(CASE["executed"])
    settings = OnlineSettings(lookahead_min=CASE["lookahead_min"], method="heuristic", budget_s=2)
    outcome = plan_cycle(shift, state, settings, executed=executed, previous=previous)
    assert outcome.validation.ok, outcome.validation.summary()
    status = dict(zip(outcome.result.trains["train"], outcome.result.trains["status"], strict=True))
    assert all(status[t] != "cancelled" for t in on_line), status


def test_a_cycle_never_cancels_on_the_way_and_dropping_a_train_costs_most(cycle):
    """In a cycle's model no train may be cancelled on the way (it would still stand
    there, uncounted), and skipping a train on the line costs more than cancelling any
    train that has not departed."""
    _, _, model, _, form, adjustment, on_line = cycle
    ts = build_timespace(model.scenario, None)
    c = ts.cand
    assert (c.kind == CANCEL).any() and adjustment.forbid[c.kind == CANCEL].all()
    ix = CandidateIndex(ts)
    cancel = model.scenario.weights.cancel
    for train, legs in ix.by_train.items():
        skip = (c.kind == SKIP) & (c.leg == legs[0])
        extra = adjustment.extra_cost[skip]
        if train in on_line:
            assert (extra > len(model.entries) * cancel).all(), train
        else:
            assert (extra == 0).all(), train
