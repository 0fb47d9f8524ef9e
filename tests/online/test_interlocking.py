"""The simulator's interlocking (online/simulate/interlocking.py) on one single track.

tests/data/single_track_opposing.json: stations A and B (2 tracks each) joined by the
single-track link A-B (capacity 1). Times are steps.
"""

from __future__ import annotations

from mineplan_core.online.simulate.interlocking import INF, Conflict, Interlocking
from tests.helpers import tiny


def _line() -> Interlocking:
    return Interlocking(tiny("single_track_opposing"))


def test_an_occupied_single_track_refuses_an_opposing_train_until_it_is_clear():
    """T1 on A-B over [0, 2): T2 from B is refused while T1 is on it (saying who and
    until when), and may enter at step 2, the instant T1 has left."""
    il = _line()
    fwd, back = il.direction("A-B", "A"), il.direction("A-B", "B")
    assert (fwd, back) == (1, -1)
    il.book_run("A-B", fwd, 0, 2, "T1")
    assert il.run_conflict("A-B", back, 1, 3, "T2") == Conflict("opposing", "A-B", ("T1",), 2)
    assert il.run_conflict("A-B", back, 0, 1, "T2") is not None
    assert il.run_conflict("A-B", back, 2, 4, "T2") is None
    assert il.run_conflict("A-B", fwd, 0, 2, "T1") is None  # a train never blocks itself


def test_a_follower_waits_for_room_on_a_capacity_one_link():
    """Behind T1 in the same direction, T3 is refused as "full" until T1 leaves."""
    il = _line()
    il.book_run("A-B", 1, 0, 2, "T1")
    assert il.run_conflict("A-B", 1, 1, 3, "T3") == Conflict("full", "A-B", ("T1",), 2)
    assert il.run_conflict("A-B", 1, 2, 4, "T3") is None


def test_a_full_station_refuses_a_third_train_until_a_visit_ends():
    """Two trains standing at A (2 tracks, one with no authority to leave) keep a third
    out for good; once that visit is closed at step 5, the third may come at 6."""
    il = _line()
    il.open_visit("A", 0, "T1")  # open-ended: standing, no authority to leave
    il.open_visit("A", 0, "T2", 3)
    assert il.visit_conflict("A", 1, 2, "T3") == Conflict("full", "A", ("T1", "T2"), INF)
    assert il.visit_conflict("A", 4, 6, "T3") is None  # T2 has left at 3
    il.open_visit("A", 4, "T2")
    assert il.visit_conflict("A", 6, None, "T3").until == INF
    il.close_visit("A", 5, "T1")
    assert il.visit_conflict("A", 6, None, "T3") is None


def test_a_closure_starts_once_the_trains_booked_over_it_have_cleared():
    """Closing A-B over [1, 5) while T1 runs on it until 2 closes it over [2, 5); a run
    in the closure is refused, one after it is not."""
    il = _line()
    il.book_run("A-B", 1, 0, 2, "T1")
    assert il.add_closure("A-B", 1, 5) == (2, 5)
    assert il.run_conflict("A-B", -1, 3, 5, "T2") == Conflict("closed", "A-B", (), 5)
    assert il.run_conflict("A-B", -1, 5, 7, "T2") is None
    assert il.add_closure("A-B", 0, 2) is None  # over before T1 has cleared: nothing closed
