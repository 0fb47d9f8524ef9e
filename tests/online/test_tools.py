"""Around the loop: maintenance windows, why trains wait, authorities, the simulator, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from mineplan_core.cli import main
from mineplan_core.online import MaintenanceJob, OnlineSettings, allocate_maintenance, run_replay
from mineplan_core.online.publish.authority import AUTHORITY_COLUMNS, movement_authorities
from mineplan_core.online.publish.explain import why_waits
from mineplan_core.online.replan.maintenance import as_possessions, with_possessions
from mineplan_core.online.simulate.events import parse_events
from mineplan_core.results.plan import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario

DATA = Path(__file__).parents[1] / "data"
FAST = OnlineSettings(budget_s=2, lookahead_min=60, mip_gap=0.0)
JOB_COLUMNS = ["job", "link", "start_min", "end_min"]


def test_maintenance_job_is_placed_in_a_free_window(stations):
    """A 15-min job on B-C goes before T1's first run there; one that fits nowhere is reported."""
    plan = plan_scenario(stations, time_limit_s=2).schedule
    on_bc = plan[plan["resource"] == "B-C"]
    assert on_bc["start_min"].min() == 20.0  # T1 reaches B-C at 20
    jobs = [
        MaintenanceJob("early", "B-C", 15, earliest_min=0, latest_end_min=60),
        MaintenanceJob("tight", "B-C", 15, earliest_min=15, latest_end_min=40),
    ]
    alloc = allocate_maintenance(stations, plan, jobs)
    assert alloc.placed.values.tolist() == [["early", "B-C", 0.0, 15.0]]
    assert alloc.unplaced["job"].tolist() == ["tight"]
    assert "longest free: 10 min" in alloc.unplaced["reason"].iloc[0]


def test_unplaced_job_fed_back_makes_room(stations):
    """Fed to the solve as a possession, the tight job gets its window; the plan stays valid."""
    job = MaintenanceJob("tight", "B-C", 15, earliest_min=15, latest_end_min=40)
    placed = pd.DataFrame([("tight", "B-C", 15.0, 30.0)], columns=JOB_COLUMNS)
    roomy = with_possessions(stations, as_possessions(placed))
    result = plan_scenario(roomy, time_limit_s=2)
    assert result.validation.ok
    alloc = allocate_maintenance(stations, result.schedule, [job])
    assert alloc.placed["start_min"].tolist() == [15.0]


def test_replay_commits_maintenance_as_a_possession(stations):
    """In the loop a placed job becomes a possession the executed shift honours."""
    jobs = [MaintenanceJob("j1", "A-B", 20, earliest_min=30, latest_end_min=120)]
    session = run_replay(stations, FAST, maintenance=jobs)
    placed = session.summary()["maintenance_placed"]
    assert len(placed) == 1 and placed[0]["end_min"] - placed[0]["start_min"] >= 20
    report = validate(session.sim.executed_scenario(), session.sim.executed())
    assert report.ok, report.summary()
    assert any(p.link == "A-B" for p in session.sim.executed_scenario().possessions)


def test_why_it_waits_names_the_opposing_train(line):
    """At the meet the waiting train's wait is explained by the train it crosses."""
    plan = plan_scenario(line, time_limit_s=2).schedule
    waits = why_waits(line, plan)
    assert not waits.empty
    meet = waits[waits["cause"] == "opposing"]
    assert len(meet) >= 1
    row = meet.iloc[0]
    assert {row["train"], row["other"]} == {"T1", "T2"}


def test_why_it_waits_names_a_possession(stations):
    """A train held at a station by a closed link ahead: the cause is the possession."""
    placed = pd.DataFrame([("x", "B-C", 0.0, 40.0)], columns=JOB_COLUMNS)
    closed = with_possessions(stations, as_possessions(placed))
    plan = plan_scenario(closed, time_limit_s=2).schedule
    waits = why_waits(closed, plan)
    assert "possession" in set(waits["cause"])


