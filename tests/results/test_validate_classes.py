"""The validator reads each train's own times (issue 21): its class's run and loading
times, the holds and dwells at its stops; the same rows without a class are valid.

One hand-checkable line, 5-min steps: A (2 tracks) -10- B (1 track) -10- G (load-out,
loading 5). Class `loaded` runs 1.5x slower (A-B 15 min) and loads 2x longer (10 min);
class `fast` runs B-G in 5 min.
"""

from __future__ import annotations

import pandas as pd

from mineplan_core.model.scenario import Scenario, parse_scenario
from mineplan_core.results.validate import SCHEDULE_COLUMNS, validate, validate_file
from tests.helpers import abg_line

CLASSES = [
    {"id": "loaded", "run_factor": 1.5, "loading_factor": 2},
    {"id": "fast", "links": [{"link": "B-G", "run_min": 5}]},
]


def scenario(*trains: dict) -> Scenario:
    return parse_scenario(abg_line(**{
        "train_classes": CLASSES,
        "trains": list(trains),
    }))  # fmt: skip


def train(stops: list, cls: str | None = None, origin: str = "A") -> dict:
    out = {"id": "T1", "depart_node": origin, "depart_min": 0, "stops": stops}
    return out if cls is None else {**out, "class": cls}


def rows(*lines: str) -> pd.DataFrame:
    """Rows from 'leg,seq,resource,from,to,start,end,activity' strings of train T1."""
    recs = []
    for text in lines:
        f = text.split(",")
        recs.append(["T1", int(f[0]), int(f[1]), f[2], f[3], f[4], float(f[5]), float(f[6]),
                     f[7]])  # fmt: skip
    return pd.DataFrame(recs, columns=SCHEDULE_COLUMNS)


def kinds(report) -> list[str]:
    return [v.kind for v in report.violations]


#: A -> B at the links' own times
A_TO_B = rows("1,1,A-B,A,B,0,10,run")


def test_a_slow_class_train_running_in_the_fast_time_is_a_violation():
    slow = validate(scenario(train(["B"], "loaded")), A_TO_B)
    assert kinds(slow) == ["run_too_short"]
    assert "15 min (class loaded)" in slow.violations[0].message
    assert validate(scenario(train(["B"])), A_TO_B).ok  # the same rows, no class
    assert validate(scenario(train(["B"], "loaded")), rows("1,1,A-B,A,B,0,15,run")).ok


def test_a_fast_class_train_at_the_link_time_stands_on_the_line():
    plain = rows("1,1,A-B,A,B,0,10,run", "1,2,B-G,B,G,10,20,run")
    assert validate(scenario(train(["G"])), plain).ok
    fast = validate(scenario(train(["G"], "fast")), plain)
    assert kinds(fast) == ["run_too_long"]
    assert fast.violations[0].resource == "B-G"
    ok = rows("1,1,A-B,A,B,0,10,run", "1,2,B-G,B,G,10,15,run")
    assert validate(scenario(train(["G"], "fast")), ok).ok


def test_a_slow_loading_class_loads_its_own_time():
    loads = rows("1,1,A-B,A,B,0,15,run", "1,2,B-G,B,G,15,30,run",
                 "2,1,G,G,G,30,35,load", "2,2,B-G,G,B,35,50,run")  # fmt: skip
    report = validate(scenario(train(["G", "B"], "loaded")), loads)
    assert kinds(report) == ["load_too_short"]
    assert "loading takes 10 min (class loaded)" in report.violations[0].message


def test_leaving_before_the_hold_names_the_train_the_stop_and_both_times(tmp_path):
    held = [{"node": "B", "earliest_min": 25}, "G"]
    early = rows("1,1,A-B,A,B,0,10,run", "2,1,B,B,B,10,20,wait", "2,2,B-G,B,G,20,30,run")
    path = tmp_path / "schedule.csv"
    early.to_csv(path, index=False)  # a hand-written schedule file, read as any other
    report = validate_file(scenario(train(held)), path)
    assert kinds(report) == ["left_before_hold"]
    v = report.violations[0]
    assert (v.train, v.resource, v.start_min, v.end_min) == ("T1", "B", 20, 25)
    assert "T1" in v.message and "B" in v.message
    assert "20 min" in v.message and "25 min" in v.message
    assert validate(scenario(train(["B", "G"])), early).ok  # plain stops: no hold
    late = rows("1,1,A-B,A,B,0,10,run", "2,1,B,B,B,10,25,wait", "2,2,B-G,B,G,25,35,run")
    assert validate(scenario(train(held)), late).ok


def test_a_dwell_too_short_is_a_violation():
    dwell = [{"node": "B", "dwell_min": 15}, "G"]
    short = rows("1,1,A-B,A,B,0,10,run", "2,1,B,B,B,10,20,wait", "2,2,B-G,B,G,20,30,run")
    report = validate(scenario(train(dwell)), short)
    assert kinds(report) == ["dwell_short"]
    v = report.violations[0]
    assert (v.train, v.resource, v.start_min, v.end_min) == ("T1", "B", 10, 20)
    assert "10 min" in v.message and "at least 15 min" in v.message
    assert validate(scenario(train(["B", "G"])), short).ok
    enough = rows("1,1,A-B,A,B,0,10,run", "2,1,B,B,B,10,25,wait", "2,2,B-G,B,G,25,35,run")
    assert validate(scenario(train(dwell)), enough).ok


def test_the_loading_counts_towards_a_dwell_at_a_loadout():
    dwell = [{"node": "G", "dwell_min": 10}, "B"]
    head = ["1,1,A-B,A,B,0,10,run", "1,2,B-G,B,G,10,20,run"]
    just_loads = rows(*head, "2,1,G,G,G,20,25,load", "2,2,B-G,G,B,25,35,run")
    assert kinds(validate(scenario(train(dwell)), just_loads)) == ["dwell_short"]
    loads_and_waits = rows(*head, "2,1,G,G,G,20,25,load", "2,2,G,G,G,25,30,wait",
                           "2,3,B-G,G,B,30,40,run")  # fmt: skip
    assert validate(scenario(train(dwell)), loads_and_waits).ok
    assert validate(scenario(train(["G", "B"])), just_loads).ok


def test_a_train_still_standing_at_its_held_stop_has_not_left():
    held = [{"node": "B", "earliest_min": 100, "dwell_min": 50}, "G"]
    standing = rows("1,1,A-B,A,B,0,10,run", "2,1,B,B,B,10,120,wait")
    assert validate(scenario(train(held)), standing).ok
