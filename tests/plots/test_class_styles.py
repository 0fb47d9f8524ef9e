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
