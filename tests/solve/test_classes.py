"""Train classes, holds and priorities in the planner (issue 21), on hand-checkable lines.

Every plan is made twice, by the whole MIP and by prioritised planning, and checked
twice: its schedule rows must show the times by hand (a slow class's run takes its
class's minutes, a held train leaves at its hold, ...) and the validator, which
reads each train's class, holds and dwells on its own, must find nothing wrong with it.
"""

from __future__ import annotations

import json

import pandas as pd
import pytest

from mineplan_core.model.expansion import expand
from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.routes import plan_cost, routes_from_vector
from mineplan_core.model.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from mineplan_core.model.timespace import build_timespace
from mineplan_core.results.plan import plan_tables
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario
from mineplan_core.solve.backends.highs import HighsOptions, solve_mip
from mineplan_core.solve.prioritised import prioritised_plan
from tests.helpers import DATA, ROOT_DATA

METHODS = ("mip", "heuristic")


def line(trains: list[dict], classes: list[dict] = (), *, loadout: bool = False,
         horizon: float = 90) -> Scenario:  # fmt: skip
    """A - X - Y - B, 10 min a link, steps of 5; X and Y hold two trains (a meet), A two
    and B one. With `loadout`, X is a load-out loading in 10 min. A late departure costs
    twice a minute's wait (beta = 2): a train leaves on time and waits on the way rather
    than the other way round, so each plan is the only optimum."""
    x = {"id": "X", "kind": "loadout", "loading_min": 10, "loop_capacity": 2, "km": 5}
    return parse_scenario({
        "name": "classes", "time_step_min": 5, "horizon_min": horizon,
        "nodes": [{"id": "A", "kind": "station", "tracks": 2, "km": 0},
                  x if loadout else {"id": "X", "kind": "station", "tracks": 2, "km": 5},
                  {"id": "Y", "kind": "station", "tracks": 2, "km": 10},
                  {"id": "B", "kind": "station", "km": 15}],
        "links": [{"id": f"{a}-{z}", "from": a, "to": z, "run_min": 10}
                  for a, z in (("A", "X"), ("X", "Y"), ("Y", "B"))],
        "train_classes": list(classes),
        "trains": trains,
        "weights": {"beta": 2},
    })  # fmt: skip


def plan(s: Scenario, method: str) -> pd.DataFrame:
    """The schedule of `s` by the whole MIP (no band) or by prioritised planning, after
    checking its objective is the plan's own price."""
    exp = expand(s)
    if method == "mip":
        ts = build_timespace(s, expansion=exp)
        res = solve_mip(build_formulation(ts), HighsOptions(time_limit_s=30))
        assert res.status == "optimal"
        routes = routes_from_vector(ts, res.x)
        assert plan_cost(exp, routes) == pytest.approx(res.objective)
    else:
        routes = prioritised_plan(exp)
    tables = plan_tables(exp, routes)
    _check_valid(s, tables.schedule, tables.trains)
    return tables.schedule


def _check_valid(s: Scenario, schedule: pd.DataFrame, trains: pd.DataFrame) -> None:
    """The validator finds nothing wrong (it reads each train's class times itself)."""
    report = validate(s, schedule, trains)
    assert report.ok, [v.message for v in report.violations]


def _rows(schedule: pd.DataFrame, v) -> list:
    pick = (schedule["train"] == v.train) & (schedule["resource"] == v.resource)
    return list(schedule[pick & (schedule["start_min"] == v.start_min)].itertuples())


def rows_of(schedule: pd.DataFrame, train: str) -> list[tuple]:
    """(resource, activity, start, end) of a train's rows, in order."""
    mine = schedule[schedule["train"] == train]
    return [(r.resource, r.activity, r.start_min, r.end_min) for r in mine.itertuples()]


