"""User strings in figures are shown as text: a scenario whose ids and names hold HTML
that Plotly would render (a live `<a href>`, `<b>`, `<br>`, an entity) and a hovertemplate
placeholder is drawn in every figure, and no string of any figure holds them raw."""

from __future__ import annotations

import html
import json
import re
from dataclasses import asdict

import plotly.graph_objects as go
import pytest

from mineplan_core.plots import (
    gantt_figure,
    network_map_figure,
    time_distance_figure,
    time_space_figure,
)
from mineplan_core.plots.experiments import curve_figure
from mineplan_core.plots.live import live_figure
from mineplan_core.results.validate import validate
from mineplan_core.solve import plan_scenario
from tests.plots.hostile import LINKS, NODES, SCENARIO_NAME, TRAINS, hostile_scenario, sweep_case

HOSTILE = [SCENARIO_NAME, *NODES.values(), *LINKS.values(), *TRAINS.values()]
#: a user's `&amp;` left raw (escaped it reads `&amp;amp;`)
RAW_ENTITY = re.compile(r"&amp;(?!amp;)")


@pytest.fixture(scope="module")
def planned():
    """The scenario, its solved schedule (valid) and a broken copy's real violations."""
    scenario = hostile_scenario()
    schedule = plan_scenario(scenario).schedule
    assert validate(scenario, schedule).ok
    broken = schedule.copy()
    broken["end_min"] = broken["start_min"] + 1  # every activity too short: findings
    violations = [asdict(v) for v in validate(scenario, broken).violations]
    assert any(t in v["train"] for v in violations for t in TRAINS.values())
    return scenario, schedule, violations


def strings(fig: go.Figure) -> list[str]:
    """Every string anywhere in the figure's JSON (data, layout, annotations, ticks)."""
    out: list[str] = []

    def walk(value) -> None:
        if isinstance(value, str):
            out.append(value)
        elif isinstance(value, dict):
            for v in value.values():
                walk(v)
        elif isinstance(value, list):
            for v in value:
                walk(v)

    walk(json.loads(fig.to_json()))
    return out


def assert_shown_as_text(fig: go.Figure, *expected: str) -> str:
    """No user HTML or entity left raw anywhere; each `expected` user string is there,
    escaped once. Returns every string joined, for further checks."""
    texts = strings(fig)
    for s in texts:
        assert "<a " not in s.lower() and "</a>" not in s.lower(), s
        assert "<span" not in s and "<b>bold</b>" not in s, s
        assert not any(h in s for h in HOSTILE), s
        assert not RAW_ENTITY.search(s), s
        assert "&amp;lt;" not in s and "&amp;amp;amp;" not in s, s  # not escaped twice
    joined = "\n".join(texts)
    for name in expected:
        assert html.escape(name, quote=False) in joined, name
    return joined


def test_time_distance_chart_shows_every_user_string_as_text(planned):
    """Legend names, line labels, hovers, km ticks, the loop's lane name, the possession
    and the violations' hovers: escaped; the chart's own bold and breaks still work."""
    scenario, schedule, violations = planned
    fig = time_distance_figure(scenario, schedule, violations=violations)
    joined = assert_shown_as_text(fig, SCENARIO_NAME, *NODES.values(), *TRAINS.values())
    names = {t.name for t in fig.data if t.meta == "train"}
    assert names == {html.escape(t, quote=False) for t in TRAINS.values()}
    assert f"<b>{html.escape(TRAINS['Mtest01'], quote=False)}</b> · run<br>" in joined
    assert html.escape(LINKS["B-G-loop"], quote=False) in joined  # lane name annotation
    assert f"Possession on {html.escape(LINKS['A-B'], quote=False)}<br>" in joined
    assert any(t.meta == "violation" and t.text for t in fig.data)


def test_a_given_title_is_escaped_once(planned):
    """A page's title (Compare's "A: <plan name>") is escaped by the builder, once."""
    scenario, schedule, _ = planned
    fig = time_distance_figure(scenario, schedule, title=f"A: {TRAINS['Mtest02']}")
    assert fig.layout.title.text == "A: T2 &lt;b&gt;bold&lt;/b&gt; &amp;amp; &lt;br&gt;"


def test_time_space_occupation_and_map_show_every_user_string_as_text(planned):
    scenario, schedule, _ = planned
    everything = (*NODES.values(), *TRAINS.values())
    assert_shown_as_text(time_space_figure(scenario, schedule), SCENARIO_NAME, *everything)
    gantt = gantt_figure(scenario, schedule)
    assert_shown_as_text(gantt, SCENARIO_NAME, *everything, *LINKS.values())
    # the resources' rows are escaped names, and each tick still names its row
    axis = gantt.layout.yaxis
    assert list(axis.tickvals) == list(axis.categoryarray)
    assert all(text.startswith(val) for val, text in zip(axis.tickvals, axis.ticktext, strict=True))
    fig = network_map_figure(scenario)
    joined = assert_shown_as_text(fig, SCENARIO_NAME, *NODES.values(), *LINKS.values())
    assert f"<b>{html.escape(NODES['A'], quote=False)}</b><br>3 tracks" in joined


def test_live_chart_shows_every_user_string_as_text(planned):
    """The executed part, the dashed plan and a dispatcher's closure of a hostile link."""
    scenario, schedule, _ = planned
    fig = live_figure(scenario, schedule, schedule, 10.0, closures=[(LINKS["B-G"], 5.0, 15.0)])
    joined = assert_shown_as_text(fig, SCENARIO_NAME, *TRAINS.values(), LINKS["B-G"])
    assert f"{html.escape(SCENARIO_NAME, quote=False)} — live" in joined


def test_sweep_curve_shows_every_user_string_as_text():
    """Parameter and KPI names quote node and link ids: axis titles, legend, hovers and
    a failed variant's reason are escaped, and no id becomes a hovertemplate field."""
    table, params, kpi = sweep_case()
    fig = curve_figure(table, params, kpi)
    assert_shown_as_text(fig, LINKS["B-G-loop"], NODES["G"], NODES["B"])
    names = {t.name for t in fig.data}
    assert f"{html.escape(NODES['B'], quote=False)} tracks = 1" in names
    templates = [t.hovertemplate for t in fig.data if t.hovertemplate]
    assert templates and all("%{meta}" not in t for t in templates)
    curves = [t.hovertemplate for t in fig.data if t.mode == "lines+markers"]
    assert curves and all("&#37;{meta}" in t for t in curves)  # shown as `%{meta}`
