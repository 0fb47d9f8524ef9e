"""The independent validator: a valid schedule passes, each broken variant is caught."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pandas as pd
import pytest

from mineplan_core.model.scenario import Scenario, load_scenario
from mineplan_core.results.validate import (
    SCHEDULE_COLUMNS,
    ValidationReport,
    Violation,
    validate,
    validate_file,
)

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data"


def case2() -> Scenario:
    """Paper test case 2: A - B - G, B-G doubled by a siding; Mtest01 A->G, Mtest02 G->B."""
    return load_scenario(ROOT / "data" / "paper_case2.json")


def line() -> Scenario:
    """The validator's own line: A - J - B - G with a branch J - H and a possession on J-H."""
    return load_scenario(DATA / "validate_line.json")


def variant(base: Scenario, **changes) -> Scenario:
    """`base` with top-level fields replaced (re-validated)."""
    data = json.loads(base.to_json())
    data.update(changes)
    return Scenario.model_validate(data)


def sched(name: str) -> pd.DataFrame:
    """A schedule fixture from tests/data, ids kept as text."""
    return pd.read_csv(DATA / f"schedule_{name}.csv", dtype={"train": str})


def rows(*lines: str) -> pd.DataFrame:
    """A schedule from 'train,leg,seq,resource,from,to,start,end,activity' strings."""
    recs = []
    for text in lines:
        f = text.split(",")
        recs.append([f[0], int(f[1]), int(f[2]), f[3], f[4], f[5], float(f[6]), float(f[7]), f[8]])
    return pd.DataFrame(recs, columns=SCHEDULE_COLUMNS)


def replace_row(df: pd.DataFrame, train: str, leg: int, seq: int, text: str) -> pd.DataFrame:
    """`df` with the row (train, leg, seq) replaced by the row written in `text`."""
    keep = ~((df.train == train) & (df.leg == leg) & (df.seq == seq))
    return pd.concat([df[keep], rows(text)], ignore_index=True)


def kinds(report: ValidationReport) -> set[str]:
    """The distinct violation kinds of a report."""
    return {v.kind for v in report.violations}


#: how journeys end: a fragment of a plan (a few rows) breaks these by design
JOURNEY_END = {"stops_short", "ends_at_junction"}


def fragment(report: ValidationReport) -> ValidationReport:
    """The report of a plan fragment without its journey-end findings (not under test)."""
    return ValidationReport([v for v in report.violations if v.kind not in JOURNEY_END])


def only(report: ValidationReport, kind: str) -> list[Violation]:
    """Assert every violation is of `kind` (at least one) and return them."""
    assert kinds(report) == {kind}, report.summary()
    return report.violations


# ---- valid schedules -------------------------------------------------------------------


def test_case2_valid_schedule_passes():
    """The hand-written case 2 plan (main and parallel siding used at once) has no violations."""
    report = validate(case2(), sched("case2_valid"))
    assert report.ok, report.summary()
    assert report.summary() == "valid: no violations"
    assert report.to_dict() == {"ok": True, "violations": []}


def test_line_valid_schedule_passes():
    """A plan with a junction, a load-out queue and load between legs, and a loaded start passes."""
    report = validate(line(), sched("line_valid"))
    assert report.ok, report.summary()


def test_validate_file_reads_csv():
    """validate_file reads schedule.csv and gives the same verdict as validate."""
    assert validate_file(case2(), DATA / "schedule_case2_valid.csv").ok
    report = validate_file(case2(), DATA / "schedule_case2_opposing.csv")
    assert kinds(report) == {"opposing_trains"}


def test_validate_file_names_missing_columns(tmp_path):
    """A CSV without the required columns raises a ValueError naming the missing ones."""
    bad = tmp_path / "schedule.csv"
    bad.write_text("train,leg,resource,start_min,end_min\nMtest01,1,A-B,0,5\n")
    with pytest.raises(ValueError, match="seq, from_node, to_node, activity"):
        validate_file(case2(), bad)


def statuses(*pairs: str) -> pd.DataFrame:
    """A trains table from 'train:status' strings (no finish times)."""
    recs = [(p.split(":")[0], p.split(":")[1], None) for p in pairs]
    return pd.DataFrame(recs, columns=["train", "status", "finish_min"])


