"""`replay` writes DIR/held_back.csv: every movement the simulator started later than
the plan published for it, and why (the real command, in a temporary folder).

The line of tests/online/test_relied_departures.py (A - B - C - D, one track at B and
at C): T3 is held at C from 15 for 30 min (learnt at 15), so it cannot leave C before
45 whatever the plan says; T2 and T1 come after it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

from tests.online.test_relied_departures import LINE

COLUMNS = ["train", "node", "activity", "planned_min", "started_min", "held_min", "cause"]


def _replay(tmp_path: Path, events: list) -> Path:
    scenario = tmp_path / "line.json"
    scenario.write_text(LINE.model_dump_json(by_alias=True))
    disturbances = tmp_path / "events.json"
    disturbances.write_text(json.dumps(events))
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "mineplan_core", "replay", str(scenario), "--cycle", "5",
           "--lookahead", "60", "--budget", "1", "--disturbances", str(disturbances),
           "--out", str(out), "--quiet"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, env=os.environ, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    return out


def test_replay_writes_why_trains_were_held_back(tmp_path):
    """The hold on T3 is in held_back.csv with its cause; every row started later than
    planned; the executed shift agrees with the file."""
    out = _replay(tmp_path, [{"type": "hold", "train": "T3", "at_min": 15, "minutes": 30}])
    held = pd.read_csv(out / "held_back.csv")
    assert list(held.columns) == COLUMNS
    t3 = held[(held["train"] == "T3") & (held["node"] == "C")]
    assert len(t3) == 1 and t3["cause"].iloc[0] == "held until 45 min"
    assert (held["started_min"] > held["planned_min"]).all()
    assert (held["held_min"] == held["started_min"] - held["planned_min"]).all()
    executed = pd.read_csv(out / "executed.csv")
    leaves = executed[(executed["train"] == "T3") & (executed["resource"] == "C-D")]
    assert leaves["start_min"].iloc[0] == t3["started_min"].iloc[0] == 45


def test_replay_without_disturbances_holds_nothing_back(tmp_path):
    """Undisturbed, every published plan is executed as published: the file has its
    columns and no row."""
    held = pd.read_csv(_replay(tmp_path, []) / "held_back.csv")
    assert list(held.columns) == COLUMNS and held.empty