def meets_at(schedule: pd.DataFrame, a: str, b: str) -> set[str]:
    """The stations where trains a and b stand at one time (one arriving as or before
    the other leaves: they cross there)."""

    def spans(train):
        out: dict[str, tuple[float, float]] = {}
        rows = schedule[schedule["train"] == train].sort_values(["leg", "seq"])
        prev = None
        for r in rows.itertuples():
            if r.activity == "run":
                if prev is not None:
                    out.setdefault(r.from_node, (prev, r.start_min))
                prev = r.end_min
        return out

    sa, sb = spans(a), spans(b)
    return {n for n in sa.keys() & sb.keys()
            if sa[n][0] <= sb[n][1] and sb[n][0] <= sa[n][1]}  # fmt: skip


LOADED = {"id": "loaded", "run_factor": 2}


def test_a_slow_class_meets_where_a_fast_one_would_not():
    """T1 runs A -> B from 0, T2 B -> A from 10. Empty (10 min a link) T1 is at Y at 20
    as T2 arrives there: they cross at Y, nobody waits. Loaded (2 x: 20 min a link) T1
    is only at X at 20: it stands there until T2 has come through at 30 (10 min, less
    than T2's 20 at Y for it), so they cross at X."""
    t2 = {"id": "T2", "depart_node": "B", "depart_min": 10, "stops": ["A"]}
    empty = {"id": "T1", "depart_node": "A", "stops": ["B"]}
    sch = plan(line([empty, t2], [LOADED]), "mip")
    assert meets_at(sch, "T1", "T2") == {"Y"}
    assert rows_of(sch, "T1") == [("A-X", "run", 0, 10), ("X-Y", "run", 10, 20),
                                  ("Y-B", "run", 20, 30)]  # fmt: skip
    loaded = {**empty, "class": "loaded"}
    sch = plan(line([loaded, t2], [LOADED]), "mip")
    assert meets_at(sch, "T1", "T2") == {"X"}
    assert rows_of(sch, "T1") == [("A-X", "run", 0, 20), ("X", "wait", 20, 30),
                                  ("X-Y", "run", 30, 50), ("Y-B", "run", 50, 70)]  # fmt: skip
    assert rows_of(sch, "T2") == [("Y-B", "run", 10, 20), ("X-Y", "run", 20, 30),
                                  ("A-X", "run", 30, 40)]  # fmt: skip


def test_prioritised_planning_works_around_a_slow_class():
    """Prioritised planning places T1 first (it departs first) on its own times; T2
    then waits at Y until T1 has arrived there: at 20 behind an empty T1 (no wait),
    at 40 behind a loaded one (2 x 20 min to Y), and runs on at once."""
    t2 = {"id": "T2", "depart_node": "B", "depart_min": 10, "stops": ["A"]}
    empty = {"id": "T1", "depart_node": "A", "stops": ["B"]}
    sch = plan(line([empty, t2], [LOADED]), "heuristic")
    assert rows_of(sch, "T2") == [("Y-B", "run", 10, 20), ("X-Y", "run", 20, 30),
                                  ("A-X", "run", 30, 40)]  # fmt: skip
    sch = plan(line([{**empty, "class": "loaded"}, t2], [LOADED]), "heuristic")
    assert rows_of(sch, "T1") == [("A-X", "run", 0, 20), ("X-Y", "run", 20, 40),
                                  ("Y-B", "run", 40, 60)]  # fmt: skip
    assert rows_of(sch, "T2") == [("Y-B", "run", 10, 20), ("Y", "wait", 20, 40),
                                  ("X-Y", "run", 40, 50), ("A-X", "run", 50, 60)]  # fmt: skip


def solo(stop: dict | str, **train) -> dict:
    return {"id": "T1", "depart_node": "A", "stops": [stop, "B"], **train}


@pytest.mark.parametrize("method", METHODS)
def test_a_hold_makes_the_train_wait_at_its_stop(method):
    """Stop X with earliest_min 30: T1 is there at 10 and stands until 30 (without the
    hold it runs straight through, finishing at 30)."""
    sch = plan(line([solo("X")]), method)
    assert rows_of(sch, "T1")[-1] == ("Y-B", "run", 20, 30)
    sch = plan(line([solo({"node": "X", "earliest_min": 30})]), method)
    assert rows_of(sch, "T1") == [("A-X", "run", 0, 10), ("X", "wait", 10, 30),
                                  ("X-Y", "run", 30, 40), ("Y-B", "run", 40, 50)]  # fmt: skip


