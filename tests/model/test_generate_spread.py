"""The generator's departures: the first half of the shift by default (said), or spread."""

from __future__ import annotations

from mineplan_core.model.generate import departure_span, generate_scenario
from mineplan_core.solve import plan_scenario


def test_a_twelve_hour_shift_departs_in_its_first_half_unless_spread():
    busy = generate_scenario(trains=30, hours=12, step_min=2, loops=3, loadouts=2, seed=3)
    assert departure_span(busy)[1] <= 6 * 60  # what the issue saw
    spread = generate_scenario(
        trains=30, hours=12, step_min=2, loops=3, loadouts=2, seed=3, spread=True
    )
    first, last = departure_span(spread)
    assert first == 0 and last > 9 * 60
    # the rest of the scenario is the same: same network, stops and seed draws
    assert spread.nodes == busy.nodes and spread.links == busy.links
    assert [t.stops for t in spread.trains] == [t.stops for t in busy.trains]


def test_spread_trains_still_finish_their_trips_in_the_shift():
    s = generate_scenario(trains=12, hours=8, step_min=2, loops=3, loadouts=2, seed=1, spread=True)
    result = plan_scenario(s, method="heuristic", time_limit_s=20)
    assert result.summary["validation"]["ok"]
    assert result.summary["trains_completed"] == 12
