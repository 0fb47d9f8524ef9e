"""Realistic generated scenarios, for benchmarks, demos and sweeps.

A single-track main line between two depots (A at km 0, Z at the far end),
junctions along it, `loops` passing sidings on some of its sections and
`loadouts` load-outs at the end of short spurs. Trains start alternately from
either depot and cycle depot -> load-out -> depot.
"""

from __future__ import annotations

import numpy as np

from .scenario import Scenario, parse_scenario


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
) -> Scenario:
    """A scenario of `trains` trains, each running `cycles` depot -> load-out -> depot cycles."""
    if trains < 1 or loadouts < 1 or loops < 0 or hours <= 0 or step_min <= 0 or cycles < 1:
        raise ValueError(
            "generate needs trains >= 1, loadouts >= 1, loops >= 0, cycles >= 1, "
            "hours > 0 and step > 0"
        )
    rng = np.random.default_rng(seed)
    n_mid = max(loops, loadouts) + 2  # line nodes between the depots
    section_min = rng.integers(4, 9, size=n_mid + 1)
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
    for j, i in enumerate(spur_at):
        g = f"G{j + 1}"
        loadout_ids.append(g)
        nodes.append(
            {
                "id": g,
                "kind": "loadout",
                "loading_min": float(rng.integers(5, 11)),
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
        "name": name or f"Generated: {trains} trains, {hours:g} h, {step_min:g}-min steps",
        "time_step_min": step_min,
        "horizon_min": horizon,
        "nodes": nodes,
        "links": links,
        "trains": train_list,
        "possessions": [],
    }
    return parse_scenario(data)
