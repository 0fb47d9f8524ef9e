"""One train at a time: its rows in order, its legs and its path.

One checker per family of violations, each reading the train's rows in (leg,
seq) order and recording into the shared `Replay`; how the journey ends is judged
in `ending.py`, the occupations gathered in `resources.py`.
"""

from __future__ import annotations

from ...model.scenario import Train
from .replay import Replay, by_leg
from .report import mins
from .rows import TOL, Row


def check_sequence(v: Replay, train_id: str, rows: list[Row]) -> None:
    """Each row starts when and where the one before it ended. Reports time_gap and
    not_a_link_path."""
    train = v.trains.get(train_id)
    for a, b in zip(rows, rows[1:], strict=False):
        if b.start != a.end:
            lo, hi = min(a.end, b.start), max(a.end, b.start)
            v.add("time_gap", train_id, a.to_node, lo, hi,
                  f"Train {train_id}'s row on {a.resource} ends at {mins(a.end)} min but its next "
                  f"row on {b.resource} starts at {mins(b.start)} min.")  # fmt: skip
        # a leg boundary's continuity is judged by the leg check (legs_out_of_order)
        boundary = train is not None and 1 <= a.leg < b.leg == a.leg + 1 <= len(train.stop_nodes)
        if a.to_node != b.from_node and not boundary:
            v.add("not_a_link_path", train_id, b.resource, a.end, b.start,
                  f"Train {train_id}'s row on {a.resource} ends at {a.to_node} at {mins(a.end)} "
                  f"min but its next row on {b.resource} starts at {b.from_node}.")  # fmt: skip


def check_departure(v: Replay, train: Train, rows: list[Row]) -> None:
    """The train starts no earlier than its departure time. Reports early_departure."""
    first = rows[0]
    if first.start < train.depart_min - TOL:
        v.add("early_departure", train.id, first.from_node, first.start, train.depart_min,
              f"Train {train.id} starts at {mins(first.start)} min at {first.from_node}, "
              f"before its departure time {mins(train.depart_min)} min.")  # fmt: skip


def check_leg_numbers(v: Replay, train: Train, rows: list[Row]) -> bool:
    """Legs numbered 1, 2, ... up to the train's stops, rows numbered 1, 2, ... within
    each, and each leg ending at its stop where the next begins. Reports
    legs_out_of_order; False when the legs are not numbered 1, 2, ... (the start,
    loading, path and ending checks then have no legs to follow)."""
    first = rows[0]
    legs = by_leg(rows)
    numbers = list(legs)
    if numbers != list(range(1, len(numbers) + 1)) or numbers[-1] > len(train.stop_nodes):
        v.add("legs_out_of_order", train.id, first.resource, first.start, rows[-1].end,
              f"Train {train.id} has legs {', '.join(map(str, numbers))}; expected 1, 2, ... up "
              f"to its {len(train.stop_nodes)} stop(s).")  # fmt: skip
        return False
    for k, leg_rows in legs.items():
        seqs = [r.seq for r in leg_rows]
        if seqs != list(range(1, len(seqs) + 1)):
            v.add("legs_out_of_order", train.id, leg_rows[0].resource, leg_rows[0].start,
                  leg_rows[-1].end,
                  f"Train {train.id}'s leg {k} has seq numbers {', '.join(map(str, seqs))}; "
                  "expected 1, 2, 3, ...")  # fmt: skip
        nxt = legs.get(k + 1)
        if nxt is not None:
            _check_leg_boundary(v, train, k, leg_rows[-1], nxt[0])
    return True


def check_start(v: Replay, train: Train, rows: list[Row]) -> None:
    """The train starts at its departure node. Reports wrong_start."""
    first = rows[0]
    if first.from_node != train.depart_node:
        v.add("wrong_start", train.id, first.from_node, first.start, first.end,
              f"Train {train.id} starts at {first.from_node} at {mins(first.start)} min, "
              f"not at its departure node {train.depart_node}.")  # fmt: skip


def check_loading(v: Replay, train: Train, rows: list[Row]) -> None:
    """Every leg after the first that starts at a load-out loads there before it runs
    away, and loads nowhere else: a load-out passed on the way is run through.
    (A first leg may load at its departure node: the planner starts such a train
    at the exit, loaded, but another tool may load it first.) Reports missing_load
    and load_not_at_stop."""
    for k, leg_rows in by_leg(rows).items():
        if k >= 2:
            _check_loading(v, train.id, k, leg_rows)
        start = train.depart_node if k == 1 else train.stop_nodes[k - 2]
        for r in leg_rows:
            if r.activity == "load" and r.resource != start:
                v.add("load_not_at_stop", train.id, r.resource, r.start, r.end,
                      f"Train {train.id} loads at {r.resource} at {r.when} in leg {k}, which "
                      f"starts at {start}; only a stop is a load (a load-out passed on the "
                      "way is run through).")  # fmt: skip


