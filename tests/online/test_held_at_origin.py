"""A dense line leaves no train at its origin all shift (issue 18).

Three trains A -> B, due 5 min apart, on one 25-min single-track link that clears
one train every 25 min, in a 60-min shift: T1 runs 0-25, T2 25-50, and T3 can
leave only at 50, on a hop the shift's end cuts off. The shift solve dispatches
it (on its way at the end); the loop used to hold it at A to the end, planning
whole hops only, so it never departed. Hand-checkable: 3 trains, 12 steps.
"""

from __future__ import annotations

import numpy as np

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.online import OnlineSettings, run_replay
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario


def _line():
    return parse_scenario({
        "name": "One 25-min section, three trains 5 min apart, 60-min shift",
        "time_step_min": 5,
        "horizon_min": 60,
        "nodes": [
            {"id": "A", "kind": "station", "tracks": 3, "km": 0},
            {"id": "B", "kind": "station", "tracks": 3, "km": 10},
        ],
        "links": [{"id": "A-B", "from": "A", "to": "B", "run_min": 25}],
        "trains": [
            {"id": f"T{k + 1}", "depart_node": "A", "depart_min": 5 * k, "stops": ["B"]}
            for k in range(3)
        ],
    })  # fmt: skip


def _first_runs(schedule) -> dict[str, float]:
    runs = schedule[schedule["activity"] == "run"]
    return runs.groupby("train")["start_min"].min().to_dict()


def test_offline_plan_dispatches_every_train():
    s = _line()
    off = plan_scenario(s, time_limit_s=5)
    assert off.validation.ok
    assert _first_runs(off.schedule) == {"T1": 0.0, "T2": 25.0, "T3": 50.0}


def test_every_train_departs_when_the_last_hop_runs_past_the_shift_end():
    s = _line()
    session = run_replay(s, OnlineSettings(cycle_min=10, lookahead_min=30, budget_s=1))
    summary = session.summary()
    assert summary["never_departed"] == 0, summary["trains_never_departed"]
    ex = session.sim.executed()
    assert _first_runs(ex) == {"T1": 0.0, "T2": 25.0, "T3": 50.0}
    status = session.sim.trains_table().set_index("train")["status"].to_dict()
    assert status == {"T1": "completed", "T2": "completed", "T3": "en_route"}
    assert validate(session.sim.executed_scenario(), ex, session.sim.trains_table(),
                    runs_may_be_slow=True).ok  # fmt: skip
    # cycles.csv's count at each cycle (0, 10, ..., 50 min) of the trains due by then with
    # no departure yet: T2 due at 5 leaves at 25, T3 due at 10 leaves at 50 (not yet run)
    assert session.cycles_table()["trains_not_departed"].tolist() == [0, 1, 2, 1, 1, 1]


def _hold_cost(now: int, lookahead: int) -> tuple[float, float, float]:
    """T3 (due at 10) still at A at step `now`: (the shift's last step minus the plan's
    end in minutes, the extra cost of T3 standing at A at the plan's end, its skip cost)."""
    from mineplan_core.model.timespace import HORIZON, SKIP, build_timespace
    from mineplan_core.online.replan.cycle_model import build_cycle_model
    from mineplan_core.online.replan.pathmap import CandidateIndex
    from mineplan_core.online.replan.terminal import held_costs
    from mineplan_core.online.state import RailwayState, TrainState

    s = _line()
    state = RailwayState(now, {"T3": TrainState("T3", "pending", "A", None, 0, 2)}, [])
    model = build_cycle_model(s, state, lookahead)
    ts = build_timespace(model.scenario)
    ix = CandidateIndex(ts)
    extra = held_costs(ts, ix, model)
    c, leg = ts.cand, ix.by_train["T3"][0]
    hold = np.flatnonzero((c.leg == leg) & (c.kind == HORIZON) & (c.src == ts.legs[leg].origin))
    skip = np.flatnonzero((c.leg == leg) & (c.kind == SKIP))
    assert len(hold) == 1 and len(skip) == 1
    rest = (s.n_steps - model.origin - ts.n_steps) * s.time_step_min
    return rest, float(extra[hold[0]]), float(c.cost[hold[0]] + extra[hold[0]] - c.cost[skip[0]])


def test_a_train_held_past_the_plan_pays_its_lateness_to_the_shift_end():
    """T3 due at 10 min, at step 2 (due now) and at step 4 (10 min overdue): plan end at
    35 and 45 min of a 60-min shift: holding T3 there costs beta x (60 - due) beyond
    the cycle's own start cost from now to the plan's end, i.e. 25 = 25 + 0 and
    25 = 15 + 10 (beta = 1 per minute)."""
    rest, extra, _ = _hold_cost(now=2, lookahead=5)
    assert rest == 25.0 and extra == 25.0
    rest, extra, _ = _hold_cost(now=4, lookahead=5)
    assert rest == 15.0 and extra == 15.0 + 10.0


def test_a_train_held_to_the_shift_end_costs_just_under_cancelling_it():
    """Plan reaches the shift's end: standing at A to the end costs its horizon arc
    M - 1 - L + l less its waiting allowance (L = beta x 60, l = beta x its minutes
    overdue), so the whole hold (start + waits + horizon) < M = skip, and holding a
    train 10 min overdue costs 10 more than holding one due now."""
    holds = []
    for now, overdue in ((2, 0.0), (4, 10.0)):
        rest, extra, versus_skip = _hold_cost(now=now, lookahead=20)
        assert rest == 0.0
        assert extra > 9000  # M = 10 000: the shift scores a train never departed so
        waits = 1.0 * (12 - now) * 5  # at most max(alpha, beta) per minute from now
        assert versus_skip + waits < 0  # still cheaper than cancelling it
        assert versus_skip + waits == -1 - 60.0 + overdue
        holds.append(versus_skip + waits)
    assert holds[1] - holds[0] == 10.0
