"""Railways nobody here designed: hypothesis strategies for the property tests.

Four shapes, each with random sizes, run times, capacities, steps and horizons
(often not a multiple of the step), possessions and trains:

* `line`: stations and junctions in a row; some sections doubled by a passing
  siding between the same two nodes, the end sections included;
* `double`: two parallel tracks between two stations, joined by crossovers;
* `branches`: a trunk with spurs to several load-outs, a siding here and there;
* `mixed`: a line whose middle is doubled with crossovers and whose ends carry
  load-outs on spurs.

Every railway is connected, so every stop is reachable; what the strategies
draw is a scenario *dict* (the file format), to be parsed by the test.
"""

from __future__ import annotations

from hypothesis import strategies as st

SHAPES = ("line", "double", "branches", "mixed")


class _Build:
    def __init__(self, draw):
        self.draw = draw
        self.nodes: list[dict] = []
        self.links: list[dict] = []

    def station(self, nid: str) -> str:
        tracks = self.draw(st.integers(1, 3))
        self.nodes.append({"id": nid, "kind": "station", "tracks": tracks,
                           "km": float(len(self.nodes))})  # fmt: skip
        return nid

    def junction(self, nid: str) -> str:
        self.nodes.append({"id": nid, "kind": "junction", "km": float(len(self.nodes))})
        return nid

    def loadout(self, nid: str) -> str:
        self.nodes.append({
            "id": nid, "kind": "loadout", "km": float(len(self.nodes)),
            "loading_min": float(self.draw(st.integers(1, 10))),
            "loop_capacity": self.draw(st.integers(1, 2)),
        })  # fmt: skip
        return nid

    def stop_or_pass(self, nid: str) -> str:
        return self.station(nid) if self.draw(st.booleans()) else self.junction(nid)

    def link(self, a: str, z: str, kind: str = "main", lid: str | None = None) -> None:
        run = float(self.draw(st.integers(1, 15)))
        back = self.draw(st.one_of(st.none(), st.integers(1, 15).map(float)))
        capacity = self.draw(st.sampled_from([1, 1, 1, 2, 3])) if kind != "crossover" else 1
        self.links.append({
            "id": lid or f"{a}-{z}" + ("-loop" if kind == "siding" else ""),
            "from": a, "to": z, "kind": kind, "capacity": capacity,
            "run_min": run, "run_min_back": back,
        })  # fmt: skip

    def maybe_siding(self, a: str, z: str) -> None:
        if self.draw(st.booleans()):
            self.link(a, z, "siding")


def _line(b: _Build) -> None:
    n = b.draw(st.integers(2, 4))
    names = [b.station("S0")] + [b.stop_or_pass(f"N{i}") for i in range(1, n)]
    names.append(b.station(f"S{n}"))
    for a, z in zip(names, names[1:], strict=False):
        b.link(a, z)
        b.maybe_siding(a, z)
    if b.draw(st.booleans()):
        b.link(names[-2], b.loadout("G1"))


def _double(b: _Build) -> None:
    n = b.draw(st.integers(1, 3))
    left, right = b.station("L"), b.station("R")
    tops = [b.junction(f"A{i}") for i in range(1, n + 1)]
    bottoms = [b.junction(f"B{i}") for i in range(1, n + 1)]
    for track in (tops, bottoms):
        for a, z in zip([left, *track], [*track, right], strict=False):
            b.link(a, z)
    for i in range(n):
        if i == 0 or b.draw(st.booleans()):
            b.link(tops[i], bottoms[i], "crossover", f"X{i + 1}")


def _branches(b: _Build) -> None:
    n = b.draw(st.integers(2, 4))
    trunk = [b.station("S0")] + [b.junction(f"J{i}") for i in range(1, n)] + [b.station("S9")]
    for a, z in zip(trunk, trunk[1:], strict=False):
        b.link(a, z)
        b.maybe_siding(a, z)
    spurs = b.draw(st.integers(1, min(3, n - 1)))
    for k in range(spurs):
        b.link(trunk[1 + k], b.loadout(f"G{k + 1}"))


def _mixed(b: _Build) -> None:
    a, m1, m2, z = b.station("A"), b.junction("M1"), b.junction("M2"), b.station("Z")
    u, d = b.junction("U"), b.junction("D")
    b.link(a, m1)
    b.link(m1, u)
    b.link(m1, d)
    b.link(u, m2)
    b.link(d, m2)
    b.link(u, d, "crossover", "UD")
    b.link(m2, z)
    b.maybe_siding(m2, z)
    b.link(a, b.loadout("GA"))
    if b.draw(st.booleans()):
        b.link(z, b.loadout("GZ"))