def test_empty_schedule_and_partial_plans_are_valid():
    """Cancelled trains (no rows, the trains table says so) and a train stopped en route
    at the horizon are fine."""
    empty = pd.DataFrame(columns=SCHEDULE_COLUMNS)
    assert validate(case2(), empty, statuses("Mtest01:cancelled", "Mtest02:cancelled")).ok
    partial = rows("Mtest01,1,1,A-B,A,B,0,5,run", "Mtest01,1,2,B,B,B,5,20,wait")
    assert validate(case2(), partial, statuses("Mtest01:en_route", "Mtest02:cancelled")).ok
    # T1 finishes leg 1 at G and is still queueing for the loader at the horizon
    queueing = sched("line_valid")
    queueing = queueing[(queueing.train != "T1") | (queueing.leg == 1)]
    queueing = pd.concat([queueing, rows("T1,2,1,G,G,G,20,60,wait")], ignore_index=True)
    assert validate(line(), queueing).ok


def test_back_to_back_runs_share_a_link_boundary():
    """Half-open runs: a follower may enter a capacity-1 link the instant the leader leaves."""
    df = rows(
        "T1,1,1,A-J,A,J,0,5,run",
        "T1,1,2,J-B,J,B,5,10,run",
        "T3,1,1,A,A,A,2,5,wait",
        "T3,1,2,A-J,A,J,5,10,run",
    )
    assert fragment(validate(line(), df)).ok


# ---- one broken variant per violation kind ---------------------------------------------


def test_opposing_trains_on_b_g():
    """Two trains on B-G in opposite directions at once are reported, naming both."""
    (v,) = only(validate(case2(), sched("case2_opposing")), "opposing_trains")
    assert v.train == "Mtest01,Mtest02" and v.resource == "B-G"
    assert (v.start_min, v.end_min) == (5, 10)


def test_three_trains_on_capacity_two_link():
    """Three trains on capacity-2 A-B in the same direction at once exceed its capacity."""
    trains = [{"id": f"M{i}", "depart_node": "A", "stops": ["G"]} for i in (1, 2, 3)]
    scenario = variant(case2(), trains=trains)
    df = rows("M1,1,1,A-B,A,B,0,5,run", "M2,1,1,A-B,A,B,1,6,run", "M3,1,1,A-B,A,B,2,7,run")
    (v,) = only(fragment(validate(scenario, df)), "link_capacity")
    assert v.resource == "A-B" and v.train == "M1,M2,M3"
    assert (v.start_min, v.end_min) == (2, 5)
    assert fragment(validate(scenario, df[df.train != "M3"])).ok  # two at once is within capacity


def test_siding_capacity_counts_both_directions():
    """On a siding the capacity counts trains in either direction."""
    df = rows("Mtest01,1,1,A-B,A,B,0,5,run", "Mtest01,1,2,B-G-loop,B,G,5,15,run")
    df = pd.concat([df, rows("Mtest02,1,1,B-G-loop,G,B,0,10,run")], ignore_index=True)
    report = validate(case2(), df)
    assert kinds(report) == {"link_capacity", "opposing_trains"}
    cap = [v for v in report.violations if v.kind == "link_capacity"]
    assert cap[0].resource == "B-G-loop" and cap[0].train == "Mtest01,Mtest02"


def test_run_shorter_than_run_time():
    """A run faster than the link's run time is reported."""
    df = replace_row(sched("case2_valid"), "Mtest01", 1, 2, "Mtest01,1,2,B-G,B,G,5,12,run")
    (v,) = only(validate(case2(), df), "run_too_short")
    assert v.train == "Mtest01" and v.resource == "B-G"


def test_run_too_short_uses_the_back_direction_time():
    """Running to -> from is held to run_min_back, not run_min."""
    data = json.loads(case2().to_json())
    data["links"][1]["run_min_back"] = 12
    scenario = Scenario.model_validate(data)
    df = rows("Mtest02,1,1,B-G,G,B,0,10,run")
    (v,) = only(fragment(validate(scenario, df)), "run_too_short")
    assert v.resource == "B-G"
    assert fragment(validate(scenario, rows("Mtest02,1,1,B-G,G,B,0,12,run"))).ok


def test_departure_before_depart_min():
    """A train whose first row starts before its depart_min is reported."""
    df = replace_row(sched("line_valid"), "T3", 1, 1, "T3,1,1,A,A,A,0,5,wait")
    (v,) = only(validate(line(), df), "early_departure")
    assert v.train == "T3" and v.resource == "A"


