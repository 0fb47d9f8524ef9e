"""The rolling-horizon loop on tiny networks: re-planned meets, pins, closures, stability."""

from __future__ import annotations

from pathlib import Path

from mineplan_core.online import (
    OnlineSettings,
    PinDeparture,
    PinMeet,
    find_meets,
    parse_events,
    run_replay,
)
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario

DATA = Path(__file__).parents[1] / "data"
FAST = OnlineSettings(budget_s=2, lookahead_min=60, mip_gap=0.0)


def _meet_places(scenario, schedule) -> set[str]:
    return set(find_meets(scenario, schedule)["place"])


def _clean(session) -> None:
    report = validate(session.sim.executed_scenario(), session.sim.executed())
    assert report.ok, report.summary()


def test_undisturbed_shift_executes_the_first_plan(line):
    """With nothing going wrong the executed timetable is the first published plan."""
    session = run_replay(line, FAST)
    first = session.records[0].outcome.published.schedule
    executed = session.sim.executed()
    cols = ["train", "resource", "start_min", "end_min", "activity"]
    key = ["train", "start_min"]
    planned = first[cols].sort_values(key).values.tolist()
    assert planned == executed[cols].sort_values(key).values.tolist()
    assert session.cycles_table()["trains_changed"].sum() == 0
    _clean(session)


def test_delayed_train_causes_a_replanned_meet(line):
    """T1 reported 12 min late at its departure: the meet moves from B-C-loop to A-B-loop."""
    late = parse_events([{"type": "late_departure", "train": "T1", "minutes": 12}])
    session = run_replay(line, FAST, events=late)
    first = session.records[0].outcome.published.schedule
    assert _meet_places(line, first) == {"B-C-loop"}
    assert _meet_places(line, session.sim.executed()) == {"A-B-loop"}
    assert session.records[1].trains_changed >= 1  # the cycle that learnt of the delay
    kinds = {c["kind"] for c in session.records[1].outcome.changes}
    assert "route" in kinds
    _clean(session)


def test_stability_weight_keeps_the_old_meet(line):
    """A prohibitive route-change weight keeps the published meet; the late train waits."""
    late = parse_events([{"type": "late_departure", "train": "T1", "minutes": 12}])
    sticky = OnlineSettings(budget_s=2, lookahead_min=60, mip_gap=0.0, stability_route=1000)
    session = run_replay(line, sticky, events=late)
    assert _meet_places(line, session.sim.executed()) == {"B-C-loop"}
    _clean(session)


def test_departure_pin_is_respected(line):
    """A pinned departure (T1 from A at 20) is planned and executed at that minute."""
    pin = PinDeparture(train="T1", node="A", at_min=20)
    session = run_replay(line, FAST, pins=[pin])
    executed = session.sim.executed()
    first_run = executed[executed["train"] == "T1"].sort_values("start_min").iloc[0]
    assert (first_run["from_node"], first_run["start_min"]) == ("A", 20.0)
    _clean(session)


def test_meet_pin_moves_the_crossing(line):
    """Pinning T1 and T2 to meet on section A-B at 18 min moves the meet off B-C-loop."""
    unpinned = plan_scenario(line, time_limit_s=2)
    assert _meet_places(line, unpinned.schedule) == {"B-C-loop"}
    pin = PinMeet(train_a="T1", train_b="T2", link="A-B-loop", at_min=18)
    session = run_replay(line, FAST, pins=[pin])
    first = session.records[0].outcome.published.schedule
    assert _meet_places(line, first) == {"A-B-loop"}
    on = first[(first["start_min"] <= 18) & (first["end_min"] > 18)]
    assert set(on["resource"]) == {"A-B", "A-B-loop"}
    assert _meet_places(line, session.sim.executed()) == {"A-B-loop"}
    _clean(session)


def test_link_closed_mid_shift_is_honoured(stations):
    """B-C closed 15-40 min, announced at 15: T1 waits at B and runs after the closure."""
    close = parse_events([{"type": "close_link", "link": "B-C", "start_min": 15, "end_min": 40}])
    session = run_replay(stations, FAST, events=close)
    executed = session.sim.executed()
    on_bc = executed[executed["resource"] == "B-C"]
    assert ((on_bc["end_min"] <= 15) | (on_bc["start_min"] >= 40)).all()
    assert session.summary()["possessions_happened"] == [
        {"link": "B-C", "start_min": 15.0, "end_min": 40.0}
    ]
    _clean(session)


def test_closure_waits_for_a_train_already_authorised(stations):
    """A closure starting while T1 is authorised over the link begins once T1 has cleared it."""
    close = parse_events([{"type": "close_link", "link": "B-C", "start_min": 25, "end_min": 40}])
    session = run_replay(stations, FAST, events=close)
    happened = session.summary()["possessions_happened"]
    assert happened == [{"link": "B-C", "start_min": 30.0, "end_min": 40.0}]
    _clean(session)


def test_a_pin_that_can_no_longer_be_met_is_set_aside_not_the_train(stations):
    """T1 pinned to leave B at 30; B-C then closes 25-40: the cycles that cannot meet the
    pin keep T1 on the line (not dropped from the plan) and say the pin was set aside."""
    close = parse_events([{"type": "close_link", "link": "B-C", "start_min": 25, "end_min": 40}])
    pin = PinDeparture(train="T1", node="B", at_min=30)
    session = run_replay(stations, FAST, events=close, pins=[pin])
    blocked = [r for r in session.records if 25 <= r.now_min <= 30]
    assert blocked
    for rec in blocked:
        status = dict(zip(rec.outcome.result.trains["train"], rec.outcome.result.trains["status"],
                          strict=True))  # fmt: skip
        assert status["T1"] != "cancelled"
        assert any("set aside" in note for note in rec.outcome.notes.pins)
    _clean(session)


def test_cycles_solve_with_the_offline_search(line):
    """Issue 18, one engine: every cycle runs the route-based stages (the repaired warm
    start first, then prioritised planning), and the plan it publishes is a plan of
    the adjusted model (a cycle's objective is its summary's, priced by the same
    search) that the validator accepts; method mip still takes the model path."""
    session = run_replay(line, FAST)
    for rec in session.records:
        s = rec.outcome.result.summary
        if not rec.outcome.model.scenario.trains:
            continue
        stages = [r["stage"] for r in s["stages"]]
        assert stages[:2] == ["warm_start", "first_plan"], stages
        assert rec.outcome.result.validation.ok
        assert rec.bound_kind in {"uncoupled", "lp", "mip"}
        assert 0 < rec.budget_used <= 1.25  # the cycle's share of its budget (+ reserve)
    mip = run_replay(line, OnlineSettings(budget_s=2, lookahead_min=60, mip_gap=0.0,
                                          method="mip"))  # fmt: skip
    methods = {r.method for r in mip.records if r.outcome.model.scenario.trains}
    assert methods and all(m.startswith(("mip", "heuristic")) for m in methods), methods
    assert not any(r.outcome.result.summary.get("stages") for r in mip.records)