@st.composite
def train_classes(draw, links: list[dict]) -> list[dict]:
    """One or two train classes: a run factor (faster or slower than the links' own
    times), sometimes a link of their own (a climb), a loading factor, a delay weight."""
    classes = []
    for k in range(draw(st.integers(1, 2))):
        own = []
        if links and draw(st.booleans()):
            link = draw(st.sampled_from(links))
            back = draw(st.one_of(st.none(), st.integers(1, 20).map(float)))
            own.append({"link": link["id"], "run_min": float(draw(st.integers(1, 20))),
                        "run_min_back": back})  # fmt: skip
        classes.append({
            "id": f"C{k + 1}",
            "run_factor": draw(st.sampled_from([0.5, 1.0, 1.4, 2.0])),
            "loading_factor": draw(st.sampled_from([0.5, 1.0, 1.5])),
            "delay_weight": draw(st.sampled_from([1.0, 2.0, 0.5])),
            "links": own,
        })  # fmt: skip
    return classes


def _with_classes(draw, data: dict) -> dict:
    """`data` with train classes, per-train classes and priorities, and holds (an
    earliest departure, a dwell) at some intermediate stops."""
    classes = draw(train_classes(data["links"]))
    horizon = int(data["horizon_min"])
    for t in data["trains"]:
        t["class"] = draw(st.sampled_from([None, *[c["id"] for c in classes]]))
        t["priority"] = draw(st.sampled_from([1.0, 1.0, 2.0, 0.5]))
        for j in range(len(t["stops"]) - 1):  # the last stop holds nothing
            if draw(st.booleans()):
                earliest = draw(st.one_of(st.none(), st.integers(0, horizon).map(float)))
                dwell = float(draw(st.integers(0, 10)))
                t["stops"][j] = {"node": t["stops"][j], "earliest_min": earliest,
                                 "dwell_min": dwell}  # fmt: skip
    return {**data, "name": data["name"] + " with classes", "train_classes": classes}


@st.composite
def railways(
    draw, max_trains: int = 4, shapes: tuple[str, ...] = SHAPES, classes: bool = False
) -> dict:
    """A scenario dict on a railway of one of the shapes, with trains and possessions;
    with `classes`, also train classes, priorities and holds at intermediate stops."""
    b = _Build(draw)
    shape = draw(st.sampled_from(shapes))
    {"line": _line, "double": _double, "branches": _branches, "mixed": _mixed}[shape](b)
    step = draw(st.sampled_from([1, 2, 3, 4, 5]))
    horizon = float(draw(st.integers(4 * step, 90)))
    stand = [n["id"] for n in b.nodes if n["kind"] != "junction"]
    trains = []
    for k in range(draw(st.integers(1, max_trains))):
        start = draw(st.sampled_from(stand))
        stops, here = [], start
        for _ in range(draw(st.integers(1, 3))):
            nxt = draw(st.sampled_from([p for p in stand if p != here]))
            stops.append(nxt)
            here = nxt
        depart = float(draw(st.integers(0, int(horizon // 2))))
        trains.append({"id": f"T{k + 1}", "depart_node": start, "depart_min": depart,
                       "stops": stops})  # fmt: skip
    possessions = []
    for _ in range(draw(st.integers(0, 2))):
        link = draw(st.sampled_from(b.links))["id"]
        lo = float(draw(st.integers(0, int(horizon))))
        possessions.append({"link": link, "start_min": lo,
                            "end_min": lo + draw(st.integers(1, 30))})  # fmt: skip
    data = {
        "name": f"generated {shape}",
        "time_step_min": float(step),
        "horizon_min": horizon,
        "nodes": b.nodes,
        "links": b.links,
        "trains": trains,
        "possessions": possessions,
        "solver": {"time_limit_s": 5, "threads": 1, "parallel": False},
    }
    return _with_classes(draw, data) if classes else data


@st.composite
def disturbances(draw, data: dict) -> list[dict]:
    """A disturbance file (JSON list) for a scenario dict drawn by `railways`: late
    departures, holds, slow runs and loadings, link closures and random rates."""
    horizon = int(data["horizon_min"])
    trains = [t["id"] for t in data["trains"]]
    links = [x["id"] for x in data["links"]]
    loadouts = [n["id"] for n in data["nodes"] if n["kind"] == "loadout"]
    minutes = st.integers(1, 15).map(float)
    at = st.integers(0, horizon).map(float)
    kinds = [
        st.builds(lambda t, m: {"type": "late_departure", "train": t, "minutes": m},
                  st.sampled_from(trains), minutes),
        st.builds(lambda t, a, m: {"type": "hold", "train": t, "at_min": a, "minutes": m},
                  st.sampled_from(trains), at, minutes),
        st.builds(lambda t, x, m: {"type": "slow_run", "train": t, "link": x, "extra_min": m},
                  st.sampled_from(trains), st.sampled_from(links), minutes),
        st.builds(lambda x, a, m: {"type": "close_link", "link": x, "start_min": a,
                                   "end_min": a + m}, st.sampled_from(links), at, minutes),
        st.builds(lambda r: {"type": "random", "late_departure": r, "slow_run": r,
                             "slow_loading": r, "close_link": r},
                  st.sampled_from([0.3, 1.0])),
    ]  # fmt: skip
    if loadouts:
        kinds.append(
            st.builds(lambda g, a, m: {"type": "slow_loading", "node": g, "at_min": a,
                                       "extra_min": m}, st.sampled_from(loadouts), at, minutes)
        )  # fmt: skip
    return draw(st.lists(st.one_of(kinds), max_size=5))
