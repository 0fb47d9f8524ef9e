"""One train at a time: its rows, its legs, its path and how its journey ends.

One checker per family of violations, each reading the train's rows in (leg,
seq) order and recording into the shared `Replay`; the occupations it gathers
(runs on links, loadings, node visits) are judged together in `resources.py`.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

from ...model.scenario import Node, Scenario, Train
from ..columns import ACTIVITIES
from .report import Violation, mins
from .rows import TOL, Row


@dataclass
class Replay:
    """The scenario's lookups, the violations found and the occupations gathered."""

    s: Scenario
    out: list[Violation] = field(default_factory=list)
    # link -> (start, end, direction, train): +1 from->to, -1 back, 0 unknown
    runs: dict[str, list[tuple[float, float, int, str]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    loads: dict[str, list[tuple[float, float, str]]] = field(
        default_factory=lambda: defaultdict(list)
    )
    visits: dict[str, list[tuple[float, float, str]]] = field(
        default_factory=lambda: defaultdict(list)
    )

    def __post_init__(self) -> None:
        self.nodes: dict[str, Node] = {n.id: n for n in self.s.nodes}
        self.links = {link.id: link for link in self.s.links}
        self.trains: dict[str, Train] = {tr.id: tr for tr in self.s.trains}
        self.end = self.s.plan_end_min

    def add(self, kind: str, train: str, resource: str, start: float, end: float, msg: str):
        """Record one violation."""
        self.out.append(Violation(kind, train, resource, start, end, msg))

    def at_end(self, minute: float) -> bool:
        """Is `minute` the plan's end (where unfinished journeys are cut off)?"""
        return abs(minute - self.end) <= TOL


# ---- single rows -----------------------------------------------------------------------


def check_row(v: Replay, r: Row) -> None:
    """Duration, horizon, activity and resource of one row; gather its occupation."""
    if r.end < r.start:
        v.add("negative_duration", r.train, r.resource, r.start, r.end,
              f"Train {r.train} has a {r.activity} row on {r.resource} that ends before it "
              f"starts ({r.when}).")  # fmt: skip
    if r.start < -TOL or r.end > v.end + TOL:
        v.add("outside_horizon", r.train, r.resource, r.start, r.end,
              f"Train {r.train}'s {r.activity} row on {r.resource} ({r.when}) lies outside "
              f"the plan, which runs from 0 to {mins(v.end)} min.")  # fmt: skip
    if r.activity not in ACTIVITIES:
        v.add("bad_activity", r.train, r.resource, r.start, r.end,
              f"Train {r.train} has unknown activity {r.activity!r} on {r.resource} at "
              f"{r.when}; expected one of {', '.join(ACTIVITIES)}.")  # fmt: skip
    elif r.activity == "run":
        _check_run(v, r)
    else:
        _check_stand(v, r)


def _check_run(v: Replay, r: Row) -> None:
    """A run row: a known link, between its two ends, no faster than its run time."""
    link = v.links.get(r.resource)
    if link is None:
        v.add("unknown_resource", r.train, r.resource, r.start, r.end,
              f"Train {r.train} runs on {r.resource!r} at {r.when}, which is not a link of "
              "the scenario.")  # fmt: skip
        return
    ends = (link.from_, link.to)
    if not r.to_node and r.from_node in ends:
        direction = 1 if r.from_node == link.from_ else -1
        v.runs[link.id].append((r.start, r.end, direction, r.train))
        if not v.at_end(r.end):
            v.add("run_cut_short", r.train, r.resource, r.start, r.end,
                  f"Train {r.train}'s run on link {link.id} from {r.from_node} ends at "
                  f"{mins(r.end)} min without reaching a node; only the plan's end "
                  f"({mins(v.end)} min) may cut a run off.")  # fmt: skip
        return
    if r.from_node == r.to_node and r.from_node in ends:
        v.add("reversal", r.train, r.resource, r.start, r.end,
              f"Train {r.train} enters link {link.id} at {r.from_node} and comes back out at "
              f"{r.to_node} ({r.when}); a train never reverses on a link or siding.")  # fmt: skip
        v.runs[link.id].append((r.start, r.end, 0, r.train))
        return
    if (r.from_node, r.to_node) == ends:
        need, direction = link.run_min, 1
    elif (r.to_node, r.from_node) == ends:
        need, direction = link.back_min, -1
    else:
        v.add("not_a_link_path", r.train, r.resource, r.start, r.end,
              f"Train {r.train} runs on link {link.id} from {r.from_node} to {r.to_node} at "
              f"{r.when}, but the link joins {link.from_} and {link.to}.")  # fmt: skip
        v.runs[link.id].append((r.start, r.end, 0, r.train))  # still on the link
        return
    if r.end - r.start < need - TOL:
        v.add("run_too_short", r.train, r.resource, r.start, r.end,
              f"Train {r.train} runs {r.from_node} to {r.to_node} on link {link.id} in "
              f"{mins(r.end - r.start)} min ({r.when}); it takes at least "
              f"{mins(need)} min.")  # fmt: skip
    v.runs[link.id].append((r.start, r.end, direction, r.train))


def _check_stand(v: Replay, r: Row) -> None:
    """A wait or load row: a known node, standing still, loads only at load-outs."""
    node = v.nodes.get(r.resource)
    what = "waits" if r.activity == "wait" else "loads"
    if node is None:
        v.add("unknown_resource", r.train, r.resource, r.start, r.end,
              f"Train {r.train} {what} at {r.resource!r} at {r.when}, which is not a node of "
              "the scenario.")  # fmt: skip
        return
    if r.from_node != r.resource or r.to_node != r.resource:
        v.add("not_a_link_path", r.train, r.resource, r.start, r.end,
              f"Train {r.train} {what} at {r.resource} at {r.when} but the row says it goes "
              f"from {r.from_node} to {r.to_node}.")  # fmt: skip
    if r.activity == "wait" and node.kind == "junction":
        v.add("bad_activity", r.train, r.resource, r.start, r.end,
              f"Train {r.train} waits at junction {node.id} at {r.when}; trains cannot "
              "stand at a junction.")  # fmt: skip
    if r.activity != "load":
        return
    if node.kind != "loadout":
        v.add("load_outside_loadout", r.train, r.resource, r.start, r.end,
              f"Train {r.train} loads at {node.kind} {node.id} at {r.when}, which is not a "
              "load-out.")  # fmt: skip
        return
    # a loading the plan's end cuts off is not too short
    if r.end - r.start < node.loading_min - TOL and not v.at_end(r.end):
        v.add("load_too_short", r.train, r.resource, r.start, r.end,
              f"Train {r.train} loads at {node.id} for {mins(r.end - r.start)} min ({r.when}); "
              f"loading takes {mins(node.loading_min)} min.")  # fmt: skip
    v.loads[node.id].append((r.start, r.end, r.train))


# ---- one train's rows in order ---------------------------------------------------------


def check_sequence(v: Replay, train_id: str, rows: list[Row]) -> None:
    """Each row starts when and where the one before it ended."""
    train = v.trains.get(train_id)
    for a, b in zip(rows, rows[1:], strict=False):
        if b.start != a.end:
            lo, hi = min(a.end, b.start), max(a.end, b.start)
            v.add("time_gap", train_id, a.to_node, lo, hi,
                  f"Train {train_id}'s row on {a.resource} ends at {mins(a.end)} min but its next "
                  f"row on {b.resource} starts at {mins(b.start)} min.")  # fmt: skip
        # a leg boundary's continuity is judged by the leg check (legs_out_of_order)
        boundary = train is not None and 1 <= a.leg < b.leg == a.leg + 1 <= len(train.stops)
        if a.to_node != b.from_node and not boundary:
            v.add("not_a_link_path", train_id, b.resource, a.end, b.start,
                  f"Train {train_id}'s row on {a.resource} ends at {a.to_node} at {mins(a.end)} "
                  f"min but its next row on {b.resource} starts at {b.from_node}.")  # fmt: skip


def by_leg(rows: list[Row]) -> dict[int, list[Row]]:
    legs: dict[int, list[Row]] = {}
    for r in rows:
        legs.setdefault(r.leg, []).append(r)
    return legs


def check_legs(v: Replay, train: Train, rows: list[Row]) -> bool:
    """Start place and time, leg numbering and ends, and loading between legs.

    False when the legs are not numbered 1, 2, ... (the path and ending checks
    then have no legs to follow)."""
    first = rows[0]
    if first.start < train.depart_min - TOL:
        v.add("early_departure", train.id, first.from_node, first.start, train.depart_min,
              f"Train {train.id} starts at {mins(first.start)} min at {first.from_node}, "
              f"before its departure time {mins(train.depart_min)} min.")  # fmt: skip
    legs = by_leg(rows)
    numbers = list(legs)
    if numbers != list(range(1, len(numbers) + 1)) or numbers[-1] > len(train.stops):
        v.add("legs_out_of_order", train.id, first.resource, first.start, rows[-1].end,
              f"Train {train.id} has legs {', '.join(map(str, numbers))}; expected 1, 2, ... up "
              f"to its {len(train.stops)} stop(s).")  # fmt: skip
        return False
    if first.from_node != train.depart_node:
        v.add("wrong_start", train.id, first.from_node, first.start, first.end,
              f"Train {train.id} starts at {first.from_node} at {mins(first.start)} min, "
              f"not at its departure node {train.depart_node}.")  # fmt: skip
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
        if k >= 2:
            _check_loading(v, train.id, k, leg_rows)
    return True


def _check_leg_boundary(v: Replay, train: Train, k: int, last: Row, nxt: Row) -> None:
    """Leg k must end at stops[k-1], and leg k+1 must start where leg k ended."""
    stop = train.stops[k - 1]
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
    nor runs on after its last one."""
    for k, leg_rows in by_leg(rows).items():
        if not 1 <= k <= len(train.stops):
            continue  # reported as legs_out_of_order
        stop, last_leg = train.stops[k - 1], k == len(train.stops)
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


def check_ending(v: Replay, train: Train, rows: list[Row], status) -> None:
    """How the journey ends agrees with the rows: completed trains reached their last
    stop, unfinished ones run to the plan's end, and only a cancelled train stops
    short, at a station (nowhere else can a train be taken off the line)."""
    given, finish = status if status is not None else (None, None)
    if not rows:
        if given == "completed":
            v.add("stops_short", train.id, train.depart_node, 0.0, 0.0,
                  f"Train {train.id} is marked completed but has no rows.")  # fmt: skip
        return
    last = rows[-1]
    standing = last.activity in ("wait", "load")
    where = last.resource if standing else last.to_node
    reached = last.leg == len(train.stops) and where == train.stops[-1] and not standing
    if reached:
        actual = "completed"
    elif v.at_end(last.end):
        actual = "en_route"
    else:
        actual = "stopped"
        node = v.nodes.get(where)
        if node is not None and node.kind == "junction":
            v.add("ends_at_junction", train.id, where, last.end, last.end,
                  f"Train {train.id}'s rows end at junction {where} at {mins(last.end)} min, "
                  "where no train can stand.")  # fmt: skip
        elif where and (given != "cancelled" or node is None or node.kind != "station"):
            # the planner takes a train off the line only at a station
            more = len(train.stops) - last.leg + (0 if where == train.stops[last.leg - 1] else 1)
            v.add("stops_short", train.id, where, last.end, last.end,
                  f"Train {train.id}'s rows end at {where} at {mins(last.end)} min with "
                  f"{more} stop(s) still to go, but it is not cancelled.")  # fmt: skip
    if given is None:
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


def gather_visits(v: Replay, train_id: str, rows: list[Row]) -> None:
    """Turn a train's rows into closed node visits [arrive, depart]."""
    visits: list[list] = []  # [node, arrive, depart]

    def at(node: str, arrive: float, depart: float, stay: bool) -> None:
        """Be at `node` over [arrive, depart]; `stay` continues the current visit."""
        if stay and visits and visits[-1][0] == node:
            visits[-1][2] = max(visits[-1][2], depart)
        else:
            visits.append([node, arrive, max(arrive, depart)])

    for i, r in enumerate(rows):
        if r.activity in ("wait", "load"):
            at(r.resource, r.start, r.end, stay=True)
        else:  # a run (or an unknown activity) moves from_node -> to_node
            at(r.from_node, r.start, r.start, stay=i > 0)
            if r.to_node:  # empty: still on the link at the plan's end
                at(r.to_node, r.end, r.end, stay=False)
    for node, arrive, depart in visits:
        v.visits[node].append((arrive, depart, train_id))