def test_run_during_possession():
    """A run on a link while it is closed for maintenance is reported."""
    scenario = variant(case2(), possessions=[{"link": "B-G", "start_min": 10, "end_min": 12}])
    (v,) = only(validate(scenario, sched("case2_valid")), "possession")
    assert v.train == "Mtest01" and v.resource == "B-G"
    assert (v.start_min, v.end_min) == (10, 12)


def test_run_ending_as_possession_starts_is_allowed():
    """Half-open possession: a run ending exactly when the link closes is fine."""
    scenario = variant(case2(), possessions=[{"link": "B-G", "start_min": 15, "end_min": 20}])
    assert validate(scenario, sched("case2_valid")).ok


def test_gap_in_time():
    """A train unaccounted for between two rows is a time gap."""
    df = replace_row(sched("case2_valid"), "Mtest01", 1, 2, "Mtest01,1,2,B-G,B,G,6,16,run")
    (v,) = only(validate(case2(), df), "time_gap")
    assert v.train == "Mtest01" and (v.start_min, v.end_min) == (5, 6)


def test_negative_duration():
    """A row ending before it starts is reported."""
    df = rows(
        "Mtest01,1,1,A-B,A,B,0,5,run",
        "Mtest01,1,2,B,B,B,5,3,wait",
        "Mtest01,1,3,B-G,B,G,3,13,run",
    )
    (v,) = only(fragment(validate(case2(), df)), "negative_duration")
    assert v.train == "Mtest01" and v.resource == "B"


def test_path_that_jumps():
    """A B -> G row followed by a row starting at A is not a path, and runs on past G."""
    report = validate(case2(), sched("case2_path_jump"))
    assert kinds(report) == {"not_a_link_path", "after_last_stop"}
    (v,) = [v for v in report.violations if v.kind == "not_a_link_path"]
    assert v.train == "Mtest01" and v.start_min == 15


def test_run_between_wrong_nodes_and_wait_elsewhere():
    """Run rows must join their link's ends, and wait rows must stand at their node."""
    df = replace_row(sched("case2_valid"), "Mtest02", 1, 1, "Mtest02,1,1,B-G-loop,G,A,0,10,run")
    report = fragment(validate(case2(), df))
    assert kinds(report) == {"not_a_link_path"}
    assert [v.resource for v in report.violations] == ["B-G-loop"]
    df = rows("Mtest01,1,1,A,A,B,0,5,wait", "Mtest01,1,2,A-B,A,B,5,10,run")
    report = fragment(validate(case2(), df))
    assert kinds(report) == {"not_a_link_path"}
    assert report.violations[0].resource == "A"


def test_station_over_capacity():
    """A train arriving at one-track station B while another waits there is reported."""
    df = rows(
        "Mtest01,1,1,A-B,A,B,0,5,run",
        "Mtest01,1,2,B,B,B,5,10,wait",
        "Mtest01,1,3,B-G,B,G,10,20,run",
        "Mtest02,1,1,B-G-loop,G,B,0,10,run",
    )
    (v,) = only(validate(case2(), df), "station_capacity")
    assert v.resource == "B" and v.train == "Mtest01,Mtest02"
    assert (v.start_min, v.end_min) == (10, 10)  # closed visits touching at an instant


def test_junction_over_capacity():
    """Two trains passing a junction at the same instant exceed its capacity of one."""
    df = sched("line_valid")
    df = df[df.train != "T3"]
    df = pd.concat(
        [
            df,
            rows("T3,1,1,A,A,A,2,37,wait", "T3,1,2,A-J,A,J,37,42,run", "T3,1,3,J-H,J,H,42,47,run"),
        ],
        ignore_index=True,
    )
    (v,) = only(validate(line(), df), "junction_capacity")
    assert v.resource == "J" and v.train == "T1,T3" and v.start_min == 42


def test_wait_at_junction_is_bad_activity():
    """Trains cannot stand at a junction: a wait row there is a bad activity."""
    df = rows("T3,1,1,A-J,A,J,5,10,run", "T3,1,2,J,J,J,10,12,wait", "T3,1,3,J-H,J,H,12,17,run")
    (v,) = only(fragment(validate(line(), df)), "bad_activity")
    assert v.resource == "J"


