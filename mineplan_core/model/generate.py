"""Realistic generated scenarios, for benchmarks, demos and sweeps.

A single-track main line between two depots (A at km 0, Z at the far end),
junctions along it, `loops` passing sidings on some of its sections and
`loadouts` load-outs at the end of short spurs. Trains start alternately from
either depot and cycle depot -> load-out -> depot.

`congestion` makes the shift a dispatcher's hard one: departures come `congestion`
times faster than the single track can clear them (1: about what the line's
longest single-track block lets through, both directions taking turns; 2: twice
that), sections are unevenly long, and the load-outs load at clearly different
speeds — so trains meet at every loop, queue at the load-outs and wait at the
depots, some for hours.
"""

from __future__ import annotations

import numpy as np

from .scenario import Scenario, parse_scenario


def _longest_block(section_min: np.ndarray, loop_sections) -> float:
    """Minutes of the longest stretch of single track between two passing points
    (the depots, the middle station and the ends of every loop): one train per
    direction per that long is about what the line clears."""
    n_mid = len(section_min) - 1
    loops = {int(k) for k in loop_sections}  # section k joins line nodes k and k + 1
    points = sorted({0, n_mid + 1, n_mid // 2 + 1} | loops | {k + 1 for k in loops})
    blocks = [
        section_min[a:b].sum()
        for a, b in zip(points, points[1:], strict=False)
        if not (b == a + 1 and a in loops)
    ]  # a looped section is no single track
    return float(max(blocks, default=section_min.max()))


def generate_scenario(
    trains: int = 5,
    hours: float = 4,
    step_min: float = 1,
    loops: int = 3,
    loadouts: int = 2,
    seed: int = 0,
    cycles: int = 1,
    interval_min: float | None = None,
    name: str | None = None,
    congestion: float | None = None,
    spread: bool = False,
) -> Scenario:
    """A scenario of `trains` trains, each running `cycles` depot -> load-out -> depot cycles.

    Departures come every `interval_min`; by default at most every 15 min over the
    first half of the horizon (a 30-train 12-h shift departs in its first 6 h). With
    `spread` (and no `interval_min` or `congestion`) they are spaced over the whole
    shift instead, the last one early enough to finish its cycles before the end
    (`departure_span` says which it is)."""
    if trains < 1 or loadouts < 1 or loops < 0 or hours <= 0 or step_min <= 0 or cycles < 1:
        raise ValueError(
            "generate needs trains >= 1, loadouts >= 1, loops >= 0, cycles >= 1, "
            "hours > 0 and step > 0"
        )
    if congestion is not None and not congestion > 0:
        raise ValueError("generate needs congestion > 0")
    rng = np.random.default_rng(seed)
    n_mid = max(loops, loadouts) + 2  # line nodes between the depots
    low, high = (3, 13) if congestion is not None else (4, 9)  # uneven when congested
    section_min = rng.integers(low, high, size=n_mid + 1)
    km_per_min = 0.5
    kms = np.concatenate([[0.0], np.cumsum(section_min) * km_per_min])
    line = ["A"] + [f"X{i + 1}" for i in range(n_mid)] + ["Z"]
    nodes = [{"id": "A", "kind": "station", "tracks": max(2, trains), "km": 0.0}]
    middle = n_mid // 2
    for i in range(n_mid):
        kind = "station" if i == middle else "junction"
        node = {"id": line[i + 1], "kind": kind, "km": float(kms[i + 1])}
        if kind == "station":
            node["tracks"] = 2
        nodes.append(node)
    nodes.append({"id": "Z", "kind": "station", "tracks": max(2, trains), "km": float(kms[-1])})
    links = []
    for i in range(n_mid + 1):
        a, z = line[i], line[i + 1]
        run = float(section_min[i])
        links.append({"id": f"{a}-{z}", "from": a, "to": z, "kind": "main", "run_min": run})
    # sidings on evenly spread sections, never the two at the depots
    loop_sections = np.linspace(1, n_mid - 1, num=loops).round().astype(int) if loops else []
    for i in sorted(set(int(k) for k in loop_sections)):
        a, z = line[i], line[i + 1]
        run = float(section_min[i]) + 1
        links.append({"id": f"{a}-{z}-loop", "from": a, "to": z, "kind": "siding", "run_min": run})
    spur_at = np.linspace(1, n_mid, num=loadouts).round().astype(int)
    loadout_ids = []
    # a fast and a slow load-out when congested (drawn as before otherwise: the same
    # seed keeps giving the same scenario)
    slow_fast = np.linspace(5.0, 15.0, num=len(spur_at)).round()
    for j, i in enumerate(spur_at):
        g = f"G{j + 1}"
        loadout_ids.append(g)
        nodes.append(
            {
                "id": g,
                "kind": "loadout",
                "loading_min": float(rng.integers(5, 11))
                if congestion is None
                else float(slow_fast[j]),
                "loop_capacity": int(rng.integers(1, 3)),
                "km": float(kms[i]) + 0.5,
            }
        )
        links.append(
            {"id": f"{line[i]}-{g}", "from": line[i], "to": g, "kind": "main", "run_min": 3.0}
        )
    horizon = hours * 60
    # departures every `interval_min` (default: half the horizon spread, at most 15 min,
    # which keeps the first hours congested: meets, queues at the load-outs)
    spacing = interval_min if interval_min is not None else min(horizon * 0.5 / trains, 15.0)
    if congestion is not None and interval_min is None:
        spacing = _longest_block(section_min, loop_sections) / congestion
    elif spread and interval_min is None and trains > 1:
        # the longest cycle runs the whole line both ways, the spur, the slowest loading,
        # with a quarter more for meets: the last train leaves that long before the end
        trip = cycles * 1.25 * (2 * float(section_min.sum()) + 2 * 3.0 + 10.0)
        spacing = max(spacing, max(horizon - trip, 0.0) / (trains - 1))
    train_list = []
    for t in range(trains):
        depot = "A" if t % 2 == 0 else "Z"
        stops = []
        for _ in range(cycles):
            stops += [str(rng.choice(loadout_ids)), depot]
        depart = float(round(t * spacing / step_min) * step_min)
        train_list.append(
            {"id": f"T{t + 1:02d}", "depart_node": depot, "depart_min": depart, "stops": stops}
        )
    data = {
        "name": name
        or f"Generated: {trains} train{'' if trains == 1 else 's'}, {hours:g} h, "
        f"{step_min:g}-min steps"
        + ("" if congestion is None else f", congestion x{congestion:g}"),
        "time_step_min": step_min,
        "horizon_min": horizon,
        "nodes": nodes,
        "links": links,
        "trains": train_list,
        "possessions": [],
    }
    return parse_scenario(data)


def departure_span(scenario: Scenario) -> tuple[float, float]:
    """(first, last) departure minute of a scenario's trains, to say when they leave."""
    departs = [t.depart_min for t in scenario.trains]
    return min(departs), max(departs)
