"""The Scenario page's generator: departures spread over the shift, and said."""

from __future__ import annotations

from mineplan_core.model.generate import departure_span
from tests.ui.apptest import shown


def test_the_scenario_page_spreads_and_says_when_they_leave(at):
    """Generate on the page (spread is on): the message names the first and last departure."""
    at.number_input(key="gen_trains").set_value(30)
    at.number_input(key="gen_hours").set_value(12.0)
    [submit] = [b for b in at.button if b.label == "Generate"]
    submit.click().run()
    [flash] = [shown(s.value) for s in at.success]  # the page escapes the message's text
    last = departure_span(at.session_state["scenario"])[1]
    assert last > 9 * 60
    assert "departures from 06:00 to " in flash and flash.endswith(".")
    assert "to 11:" not in flash and "to 10:" not in flash