def test_loop_over_capacity():
    """More trains in a load-out's loop than loop_capacity is reported."""
    data = json.loads(line().to_json())
    data["nodes"][3]["loop_capacity"] = 1
    scenario = Scenario.model_validate(data)
    assert validate(scenario, sched("line_valid")).ok
    df = replace_row(sched("line_valid"), "T2", 1, 1, "T2,1,1,G,G,G,0,21,wait")
    df = replace_row(df, "T2", 1, 2, "T2,1,2,B-G-loop,G,B,21,31,run")
    (v,) = only(validate(scenario, df), "loop_capacity")
    assert v.resource == "G" and v.train == "T1,T2" and (v.start_min, v.end_min) == (20, 21)


def test_loader_overlap():
    """Two trains loading at one load-out at once are reported."""
    (v,) = only(validate(line(), sched("line_loader_overlap")), "loader_capacity")
    assert v.resource == "G" and v.train == "T1,T2" and (v.start_min, v.end_min) == (22, 25)


def test_missing_load_on_leg_starting_at_loadout():
    """A leg starting at a load-out that runs away without loading is reported."""
    (v,) = only(validate(line(), sched("line_missing_load")), "missing_load")
    assert v.train == "T1" and v.resource == "G" and v.end_min == 27


def test_load_too_short():
    """A load row shorter than the load-out's loading time is reported."""
    df = replace_row(sched("line_valid"), "T1", 2, 2, "T1,2,2,G,G,G,22,25,load")
    df = pd.concat([df, rows("T1,2,2,G,G,G,25,27,wait")], ignore_index=True)
    df.loc[(df.train == "T1") & (df.leg == 2) & (df.start_min >= 25), "seq"] += 1
    (v,) = only(validate(line(), df), "load_too_short")
    assert v.train == "T1" and v.resource == "G"


def test_load_outside_loadout():
    """A load row at a station is reported."""
    df = replace_row(sched("line_valid"), "T3", 1, 1, "T3,1,1,A,A,A,2,5,load")
    (v,) = only(validate(line(), df), "load_outside_loadout")
    assert v.train == "T3" and v.resource == "A"


def test_wrong_start():
    """A train whose first row leaves a node other than its depart_node is reported."""
    df = sched("line_valid")
    df = pd.concat([df[df.train != "T3"], rows("T3,1,1,J-H,J,H,10,15,run")], ignore_index=True)
    (v,) = only(validate(line(), df), "wrong_start")
    assert v.train == "T3" and v.resource == "J"


def test_legs_out_of_order():
    """Skipped leg numbers, and a leg not ending at its stop, are reported."""
    skipped = sched("line_valid")
    skipped.loc[(skipped.train == "T1") & (skipped.leg == 2), "leg"] = 3
    (v,) = only(validate(line(), skipped), "legs_out_of_order")
    assert v.train == "T1"
    # leg 1 cut short at B: leg 2 then starts at B instead of at stop G
    early = sched("line_valid")
    early.loc[(early.train == "T1") & (early.leg == 1) & (early.seq == 3), ["leg", "seq"]] = [2, 0]
    early = early.sort_values(["train", "leg", "seq"])
    early.loc[(early.train == "T1") & (early.leg == 2), "seq"] = range(1, 7)
    report = validate(line(), early)
    # leg 2 now runs B -> G -> B: it also comes back to B, a reversal inside a leg
    assert kinds(report) == {"legs_out_of_order", "reversal"}
    assert {v.train for v in report.violations} == {"T1"}


def test_unknown_train_resource_and_activity():
    """Unknown trains, unknown resources and unknown activities are each reported."""
    ghost = pd.concat([sched("case2_valid"), rows("Ghost,1,1,A-B,A,B,10,15,run")])
    (v,) = only(validate(case2(), ghost), "unknown_train")
    assert v.train == "Ghost"
    df = replace_row(sched("case2_valid"), "Mtest01", 1, 1, "Mtest01,1,1,A-Z,A,B,0,5,run")
    (v,) = only(validate(case2(), df), "unknown_resource")
    assert v.resource == "A-Z" and v.train == "Mtest01"
    df = replace_row(sched("case2_valid"), "Mtest01", 1, 2, "Mtest01,1,2,B-G,B,G,5,15,fly")
    (v,) = only(validate(case2(), df), "bad_activity")
    assert v.train == "Mtest01"