def _check_leg_boundary(v: Replay, train: Train, k: int, last: Row, nxt: Row) -> None:
    """Leg k must end at stops[k-1], and leg k+1 must start where leg k ended."""
    stop = train.stop_nodes[k - 1]
    if last.to_node != stop:
        v.add("legs_out_of_order", train.id, last.to_node, last.end, nxt.start,
              f"Train {train.id}'s leg {k} ends at {last.to_node} at {mins(last.end)} min, not at "
              f"its stop {stop}, yet leg {k + 1} follows.")  # fmt: skip
    if nxt.from_node != last.to_node:
        v.add("legs_out_of_order", train.id, nxt.from_node, last.end, nxt.start,
              f"Train {train.id}'s leg {k + 1} starts at {nxt.from_node} at {mins(nxt.start)} min, "
              f"but leg {k} ended at {last.to_node}.")  # fmt: skip


def _check_loading(v: Replay, train_id: str, k: int, leg_rows: list[Row]) -> None:
    """A leg k >= 2 starting at a load-out loads there before it runs away."""
    place = leg_rows[0].from_node
    node = v.nodes.get(place)
    if node is None or node.kind != "loadout":
        return
    for r in leg_rows:
        if r.activity == "load" and r.resource == place:
            return
        if r.activity == "run":
            v.add("missing_load", train_id, place, leg_rows[0].start, r.start,
                  f"Train {train_id}'s leg {k} leaves load-out {place} at {mins(r.start)} min "
                  "without loading there.")  # fmt: skip
            return


def check_path(v: Replay, train: Train, rows: list[Row]) -> None:
    """Within a leg a train never comes back to a node (it turns only at its stops),
    and it ends the leg where it reaches the leg's stop: it neither passes its stop
    nor runs on after its last one. Reports reversal, after_last_stop, missing_load
    (a load-out stop passed) and passes_stop."""
    for k, leg_rows in by_leg(rows).items():
        if not 1 <= k <= len(train.stop_nodes):
            continue  # reported as legs_out_of_order
        stop, last_leg = train.stop_nodes[k - 1], k == len(train.stop_nodes)
        seen = {leg_rows[0].from_node}
        for i, r in enumerate(leg_rows):
            if r.activity != "run" or not r.to_node or r.to_node == r.from_node:
                continue  # standing, cut off, or reported as a reversal on the link
            if r.to_node in seen:
                v.add("reversal", train.id, r.resource, r.start, r.end,
                      f"Train {train.id} comes back to {r.to_node} at {mins(r.end)} min in leg "
                      f"{k}; a train turns only at its stops.")  # fmt: skip
            seen.add(r.to_node)
            if r.to_node == stop and i < len(leg_rows) - 1:
                after = leg_rows[i + 1]
                if last_leg:
                    v.add("after_last_stop", train.id, stop, after.start, leg_rows[-1].end,
                          f"Train {train.id} reaches its last stop {stop} at {mins(r.end)} min and "
                          f"goes on ({after.activity} on {after.resource} from "
                          f"{mins(after.start)} min).")  # fmt: skip
                elif v.nodes.get(stop) is not None and v.nodes[stop].kind == "loadout":
                    v.add("missing_load", train.id, stop, r.end, after.start,
                          f"Train {train.id} reaches its load-out stop {stop} at {mins(r.end)} min "
                          f"in leg {k} and goes on without loading.")  # fmt: skip
                else:
                    v.add("passes_stop", train.id, stop, r.end, after.start,
                          f"Train {train.id} reaches its stop {stop} at {mins(r.end)} min in leg "
                          f"{k} and goes on in the same leg.")  # fmt: skip
                break


def check_holds(v: Replay, train: Train, rows: list[Row]) -> None:
    """The train leaves no stop before its hold (`earliest_min`) and stands at each stop
    at least its `dwell_min` from arrival to leaving (at a load-out the loading counts
    towards it). Leg k >= 2 starts at stop k-1: its first row starts on arrival there,
    its first run is the leaving (a leg with no run has not left). Reports
    left_before_hold and dwell_short."""
    rules = train.stop_rules
    for k, leg_rows in by_leg(rows).items():
        if not 2 <= k <= len(rules):
            continue  # the first leg leaves at depart_min (early_departure)
        rule = rules[k - 2]
        if not rule.holds:
            continue
        leave = next((r.start for r in leg_rows if r.activity == "run"), None)
        if leave is None:
            continue
        arrive = leg_rows[0].start
        if rule.earliest_min is not None and leave < rule.earliest_min - TOL:
            v.add("left_before_hold", train.id, rule.node, leave, rule.earliest_min,
                  f"Train {train.id} leaves its stop {rule.node} at {mins(leave)} min, before "
                  f"its hold there: not before {mins(rule.earliest_min)} min.")  # fmt: skip
        if leave - arrive < rule.dwell_min - TOL:
            v.add("dwell_short", train.id, rule.node, arrive, leave,
                  f"Train {train.id} stands at its stop {rule.node} for {mins(leave - arrive)} "
                  f"min (arrives at {mins(arrive)} min, leaves at {mins(leave)} min); it must "
                  f"stand there at least {mins(rule.dwell_min)} min.")  # fmt: skip