@pytest.mark.parametrize("method", METHODS)
def test_a_dwell_makes_the_train_stand_at_least_its_dwell(method):
    """Stop X with dwell_min 12: T1 arrives at 10 and stands 15 min (12 rounded up to
    whole 5-min steps) before it leaves at 25; with a hold at 20 as well, the dwell
    still decides (25 > 20); with a hold at 40, the hold does."""
    sch = plan(line([solo({"node": "X", "dwell_min": 12})]), method)
    assert rows_of(sch, "T1") == [("A-X", "run", 0, 10), ("X", "wait", 10, 25),
                                  ("X-Y", "run", 25, 35), ("Y-B", "run", 35, 45)]  # fmt: skip
    sch = plan(line([solo({"node": "X", "dwell_min": 12, "earliest_min": 20})]), method)
    assert rows_of(sch, "T1")[1] == ("X", "wait", 10, 25)
    sch = plan(line([solo({"node": "X", "dwell_min": 12, "earliest_min": 40})]), method)
    assert rows_of(sch, "T1")[1] == ("X", "wait", 10, 40)


@pytest.mark.parametrize("method", METHODS)
def test_a_dwelling_train_holds_its_track(method):
    """X has one track; T1 and T2 both run A -> B from 0 with a 20-min dwell at X. T1
    stands at X 10-30, so T2 may arrive there only at 35 (one step after T1 leaves:
    the track is T1's at 30): it departs 25 late and stands 35-55."""
    stop = {"node": "X", "dwell_min": 20}
    s = line([solo(stop), {**solo(stop), "id": "T2"}])
    nodes = [n.model_copy(update={"tracks": 1}) if n.id == "X" else n for n in s.nodes]
    sch = plan(s.model_copy(update={"nodes": nodes}), method)
    assert rows_of(sch, "T1")[:2] == [("A-X", "run", 0, 10), ("X", "wait", 10, 30)]
    assert rows_of(sch, "T2")[:2] == [("A-X", "run", 25, 35), ("X", "wait", 35, 55)]


@pytest.mark.parametrize("method", METHODS)
def test_a_dwell_at_a_load_out_counts_the_loading(method):
    """X loads in 10 min: a 20-min dwell there is 10 min in the loop and 10 loading
    (stay = max(dwell, loading)); a 5-min dwell is the loading alone."""
    sch = plan(line([solo({"node": "X", "dwell_min": 20})], loadout=True), method)
    assert rows_of(sch, "T1")[:3] == [("A-X", "run", 0, 10), ("X", "wait", 10, 20),
                                      ("X", "load", 20, 30)]  # fmt: skip
    assert rows_of(sch, "T1")[3][2] == 30  # it leaves X at 30
    sch = plan(line([solo({"node": "X", "dwell_min": 5})], loadout=True), method)
    assert rows_of(sch, "T1")[1:3] == [("X", "load", 10, 20), ("X-Y", "run", 20, 30)]


@pytest.mark.parametrize("method", METHODS)
def test_a_class_loads_at_its_own_loading_time(method):
    """Class `big` loads 2 x slower: 20 min at X where the load-out's own time is 10."""
    big = {"id": "big", "loading_factor": 2}
    sch = plan(line([solo("X", **{"class": "big"})], [big], loadout=True), method)
    assert rows_of(sch, "T1") == [("A-X", "run", 0, 10), ("X", "load", 10, 30),
                                  ("X-Y", "run", 30, 40), ("Y-B", "run", 40, 50)]  # fmt: skip
    sch = plan(line([solo("X")], [big], loadout=True), method)
    assert rows_of(sch, "T1")[1] == ("X", "load", 10, 20)


def two_from_a(first: dict, second: dict, classes=()) -> Scenario:
    """T1 and T2 both A -> B at 0 on the single track: one must follow the other."""
    base = {"depart_node": "A", "depart_min": 0, "stops": ["B"]}
    return line([{**base, "id": "T1", **first}, {**base, "id": "T2", **second}], classes)


