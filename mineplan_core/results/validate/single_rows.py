"""Single rows, one family at a time: times, activity, runs, standing and loading.

Each checker reads one row, reports its family's violations into the shared
`Replay` and gathers the row's occupation (a run on its link, a loading).
"""

from __future__ import annotations

from ...model.scenario import Node
from ..columns import ACTIVITIES
from .replay import Replay
from .report import mins
from .rows import TOL, Row


def check_row(v: Replay, r: Row) -> None:
    """Every single-row family, in order: times, activity, then the run's or the
    standing's own checks."""
    check_times(v, r)
    if not check_activity(v, r):
        return
    if r.activity == "run":
        check_run(v, r)
        return
    node = check_stand(v, r)
    if node is not None and r.activity == "load":
        check_load(v, r, node)


def check_times(v: Replay, r: Row) -> None:
    """The row lies forwards in time within the plan. Reports negative_duration and
    outside_horizon."""
    if r.end < r.start:
        v.add("negative_duration", r.train, r.resource, r.start, r.end,
              f"Train {r.train} has a {r.activity} row on {r.resource} that ends before it "
              f"starts ({r.when}).")  # fmt: skip
    if r.start < -TOL or r.end > v.end + TOL:
        v.add("outside_horizon", r.train, r.resource, r.start, r.end,
              f"Train {r.train}'s {r.activity} row on {r.resource} ({r.when}) lies outside "
              f"the plan, which runs from 0 to {mins(v.end)} min.")  # fmt: skip


def check_activity(v: Replay, r: Row) -> bool:
    """The row's activity is one of the contract's. Reports bad_activity; False if not."""
    if r.activity in ACTIVITIES:
        return True
    v.add("bad_activity", r.train, r.resource, r.start, r.end,
          f"Train {r.train} has unknown activity {r.activity!r} on {r.resource} at "
          f"{r.when}; expected one of {', '.join(ACTIVITIES)}.")  # fmt: skip
    return False


def check_run(v: Replay, r: Row) -> None:
    """A run row: a known link, between its two ends, no faster than the train's run
    time there (its class's: `Scenario.run_min`);
    gathers the run on its link. Reports unknown_resource, run_cut_short, reversal
    (out at the end it came in), not_a_link_path and run_too_short."""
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
        _check_not_standing(v, r, link, v.run_need(r.train, link, direction > 0))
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
        direction = 1
    elif (r.to_node, r.from_node) == ends:
        direction = -1
    else:
        v.add("not_a_link_path", r.train, r.resource, r.start, r.end,
              f"Train {r.train} runs on link {link.id} from {r.from_node} to {r.to_node} at "
              f"{r.when}, but the link joins {link.from_} and {link.to}.")  # fmt: skip
        v.runs[link.id].append((r.start, r.end, 0, r.train))  # still on the link
        return
    need = v.run_need(r.train, link, direction > 0)  # the train's own class's time
    if r.end - r.start < need - TOL:
        v.add("run_too_short", r.train, r.resource, r.start, r.end,
              f"Train {r.train} runs {r.from_node} to {r.to_node} on link {link.id} in "
              f"{mins(r.end - r.start)} min ({r.when}); it takes at least "
              f"{mins(need)} min{v.of_class(r.train)}.")  # fmt: skip
    _check_not_standing(v, r, link, need)
    v.runs[link.id].append((r.start, r.end, direction, r.train))


def _check_not_standing(v: Replay, r: Row, link, need: float) -> None:
    """No train stands on a main line or crossover: a run there takes its run time (the
    train's class's, `need`), rounded up to whole steps as the planner runs it, and no
    more (only a siding is a place to wait; an executed shift's disturbed runs may be
    slower). Reports run_too_long."""
    if link.kind == "siding" or v.runs_may_be_slow:
        return
    most = v.in_steps(need)
    if r.end - r.start > most + TOL:
        v.add("run_too_long", r.train, r.resource, r.start, r.end,
              f"Train {r.train} takes {mins(r.end - r.start)} min on {link.kind} {link.id} "
              f"from {r.from_node} ({r.when}); it runs in {mins(most)} min"
              f"{v.of_class(r.train)}, and no train "
              "stands on a line (only a siding is a place to wait).")  # fmt: skip


def check_stand(v: Replay, r: Row) -> Node | None:
    """A wait or load row: a known node, standing still, never waiting at a junction.
    Reports unknown_resource, not_a_link_path and bad_activity; returns the node
    (None if unknown)."""
    node = v.nodes.get(r.resource)
    what = "waits" if r.activity == "wait" else "loads"
    if node is None:
        v.add("unknown_resource", r.train, r.resource, r.start, r.end,
              f"Train {r.train} {what} at {r.resource!r} at {r.when}, which is not a node of "
              "the scenario.")  # fmt: skip
        return None
    if r.from_node != r.resource or r.to_node != r.resource:
        v.add("not_a_link_path", r.train, r.resource, r.start, r.end,
              f"Train {r.train} {what} at {r.resource} at {r.when} but the row says it goes "
              f"from {r.from_node} to {r.to_node}.")  # fmt: skip
    if r.activity == "wait" and node.kind == "junction":
        v.add("bad_activity", r.train, r.resource, r.start, r.end,
              f"Train {r.train} waits at junction {node.id} at {r.when}; trains cannot "
              "stand at a junction.")  # fmt: skip
    return node


def check_load(v: Replay, r: Row, node: Node) -> None:
    """A load row: at a load-out, for its whole loading time unless the plan's end
    cuts it off; gathers the loading. Reports load_outside_loadout and load_too_short."""
    if node.kind != "loadout":
        v.add("load_outside_loadout", r.train, r.resource, r.start, r.end,
              f"Train {r.train} loads at {node.kind} {node.id} at {r.when}, which is not a "
              "load-out.")  # fmt: skip
        return
    # a loading the plan's end cuts off is not too short
    need = v.loading_need(r.train, node)  # the train's own class's loading time
    if r.end - r.start < need - TOL and not v.at_end(r.end):
        v.add("load_too_short", r.train, r.resource, r.start, r.end,
              f"Train {r.train} loads at {node.id} for {mins(r.end - r.start)} min ({r.when}); "
              f"loading takes {mins(need)} min{v.of_class(r.train)}.")  # fmt: skip
    v.loads[node.id].append((r.start, r.end, r.train))
