"""The dashboard's Live page in Streamlit's AppTest: start a shift, step, disturb, pin."""

from __future__ import annotations

import json
from pathlib import Path

from streamlit.testing.v1 import AppTest

ROOT = Path(__file__).resolve().parents[2]


def _live() -> AppTest:
    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=60).run()
    at.switch_page("pages/5_Live.py").run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def _button(at: AppTest, label: str):
    [b] = [b for b in at.button if b.label == label]
    return b


def _started(trains: int) -> AppTest:
    """The Live page with a generated 2-hour shift of `trains` started (1 s budget)."""
    at = _live()
    at.number_input(key="live_trains").set_value(trains)
    at.number_input(key="live_hours").set_value(2.0)
    at.number_input(key="live_budget").set_value(1.0)
    _button(at, "Start the shift").click().run()
    return at


def test_live_page_replays_and_replans():
    """A started shift steps with a clock, draws executed and planned lines, takes a delay."""
    at = _started(3)
    _button(at, "Next cycle").click().run()
    assert not at.exception, [e.message for e in at.exception]
    at.selectbox(key="live_delay_train").set_value("T02")
    _button(at, "Delay the train").click().run()
    _button(at, "Run 6 cycles").click().run()
    assert not at.exception, [e.message for e in at.exception]
    session = at.session_state["live"]
    assert len(session.records) == 7
    assert any(e.type in ("hold", "late_departure") for e in session.sim.events)
    charts = {c.key.rsplit("_", 1)[0]: json.loads(c.proto.spec) for c in at.get("plotly_chart")}
    metas = {t.get("meta") for t in charts["live_td"]["data"]}
    assert {"train", "plan_train"} <= metas
    shapes = charts["live_td"]["layout"].get("shapes", [])
    assert any(s.get("line", {}).get("color") == "#d62728" for s in shapes)  # the now line
    assert "live_cycles" in charts


def test_live_chart_before_the_first_cycle_reads_clock_times_ahead():
    """With nothing run yet the time axis is the shift's clock from its start to the
    lookahead (not plotly's empty −1…6)."""
    from datetime import datetime, timedelta

    import pandas as pd

    from mineplan_core.model.generate import generate_scenario
    from mineplan_core.plots.live import live_figure

    s = generate_scenario(trains=3, hours=2, step_min=1, loops=3, loadouts=2, seed=1)
    empty = pd.DataFrame(columns=["train", "leg", "seq", "resource", "from_node", "to_node",
                                  "start_min", "end_min", "activity"])  # fmt: skip
    start = datetime(2026, 1, 5, 6, 0)
    fig = live_figure(s, empty, empty, 0.0, shift_start=start, ahead_min=90)
    assert fig.layout.xaxis.type == "date"
    assert list(fig.layout.xaxis.range) == [start, start + timedelta(minutes=90)]


def test_every_planned_train_is_in_the_live_legend_and_the_tables_read_clock_times():
    """After two cycles every train of the published plan has a legend entry (trains
    not yet moving by their dashed line), with a key to the dashes; the Why-it-waits,
    Cycles and authorities tables use clock times and plain column names."""
    at = _started(4)
    _button(at, "Next cycle").click().run()
    _button(at, "Next cycle").click().run()
    assert not at.exception, [e.message for e in at.exception]
    session = at.session_state["live"]
    [fig] = [json.loads(c.proto.spec) for c in at.get("plotly_chart") if "live_td" in c.key]
    legend = {t["name"] for t in fig["data"] if t.get("showlegend", True) and t.get("name")}
    assert set(session.published["train"]) <= legend
    assert "published plan (dashed)" in legend
    frames = [d.value for d in at.dataframe]
    cycles = next(f for f in frames if "Solve time (s)" in f.columns)
    assert list(cycles.columns)[:2] == ["Cycle", "At"] and cycles["At"].tolist() == [
        "06:00", "06:05"
    ]  # fmt: skip
    # each cycle's share of its budget and what its gap is to, in plain words
    assert ((cycles["Budget used (%)"] >= 0) & (cycles["Budget used (%)"] <= 150)).all()
    assert set(cycles["Gap to"]) <= {"every train alone", "LP relaxation", "MIP bound"}
    why = next(f for f in frames if "Because of" in f.columns)
    assert not any(c.endswith("_min") for f in frames for c in map(str, f.columns))
    assert all(":" in t for t in why["From"])
