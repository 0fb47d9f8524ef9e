"""The real-time methods: each on networks where the optimum or a sure bound is known."""

import time

import numpy as np
import pytest

from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.scenario import SolverSettings
from mineplan_core.model.timespace import build_timespace
from mineplan_core.results.plan import extract_plan
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario
from mineplan_core.solve.backends.highs import HighsOptions, solve_mip
from mineplan_core.solve.greedy import greedy_plan
from mineplan_core.solve.improve import improve
from mineplan_core.solve.windows import improve_by_windows
from tests.helpers import paper_case, tiny


def _quiet(*_args):
    return None


def _rows_ok(form, x) -> bool:
    ax = form.matrix @ x
    return bool(np.all(ax <= form.row_hi + 1e-6) and np.all(ax >= form.row_lo - 1e-6))


@pytest.fixture(scope="module")
def shift():
    """A congested 10-leg, 4-hour, 1-minute shift and its model."""
    s = generate_scenario(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1)
    ts = build_timespace(s, band_min=60)
    return s, ts, build_formulation(ts)


@pytest.mark.parametrize(
    "name", ["single_track_opposing", "capacity2_link", "possession", "loadout_queue"]
)
def test_greedy_plan_is_valid_on_tiny_networks(name):
    """Prioritised planning satisfies every model row and the validator, and cancels no one."""
    s = tiny(name)
    ts = build_timespace(s)
    form = build_formulation(ts)
    x = greedy_plan(form)
    assert _rows_ok(form, x)
    plan = extract_plan(ts, x)
    assert validate(s, plan.schedule).ok
    assert set(plan.trains["status"]) == {"completed"}


def test_greedy_matches_the_optimum_on_the_paper_cases():
    """On cases 1-4 the heuristic alone is optimal (the MIP proves it)."""
    for k in (1, 2, 3, 4):
        form = build_formulation(build_timespace(paper_case(k)))
        x = greedy_plan(form)
        assert form.cost @ x == pytest.approx(solve_mip(form).objective)


def test_greedy_valid_on_a_congested_shift(shift):
    """On a congested shift the heuristic's plan is feasible for the model and validates."""
    s, ts, form = shift
    x = greedy_plan(form)
    assert _rows_ok(form, x)
    assert validate(s, extract_plan(ts, x).schedule).ok


def test_lp_guided_never_worse_than_its_warm_start(shift):
    """LP-guided improvement returns a plan at most as costly as the warm start, bound below."""
    s, ts, form = shift
    x0 = greedy_plan(form)
    settings = SolverSettings(mip_rel_gap=0.0)
    res, method, _ = improve(form, x0, time.perf_counter() + 120, settings, _quiet)
    assert res.objective <= form.cost @ x0 + 1e-9
    assert res.bound <= res.objective + 1e-6
    assert _rows_ok(form, res.x)
    assert validate(s, extract_plan(ts, res.x).schedule).ok


def test_auto_reaches_the_proven_optimum_on_the_shift(shift):
    """With time enough, auto proves optimality and matches a plain MIP's optimum."""
    s, ts, form = shift
    result = plan_scenario(s, time_limit_s=300, method="auto", band_min=60)
    plain = solve_mip(form, HighsOptions(time_limit_s=300))
    assert result.summary["status"] == "optimal" and plain.status == "optimal"
    assert result.summary["objective"] == pytest.approx(plain.objective)
    assert result.validation.ok


def test_window_decomposition_stitched_plan_validates(shift):
    """Window-by-window re-optimisation keeps every row satisfied and never gets worse."""
    s, ts, form = shift
    x0 = greedy_plan(form)
    x, _ = improve_by_windows(
        form, x0, time.perf_counter() + 120, SolverSettings(), _quiet, window_min=60
    )
    assert form.cost @ x <= form.cost @ x0 + 1e-9
    assert _rows_ok(form, x)
    assert validate(s, extract_plan(ts, x).schedule).ok


def test_a_bad_warm_start_is_ignored():
    """A caller's infeasible warm start is not used: the plan still validates."""
    s = paper_case(4)

    def everyone_everywhere(form):
        return np.ones(form.n_vars)

    result = plan_scenario(s, warm_start=everyone_everywhere)
    assert result.validation.ok and result.summary["trains_cancelled"] == 0


