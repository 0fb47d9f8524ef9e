"""Plan charts fit their time axis to the plan (the whole shift on request), and a
figure is tall enough for every entry of its legend."""

from __future__ import annotations

from datetime import datetime

import pandas as pd
import pytest

from mineplan_core.model.generate import generate_scenario
from mineplan_core.plots import gantt_figure, time_distance_figure
from mineplan_core.solve import plan_scenario
from mineplan_core.ui.present import sized

SHIFT = datetime(2026, 1, 5, 6, 0)


@pytest.fixture(scope="module")
def thirty():
    """30 trains in a 12-h shift, all home hours before its end (heuristic plan)."""
    s = generate_scenario(trains=30, hours=12, step_min=2, loops=3, loadouts=2, seed=3)
    result = plan_scenario(s, method="heuristic", time_limit_s=30)
    assert result.summary["validation"]["ok"]
    return s, result.schedule


def end_of(fig) -> pd.Timestamp:
    return pd.Timestamp(fig.layout.xaxis.range[1])


def test_the_time_axis_ends_just_after_the_last_activity(thirty):
    s, schedule = thirty
    last = SHIFT + pd.Timedelta(minutes=float(schedule["end_min"].max()))
    shift_end = SHIFT + pd.Timedelta(minutes=s.horizon_min)
    assert last < shift_end - pd.Timedelta(hours=1)  # the case of the issue
    for fig in (time_distance_figure(s, schedule, shift_start=SHIFT),
                gantt_figure(s, schedule, shift_start=SHIFT)):  # fmt: skip
        assert last < end_of(fig) <= last + pd.Timedelta(minutes=0.02 * s.horizon_min + 4)
    for fig in (time_distance_figure(s, schedule, shift_start=SHIFT, whole_shift=True),
                gantt_figure(s, schedule, shift_start=SHIFT, whole_shift=True)):  # fmt: skip
        assert end_of(fig) == shift_end


def test_a_thirty_train_legend_gets_the_height_it_needs(thirty):
    """On a slide the legend's 30 entries in 17-px type need more than the 760 px slide
    height: the figure grows to fit them (they were cut off at T21)."""
    s, schedule = thirty
    fig = sized(time_distance_figure(s, schedule, presentation=True), 760)
    trains = [t for t in fig.data if t.meta == "train" and t.showlegend is not False]
    assert len(trains) == 30
    per_entry = 1.7 * fig.layout.legend.font.size
    assert fig.layout.height >= 30 * per_entry + fig.layout.margin.t + fig.layout.margin.b
    few = generate_scenario(trains=3, hours=3, step_min=2, loops=1, loadouts=1, seed=1)
    small = plan_scenario(few, method="heuristic", time_limit_s=10).schedule
    assert sized(time_distance_figure(few, small), 560).layout.height == 560


def test_train_labels_do_not_pile_up_at_the_load_outs(thirty):
    """30 trains: no two labels on the main panel closer than the label gap in both time
    and km, apart from each train's first (at its depot); every train keeps a label."""
    from mineplan_core.plots.timedistance import LABEL_GAP

    s, schedule = thirty
    fig = time_distance_figure(s, schedule)
    main = [t for t in fig.data if t.meta == "train"]
    labels = [
        (t.name, x, y, i)
        for t in main
        for i, (x, y, text) in enumerate(zip(t.x, t.y, t.text, strict=True))
        if text
    ]
    assert {name for name, *_ in labels} == {t.name for t in main}  # each keeps one
    firsts = {name: min(x for n, x, *_ in labels if n == name) for name, *_ in labels}
    later = [(x, y) for name, x, y, _ in labels if x != firsts[name]]
    dx = LABEL_GAP * float(fig.layout.xaxis.range[1])
    ys = [y for t in main for y in t.y if y is not None]
    dy = LABEL_GAP * (max(ys) - min(ys))
    every = [(x, y) for _, x, y, _ in labels]
    for x, y in later:
        near = [(a, b) for a, b in every if abs(a - x) < dx and abs(b - y) < dy]
        assert near == [(x, y)], (x, y, near)
    n_labels = sum(1 for t in main for text in t.text if text)
    assert n_labels < 2 * 30  # legs at the load-outs lost their piled-up labels