def test_authorities_stop_where_a_train_can_stand(line):
    """Each train's authority list is ordered and ends at a station or load-out."""
    plan = plan_scenario(line, time_limit_s=2).schedule
    auth = movement_authorities(line, plan, 0.0)
    assert list(auth.columns) == AUTHORITY_COLUMNS
    for _, rows in auth.groupby("train"):
        assert rows["seq"].tolist() == list(range(1, len(rows) + 1))
        assert rows["earliest_entry_min"].is_monotonic_increasing
        assert rows.iloc[-1]["to_node"] in {"A", "C"}


def test_simulator_holds_a_train_rather_than_conflict(line):
    """T2 runs 8 min slow on B-C-loop: T1 is held, the executed shift still validates clean."""
    slow = parse_events([{"type": "slow_run", "train": "T2", "link": "B-C-loop", "extra_min": 8}])
    session = run_replay(
        line, OnlineSettings(budget_s=2, lookahead_min=60, freeze_min=0), events=slow
    )
    executed = session.sim.executed()
    t2 = executed[(executed["train"] == "T2") & (executed["resource"] == "B-C-loop")].iloc[0]
    assert t2["end_min"] - t2["start_min"] >= 18
    report = validate(session.sim.executed_scenario(), executed)
    assert report.ok, report.summary()
    assert set(session.sim.trains_table()["status"]) == {"completed"}


def test_replay_cli_writes_its_files(tmp_path, line):
    """`replay` writes per-cycle plans, the KPI log, the executed shift, trains and summary."""
    out = tmp_path / "run"
    code = main([
        "replay", str(DATA / "online_line.json"), "--cycle", "5", "--lookahead", "60",
        "--disturbances", str(DATA / "online_disturbances.json"), "--seed", "3",
        "--budget", "2", "--out", str(out),
    ])  # fmt: skip
    assert code == 0
    cycles = pd.read_csv(out / "cycles.csv")
    cols = ["cycle", "now_min", "solve_s", "gap", "trains_changed", "loads_done",
            "trains_not_departed", "budget_used", "bound_kind", "method"]  # fmt: skip
    assert list(cycles.columns) == cols
    assert (cycles["trains_not_departed"] >= 0).all()
    # each cycle's share of its 2-s budget, measured as solve_s / 2 (the whole cycle)
    assert ((cycles["budget_used"] - cycles["solve_s"] / 2).abs() < 0.01).all()
    assert set(cycles["bound_kind"]) <= {"uncoupled", "lp", "mip", "none"}
    assert cycles["method"].notna().all()
    assert len(cycles) >= 5
    for n in range(len(cycles)):
        sched = pd.read_csv(out / "cycles" / f"{n:03d}" / "schedule.csv")
        assert list(sched.columns) == SCHEDULE_COLUMNS
    assert list(pd.read_csv(out / "executed.csv").columns) == SCHEDULE_COLUMNS
    assert list(pd.read_csv(out / "trains.csv").columns) == TRAINS_COLUMNS
    summary = json.loads((out / "summary.json").read_text())
    assert summary["executed_validation"]["ok"] is True
    assert summary["possessions_happened"][0]["link"] == "B-C-loop"
    auth = json.loads((out / "cycles" / "000" / "authorities.json").read_text())
    assert auth["format"].startswith("mineplan-movement-authority")


def test_why_it_waits_on_a_plan_published_mid_shift(line):
    """A plan published mid-shift: no train is said to wait before its rows begin."""
    late = parse_events([{"type": "late_departure", "train": "T1", "minutes": 12}])
    session = run_replay(line, FAST, events=late)
    published = session.records[3].outcome.published.schedule  # at 15 min, T2 under way
    waits = why_waits(line, published)
    first = published.groupby("train")["start_min"].min()
    for w in waits.itertuples(index=False):
        assert w.start_min >= first[w.train] or w.leg == 1, w.message
    assert not ((waits["train"] == "T2") & (waits["start_min"] < first["T2"])).any()
