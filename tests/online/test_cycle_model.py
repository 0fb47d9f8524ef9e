"""Railway state -> the cycle scenario (online/replan/cycle_model.py), by hand.

tests/data/single_track_opposing.json: 5-min steps, A-B 10 min (2 steps), shift of
8 steps; T1 runs A -> B, T2 runs B -> A, both scheduled to leave at 0.
"""

from __future__ import annotations

import pytest

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.online.replan.cycle_model import build_cycle_model
from mineplan_core.online.state import Action, Move, RailwayState, TrainState
from tests.helpers import tiny

SHIFT = tiny("single_track_opposing")


def _trains(model) -> list[tuple]:
    return [(t.id, t.depart_node, t.depart_min, t.stops) for t in model.scenario.trains]


def test_a_train_under_way_becomes_a_portal_into_where_its_run_ends():
    """At step 1 T1 is on its run A -> B (steps 0..2): the cycle (from step 0, one step
    back) gives it a one-track portal station and a one-step link into B, arriving at
    step 2, with its run reserved; T2, not departed, leaves B no earlier than now."""
    run = Move("run", "A-B", "A", "B", 0, 2)
    state = RailwayState(
        1,
        {
            "T1": TrainState("T1", "moving", "A", 0, 0, 0, booked=[Action("hop", 1, "A", [run])]),
            "T2": TrainState("T2", "pending", "B", None, 0, 0),
        },
        [],
    )
    model = build_cycle_model(SHIFT, state, 4)
    assert (model.back, model.origin, model.step_min) == (1, 0, 5.0)
    t1, t2 = model.entries["T1"], model.entries["T2"]
    assert (t1.kind, t1.node, t1.arrive, t1.stops) == ("portal", "B", 2, ["B"])
    assert [m for a in t1.reserved for m in a.moves] == [run] and t1.on_railway
    assert (t2.kind, t2.node, t2.arrive) == ("pending", "B", 1) and not t2.on_railway
    assert model.shift_leg("T1", 1) is None  # the portal's own leg is no leg of the shift
    portal = model.scenario.node("@T1")
    assert (portal.kind, portal.tracks) == ("station", 1)
    link = model.scenario.link("@T1>B")
    assert (link.from_, link.to, link.run_min) == ("@T1", "B", 5.0)
    assert _trains(model) == [("T1", "@T1", 5.0, ["B"]), ("T2", "B", 5.0, ["A"])]
    assert model.scenario.horizon_min == 25.0  # back 1 + lookahead 4 steps


def test_the_cycle_clock_starts_one_step_back_and_ends_with_the_shift():
    """At step 3, T1 ready only then and T2 done at step 1: the cycle runs from step 2 to
    the shift's end (6 steps, not the 1 + 10 asked), T2 is left out, T1 leaves one step
    in, and possessions move onto the cycle's clock (those already over are dropped)."""
    state = RailwayState(
        3,
        {
            "T1": TrainState("T1", "pending", "A", None, 0, 3),
            "T2": TrainState("T2", "done", "A", 0, 1, 0, finish=1),
        },
        [("A-B", 20.0, 30.0), ("A-B", 0.0, 5.0)],
    )
    model = build_cycle_model(SHIFT, state, 10)
    assert (model.back, model.origin) == (1, 2)
    assert list(model.entries) == ["T1"] and model.beyond == []
    assert _trains(model) == [("T1", "A", 5.0, ["B"])]
    assert model.scenario.horizon_min == 30.0
    assert [(p.link, p.start_min, p.end_min) for p in model.scenario.possessions] == [
        ("A-B", 10.0, 20.0)
    ]


#: A -J- B, 5-min steps, both links 10 min (2 steps); T1 runs A -> B
JUNCTION_LINE = {
    "name": "a line through a junction",
    "time_step_min": 5,
    "horizon_min": 60,
    "nodes": [
        {"id": "A", "kind": "station", "tracks": 1, "km": 0},
        {"id": "J", "kind": "junction", "km": 1},
        {"id": "B", "kind": "station", "tracks": 1, "km": 2},
    ],
    "links": [
        {"id": "A-J", "from": "A", "to": "J", "run_min": 10},
        {"id": "J-B", "from": "J", "to": "B", "run_min": 10},
    ],
    "trains": [{"id": "T1", "depart_node": "A", "depart_min": 0, "stops": ["B"]}],
}


@pytest.mark.parametrize(
    ("closures", "twin"),
    [([], [(1, 3), (3, 5)]), ([("J-B", 15.0, 25.0)], [(3, 5), (5, 7)])],
    ids=["open-line", "closed-ahead-of-the-real-train"],
)
def test_a_slowed_hop_is_forced_as_a_twin_clear_of_the_closures(closures, twin):
    """T1's booked hop leaves A at step 1 and is slowed on A-J (steps 1..5, not 2
    steps), then J-B 5..7. The model forces a twin at nominal times: from the hop's
    start when the line is open; when J-B is closed 15-25 min (steps 3..5, where that
    twin would be, but before the real train gets there) the twin leaves two steps
    later and runs within the real hop's time, so it stays clear of the closure."""
    shift = parse_scenario(JUNCTION_LINE)
    hop = Action("hop", 1, "A", [Move("run", "A-J", "A", "J", 1, 5),
                                 Move("run", "J-B", "J", "B", 5, 7)])  # fmt: skip
    booked = TrainState("T1", "pending", "A", None, 0, 1, booked=[hop])
    model = build_cycle_model(shift, RailwayState(1, {"T1": booked}, closures), 10)
    e = model.entries["T1"]
    assert model.origin == 0 and e.kind == "pending"
    assert [(m.resource, m.start, m.end) for _, m in e.forced] == [
        ("A-J", *twin[0]),
        ("J-B", *twin[1]),
    ]
    assert e.start == twin[0][0]
    assert e.ready == 7  # standing at B until the real train arrives
    assert [m for a in e.reserved for m in a.moves] == hop.moves  # what it really holds