def test_report_summary_and_dict():
    """A failing report counts its kinds and serialises every field."""
    report = validate(case2(), sched("case2_opposing"))
    assert not report.ok
    assert report.summary().startswith("1 violation: 1 opposing_trains\n- Trains ")
    (d,) = report.to_dict()["violations"]
    assert set(d) == {"kind", "train", "resource", "start_min", "end_min", "message"}
    assert "B-G" in d["message"] and "Mtest01" in d["message"]


# ---- scale and independence -----------------------------------------------------------


def test_five_thousand_rows_on_a_busy_line_are_valid():
    """A 5,000-row schedule of 500 trains following at headway on a capacity-1000 line
    is judged valid (no false conflict at that scale)."""
    n_trains, n_links = 500, 10
    nodes = [{"id": f"S{i}", "kind": "station", "tracks": 1000} for i in range(n_links + 1)]
    links = [
        {"id": f"L{i}", "from": f"S{i}", "to": f"S{i + 1}", "capacity": 1000, "run_min": 2}
        for i in range(n_links)
    ]
    trains = [{"id": f"X{k}", "depart_node": "S0", "stops": [f"S{n_links}"]} for k in range(500)]
    scenario = Scenario.model_validate(
        {"horizon_min": 2000, "nodes": nodes, "links": links, "trains": trains}
    )
    recs = [
        [f"X{k}", 1, i + 1, f"L{i}", f"S{i}", f"S{i + 1}", k + 2 * i, k + 2 * i + 2, "run"]
        for k in range(n_trains)
        for i in range(n_links)
    ]
    df = pd.DataFrame(recs, columns=SCHEDULE_COLUMNS)
    assert len(df) == 5000
    report = validate(scenario, df)  # its speed is measured in bench/, not here
    assert report.ok, report.summary()[:500]


def test_validator_is_independent_of_the_planner():
    """The validator imports only the scenario and the contract's columns (a true second
    opinion): nothing of the network, time-space model, formulation or solvers."""
    package = ROOT / "mineplan_core" / "results" / "validate"
    outside = set()
    for path in package.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (
                node.level > 1 or (node.module or "").startswith("mineplan")
            ):
                outside.add(node.module)
            elif isinstance(node, ast.Import):
                outside.update(a.name for a in node.names if a.name.startswith("mineplan"))
    # from results/validate/: ...model.scenario and ..columns
    assert outside == {"model.scenario", "columns"}


def test_run_cut_off_by_the_horizon_is_valid():
    """A train still on a link when the horizon ends (empty to_node) is no violation."""
    from mineplan_core.solve import plan_scenario

    data = json.loads((ROOT / "data" / "paper_case3.json").read_text())
    data["links"] = [link for link in data["links"] if link["id"] != "B-G-loop"]
    result = plan_scenario(Scenario.model_validate(data), method="mip")
    cut = result.schedule[result.schedule["to_node"].isna()]
    assert len(cut) >= 1  # someone is mid-link at 20 min
    assert result.validation.ok, result.validation.summary()


def test_run_ending_nowhere_before_the_horizon_is_flagged():
    """An empty to_node before the plan's end is a run cut short (only the end may cut one)."""
    report = validate(case2(), rows("Mtest02,1,1,B-G,G,,0,10,run"))
    assert "run_cut_short" in kinds(report)


def test_only_a_stop_is_a_load():
    """Issue 17 item 4: on A - G1 - G2 a train with stops [G2, A] runs through G1; the
    50-min plan without loads at G1 is valid, loading at G1 (a load-out passed on the
    way) is load_not_at_stop, in either direction."""
    s = load_scenario(DATA / "pass_loadout.json")
    through = rows("T,1,1,A-G1,A,G1,0,10,run", "T,1,2,G1-G2,G1,G2,10,20,run",
                   "T,2,1,G2,G2,G2,20,30,load", "T,2,2,G1-G2,G2,G1,30,40,run",
                   "T,2,3,A-G1,G1,A,40,50,run")  # fmt: skip
    assert validate(s, through).ok, validate(s, through).summary()
    loaded = rows("T,1,1,A-G1,A,G1,0,10,run", "T,1,2,G1,G1,G1,10,20,load",
                  "T,1,3,G1-G2,G1,G2,20,30,run", "T,2,1,G2,G2,G2,30,40,load",
                  "T,2,2,G1-G2,G2,G1,40,50,run", "T,2,3,G1,G1,G1,50,60,load",
                  "T,2,4,A-G1,G1,A,60,70,run")  # fmt: skip
    report = validate(s, loaded)
    assert report.kinds() == {"load_not_at_stop"}
    assert [(v.resource, v.start_min) for v in report.violations] == [("G1", 10.0), ("G1", 50.0)]


