"""Shared resources, judged over every train at once: links, nodes, loaders.

The occupations gathered from each train's rows (`replay.py`, `single_rows.py`)
are swept in time, one checker per family: opposing trains on one link, more
trains than a link, a station, a junction, a load-out loop or a loader holds, and
runs during a possession.
"""

from __future__ import annotations

from collections import Counter, defaultdict

from .replay import Replay
from .report import mins, names, span


def _overloads(
    intervals: list[tuple[float, float, str]], capacity: int, closed: bool
) -> list[tuple[float, float, list[str]]]:
    """Periods when more than `capacity` distinct trains hold a resource at once.

    A sort-based sweep over (start, end, train) intervals, closed [s, e] or
    half-open [s, e). Returns (from, to, trains involved) per overloaded period.
    """
    events = []
    for s, e, train in intervals:
        if e < s or (not closed and e == s):
            continue  # nothing occupied (negative durations are reported elsewhere)
        # closed: starts before ends at equal times; half-open: ends before starts
        events.append((s, 0 if closed else 1, 1, train))
        events.append((e, 1 if closed else 0, -1, train))
    events.sort()
    active: Counter[str] = Counter()
    out: list[tuple[float, float, list[str]]] = []
    since: float | None = None
    involved: set[str] = set()
    for t, _, delta, train in events:
        active[train] += delta
        if active[train] == 0:
            del active[train]
        if since is None:
            if len(active) > capacity:
                since, involved = t, set(active)
        else:
            if delta > 0:
                involved.add(train)
            if len(active) <= capacity:
                out.append((since, t, sorted(involved)))
                since = None
    return out


def check_opposing(v: Replay) -> None:
    """No two trains on one link in opposite directions at once. Reports
    opposing_trains."""
    for link_id, runs in v.runs.items():
        _opposing(v, link_id, runs)


def check_link_capacity(v: Replay) -> None:
    """No more trains on a link than it holds: per direction on a main line or
    crossover, in either direction on a siding. Reports link_capacity."""
    for link_id, runs in v.runs.items():
        link = v.links[link_id]
        if link.kind == "siding":
            groups = {"in either direction": [(s, e, t) for s, e, _, t in runs]}
        else:
            groups = {
                f"from {a} to {b}": [(s, e, t) for s, e, d, t in runs if d == sign]
                for sign, a, b in ((1, link.from_, link.to), (-1, link.to, link.from_))
            }
        for how, intervals in groups.items():
            for lo, hi, trains in _overloads(intervals, link.capacity, closed=False):
                v.add(
                    "link_capacity", ",".join(trains), link_id, lo, hi,
                    f"{len(trains)} trains ({names(trains)}) are on link {link_id} "
                    f"{how} {span(lo, hi)}; its capacity is "
                    f"{link.capacity}.",
                )  # fmt: skip


def check_possessions(v: Replay) -> None:
    """No run on a link while a possession closes it. Reports possession."""
    closed: dict[str, list[tuple[float, float]]] = defaultdict(list)
    for p in v.s.possessions:
        closed[p.link].append((p.start_min, p.end_min))
    for link_id, runs in v.runs.items():
        for p_start, p_end in closed.get(link_id, []):
            for s, e, _, t in runs:
                if s < p_end and e > p_start:
                    v.add(
                        "possession", t, link_id, max(s, p_start), min(e, p_end),
                        f"Train {t} runs on link {link_id} during {mins(s)}-{mins(e)} min, "
                        f"but the link is closed {mins(p_start)}-{mins(p_end)} min.",
                    )  # fmt: skip


def _opposing(v: Replay, link_id: str, runs: list[tuple[float, float, int, str]]) -> None:
    """Pairs of trains on one link in opposite directions at once (sweep)."""
    events = []
    for i, (s, e, d, _) in enumerate(runs):
        if d != 0 and e > s:
            events.append((s, 1, i))  # at equal times ends (0) come before starts (1)
            events.append((e, 0, i))
    events.sort()
    active: dict[int, set[int]] = {1: set(), -1: set()}
    for _, is_start, i in events:
        s, e, d, train = runs[i]
        if not is_start:
            active[d].discard(i)
            continue
        for j in sorted(active[-d]):
            s2, e2, _, other = runs[j]
            if other != train:
                pair = sorted([train, other])
                lo, hi = max(s, s2), min(e, e2)
                v.add(
                    "opposing_trains", ",".join(pair), link_id, lo, hi,
                    f"Trains {other} ({mins(s2)}-{mins(e2)} min) and {train} "
                    f"({mins(s)}-{mins(e)} min) are on link {link_id} in opposite directions "
                    f"{span(lo, hi)}.",
                )  # fmt: skip
        active[d].add(i)


def check_node_capacity(v: Replay) -> None:
    """No more trains at a node than it holds: a station's tracks, one at a junction,
    a load-out's loop. Reports station_capacity, junction_capacity and loop_capacity."""
    for node_id, visits in v.visits.items():
        node = v.nodes.get(node_id)
        if node is None:
            continue  # reported as unknown_resource or not_a_link_path
        if node.kind == "station":
            kind, cap, what = "station_capacity", node.tracks, f"station {node_id}"
        elif node.kind == "junction":
            kind, cap, what = "junction_capacity", 1, f"junction {node_id}"
        else:
            kind, cap, what = "loop_capacity", node.loop_capacity, f"load-out {node_id}"
        for lo, hi, trains in _overloads(visits, cap, closed=True):
            v.add(
                kind, ",".join(trains), node_id, lo, hi,
                f"{len(trains)} trains ({names(trains)}) are at {what} at once "
                f"{span(lo, hi)}; it holds {cap}.",
            )  # fmt: skip


def check_loader_capacity(v: Replay) -> None:
    """A load-out loads one train at a time. Reports loader_capacity."""
    for node_id, loads in v.loads.items():
        for lo, hi, trains in _overloads(loads, 1, closed=False):
            v.add(
                "loader_capacity", ",".join(trains), node_id, lo, hi,
                f"Trains {names(trains)} load at load-out {node_id} at the same time "
                f"{span(lo, hi)}; it loads one train at a time.",
            )  # fmt: skip
