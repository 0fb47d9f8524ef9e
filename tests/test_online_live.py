"""The dashboard's Live page in Streamlit's AppTest: start a shift, step, disturb, pin."""

from __future__ import annotations

import json
from pathlib import Path

from streamlit.testing.v1 import AppTest

ROOT = Path(__file__).resolve().parents[1]


def _live() -> AppTest:
    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=60).run()
    at.switch_page("pages/5_Live.py").run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def _button(at: AppTest, label: str):
    [b] = [b for b in at.button if b.label == label]
    return b


def test_live_page_replays_and_replans():
    """A started shift steps with a clock, draws executed and planned lines, takes a delay."""
    at = _live()
    at.number_input(key="live_trains").set_value(3)
    at.number_input(key="live_hours").set_value(2.0)
    at.number_input(key="live_budget").set_value(1.0)
    _button(at, "Start the shift").click().run()
    _button(at, "Next cycle").click().run()
    assert not at.exception, [e.message for e in at.exception]
    at.selectbox(key="live_delay_train").set_value("T02")
    _button(at, "Delay the train").click().run()
    _button(at, "Run 6 cycles").click().run()
    assert not at.exception, [e.message for e in at.exception]
    session = at.session_state["live"]
    assert len(session.records) == 7
    assert any(e.type in ("hold", "late_departure") for e in session.sim.events)
    charts = {c.key: json.loads(c.proto.spec) for c in at.get("plotly_chart")}
    metas = {t.get("meta") for t in charts["live_td"]["data"]}
    assert {"train", "plan_train"} <= metas
    shapes = charts["live_td"]["layout"].get("shapes", [])
    assert any(s.get("line", {}).get("color") == "#d62728" for s in shapes)  # the now line
    assert "live_cycles" in charts