def test_a_train_standing_on_a_main_line_is_run_too_long():
    """Issue 17 item 5: B-G's 10-min run taken in 15 means standing on the main line
    (run_too_long); the run time rounded up to whole steps is fine, a siding may be
    waited on."""
    df = rows("Mtest01,1,1,A-B,A,B,0,5,run", "Mtest01,1,2,B-G,B,G,5,20,run")
    (v,) = only(fragment(validate(case2(), df)), "run_too_long")
    assert (v.train, v.resource) == ("Mtest01", "B-G")
    on_time = rows("Mtest01,1,1,A-B,A,B,0,5,run", "Mtest01,1,2,B-G,B,G,5,15,run")
    assert fragment(validate(case2(), on_time)).ok
    seven = variant(case2(), time_step_min=7.0, horizon_min=28.0)  # 10 min runs in 14
    assert fragment(validate(seven, rows("Mtest02,1,1,B-G,G,B,0,14,run"))).ok
    assert only(fragment(validate(seven, rows("Mtest02,1,1,B-G,G,B,0,15,run"))), "run_too_long")
    loop = rows("Mtest02,1,1,B-G-loop,G,B,0,20,run")  # a 10-min siding run with a wait
    assert fragment(validate(case2(), loop)).ok


def test_every_train_needs_a_status_or_rows():
    """Issue 17 item 5: a trains table that omits a train is missing_status; without a
    trains table, a train with no rows that could have departed is stops_short."""
    partial = rows("Mtest01,1,1,A-B,A,B,0,5,run", "Mtest01,1,2,B,B,B,5,20,wait")
    (v,) = only(validate(case2(), partial, statuses("Mtest01:en_route")), "missing_status")
    assert v.train == "Mtest02"
    (v,) = only(validate(case2(), partial), "stops_short")
    assert v.train == "Mtest02"
    # a train departing after the plan's end (14: 7-min steps, horizon 20) has no rows
    # and needs no status to say so
    late = json.loads(case2().to_json())
    late.update(time_step_min=7.0, horizon_min=20.0)
    late["trains"][1]["depart_min"] = 17.0
    short = rows("Mtest01,1,1,A-B,A,B,0,7,run", "Mtest01,1,2,B,B,B,7,14,wait")
    assert validate(Scenario.model_validate(late), short).ok


def test_a_cancelled_train_stands_at_its_station_to_the_end():
    """Issue 17 item 5: X is cancelled at one-track station B at 10 min; it stands there,
    so Y passing B at 20 min is two trains at B (station_capacity). Before, X was
    counted at B for that instant only and the plan validated clean."""
    s = load_scenario(DATA / "one_track_station.json")
    df = rows("X,1,1,A-B,A,B,0,10,run",
              "Y,1,1,A-B,A,B,10,20,run", "Y,1,2,B-C,B,C,20,30,run")  # fmt: skip
    report = validate(s, df, statuses("X:cancelled", "Y:completed"))
    (v,) = only(report, "station_capacity")
    assert (v.resource, v.start_min, v.end_min) == ("B", 20.0, 20.0)
    # X standing at B to the end is fine when nobody else needs B afterwards
    assert validate(s, df[df.train == "X"], statuses("X:cancelled", "Y:cancelled")).ok


def test_not_departed_is_a_status_for_a_train_without_rows():
    """Issue 17 item 6: a train with no rows is cancelled or not_departed; en_route means
    it has rows (it is on its way), so en_route without rows is a status_mismatch, and
    not_departed with rows too."""
    partial = rows("Mtest01,1,1,A-B,A,B,0,5,run", "Mtest01,1,2,B,B,B,5,20,wait")
    assert validate(case2(), partial, statuses("Mtest01:en_route", "Mtest02:not_departed")).ok
    (v,) = only(validate(case2(), partial, statuses("Mtest01:en_route", "Mtest02:en_route")),
                "status_mismatch")  # fmt: skip
    assert v.train == "Mtest02"
    report = validate(case2(), partial, statuses("Mtest01:not_departed", "Mtest02:cancelled"))
    (v,) = only(report, "status_mismatch")
    assert v.train == "Mtest01"
