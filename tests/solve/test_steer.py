"""A caller's adjustment steers the route-based search (issue 18: one engine).

On two opposing trains on one single track (5-min steps, a 10-min run), where the
right answer is known by hand: one train runs at 0, the other waits for it and
runs at 10. An adjustment forbidding T1's start before 15 min, or charging T2 for
leaving at 0, decides which; the route-based search (method auto) and the MIP on
the adjusted model (method mip, the model path) must agree on it.
"""

from __future__ import annotations

import numpy as np
import pytest

from mineplan_core.model.expansion import expand
from mineplan_core.model.routes import plan_cost, route_keys
from mineplan_core.model.timespace import START, Adjustment, build_timespace
from mineplan_core.solve import plan_scenario
from mineplan_core.solve.prioritised import prioritised_plan
from mineplan_core.solve.steer import Steer
from tests.helpers import tiny


@pytest.fixture
def opposing():
    return tiny("single_track_opposing")


def _starts(ts, train: str, before: int) -> np.ndarray:
    """Candidates starting `train`'s first leg before step `before`."""
    c = ts.cand
    first = [leg.index for leg in ts.legs if leg.train == train][0]
    return (c.leg == first) & (c.kind == START) & (c.t0 < before)


def _not_before(train: str, step: int):
    def adjust(ts):
        return Adjustment(forbid=_starts(ts, train, step))

    return adjust


def _charge_leaving_at_0(train: str, cost: float):
    def adjust(ts):
        return Adjustment(extra_cost=np.where(_starts(ts, train, 1), cost, 0.0))

    return adjust


def _first_run(result, train: str) -> float:
    rows = result.schedule[(result.schedule["train"] == train)
                           & (result.schedule["activity"] == "run")]  # fmt: skip
    return float(rows["start_min"].min())


def test_unadjusted_one_train_waits_for_the_other(opposing):
    result = plan_scenario(opposing, time_limit_s=5)
    assert result.validation.ok
    assert sorted(_first_run(result, t) for t in ("T1", "T2")) == [0.0, 10.0]


def test_a_forbidden_start_is_never_planned(opposing):
    """T1 may not leave before step 3 (15 min): T2 runs first, T1 leaves at 15 at the
    earliest; the search and the MIP on the adjusted model find the same optimum."""
    adjust = _not_before("T1", 3)
    route = plan_scenario(opposing, time_limit_s=5, adjust=adjust)
    model = plan_scenario(opposing, time_limit_s=5, adjust=adjust, method="mip")
    for r in (route, model):
        assert r.validation.ok
        assert _first_run(r, "T1") >= 15.0
        assert _first_run(r, "T2") == 0.0
    assert route.summary["method"] != model.summary["method"]  # two engines, one answer
    assert route.summary["objective"] == pytest.approx(model.summary["objective"])


def test_an_extra_cost_is_priced_and_avoided(opposing):
    """Leaving at 0 costs T2 1000 more: T1 goes first, T2 at 10, and the objective
    is the scenario's own (the extra is not paid) as the MIP on the adjusted model has."""
    adjust = _charge_leaving_at_0("T2", 1000.0)
    route = plan_scenario(opposing, time_limit_s=5, adjust=adjust)
    model = plan_scenario(opposing, time_limit_s=5, adjust=adjust, method="mip")
    plain = plan_scenario(opposing, time_limit_s=5)
    assert route.validation.ok
    assert (_first_run(route, "T1"), _first_run(route, "T2")) == (0.0, 10.0)
    assert route.summary["objective"] == pytest.approx(model.summary["objective"])
    assert route.summary["objective"] == pytest.approx(plain.summary["objective"])


def test_a_paid_extra_cost_is_in_the_objective(opposing):
    """Both of T1's and T2's departures at 0 cost 1000 more: someone must pay once or
    wait; either way the search's objective is the adjusted model's optimum."""

    def adjust(ts):
        both = _starts(ts, "T1", 1) | _starts(ts, "T2", 1)
        return Adjustment(extra_cost=np.where(both, 1000.0, 0.0))

    route = plan_scenario(opposing, time_limit_s=5, adjust=adjust)
    model = plan_scenario(opposing, time_limit_s=5, adjust=adjust, method="mip")
    plain = plan_scenario(opposing, time_limit_s=5)
    assert route.validation.ok and model.validation.ok
    assert route.summary["objective"] == pytest.approx(model.summary["objective"])
    assert route.summary["objective"] > plain.summary["objective"]  # waiting costs more


def test_prioritised_planning_keeps_off_forbidden_candidates(opposing):
    """On its own graphs, with the steer on the expansion: no route uses a forbidden
    candidate, and each route's cost is the scenario's plus the adjustment's."""
    exp = expand(opposing)
    whole = build_timespace(opposing, band_min=None, expansion=exp)
    steer = Steer(whole, _not_before("T1", 3)(whole))
    plain_cost = plan_cost(exp, prioritised_plan(exp))
    exp.steer = steer
    plan = prioritised_plan(exp)
    for r in plan:
        _, forbidden = steer.look_up(route_keys(whole, r))
        assert not forbidden.any()
    t1 = [r for r in plan if exp.legs[r.leg].train == "T1"][0]
    assert t1.start >= 3
    assert np.isfinite(plan_cost(exp, plan)) and plan_cost(exp, plan) >= plain_cost


def test_a_movement_the_whole_model_lacks_is_forbidden(opposing):
    exp = expand(opposing)
    whole = build_timespace(opposing, band_min=None, expansion=exp)
    steer = Steer(whole, Adjustment())
    beyond = steer.keys(0, START, exp.legs[0].origin, exp.n_steps + 1)  # after the end
    extra, forbidden = steer.look_up(np.array([beyond]))
    assert forbidden[0] and extra[0] == 0.0
    inside = steer.keys(0, START, exp.legs[0].origin, 0)
    assert not steer.look_up(np.array([inside]))[1][0]
