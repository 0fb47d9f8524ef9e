"""The route-based strategy on congested shifts: first plans, orders, trust region, anytime."""

from __future__ import annotations

import numpy as np
import pytest

import mineplan_core.solve.prioritised as prioritised
from bench.fcfs import fcfs
from mineplan_core.model.expansion import expand
from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.routes import CandidateLookup, plan_cost
from mineplan_core.model.timespace import build_timespace
from mineplan_core.results.kpis import plan_kpis
from mineplan_core.solve import plan_scenario
from mineplan_core.solve.params import SolveParams, SolveStatus
from mineplan_core.solve.prioritised import prioritised_plan, trains_of
from mineplan_core.solve.region import at_edge, region_windows
from mineplan_core.solve.warmstart import directions_from_arcs
from tests.helpers import tiny


@pytest.fixture(scope="module")
def congested():
    """16 trains over 8 h on 6 loops, offered twice as fast as the single track clears."""
    return generate_scenario(trains=16, hours=8, step_min=1, loops=6, loadouts=2, seed=3,
                             congestion=2.0)  # fmt: skip


def _rows_hold(form, routes) -> bool:
    x = CandidateLookup(form.ts).vector(routes)
    assert x is not None, "a route is not a candidate of the model"
    full = np.zeros(form.n_vars)
    full[: form.n_x] = x
    full[form.n_x :] = directions_from_arcs(form, full)
    ax = form.matrix @ full
    return bool(np.all(ax <= form.row_hi + 1e-6) and np.all(ax >= form.row_lo - 1e-6))


@pytest.mark.parametrize("name", ["loadout_queue", "capacity2_link", "possession",
                                  "siding_beside_main", "siding_capacity2_opposing"])  # fmt: skip
def test_prioritised_routes_satisfy_every_row_of_the_whole_model(name):
    """Prioritised planning counts capacity exactly as the formulation does: its plan,
    made without any model, satisfies every row of the whole model."""
    s = tiny(name)
    exp = expand(s)
    form = build_formulation(build_timespace(s, band_min=None, expansion=exp))
    assert _rows_hold(form, prioritised_plan(exp))


def test_prioritised_routes_hold_on_a_congested_shift(congested):
    """On a congested shift too, the first plan satisfies every row of the whole model."""
    exp = expand(congested)
    form = build_formulation(build_timespace(congested, band_min=None, expansion=exp))
    assert _rows_hold(form, prioritised_plan(exp))


def test_the_widening_look_out_finds_the_same_route(congested, monkeypatch):
    """Searching a few hours ahead and widening when needed gives the same plan as
    searching the whole horizon at once (the look-out rule is exact)."""
    exp = expand(congested)
    quick = plan_cost(exp, prioritised_plan(exp))
    real = prioritised._plan_within
    monkeypatch.setattr(
        prioritised,
        "_plan_within",
        lambda e, legs, occ, w, c, cap, full: real(e, legs, occ, w, c, e.n_steps, full),
    )
    assert plan_cost(exp, prioritised_plan(exp)) == quick


def test_auto_beats_first_come_first_served(congested):
    """After a few hundred search moves (a work limit: the same on any machine) auto is
    better than the first-come-first-served baseline on objective and never worse on
    loads delivered; its plan validates."""
    base = fcfs(congested)
    params = SolveParams.from_scenario(congested, time_limit_s=600)
    result = plan_scenario(congested, params=params.replace(max_moves=300, parallel=False))
    assert result.validation.ok
    assert result.summary["objective"] < base["objective"]
    loads = plan_kpis(congested, result.schedule, result.trains)["loads_delivered"]
    assert loads >= base["loads_delivered"]


def test_more_time_never_gives_a_worse_plan(congested):
    """Anytime and monotone: with the same seed the objective after a longer budget is
    never worse than after a shorter one (every plan validated)."""
    objectives = []
    for budget in (1.0, 2.0, 4.0):
        result = plan_scenario(congested, time_limit_s=budget)
        assert result.validation.ok
        objectives.append(result.summary["objective"])
    assert objectives == sorted(objectives, reverse=True), objectives


def test_trust_region_holds_the_plan_and_finds_its_edge(congested):
    """The region around a plan contains it; a leg whose start is forced onto the
    region's lower edge is reported at the edge."""
    exp = expand(congested)
    plan = prioritised_plan(exp)
    delta = np.full(len(exp.legs), 5)
    windows = region_windows(exp, plan, delta)
    ts = build_timespace(congested, expansion=exp, windows=windows)
    assert CandidateLookup(ts).vector(plan) is not None
    assert not at_edge(exp, plan, windows).any()
    lo = windows[0].copy()
    late = next(r for r in plan if r.start is not None and r.start > exp.e_start[r.leg] + 5)
    lo[late.leg, exp.legs[late.leg].origin] = late.start  # the region stops it there
    assert at_edge(exp, plan, (lo, windows[1]))[late.leg]