def test_time_limit_returns_best_plan_with_bound_and_gap(shift):
    """A tiny time limit still returns a valid plan, says so, and reports bound and gap."""
    s, _, _ = shift
    result = plan_scenario(s, time_limit_s=0.3, method="auto", band_min=60)
    assert result.validation.ok
    assert result.summary["status"] in {"time_limit", "optimal", "feasible"}
    assert result.summary["objective"] >= result.summary["bound"] - 1e-6 or not np.isfinite(
        result.summary["bound"]
    )


def test_uncoupled_bound_is_below_the_optimum():
    """Every train alone on its cheapest path bounds the optimum from below, tightly when alone."""
    from mineplan_core.solve.greedy import uncoupled_bound

    for name, k in (("single_track_opposing", None), ("loadout_queue", None), (None, 4)):
        s = tiny(name) if name else paper_case(k)
        form = build_formulation(build_timespace(s))
        assert uncoupled_bound(form) <= solve_mip(form).objective + 1e-9
    alone = build_formulation(build_timespace(paper_case(1)))
    assert uncoupled_bound(alone) == pytest.approx(solve_mip(alone).objective)


def test_plan_carries_over_to_a_rebuilt_model(shift):
    """map_solution finds the same arcs in a model with a wider band: same cost, feasible."""
    from mineplan_core.solve.warmstart import map_solution

    s, ts, form = shift
    x = greedy_plan(form)
    wide = build_formulation(build_timespace(s, band_min=120))
    y = map_solution(ts, x, wide)
    assert wide.cost @ y == pytest.approx(form.cost @ x)
    assert _rows_ok(wide, y)


def test_too_tight_a_band_is_widened_instead_of_cancelling():
    """A 5-minute band forces cancellations; the solve widens it and cancels no one."""
    s = generate_scenario(
        trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1, interval_min=5
    )
    tight = build_formulation(build_timespace(s, band_min=5))
    from mineplan_core.solve.model_path import _greedy_cancels

    assert _greedy_cancels(tight)
    # the band is the model of record's (methods mip and lp_guided); auto has no band
    result = plan_scenario(s, time_limit_s=60, band_min=5, method="lp_guided")
    assert result.summary["trains_cancelled"] == 0
    assert result.summary["delay_band_min"] > 5
    assert result.validation.ok


def test_single_core_setting_still_solves_to_optimality(shift):
    """With parallel off (one variant per core in sweeps) auto still proves the optimum."""
    s, _, form = shift
    serial = s.model_copy(update={"solver": s.solver.model_copy(update={"parallel": False})})
    result = plan_scenario(serial, time_limit_s=300, band_min=60)
    assert result.summary["status"] == "optimal"
    assert result.summary["objective"] == pytest.approx(
        solve_mip(form, HighsOptions(time_limit_s=300)).objective
    )


def test_trains_the_plan_cannot_reach_or_does_not_move_are_not_departed():
    """Issue 17 item 6: 7-min steps, horizon 20, so the plan ends at 14. X departs at
    17, after the plan's end: not_departed, and it costs nothing (before: cancelled,
    10,000). W departs at 13, i.e. at the plan's last step (14): it cannot leave before
    the end, not_departed with no rows (before: en_route with no rows). Every method;
    the plan validates with its statuses; the KPIs count them."""
    import json

    from mineplan_core.model.scenario import Scenario
    from mineplan_core.results.kpis import plan_kpis
    from mineplan_core.results.validate import validate
    from mineplan_core.solve import plan_scenario

    data = json.loads(tiny("one_track_station").to_json())
    data.update(time_step_min=7.0, horizon_min=20.0)
    data["trains"] = [
        {"id": "X", "depart_node": "A", "depart_min": 17, "stops": ["C"]},
        {"id": "W", "depart_node": "A", "depart_min": 13, "stops": ["C"]},
    ]
    s = Scenario.model_validate(data)
    for method in ("heuristic", "auto", "mip"):
        res = plan_scenario(s, time_limit_s=5, method=method)
        assert res.validation.ok, res.validation.summary()
        assert validate(s, res.schedule, res.trains).ok
        status = dict(zip(res.trains["train"], res.trains["status"], strict=True))
        assert status == {"X": "not_departed", "W": "not_departed"}
        assert len(res.schedule) == 0
        assert res.summary["trains_not_departed"] == 2
        assert res.summary["trains_cancelled"] == 0
        # W: 1 min late (beta) + 14 + 14 min still to run (rho); X: nothing
        assert res.summary["objective"] == 29.0
        assert plan_kpis(s, res.schedule, res.trains)["trains_not_departed"] == 2
