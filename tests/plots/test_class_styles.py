"""Train classes in the time-distance chart (issue 21): a class by its dash and one
legend group per class; trains without a class as before."""

from __future__ import annotations

from mineplan_core.plots import time_distance_figure
from mineplan_core.plots.timedistance.traces import CLASS_DASHES, CLASS_GROUP
from tests.helpers import CASE3_LOADED, paper_case, schedule_frame


def classed(hostile: str = "loaded"):
    """Paper case 3 with classes `hostile` (Mtest01, Mtest03) and empty (Mtest02)."""
    s = paper_case(3)
    data = s.model_dump(by_alias=True)
    data["train_classes"] = [{"id": hostile, "run_factor": 1.4}, {"id": "empty"}]
    for t, cls in zip(data["trains"], [hostile, "empty", hostile], strict=True):
        t["class"] = cls
    return type(s).model_validate(data), schedule_frame(CASE3_LOADED)


def test_each_class_has_its_dash_and_one_legend_group_titled_with_it():
    s, sch = classed()
    fig = time_distance_figure(s, sch)
    main = {t.name: t for t in fig.data if t.meta == "train"}
    assert [main[n].line.dash for n in ("Mtest01", "Mtest02", "Mtest03")] == [
        CLASS_DASHES[0], CLASS_DASHES[1], CLASS_DASHES[0]
    ]  # fmt: skip
    groups = {n: t.legendgroup for n, t in main.items()}
    assert groups["Mtest01"] == groups["Mtest03"] == CLASS_GROUP + "loaded"
    assert groups["Mtest02"] == CLASS_GROUP + "empty"
    assert main["Mtest01"].legendgrouptitle.text == "Class loaded"
    # a train's waits and loadings hide and show with its class
    bars = [t for t in fig.data if t.meta in ("load", "wait")]
    assert bars and all(t.legendgroup.startswith(CLASS_GROUP) for t in bars)


def test_trains_without_a_class_keep_a_solid_line_and_their_own_group():
    s, sch = paper_case(3), schedule_frame(CASE3_LOADED)
    main = [t for t in time_distance_figure(s, sch).data if t.meta == "train"]
    assert all(t.line.dash == "solid" and t.legendgroup == t.name for t in main)
    assert all(not t.legendgrouptitle.text for t in main)


def test_a_class_name_is_shown_as_text_in_the_legend():
    s, sch = classed("<b>x</b>")
    [first] = [t for t in time_distance_figure(s, sch).data if t.name == "Mtest01"]
    assert first.legendgrouptitle.text == "Class &lt;b&gt;x&lt;/b&gt;"


def _through_siding():
    """A siding A-B run in 10 min by the links' time (two one-step halves at 5-min
    steps); class `slow` runs it in 20 min: one train of each, straight through."""
    from mineplan_core.model.scenario import parse_scenario
    from mineplan_core.solve import plan_scenario

    s = parse_scenario({
        "time_step_min": 5, "horizon_min": 60,
        "nodes": [{"id": "A", "kind": "station", "tracks": 2},
                  {"id": "B", "kind": "station", "tracks": 2}],
        "links": [{"id": "loop", "from": "A", "to": "B", "kind": "siding", "capacity": 2,
                   "run_min": 10}],
        "train_classes": [{"id": "slow", "run_factor": 2}],
        "trains": [{"id": "Fast", "depart_node": "A", "stops": ["B"]},
                   {"id": "Slow", "depart_node": "A", "stops": ["B"], "class": "slow"}],
    })  # fmt: skip
    return s, plan_scenario(s, method="heuristic")


def test_the_time_space_path_runs_a_slow_class_at_its_own_pace_without_a_wait():
    """The time-space figure places a run along the place network in the train's own
    steps: the slow class's 20-min siding run passes the siding's middle at 10 min,
    not at 5 min followed by a 10-min wait drawn there (the links' own steps)."""
    from mineplan_core.model.network import build_place_network
    from mineplan_core.plots.timespace import train_place_path

    s, result = _through_siding()
    assert result.validation.ok, result.validation.summary()
    net = build_place_network(s)
    for train, middle in (("Fast", 5.0), ("Slow", 10.0)):
        rows = result.schedule[result.schedule["train"] == train]
        start = float(rows["start_min"].min())
        pts = train_place_path(s, net, rows)
        at_siding = [t - start for t, p in pts if net.places[p].kind == "siding"]
        assert at_siding == [middle], (train, pts)
