"""A dense line leaves no train at its origin all shift (issue 18).

Three trains A -> B, due 5 min apart, on one 25-min single-track link that clears
one train every 25 min, in a 60-min shift: T1 runs 0-25, T2 25-50, and T3 can
leave only at 50, on a hop the shift's end cuts off. The shift solve dispatches
it (on its way at the end); the loop used to hold it at A to the end, planning
whole hops only, so it never departed. Hand-checkable: 3 trains, 12 steps.
"""

from __future__ import annotations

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
