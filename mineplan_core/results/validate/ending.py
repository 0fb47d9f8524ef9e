"""How a train's journey ends: where its rows stop, and whether its status agrees."""

from __future__ import annotations

from ...model.scenario import Train
from ..columns import TRAIN_STATUSES
from .replay import Replay
from .report import mins
from .rows import TOL, Row

#: train -> (status, finish_min or None) as given in a trains table
Status = tuple[str, float | None] | None


def how_it_ends(v: Replay, train: Train, rows: list[Row]) -> tuple[str, str | None]:
    """What the (non-empty) rows say: completed (the last stop reached), en_route (cut
    off at the plan's end) or stopped (short of it); and where the train is then."""
    last = rows[-1]
    standing = last.activity in ("wait", "load")
    where = last.resource if standing else last.to_node
    if last.leg == len(train.stop_nodes) and where == train.stop_nodes[-1] and not standing:
        return "completed", where
    if v.at_end(last.end):
        return "en_route", where
    return "stopped", where


def check_ending(v: Replay, train: Train, rows: list[Row], status: Status) -> None:
    """Only a cancelled train stops short, at a station (nowhere else can a train be
    taken off the line), and no train ends at a junction. Reports stops_short
    (also a completed train without rows) and ends_at_junction."""
    given = status[0] if status is not None else None
    if not rows:
        if given == "completed":
            v.add("stops_short", train.id, train.depart_node, 0.0, 0.0,
                  f"Train {train.id} is marked completed but has no rows.")  # fmt: skip
        elif status is None and not v.cannot_depart(train):
            v.add("stops_short", train.id, train.depart_node, train.depart_min, train.depart_min,
                  f"Train {train.id} has no rows, though it could depart at "
                  f"{mins(train.depart_min)} min; without a trains table nothing says it was "
                  "cancelled or not departed.")  # fmt: skip
        return
    actual, where = how_it_ends(v, train, rows)
    if actual != "stopped":
        return
    last = rows[-1]
    node = v.nodes.get(where)
    if node is not None and node.kind == "junction":
        v.add("ends_at_junction", train.id, where, last.end, last.end,
              f"Train {train.id}'s rows end at junction {where} at {mins(last.end)} min, "
              "where no train can stand.")  # fmt: skip
    elif where and (given != "cancelled" or node is None or node.kind != "station"):
        # the planner takes a train off the line only at a station
        nodes = train.stop_nodes
        more = len(nodes) - last.leg + (0 if where == nodes[last.leg - 1] else 1)
        v.add("stops_short", train.id, where, last.end, last.end,
              f"Train {train.id}'s rows end at {where} at {mins(last.end)} min with "
              f"{more} stop(s) still to go, but it is not cancelled.")  # fmt: skip


def check_status(v: Replay, train: Train, rows: list[Row], status: Status) -> None:
    """The status given in the trains table agrees with the rows: completed trains
    reached their last stop (at the finish given), en-route ones run to the plan's
    end. Reports status_mismatch."""
    if status is None:
        return
    given, finish = status
    if not rows:
        _check_no_rows(v, train, given)
        return
    actual, where = how_it_ends(v, train, rows)
    last = rows[-1]
    if given not in TRAIN_STATUSES:
        v.add("status_mismatch", train.id, where, last.end, last.end,
              f"Train {train.id} has status {given!r} in the trains table; expected one of "
              f"{', '.join(TRAIN_STATUSES)}.")  # fmt: skip
        return
    # a train cancelled at a station at the plan's very end looks en route
    expected = {
        "completed": {"completed"},
        "en_route": {"en_route", "cancelled"},
        "stopped": {"cancelled"},
    }
    if given not in expected[actual]:
        v.add("status_mismatch", train.id, where, last.end, last.end,
              f"Train {train.id} is marked {given}, but its rows say "
              f"{'it ' + actual if actual != 'stopped' else 'it stops short'} "
              f"({last.activity} on {last.resource} ending at {mins(last.end)} min).")  # fmt: skip
    elif given == "completed" and finish is not None and abs(finish - last.end) > TOL:
        v.add("status_mismatch", train.id, where, last.end, finish,
              f"Train {train.id} is marked completed at {mins(finish)} min, but its last row ends "
              f"at {mins(last.end)} min.")  # fmt: skip


def _check_no_rows(v: Replay, train: Train, given: str) -> None:
    """A train with no rows is cancelled or not departed (completed: `stops_short`).
    Reports status_mismatch."""
    if given in ("cancelled", "not_departed", "completed"):
        return
    v.add("status_mismatch", train.id, train.depart_node, train.depart_min, train.depart_min,
          f"Train {train.id} is marked {given!r} but has no rows; a train that has not left "
          f"{train.depart_node} is cancelled or not_departed.")  # fmt: skip


def check_listed(v: Replay, status: dict) -> None:
    """Every train of the scenario has a status in the trains table. Reports
    missing_status."""
    for train in v.s.trains:
        if train.id not in status:
            v.add("missing_status", train.id, train.depart_node, 0.0, 0.0,
                  f"Train {train.id} is in the scenario but not in the trains table.")  # fmt: skip
