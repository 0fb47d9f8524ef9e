"""Any scenario `solve` accepts replays, and every plan it publishes and the shift it
executes pass the strict validator: the bundled scenarios, generated shifts, and the
cases search found (tests/data/replay/, one file per failing example)."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from mineplan_core.cli import main
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.scenario import load_scenario, parse_scenario
from mineplan_core.online import OnlineSettings
from mineplan_core.results.validate import validate_file
from tests.helpers import DATA, ROOT_DATA, replay_clean

REPO = ROOT_DATA.parent
CASES = sorted((DATA / "replay").glob("*.json"))
#: seeded random disturbances: late departures, slow runs and loadings, closures
RANDOM = [{"type": "random", "late_departure": 0.5, "slow_run": 0.3, "slow_loading": 1,
           "close_link": 1}]  # fmt: skip


def test_issue_case_replays_and_its_files_validate(tmp_path):
    """paper case 2 with Mtest01 5 min late (crashed in why-it-waits on a run cut off by
    the horizon): exit 0, every cycle's files written, and executed.csv + trains.csv
    validate clean when read back from the files (empty to_node of a cut-off run)."""
    events = tmp_path / "late.json"
    events.write_text('[{"type":"late_departure","train":"Mtest01","minutes":5}]')
    out = tmp_path / "run"
    code = main(["replay", str(ROOT_DATA / "paper_case2.json"), "--disturbances", str(events),
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    scenario = load_scenario(ROOT_DATA / "paper_case2.json")
    n = len(pd.read_csv(out / "cycles.csv"))
    for k in range(n):
        waits = pd.read_csv(out / "cycles" / f"{k:03d}" / "waits.csv")
        assert "cause" in waits.columns
    report = validate_file(scenario, out / "executed.csv", out / "trains.csv")
    assert report.ok, report.summary()
    executed = pd.read_csv(out / "executed.csv")
    assert executed["end_min"].max() == scenario.plan_end_min  # nothing past the shift
    mine = executed[executed["train"] == "Mtest01"]
    assert mine["end_min"].max() == 20.0  # late, it gets home at the shift's very end
    # (the cycles plan whole hops: it leaves A at 5 and runs through, where it used to be
    # given a hop it could not finish and waited at B)
    trains = pd.read_csv(out / "trains.csv").set_index("train")["status"]
    assert trains["Mtest01"] == "completed"


@pytest.mark.parametrize("path", sorted(ROOT_DATA.glob("*.json")), ids=lambda p: p.stem)
@pytest.mark.parametrize(
    ("cycle", "lookahead", "events"),
    [(5, 120, []), (2, 10, RANDOM), (7, 30, RANDOM)],
    ids=["default", "short-cycles", "long-cycles"],
)
def test_every_bundled_scenario_replays_clean(path, cycle, lookahead, events):
    """Each scenario in data/, undisturbed with the default cycle and with seeded random
    disturbances at short and long cycles: clean plans, clean executed shift."""
    online = OnlineSettings(cycle_min=cycle, lookahead_min=lookahead, budget_s=1)
    assert replay_clean(load_scenario(path), events, 3, online).done  # checked to the end


@pytest.mark.parametrize(
    ("gen", "cycle", "freeze"),
    [
        (dict(trains=4, hours=1.5, step_min=1, loops=2, loadouts=2, seed=4), 5, None),
        (dict(trains=5, hours=2, step_min=3, loops=1, loadouts=1, seed=7, cycles=2), 10, 0),
        (dict(trains=3, hours=1, step_min=2, loops=0, loadouts=2, seed=9), 4, 10),
    ],
    ids=["1-min-step", "3-min-step-two-cycles", "no-loops-long-freeze"],
)
def test_generated_shifts_replay_clean(gen, cycle, freeze):
    """Generated shifts with seeded random disturbances replay clean."""
    online = OnlineSettings(cycle_min=cycle, lookahead_min=45, freeze_min=freeze, budget_s=1)
    assert replay_clean(generate_scenario(**gen), RANDOM, 5, online).done  # to the end


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_cases_found_by_search_replay_clean(path):
    """Each railway, disturbance script and cycle setting that once published a wrong
    plan (its `about` says what went wrong) now replays clean."""
    case = json.loads(path.read_text())
    if "scenario_file" in case:
        scenario = load_scenario(REPO / case["scenario_file"])
    else:
        scenario = parse_scenario(case["scenario"])
    online = OnlineSettings(budget_s=1, **case["settings"])
    assert replay_clean(scenario, case["events"], case["seed"], online).done  # to the end


def test_no_case_file_is_lost():
    """The regression folder holds the cases the fixes were made for."""
    assert len(CASES) >= 9 and all(json.loads(p.read_text())["about"] for p in CASES)
