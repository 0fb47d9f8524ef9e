"""Each constraint family on a tiny network whose right answer is known by hand.

Every test solves the full model (the optimum must match the hand calculation
and validate), then solves it again with that one family switched off and shows
the independent validator catching exactly what the family prevents.
"""

import numpy as np
import pytest

from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.timespace import build_timespace
from mineplan_core.results.plan import extract_plan
from mineplan_core.results.validate import validate
from mineplan_core.solve.backends.highs import HighsOptions, solve_mip
from tests.helpers import runs, tiny


def _solve(scenario, drop: str | None = None):
    ts = build_timespace(scenario)
    form = build_formulation(ts)
    if drop is not None:
        rows = form.family(drop).rows
        assert rows.stop > rows.start, f"family {drop} has no rows here"
        form.row_hi[rows], form.row_lo[rows] = np.inf, -np.inf
    res = solve_mip(form, HighsOptions(time_limit_s=30))
    assert res.status == "optimal"
    plan = extract_plan(ts, res.x)
    return res, plan, validate(scenario, plan.schedule)


def test_opposing_trains_take_turns_on_single_track():
    """Two opposing trains on one 10-min single track: one waits for the other (objective 30)."""
    s = tiny("single_track_opposing")
    res, plan, report = _solve(s)
    assert report.ok, report.summary()
    assert res.objective == pytest.approx(20 + 10)  # two 10-min runs + 10 min late start
    t1, t2 = runs(plan.schedule, "T1").iloc[0], runs(plan.schedule, "T2").iloc[0]
    assert t1.end_min <= t2.start_min or t2.end_min <= t1.start_min


def test_track_capacity_is_what_keeps_opposing_trains_apart():
    """Without the arc capacity rows both trains run at once, and the validator says so."""
    _, _, report = _solve(tiny("single_track_opposing"), drop="track_capacity")
    assert "opposing_trains" in {v.kind for v in report.violations}


def test_capacity_two_link_runs_followers_one_headway_apart():
    """Three trains on a capacity-2, 10-min link leave 0, 5 and 10 min (objective 45)."""
    s = tiny("capacity2_link")
    res, plan, report = _solve(s)
    assert report.ok, report.summary()
    assert res.objective == pytest.approx(30 + 0 + 5 + 10)
    starts = sorted(plan.schedule["start_min"])
    assert starts == [0, 5, 10]


def test_possession_delays_the_train_until_the_link_reopens():
    """A link closed 0-15 min: the train leaves at 15 (objective 10 run + 15 late)."""
    s = tiny("possession")
    res, plan, report = _solve(s)
    assert report.ok, report.summary()
    assert runs(plan.schedule, "T1").iloc[0].start_min == 15
    assert res.objective == pytest.approx(25)


def test_loadout_queue_loads_one_train_at_a_time():
    """Two trains at a 10-min load-out with a 2-train loop: one queues (objective 70)."""
    s = tiny("loadout_queue")
    res, plan, report = _solve(s)
    assert report.ok, report.summary()
    assert res.objective == pytest.approx(70)
    loads = plan.schedule[plan.schedule["activity"] == "load"].sort_values("start_min")
    assert len(loads) == 2
    assert loads.iloc[0].end_min <= loads.iloc[1].start_min


def test_loop_capacity_one_makes_the_second_train_wait_at_the_depot():
    """With room for one train at the load-out the second leaves after the first returns (90)."""
    s = tiny("loadout_queue")
    data = s.model_dump(by_alias=True)
    data["nodes"][1]["loop_capacity"] = 1
    from mineplan_core.model.scenario import parse_scenario

    res, plan, report = _solve(parse_scenario(data))
    assert report.ok, report.summary()
    assert res.objective == pytest.approx(90)


def test_node_capacity_is_what_limits_the_loadout():
    """Without node capacity both trains stand at a 1-train load-out at once."""
    from mineplan_core.model.scenario import parse_scenario

    data = tiny("loadout_queue").model_dump(by_alias=True)
    data["nodes"][1]["loop_capacity"] = 1
    _, _, report = _solve(parse_scenario(data), drop="node_capacity")
    assert "loop_capacity" in {v.kind for v in report.violations}