def first_away(sch: pd.DataFrame) -> str:
    runs = sch[sch["activity"] == "run"]
    return str(runs.sort_values(["start_min", "train"]).iloc[0]["train"])


@pytest.mark.parametrize("method", [*METHODS, "auto"])
def test_a_priority_train_is_served_first(method):
    """Only one of T1 and T2 can have the track at 0; the other leaves 10 late. The one
    with priority 2 (its late minutes count twice) goes first, whichever it is in the
    file; so does one whose class weighs its delay 3 x."""

    def solve(s):
        if method == "auto":
            result = plan_scenario(s, method="auto", time_limit_s=10)
            assert result.validation.ok, result.validation.summary()
            return result.schedule
        return plan(s, method)

    assert first_away(solve(two_from_a({}, {"priority": 2}))) == "T2"
    assert first_away(solve(two_from_a({"priority": 2}, {}))) == "T1"
    ship = [{"id": "ship", "delay_weight": 3}]
    sch = solve(two_from_a({}, {"class": "ship"}, ship))
    assert first_away(sch) == "T2"
    assert rows_of(sch, "T1")[0] == ("A-X", "run", 10, 20)


def _scenarios() -> list:
    out = []
    for path in sorted([*DATA.glob("*.json"), *ROOT_DATA.glob("*.json")]):
        try:
            s = load_scenario(path)
        except ScenarioError:
            continue  # the files of bad input
        if not s.has_classes:  # (the bundled ore line has classes of its own)
            out.append(pytest.param(s, id=path.stem))
    return out


def with_neutral_class(s: Scenario) -> Scenario:
    """`s` with every train in a class that changes nothing (factors 1, weight 1) and an
    explicit priority 1: the class path of every reader, with the old meaning."""
    data = json.loads(s.to_json())
    data["train_classes"] = [{"id": "same", "run_factor": 1, "loading_factor": 1,
                              "delay_weight": 1, "links": []}]  # fmt: skip
    for t in data["trains"]:
        t["class"], t["priority"] = "same", 1
    return parse_scenario(data)


@pytest.mark.parametrize("s", _scenarios())
def test_a_class_that_changes_nothing_plans_as_before(s):
    """Every scenario of tests/data and data/: with every train in a neutral class, the
    model has the same candidates and rows, and prioritised planning gives the same
    routes, rows and objective, as without classes."""
    same = with_neutral_class(s)
    assert same.has_classes and not s.has_classes
    a, b = expand(s), expand(same)
    for leg in b.legs:
        assert leg.cls == 1 and leg.weight == 1
        assert (b.steps_of(leg.index) == a.net.arc_steps).all()
    ta, tb = (
        build_timespace(s, band_min=60, expansion=a),
        build_timespace(same, band_min=60, expansion=b),
    )
    for col in ("leg", "kind", "arc", "t0", "t1", "cost"):
        assert (getattr(ta.cand, col) == getattr(tb.cand, col)).all(), col
    fa, fb = build_formulation(ta), build_formulation(tb)
    assert (fa.matrix != fb.matrix).nnz == 0 and (fa.row_hi == fb.row_hi).all()
    pa, pb = prioritised_plan(a), prioritised_plan(b)
    assert plan_cost(a, pa) == plan_cost(b, pb)
    pd.testing.assert_frame_equal(plan_tables(a, pa).schedule, plan_tables(b, pb).schedule)


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_paper_cases_with_a_neutral_class_have_the_same_optimum(k):
    """The paper's cases by the whole MIP: the same optimum and the same rows with
    every train in a neutral class as without."""
    s = load_scenario(ROOT_DATA / f"paper_case{k}.json")
    out = []
    for case in (s, with_neutral_class(s)):
        exp = expand(case)
        ts = build_timespace(case, expansion=exp)
        res = solve_mip(build_formulation(ts), HighsOptions(time_limit_s=30))
        assert res.status == "optimal"
        out.append((res.objective, plan_tables(exp, routes_from_vector(ts, res.x)).schedule))
    assert out[0][0] == pytest.approx(out[1][0])
    pd.testing.assert_frame_equal(out[0][1], out[1][1])
