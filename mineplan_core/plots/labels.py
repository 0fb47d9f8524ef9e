"""Words on the figures' axes: close places de-cluttered, expanded places in plain words."""

from __future__ import annotations

from collections.abc import Sequence

#: close places share one label when nearer than this share of the axis span
MIN_LABEL_GAP = 0.05


def spread_labels(
    values: Sequence[float], texts: Sequence[str], min_gap: float = MIN_LABEL_GAP
) -> list[str]:
    """Tick texts with no two labels closer than `min_gap` of the axis span: a run of
    ticks closer than that is labelled once, on its first tick, with every name
    ("X1 · G1"); its other ticks (and their grid lines) stay, unlabelled."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    span = (values[order[-1]] - values[order[0]]) if len(order) > 1 else 0.0
    gap = min_gap * span
    out = [""] * len(values)
    head = None
    for i in order:
        if head is not None and values[i] - values[head] < gap:
            out[head] += " · " + texts[i]
        else:
            head = i
            out[i] = texts[i]
    return out


def place_words(places, ends: dict[str, tuple[str, str]] | None = None) -> list[str]:
    """Plain words for the places of the expanded network (`network.Place`), instead of
    the model's ids (`G:in`, `B-G#1`, `B-G-loop~>`). `ends` (link id -> its from and to
    node) names the way a train standing in the middle of a siding faces."""
    ends = ends or {}
    per_link: dict[str, list[int]] = {}
    for i, p in enumerate(places):
        if p.kind == "dummy":
            per_link.setdefault(p.link, []).append(i)
    out = []
    for i, p in enumerate(places):
        if p.kind == "loadout_in":
            out.append(f"{p.node} arriving")
        elif p.kind == "loadout_out":
            out.append(f"{p.node} loaded, leaving")
        elif p.kind == "siding" and p.link in ends:
            towards = ends[p.link][1] if p.direction > 0 else ends[p.link][0]
            out.append(f"{p.link} (middle, towards {towards})")
        elif p.kind == "siding":
            out.append(f"{p.link} (middle)")
        elif p.kind == "dummy":
            mine = per_link[p.link]  # made in order from the link's `from` end
            out.append(f"{p.link} ({mine.index(i) + 1}/{len(mine) + 1} of the way)")
        else:
            out.append(p.node or p.id)
    return out


def thin_labels(
    points: Sequence[tuple[float, float]],
    must: Sequence[bool],
    dx: float,
    dy: float,
) -> list[bool]:
    """Which labelled points (x, y) keep their label, so that labels do not pile up
    (trains leaving a load-out one after another): every `must` point keeps its label;
    the others, in x order, only when no label kept so far is within `dx` along x and
    `dy` along y of them."""
    keep = list(must)
    kept = [p for p, m in zip(points, must, strict=True) if m]
    for i in sorted(range(len(points)), key=lambda i: points[i][0]):
        if must[i]:
            continue
        x, y = points[i]
        if all(abs(x - kx) >= dx or abs(y - ky) >= dy for kx, ky in kept):
            keep[i] = True
            kept.append((x, y))
    return keep
