"""The cycle sees past its lookahead: whole hops only, and a lookahead long enough for one.

Two hand-made lines (tests/data): `short_lookahead.json`, 15-min hops planned with a
10-min lookahead (every train used to stand at its origin all shift), and
`long_hops.json`, 50-min hops with a 60-min lookahead (cycles used to publish hops
the plan's end cut off, which the simulator never starts).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd

from mineplan_core.online import OnlineSettings, run_replay
from mineplan_core.online.replan.lookahead import cycle_lookahead, longest_hop_min
from mineplan_core.results.validate import validate, validate_file
from mineplan_core.solve import plan_scenario
from tests.helpers import DATA, tiny


def _journeys_min(scenario, trains: pd.DataFrame) -> float:
    """Sum over trains of (home - scheduled departure): the shift objective at unit weights."""
    dep = {t.id: t.depart_min for t in scenario.trains}
    done = trains.dropna(subset=["finish_min"])
    return float(sum(r.finish_min - dep[r.train] for r in done.itertuples(index=False)))


def test_longest_hop_runs_through_junctions_to_the_next_hold_point(line):
    """online_line: A -(10)- junction B -(10)- C: one hop of 20 min (the loop takes longer)."""
    assert longest_hop_min(line) == 20.0
    got = cycle_lookahead(line, 10, 5, 5)
    assert got.extended and got.used_min == 5 + 5 + 2 * 20  # no load-out there
    assert not cycle_lookahead(line, 120, 5, 5).extended


def test_lookahead_shorter_than_a_hop_dispatches_every_train(tmp_path):
    """`replay --cycle 5 --lookahead 10` on 15-min hops (the real command): it says the
    lookahead is extended, every train leaves and gets home, and the shift is as long as
    the offline plan's within one step per train."""
    path = DATA / "short_lookahead.json"
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "mineplan_core", "replay", str(path), "--cycle", "5",
           "--lookahead", "10", "--budget", "2", "--out", str(out)]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "lookahead 10 min cannot hold a train's next hop" in done.stderr
    assert "0 never departed" in done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["never_departed"] == 0
    assert summary["lookahead"]["used_min"] > 10
    scenario = tiny("short_lookahead")
    report = validate_file(scenario, out / "executed.csv", out / "trains.csv")
    assert report.ok, report.summary()
    trains = pd.read_csv(out / "trains.csv")
    assert set(trains["status"]) == {"completed"}
    offline = plan_scenario(scenario, time_limit_s=10)
    assert set(offline.trains["status"]) == {"completed"}
    slack = len(scenario.trains) * scenario.time_step_min
    assert _journeys_min(scenario, trains) <= _journeys_min(scenario, offline.trains) + slack


def test_what_a_cycle_publishes_for_now_is_executed():
    """Undisturbed, every movement a cycle publishes to start before the next cycle is
    executed at its published time (a departure published and never made was how the
    loop left trains at their origin)."""
    scenario = tiny("short_lookahead")
    g = scenario.time_step_min
    session = run_replay(scenario, OnlineSettings(cycle_min=5, lookahead_min=10, budget_s=1))
    ex = session.sim.executed()
    done = {(r.train, r.resource, r.start_min) for r in ex.itertuples(index=False)}
    missed = [
        (rec.cycle, train, m.resource, m.start * g)
        for rec, nxt in zip(session.records, session.records[1:], strict=False)
        for train, acts in rec.outcome.published.actions.items()
        for a in acts
        for m in a.moves
        if m.start * g < nxt.now_min and (train, m.resource, m.start * g) not in done
    ]
    assert missed == []
    assert validate(session.sim.executed_scenario(), ex).ok


def test_cycles_publish_whole_hops_only():
    """50-min hops, lookahead 60, cycles of 10: no cycle publishes a hop that its plan's
    end cuts off, and every train is dispatched and gets home."""
    scenario = tiny("long_hops")
    session = run_replay(scenario, OnlineSettings(cycle_min=10, lookahead_min=60, budget_s=1))
    cut = [
        (rec.cycle, train, a.start)
        for rec in session.records
        for train, acts in rec.outcome.published.actions.items()
        for a in acts
        if not a.complete
    ]
    assert cut == []
    trains = session.sim.trains_table()
    assert set(trains["status"]) == {"completed"}
    assert session.summary()["never_departed"] == 0
    assert validate(session.sim.executed_scenario(), session.sim.executed()).ok


def test_summary_counts_only_trains_already_due_mid_shift():
    """Mid-shift, a train whose departure time has not come is not 'never departed'
    (after the shift, every train with no executed run is: the tests above)."""
    from mineplan_core.online import ReplaySession

    scenario = tiny("short_lookahead")
    session = ReplaySession(scenario, OnlineSettings(cycle_min=5, lookahead_min=10, budget_s=1))
    session.step()  # now 5 min: T1 left at 0, T3 and T4 are due at 15 and 30
    ran = set(session.sim.executed().query("activity == 'run'")["train"])
    assert {"T3", "T4"}.isdisjoint(ran)
    assert session.summary()["never_departed"] == 0
