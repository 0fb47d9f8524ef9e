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


def test_an_open_ended_visit_can_be_taken_to_end_when_planned():
    """T1 and T2 stand at A (2 tracks) without authority to leave: a third train is
    refused for good, unless T1 is taken to leave at 3 as planned; open_stays names
    the two it might rely on."""
    il = _line()
    il.open_visit("A", 0, "T1")
    il.open_visit("A", 1, "T2")
    assert il.visit_conflict("A", 5, 6, "T3") is not None
    planned = {"T1": 3}.get
    assert il.visit_conflict("A", 5, 6, "T3", planned) is None
    assert il.visit_conflict("A", 3, 6, "T3", planned) is not None  # T1 still there at 3
    assert sorted(il.open_stays("A", 5, 6, "T3")) == ["T1", "T2"]


def test_nothing_past_the_shift_end_is_a_conflict():
    """The shift ends at step 8: T1 on A-B over [7, 10) holds it over [7, 8) only; an
    opposing run from 8 and a visit after 8 are no conflict, a run over [6, 9) is."""
    il = _line()
    assert il.end == 8
    il.book_run("A-B", 1, 7, 10, "T1")
    assert il.runs["A-B"] == [(7, 8, 1, "T1")]
    assert il.run_conflict("A-B", -1, 8, 10, "T2") is None
    assert il.run_conflict("A-B", -1, 6, 9, "T2") is not None
    assert il.open_visit("B", 9, "T1") is None  # arrives after the shift: nothing booked
    il.open_visit("B", 8, "T1")
    il.open_visit("B", 8, "T3")
    assert il.visit_conflict("B", 9, None, "T4") is None
    assert il.visit_conflict("B", 8, 8, "T4") is not None  # 2 tracks, both taken at 8


def test_tentative_bookings_are_taken_back_latest_first():
    """Between begin and undo, runs, loads, visits and a visit's closing are all taken
    back; after commit they stay."""
    il = _line()
    il.open_visit("A", 0, "T1")
    il.begin()
    il.close_visit("A", 2, "T1")
    il.book_run("A-B", 1, 2, 4, "T1")
    il.open_visit("B", 4, "T1")
    il.book_load("B", 4, 5, "T1")
    il.undo()
    assert il.visits["A"] == [["T1", 0, None]] and not il.visits["B"]
    assert not il.runs["A-B"] and not il.loads["B"]
    il.begin()
    il.book_run("A-B", 1, 2, 4, "T1")
    il.commit()
    il.undo()  # nothing tentative any more
    assert il.runs["A-B"] == [(2, 4, 1, "T1")]
