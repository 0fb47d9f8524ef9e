"""The Trains page's helpers: new train ids, and a shift of trains cycling at an interval."""

from __future__ import annotations

import pandas as pd

from .tables import typed


def next_train_ids(existing: list[str], n: int, prefix: str = "T") -> list[str]:
    """n ids `T01`, `T02`, ... not already taken."""
    taken, out, k = set(existing), [], 1
    while len(out) < n:
        tid = f"{prefix}{k:02d}"
        if tid not in taken:
            out.append(tid)
        k += 1
    return out


def fill_shift(
    n: int,
    interval_min: float,
    first_min: float,
    depots: list[str],
    loadouts: list[str],
    cycles: int = 1,
    existing_ids: list[str] | None = None,
) -> pd.DataFrame:
    """A trains table of n trains departing every `interval_min` from `first_min`,
    alternating over `depots`; each runs `cycles` times depot -> load-out -> depot,
    load-outs taken in turn."""
    if n < 1 or not depots or not loadouts or cycles < 1 or interval_min < 0:
        raise ValueError("need at least one train, depot, load-out and cycle")
    ids = next_train_ids(existing_ids or [], n)
    rows = []
    for i, tid in enumerate(ids):
        depot = depots[i % len(depots)]
        stops = []
        for c in range(cycles):
            stops += [loadouts[(i + c) % len(loadouts)], depot]
        rows.append(
            {
                "id": tid,
                "depart_node": depot,
                "depart_min": float(first_min + i * interval_min),
                "stops": " → ".join(stops),
            }
        )
    return typed("trains", pd.DataFrame(rows))
