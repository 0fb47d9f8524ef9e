"""The paper's test cases 1-4 (Tables 2-5) on the rebuilt sample network."""

import pytest

from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.timespace import build_timespace
from mineplan_core.solve import plan_scenario
from mineplan_core.solve.backends.highs import HighsOptions, solve_mip
from mineplan_core.solve.backends.pyomo import solve_pyomo
from tests.helpers import paper_case, runs


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_case_plan_is_valid_and_nobody_cancelled(k):
    """Each case: an optimal, validated plan in which every train reaches its destination."""
    result = plan_scenario(paper_case(k), method="mip")
    assert result.validation.ok, result.validation.summary()
    assert result.summary["status"] == "optimal"
    assert result.summary["trains_cancelled"] == 0
    assert set(result.trains["status"]) == {"completed"}
    assert (result.trains["finish_min"] <= 20).all()


def test_case2_opposing_trains_meet_at_the_siding():
    """Case 2: Mtest01 (to G) and Mtest02 (from G) are between B and G at once, one on the loop."""
    sch = plan_scenario(paper_case(2), method="mip").schedule
    up = runs(sch, "Mtest01")
    down = runs(sch, "Mtest02")
    up_bg = up[up["resource"].isin(["B-G", "B-G-loop"])].iloc[0]
    down_bg = down[down["resource"].isin(["B-G", "B-G-loop"])].iloc[0]
    assert up_bg.start_min < down_bg.end_min and down_bg.start_min < up_bg.end_min
    assert {up_bg.resource, down_bg.resource} == {"B-G", "B-G-loop"}


def test_case4_trains_from_a_run_one_headway_apart():
    """Case 4: Mtest01 and Mtest03 both leave A for G, one time step (5 min) apart."""
    sch = plan_scenario(paper_case(4), method="mip").schedule
    first = sorted(runs(sch, t).iloc[0].start_min for t in ("Mtest01", "Mtest03"))
    assert first[1] - first[0] == 5
    arrivals = sorted(runs(sch, t).iloc[-1].end_min for t in ("Mtest01", "Mtest03"))
    assert arrivals[1] - arrivals[0] == 5


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_highs_and_pyomo_backends_agree(k):
    """The direct highspy path and the Pyomo model built from the same arrays find one optimum."""
    form = build_formulation(build_timespace(paper_case(k)))
    direct = solve_mip(form, HighsOptions(time_limit_s=30))
    via_pyomo = solve_pyomo(form, solver="pyomo-highs", time_limit_s=30)
    assert direct.status == via_pyomo.status == "optimal"
    assert direct.objective == pytest.approx(via_pyomo.objective)


def test_pyomo_solver_is_selectable_from_the_scenario():
    """solver.name = pyomo-highs runs the Pyomo backend end to end and validates."""
    s = paper_case(3)
    s = s.model_copy(update={"solver": s.solver.model_copy(update={"name": "pyomo-highs"})})
    result = plan_scenario(s)
    assert result.summary["method"].startswith("mip (pyomo-highs)")
    assert result.validation.ok and result.summary["trains_cancelled"] == 0
