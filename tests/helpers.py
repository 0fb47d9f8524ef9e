"""Small helpers shared by the core tests."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from mineplan_core.model.scenario import Scenario, load_scenario

DATA = Path(__file__).parent / "data"
ROOT_DATA = Path(__file__).parent.parent / "data"

# The output files' columns as the contract states them, written out here and not imported
# from mineplan_core.results.columns, so that a change there cannot silently pass the tests.
SCHEDULE_COLS = ["train", "leg", "seq", "resource", "from_node", "to_node",
                 "start_min", "end_min", "activity"]  # fmt: skip
TRAINS_COLS = ["train", "status", "finish_min"]

#: paper case 3's Mtest01: A->B->G on the main line, then it loads at G
MTEST01_LOADS = [
    ("Mtest01", 1, 1, "A-B", "A", "B", 0, 5, "run"),
    ("Mtest01", 1, 2, "B-G", "B", "G", 5, 15, "run"),
    ("Mtest01", 2, 1, "G", "G", "G", 15, 20, "load"),
]
#: paper case 3 with Mtest01 loading, Mtest02 waiting 5 at G then 10 more on the siding
#: (a 20-min run of 10) and Mtest03 cut off on the siding
CASE3_LOADED = [
    *MTEST01_LOADS,
    ("Mtest02", 1, 1, "G", "G", "G", 0, 5, "wait"),
    ("Mtest02", 1, 2, "B-G-loop", "G", "B", 5, 25, "run"),
    ("Mtest03", 1, 1, "B-G-loop", "B", None, 5, 20, "run"),
]


def schedule_frame(rows: list[tuple]) -> pd.DataFrame:
    """A hand-written schedule: rows in SCHEDULE_COLS order."""
    return pd.DataFrame(rows, columns=SCHEDULE_COLS)


def trains_frame(rows: list[tuple]) -> pd.DataFrame:
    """A hand-written trains table: rows in TRAINS_COLS order."""
    return pd.DataFrame(rows, columns=TRAINS_COLS)


def case3_siding() -> tuple[Scenario, pd.DataFrame]:
    """Paper case 3: Mtest01 runs and loads, Mtest02 takes the siding 10-20."""
    rows = [*MTEST01_LOADS, ("Mtest02", 1, 1, "B-G-loop", "G", "B", 10, 20, "run")]
    return paper_case(3), schedule_frame(rows)


def tiny(name: str) -> Scenario:
    """A hand-checkable scenario from tests/data."""
    return load_scenario(DATA / f"{name}.json")


def paper_case(k: int) -> Scenario:
    return load_scenario(ROOT_DATA / f"paper_case{k}.json")


def renamed_case2(name: str, nodes: dict, links: dict, trains: dict) -> dict:
    """Paper case 2 (a main line and a passing loop) as a dict, with its scenario, node,
    link and train ids renamed by the maps (every reference follows)."""
    data = json.loads((ROOT_DATA / "paper_case2.json").read_text())
    data["name"] = name
    for node in data["nodes"]:
        node["id"] = nodes[node["id"]]
    for link in data["links"]:
        link["id"] = links[link["id"]]
        link["from"], link["to"] = nodes[link["from"]], nodes[link["to"]]
    for train in data["trains"]:
        train["id"] = trains[train["id"]]
        train["depart_node"] = nodes[train["depart_node"]]
        train["stops"] = [nodes[s] for s in train["stops"]]
    for p in data.get("possessions", []):
        p["link"] = links[p["link"]]
    return data


def abg_line(**keys) -> dict:
    """The class tests' line: station A (2 tracks) - station B - load-out G (5-min
    loading), 10-min links, 5-min steps over 120 min; `keys` adds the trains, the
    train classes and anything else of the scenario file."""
    return {
        "time_step_min": 5, "horizon_min": 120,
        "nodes": [{"id": "A", "kind": "station", "tracks": 2},
                  {"id": "B", "kind": "station"},
                  {"id": "G", "kind": "loadout", "loading_min": 5}],
        "links": [{"id": "A-B", "from": "A", "to": "B", "run_min": 10},
                  {"id": "B-G", "from": "B", "to": "G", "run_min": 10}],
        **keys,
    }  # fmt: skip


def runs(schedule, train: str):
    """The run rows of one train, in order."""
    rows = schedule[(schedule["train"] == train) & (schedule["activity"] == "run")]
    return rows.sort_values(["leg", "seq"]).reset_index(drop=True)


def replay_clean(scenario: Scenario, events: list, seed: int, settings):
    """Replay a shift and check it: every published plan (with what was executed before
    it) and the executed shift validate clean, the latter with the trains' statuses,
    every cycle reproduces the committed movements, and every cycle's outputs (why it
    waits, movement authorities) can be made.
    Returns the finished session."""
    from mineplan_core.online import parse_events, run_replay
    from mineplan_core.online.publish.authority import movement_authorities
    from mineplan_core.online.publish.explain import why_waits
    from mineplan_core.results.validate import validate

    session = run_replay(scenario, settings, events=parse_events(events), seed=seed)
    for rec in session.records:
        assert rec.outcome.validation.ok, (rec.cycle, rec.outcome.validation.summary())
        # every committed movement is reproduced in the cycle's model, none dropped
        assert not rec.outcome.notes.unforced, (rec.cycle, rec.outcome.notes.unforced)
        published = rec.outcome.published.schedule
        why_waits(scenario, published)
        movement_authorities(scenario, published, rec.now_min)
    executed = session.sim.executed()
    assert (executed["end_min"] <= scenario.plan_end_min + 1e-9).all()  # nothing past the end
    # the executed shift is what happened: a disturbed run really took longer
    report = validate(session.sim.executed_scenario(), executed, session.sim.trains_table(),
                      runs_may_be_slow=True)  # fmt: skip
    assert report.ok, report.summary()
    return session
