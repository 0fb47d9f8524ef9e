"""A scenario's cross-references, checked: every problem as `field: problem`.

Run by `Scenario`'s validator on a whole file, and by `parse_scenario` on the parts
that parsed when a file has field errors too (`_lenient`), so one reading reports
every problem at once.
"""

from __future__ import annotations

from collections import deque
from types import SimpleNamespace
from typing import TYPE_CHECKING

from .trains import Stop, Train, _node_of

if TYPE_CHECKING:
    from .scenario import Scenario


def _duplicates(ids: list[str]) -> set[str]:
    seen: set[str] = set()
    return {i for i in ids if i in seen or seen.add(i)}


def cross_check(s: Scenario | SimpleNamespace) -> list[str]:
    """Every cross-reference problem of a scenario, each as `field: problem`.

    On a file with field errors this runs on `_lenient` parts: an item that failed
    its own validation is a partial one whose bad fields are None. Its id still
    counts (a node with `tracks: 0` is still the node a link names), and checks
    that need a missing field are skipped, so only real problems are reported.
    """
    problems: list[str] = []
    known = s.horizon_min is not None and s.time_step_min is not None
    if known and s.horizon_min < s.time_step_min:
        problems.append(
            f"horizon_min: {s.horizon_min:g} is shorter than one time step ({s.time_step_min:g})"
        )
    nodes = [(i, n) for i, n in enumerate(s.nodes) if n is not None and n.id is not None]
    links = [(i, x) for i, x in enumerate(s.links) if x is not None and x.id is not None]
    trains = [(i, t) for i, t in enumerate(s.trains) if t is not None and t.id is not None]
    for dup in sorted(_duplicates([n.id for _, n in nodes])):
        problems.append(f"nodes: duplicate id {dup!r}")
    for dup in sorted(_duplicates([x.id for _, x in links])):
        problems.append(f"links: duplicate id {dup!r}")
    for dup in sorted(_duplicates([t.id for _, t in trains])):
        problems.append(f"trains: duplicate id {dup!r}")
    kinds = {n.id: n.kind for _, n in nodes}
    for i, link in links:
        for key, end in (("from", link.from_), ("to", link.to)):
            if end is not None and end not in kinds:
                problems.append(f"links[{i}].{key}: unknown node {end!r} (link {link.id!r})")
        if link.from_ is not None and link.from_ == link.to:
            problems.append(f"links[{i}]: link {link.id!r} joins node {link.from_!r} to itself")
    for i, node in nodes:
        if node.kind == "loadout" and node.loading_min is not None and node.loading_min <= 0:
            problems.append(
                f"nodes[{i}].loading_min: load-out {node.id!r} needs a loading time > 0"
            )
    link_ids = {x.id for _, x in links}
    for i, p in enumerate(s.possessions):
        if p is not None and p.link is not None and p.link not in link_ids:
            problems.append(f"possessions[{i}].link: unknown link {p.link!r}")
    adjacency: dict[str, set[str]] = {n: set() for n in kinds}
    for _, link in links:
        if link.from_ in kinds and link.to in kinds:
            adjacency[link.from_].add(link.to)
            adjacency[link.to].add(link.from_)
    classes = [
        (i, c) for i, c in enumerate(getattr(s, "train_classes", []) or [])
        if c is not None and c.id is not None
    ]  # fmt: skip
    for dup in sorted(_duplicates([c.id for _, c in classes])):
        problems.append(f"train_classes: duplicate id {dup!r}")
    for i, c in classes:
        seen: set[str] = set()
        for j, own in enumerate(c.links or []):
            if own is None or own.link is None:
                continue
            if own.link not in link_ids:
                problems.append(f"train_classes[{i}].links[{j}].link: unknown link {own.link!r}")
            elif own.link in seen:
                problems.append(
                    f"train_classes[{i}].links[{j}].link: link {own.link!r} is named twice "
                    f"in class {c.id!r}"
                )
            seen.add(own.link)
    class_ids = {c.id for _, c in classes}
    for i, t in trains:
        problems.extend(_train_problems(i, t, kinds, adjacency, s.horizon_min))
        cls = getattr(t, "class_", None)
        if cls is not None and cls not in class_ids:
            problems.append(f"trains[{i}].class: unknown train class {cls!r} (train {t.id!r})")
    return problems


def _train_problems(i: int, t: Train, kinds, adjacency, horizon) -> list[str]:
    problems = []
    stops = list(t.stops or [])
    places = [t.depart_node, *(_node_of(x) for x in stops)]
    fields = ["depart_node"] + [
        f"stops[{j}].node" if isinstance(x, Stop | SimpleNamespace) else f"stops[{j}]"
        for j, x in enumerate(stops)
    ]
    if stops and isinstance(stops[-1], Stop) and stops[-1].holds:
        problems.append(
            f"trains[{i}].stops[{len(stops) - 1}]: a hold (earliest_min, dwell_min) on the "
            f"last stop means nothing: the train's plan ends on arrival there (train {t.id!r})"
        )
    for fld, place in zip(fields, places, strict=True):
        if place is None:
            continue
        if place not in kinds:
            problems.append(f"trains[{i}].{fld}: unknown node {place!r} (train {t.id!r})")
        elif kinds[place] == "junction":
            problems.append(
                f"trains[{i}].{fld}: {place!r} is a junction; trains start and stop "
                "only at stations and load-outs"
            )
    for j, (a, b) in enumerate(zip(places, places[1:], strict=False)):
        if a is None or b is None:
            continue
        if a == b:
            problems.append(f"trains[{i}].stops[{j}]: stop {b!r} repeats the previous place")
        elif a in kinds and b in kinds and b not in _reachable(adjacency, a):
            problems.append(
                f"trains[{i}].stops[{j}]: {b!r} is not reachable from {a!r} (train {t.id!r})"
            )
    if horizon is not None and t.depart_min is not None and t.depart_min > horizon:
        problems.append(
            f"trains[{i}].depart_min: {t.depart_min:g} is after the horizon "
            f"({horizon:g}) (train {t.id!r})"
        )
    return problems


def _reachable(adjacency: dict[str, set[str]], start: str) -> set[str]:
    seen, queue = {start}, deque([start])
    while queue:
        for nxt in adjacency[queue.popleft()]:
            if nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    return seen