def test_leg_chaining_departs_the_return_leg_when_loading_is_due():
    """Leg 2 starts exactly where and when leg 1 ended (train departure constraint)."""
    _, plan, _ = _solve(tiny("loadout_queue"))
    for train in ("T1", "T2"):
        rows = plan.schedule[plan.schedule["train"] == train].sort_values(["leg", "seq"])
        leg1, leg2 = rows[rows["leg"] == 1], rows[rows["leg"] == 2]
        assert leg1.iloc[-1].end_min == leg2.iloc[0].start_min
        assert leg1.iloc[-1].to_node == leg2.iloc[0].from_node == "G"


def test_flow_conservation_gives_each_leg_one_unbroken_path():
    """Each leg's rows follow on in time and place, from its origin to its destination."""
    _, plan, _ = _solve(tiny("loadout_queue"))
    for _, rows in plan.schedule.groupby(["train", "leg"]):
        rows = rows.sort_values("seq")
        assert (rows["end_min"].values[:-1] == rows["start_min"].values[1:]).all()
        assert (rows["to_node"].values[:-1] == rows["from_node"].values[1:]).all()


def test_direction_rows_keep_opposing_trains_off_a_capacity_two_link():
    """On a one-segment capacity-2 link opposing trains still never share it."""
    from mineplan_core.model.scenario import parse_scenario

    data = tiny("single_track_opposing").model_dump(by_alias=True)
    # 5 min at 5-min steps: one segment holding 2 trains, so only the direction
    # rows stop two opposing trains from running on it at once
    data["links"][0].update(capacity=2, run_min=5, run_min_back=5)
    s = parse_scenario(data)
    _, _, report = _solve(s)
    assert report.ok, report.summary()
    _, _, broken = _solve(s, drop="direction")
    assert "opposing_trains" in {v.kind for v in broken.violations}


def _cancelled_at_b_and_y_through():
    """one_track_station: X runs A -> B and is cancelled at B at 10 min; Y (alone on the
    railway) runs A -> B -> C, passing B at 20 min. As routes, and the expansion."""
    from mineplan_core.model.expansion import expand
    from mineplan_core.model.routes import Route
    from mineplan_core.model.timespace import CANCEL
    from mineplan_core.solve.occupancy import Occupancy
    from mineplan_core.solve.prioritised import plan_train, trains_of

    exp = expand(tiny("one_track_station"))
    x_legs, y_legs = trains_of(exp)
    (x_alone,) = plan_train(exp, x_legs, Occupancy(exp))
    b = exp.net.place_index["B"]
    first = int(np.flatnonzero(exp.net.arc_to[x_alone.arcs] == b)[0])
    arcs, t0 = x_alone.arcs[: first + 1], x_alone.t0[: first + 1]
    at_b = int(t0[-1] + exp.net.arc_steps[arcs[-1]])
    x = Route(x_alone.leg, x_alone.start, arcs, t0, CANCEL, b, at_b)
    return exp, x, y_legs


def test_a_cancelled_train_holds_its_station_track_to_the_end():
    """Issue 17 item 5, the model's side: X cancelled at one-track station B holds its
    track to the plan's end, so the formulation's node-capacity rows refuse Y passing
    B afterwards, prioritised planning does not route Y through B, and the validator
    agrees. Before, the cancel arc counted at B for its one step only."""
    from mineplan_core.model.routes import CandidateLookup
    from mineplan_core.results.plan import plan_tables
    from mineplan_core.solve.occupancy import Occupancy
    from mineplan_core.solve.prioritised import plan_train
    from mineplan_core.solve.warmstart import directions_from_arcs

    exp, x, y_legs = _cancelled_at_b_and_y_through()
    (y,) = plan_train(exp, y_legs, Occupancy(exp))  # Y alone: through B at 20 min
    ts = build_timespace(exp.scenario, expansion=exp)
    form = build_formulation(ts)
    vec = CandidateLookup(ts).vector([x, y])
    assert vec is not None
    full = np.zeros(form.n_vars)
    full[: form.n_x] = vec
    full[form.n_x :] = directions_from_arcs(form, full)
    rows = form.family("node_capacity").rows
    assert np.any((form.matrix @ full)[rows] > form.row_hi[rows] + 1e-9)
    plan = plan_tables(exp, [x, y])
    assert validate(exp.scenario, plan.schedule, plan.trains).kinds() == {"station_capacity"}
    occ = Occupancy(exp)
    occ.book(x)
    (y2,) = plan_train(exp, y_legs, occ)
    b = exp.net.place_index["B"]
    assert b not in exp.net.arc_to[y2.arcs]  # B is taken to the end: Y cannot pass it
    plan = plan_tables(exp, [x, y2])
    assert validate(exp.scenario, plan.schedule, plan.trains).ok
