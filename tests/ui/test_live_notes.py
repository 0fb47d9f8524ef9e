"""Live in AppTest: a closed link says who keeps an authority and is drawn; pins in
words and clock times; the settings form keeps the shift on screen and leaves slides."""

from __future__ import annotations

import json
from datetime import datetime, time

import pandas as pd

from mineplan_core.ui.live import closure_note, minutes_into_shift, pin_words
from tests.ui.test_live_page import _button, _started

SHIFT = datetime(2026, 1, 5, 6, 0)


def test_a_closure_names_the_trains_authorised_over_the_link():
    """T01 booked onto X2-X3 at 06:12, T02 on it since 06:03, T03 only after the closure."""
    executed = pd.DataFrame(
        {
            "train": ["T01", "T02", "T03", "T01"],
            "resource": ["X2-X3", "X2-X3", "X2-X3", "X1-X2"],
            "start_min": [12.0, 3.0, 40.0, 6.0],
            "end_min": [19.0, 8.0, 47.0, 12.0],
        }
    )
    note = closure_note(executed, "X2-X3", 5.0, 30.0)
    assert note.kept == (("T02", 3.0), ("T01", 12.0))
    assert note.sentence(SHIFT) == (
        "X2-X3 closed from 06:05 until 06:35. Trains already authorised keep their "
        "authority: T02 at 06:03 (on it now), T01 at 06:12 — the closure starts once "
        "they have cleared the link."
    )
    assert (
        closure_note(executed, "A-B", 5.0, 30.0)
        .sentence(SHIFT)
        .endswith("no train is authorised over it.")
    )


def test_pins_read_as_words_and_clock_times():
    from mineplan_core.online import PinDeparture, PinMeet

    meet = PinMeet(train_a="T01", train_b="T02", link="X2-X3", at_min=40.0)
    leave = PinDeparture(train="T03", node="G1", at_min=70.0)
    assert pin_words(meet, SHIFT) == "T01 and T02 meet on X2-X3 at 06:40"
    assert pin_words(leave, SHIFT) == "T03 leaves G1 at 07:10"
    assert minutes_into_shift(time(7, 10), SHIFT) == 70.0
    assert minutes_into_shift(time(5, 0), SHIFT) == 23 * 60.0  # past midnight


def test_close_the_link_on_the_page_says_who_keeps_authority_and_draws_it():
    at = _started(4)
    _button(at, "Next cycle").click().run()
    _button(at, "Next cycle").click().run()
    session = at.session_state["live"]
    now = session.now * session.g
    executed = session.sim.executed()
    ahead = executed[(executed["end_min"] > now) & executed["resource"].str.contains("-")]
    assert len(ahead), "two cycles in, some train is booked onto a link"
    link, train = ahead["resource"].iloc[0], ahead["train"].iloc[0]
    at.selectbox(key="live_close_link").set_value(link)
    _button(at, "Close the link").click().run()
    assert not at.exception, [e.message for e in at.exception]
    [warning] = [t.value for t in at.text if f"{link} closed from" in t.value]
    assert "Trains already authorised keep their authority" in warning and train in warning
    charts = {c.key.rsplit("_", 1)[0]: json.loads(c.proto.spec) for c in at.get("plotly_chart")}
    closed = [t for t in charts["live_td"]["data"] if t.get("meta") == "possession"]
    assert closed, "the closure is not drawn"


def test_pins_are_listed_in_words_not_as_objects():
    at = _started(3)
    _button(at, "Next cycle").click().run()
    _button(at, "Pin departure").click().run()
    assert not at.exception, [e.message for e in at.exception]
    shown = [t.value for t in at.text]
    assert any(" leaves " in t and ":" in t for t in shown), shown
    assert not any("PinDeparture(" in m.value for m in at.markdown)


def test_the_form_keeps_the_shift_on_screen_and_a_slide_has_none():
    """Started with 5 trains over 2 h: back from another page the form says 5 / 2 h (not
    8 / 6 h); in presentation mode there is no form at all."""
    at = _started(5)
    at.switch_page("pages/3_Plan.py").run()
    at.switch_page("pages/5_Live.py").run()
    assert at.number_input(key="live_trains").value == 5
    assert at.number_input(key="live_hours").value == 2.0
    at.session_state["presentation"] = True
    at.switch_page("pages/3_Plan.py").run()
    at.switch_page("pages/5_Live.py").run()
    assert not [b for b in at.button if b.label == "Start the shift"]
    assert not [n for n in at.number_input if n.key == "live_trains"]
    assert not at.exception