def test_the_thirty_train_congested_region_is_small():
    """30 trains over 12 h, congested: the trust-region model stays far under 400k
    variables (the whole model has about twice the limit)."""
    s = generate_scenario(trains=30, hours=12, step_min=1, loops=8, loadouts=2, seed=3,
                          congestion=2.0)  # fmt: skip
    exp = expand(s)
    plan = prioritised_plan(exp)
    windows = region_windows(exp, plan, np.full(len(exp.legs), 15))
    form = build_formulation(build_timespace(s, expansion=exp, windows=windows))
    assert form.n_vars < 400_000
    whole = build_timespace(s, band_min=None, expansion=exp)
    assert len(whole.cand) > 2 * form.n_vars


def test_summary_names_status_bound_and_stages(congested):
    """The summary keeps its contract keys and says which bound it reports and what
    each stage did."""
    result = plan_scenario(congested, time_limit_s=2)
    s = result.summary
    assert s["status"] in {st.value for st in SolveStatus}
    assert s["bound_kind"] in {"uncoupled", "mip", "lp", "none"}
    assert s["bound"] <= s["objective"]
    assert [st["stage"] for st in s["stages"]][:2] == ["first_plan", "better_orders"]
    assert s["first_plan_s"] > 0 and s["improvements"][0][1] >= s["objective"]
    assert len(trains_of(expand(congested))) == s["trains_completed"] + s["trains_en_route"]


def test_params_keep_the_scenario_settings_and_the_callers_overrides(congested):
    """SolveParams reads the file's settings; a caller's time limit and method win, and
    the solver name 'heuristic' means prioritised planning only."""
    p = SolveParams.from_scenario(congested, time_limit_s=7, method="mip")
    assert (p.time_limit_s, p.method.value, p.band_min) == (7, "mip", 60)
    s = congested.model_copy(
        update={"solver": congested.solver.model_copy(update={"name": "heuristic"})})  # fmt: skip
    assert SolveParams.from_scenario(s).method.value == "heuristic"


@pytest.mark.parametrize(
    ("method", "solver"),
    [("mip", "highs"), ("lp_guided", "highs"), ("auto", "highs"), ("heuristic", "highs"),
     ("mip", "pyomo-highs")],
)  # fmt: skip
def test_every_method_starts_from_the_first_plan(method, solver):
    """Issue 17 item 3: with almost no time, every method (the model path's mip,
    lp_guided and Pyomo too) returns a plan no worse than the first plan of
    prioritised planning; before, mip at 0.01 s cancelled all 10 trains."""
    s = generate_scenario(trains=10, hours=4, seed=1)
    exp = expand(s)
    first = plan_cost(exp, prioritised_plan(exp))
    params = SolveParams.from_scenario(s, time_limit_s=0.01, method=method).replace(solver=solver)
    res = plan_scenario(s, params=params)
    assert res.validation.ok, res.validation.summary()
    assert res.summary["objective"] <= first + 1e-6
    assert res.summary["trains_cancelled"] == 0


def test_the_incumbent_keeps_its_own_copy_of_the_plan():
    """The search offers its plan and then goes on changing that list in place (record-
    to-record travel keeps slightly worse moves); the incumbent's plan must not change
    with it. Before, it did: a written plan cost more than the objective reported for it
    (found by `mineplan score`: 1,524 against a reported 1,515 on a congested shift)."""
    from mineplan_core.model.routes import Route
    from mineplan_core.solve.incumbent import Incumbent

    s = tiny("one_track_station")
    exp = expand(s)
    inc = Incumbent(exp, lambda *a: None, 0.0)
    plan = prioritised_plan(exp)
    assert inc.offer(plan, "first plan")
    cost = inc.objective
    plan[1] = Route.skipped(1)  # the search changes its own list afterwards
    assert plan_cost(exp, inc.plan) == cost


def test_the_published_plan_is_the_one_the_summary_reports(congested):
    """The search goes on changing its own routes after offering its best plan (moves
    within the record-to-record threshold): the incumbent keeps a copy, so the routes
    published cost exactly the objective reported (they once cost more)."""
    params = SolveParams.from_scenario(congested, time_limit_s=600)
    result = plan_scenario(congested, params=params.replace(max_moves=150, parallel=False))
    assert result.validation.ok
    assert plan_cost(expand(congested), result.routes) == result.summary["objective"]
