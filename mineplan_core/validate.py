"""The independent validator: replay a timetable against its scenario.

This is the planner's "second opinion". It reads a schedule (one row per
occupation, columns `SCHEDULE_COLUMNS`) and lists every rule it breaks, using
nothing but the scenario models: no time-space network, no formulation, no
solver. Rules and the meaning of time follow the planner's model:

* a run occupies its link during [start, end) (half-open); so does a load row
  the load-out's loader, and a possession its link;
* a train *visits* a node from arrival to departure, the closed interval
  [arrive, depart]; a pass-through is the single instant [t, t]. Its first visit
  starts at its first row's start, its last visit ends at its last row's end;
* legs depart_node -> stops[0] -> stops[1] ...; a leg arriving at a load-out
  ends on arrival, the next leg queues (`wait`), loads (`load`) and leaves.

A violation naming several trains joins their ids with commas in `train`.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path

import pandas as pd

from .scenario import Node, Scenario

SCHEDULE_COLUMNS = [
    "train",
    "leg",
    "seq",
    "resource",
    "from_node",
    "to_node",
    "start_min",
    "end_min",
    "activity",
]
ACTIVITIES = ("run", "wait", "load")
TOL = 1e-6  # minutes; durations and gaps within this are treated as exact
_DECIMALS = 6  # times are rounded to this many decimals before overlap tests

_STRING_COLUMNS = ["train", "resource", "from_node", "to_node", "activity"]
_NUMBER_COLUMNS = ["leg", "seq", "start_min", "end_min"]


@dataclass(frozen=True)
class Violation:
    """One broken rule: what, which train(s), where, when, and a plain sentence."""

    kind: str
    train: str
    resource: str
    start_min: float
    end_min: float
    message: str


@dataclass
class ValidationReport:
    """Every violation found in a schedule, ordered by time."""

    violations: list[Violation] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when the schedule breaks no rule."""
        return not self.violations

    def summary(self) -> str:
        """One line of counts per kind, then one line per violation."""
        if self.ok:
            return "valid: no violations"
        n = len(self.violations)
        counts = Counter(v.kind for v in self.violations)
        head = ", ".join(f"{c} {kind}" for kind, c in sorted(counts.items()))
        lines = [f"{n} violation{'s' if n > 1 else ''}: {head}"]
        lines += [f"- {v.message}" for v in self.violations]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """A JSON-ready dict: {"ok": bool, "violations": [...]}."""
        return {"ok": self.ok, "violations": [asdict(v) for v in self.violations]}


@dataclass(frozen=True)
class _Row:
    """One schedule row, cleaned up."""

    train: str
    leg: int
    seq: int
    resource: str
    from_node: str
    to_node: str
    start: float
    end: float
    activity: str


def _t(x: float) -> str:
    """A time for a message: 12.0 -> '12', 12.5 -> '12.5'."""
    return f"{x:g}"


def _span(lo: float, hi: float) -> str:
    """'at 5 min' for an instant, 'during 5-10 min' for a period."""
    return f"at {_t(lo)} min" if lo == hi else f"during {_t(lo)}-{_t(hi)} min"


def _names(trains: list[str]) -> str:
    """'A', 'A and B', or 'A, B and C'."""
    return trains[0] if len(trains) == 1 else ", ".join(trains[:-1]) + " and " + trains[-1]


def check_columns(schedule: pd.DataFrame) -> None:
    """Raise a ValueError naming every required column the schedule lacks."""
    missing = [c for c in SCHEDULE_COLUMNS if c not in schedule.columns]
    if missing:
        raise ValueError(
            f"schedule is missing column(s) {', '.join(missing)}; "
            f"expected {','.join(SCHEDULE_COLUMNS)}"
        )


def _rows(schedule: pd.DataFrame) -> list[_Row]:
    """Rows of a schedule with typed fields; ValueError on non-numeric numbers."""
    check_columns(schedule)
    df = schedule[SCHEDULE_COLUMNS].copy()
    for col in _NUMBER_COLUMNS:
        values = pd.to_numeric(df[col], errors="coerce")
        bad = values.isna()
        if col in ("leg", "seq"):
            bad |= values.notna() & (values != values.round())
        if bad.any():
            where = ", ".join(str(i) for i in df.index[bad][:5])
            raise ValueError(f"schedule column {col} has non-numeric or bad values (rows {where})")
        df[col] = values
    for col in _STRING_COLUMNS:
        df[col] = df[col].fillna("").astype(str).str.strip()
    df["start_min"] = df["start_min"].astype(float).round(_DECIMALS)
    df["end_min"] = df["end_min"].astype(float).round(_DECIMALS)
    return [
        _Row(r[0], int(r[1]), int(r[2]), r[3], r[4], r[5], float(r[6]), float(r[7]), r[8])
        for r in df.itertuples(index=False, name=None)
    ]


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


class _Validator:
    """Holds the scenario lookups and collects violations while checking."""

    def __init__(self, scenario: Scenario):
        """Index the scenario's nodes, links, trains and possessions by id."""
        self.s = scenario
        self.nodes: dict[str, Node] = {n.id: n for n in scenario.nodes}
        self.links = {link.id: link for link in scenario.links}
        self.trains = {t.id: t for t in scenario.trains}
        self.out: list[Violation] = []
        # occupations gathered for the resource checks
        self.runs: dict[str, list[tuple[float, float, int, str]]] = defaultdict(list)
        self.loads: dict[str, list[tuple[float, float, str]]] = defaultdict(list)
        self.visits: dict[str, list[tuple[float, float, str]]] = defaultdict(list)

    def add(self, kind: str, train: str, resource: str, start: float, end: float, msg: str):
        """Record one violation."""
        self.out.append(Violation(kind, train, resource, start, end, msg))

    # ---- single rows -------------------------------------------------------------

    def check_row(self, r: _Row) -> None:
        """Activity, resource, path ends and durations of one row; gather occupations."""
        when = f"{_t(r.start)}-{_t(r.end)} min"
        if r.end < r.start:
            self.add(
                "negative_duration", r.train, r.resource, r.start, r.end,
                f"Train {r.train} has a {r.activity} row on {r.resource} that ends before "
                f"it starts ({when}).",
            )  # fmt: skip
        if r.activity not in ACTIVITIES:
            self.add(
                "bad_activity", r.train, r.resource, r.start, r.end,
                f"Train {r.train} has unknown activity {r.activity!r} on {r.resource} at "
                f"{when}; expected one of {', '.join(ACTIVITIES)}.",
            )  # fmt: skip
            return
        if r.activity == "run":
            self._check_run(r, when)
        else:
            self._check_stand(r, when)

    def _check_run(self, r: _Row, when: str) -> None:
        """A run row: a known link, between its two ends, no faster than its run time."""
        link = self.links.get(r.resource)
        if link is None:
            self.add(
                "unknown_resource", r.train, r.resource, r.start, r.end,
                f"Train {r.train} runs on {r.resource!r} at {when}, which is not a link "
                "of the scenario.",
            )  # fmt: skip
            return
        cut_off = not r.to_node and r.end >= self.s.horizon_min - TOL
        if cut_off and r.from_node in (link.from_, link.to):
            # still on the link when the horizon ends: direction from where it entered
            direction = 1 if r.from_node == link.from_ else -1
            self.runs[link.id].append((r.start, r.end, direction, r.train))
            return
        if (r.from_node, r.to_node) == (link.from_, link.to):
            need, direction = link.run_min, 1
        elif (r.from_node, r.to_node) == (link.to, link.from_):
            need, direction = link.back_min, -1
        else:
            self.add(
                "not_a_link_path", r.train, r.resource, r.start, r.end,
                f"Train {r.train} runs on link {link.id} from {r.from_node} to {r.to_node} "
                f"at {when}, but the link joins {link.from_} and {link.to}.",
            )  # fmt: skip
            self.runs[link.id].append((r.start, r.end, 0, r.train))  # still on the link
            return
        if r.end - r.start < need - TOL:
            self.add(
                "run_too_short", r.train, r.resource, r.start, r.end,
                f"Train {r.train} runs {r.from_node} to {r.to_node} on link {link.id} in "
                f"{_t(r.end - r.start)} min ({when}); it takes at least {_t(need)} min.",
            )  # fmt: skip
        self.runs[link.id].append((r.start, r.end, direction, r.train))

    def _check_stand(self, r: _Row, when: str) -> None:
        """A wait or load row: a known node, standing still, loads only at load-outs."""
        node = self.nodes.get(r.resource)
        what = "waits" if r.activity == "wait" else "loads"
        if node is None:
            self.add(
                "unknown_resource", r.train, r.resource, r.start, r.end,
                f"Train {r.train} {what} at {r.resource!r} at {when}, which is not a node "
                "of the scenario.",
            )  # fmt: skip
            return
        if r.from_node != r.resource or r.to_node != r.resource:
            self.add(
                "not_a_link_path", r.train, r.resource, r.start, r.end,
                f"Train {r.train} {what} at {r.resource} at {when} but the row says it goes "
                f"from {r.from_node} to {r.to_node}.",
            )  # fmt: skip
        if r.activity == "wait" and node.kind == "junction":
            self.add(
                "bad_activity", r.train, r.resource, r.start, r.end,
                f"Train {r.train} waits at junction {node.id} at {when}; trains cannot "
                "stand at a junction.",
            )  # fmt: skip
        if r.activity != "load":
            return
        if node.kind != "loadout":
            self.add(
                "load_outside_loadout", r.train, r.resource, r.start, r.end,
                f"Train {r.train} loads at {node.kind} {node.id} at {when}, which is not "
                "a load-out.",
            )  # fmt: skip
            return
        if r.end - r.start < node.loading_min - TOL:
            self.add(
                "load_too_short", r.train, r.resource, r.start, r.end,
                f"Train {r.train} loads at {node.id} for {_t(r.end - r.start)} min "
                f"({when}); loading takes {_t(node.loading_min)} min.",
            )  # fmt: skip
        self.loads[node.id].append((r.start, r.end, r.train))

    # ---- one train's sequence ----------------------------------------------------

    def check_train(self, train_id: str, rows: list[_Row]) -> None:
        """Row-by-row continuity, leg structure and the visits of one train."""
        rows = sorted(rows, key=lambda r: (r.leg, r.seq))
        train = self.trains.get(train_id)
        if train is None:
            self.add(
                "unknown_train", train_id, rows[0].resource, rows[0].start, rows[-1].end,
                f"Train {train_id} is in the schedule ({len(rows)} row(s)) but not in the "
                "scenario.",
            )  # fmt: skip
        for r in rows:
            self.check_row(r)
        for a, b in zip(rows, rows[1:], strict=False):
            if b.start != a.end:
                lo, hi = min(a.end, b.start), max(a.end, b.start)
                self.add(
                    "time_gap", train_id, a.to_node, lo, hi,
                    f"Train {train_id}'s row on {a.resource} ends at {_t(a.end)} min but "
                    f"its next row on {b.resource} starts at {_t(b.start)} min.",
                )  # fmt: skip
            # a leg boundary's continuity is judged by the leg check (legs_out_of_order)
            boundary = train is not None and 1 <= a.leg < b.leg == a.leg + 1 <= len(train.stops)
            if a.to_node != b.from_node and not boundary:
                self.add(
                    "not_a_link_path", train_id, b.resource, a.end, b.start,
                    f"Train {train_id}'s row on {a.resource} ends at {a.to_node} at "
                    f"{_t(a.end)} min but its next row on {b.resource} starts at "
                    f"{b.from_node}.",
                )  # fmt: skip
        if train is not None:
            self._check_legs(train_id, rows)
        self._gather_visits(train_id, rows)

    def _check_legs(self, train_id: str, rows: list[_Row]) -> None:
        """Start place and time, leg numbering and ends, and loading between legs."""
        train = self.trains[train_id]
        first = rows[0]
        if first.start < train.depart_min - TOL:
            self.add(
                "early_departure", train_id, first.from_node, first.start, train.depart_min,
                f"Train {train_id} starts at {_t(first.start)} min at {first.from_node}, "
                f"before its departure time {_t(train.depart_min)} min.",
            )  # fmt: skip
        legs: dict[int, list[_Row]] = {}
        for r in rows:
            legs.setdefault(r.leg, []).append(r)
        numbers = list(legs)
        if numbers != list(range(1, len(numbers) + 1)) or numbers[-1] > len(train.stops):
            self.add(
                "legs_out_of_order", train_id, first.resource, first.start, rows[-1].end,
                f"Train {train_id} has legs {', '.join(map(str, numbers))}; expected "
                f"1, 2, ... up to its {len(train.stops)} stop(s).",
            )  # fmt: skip
        elif first.from_node != train.depart_node:
            self.add(
                "wrong_start", train_id, first.from_node, first.start, first.end,
                f"Train {train_id} starts at {first.from_node} at {_t(first.start)} min, "
                f"not at its departure node {train.depart_node}.",
            )  # fmt: skip
        for k, leg_rows in legs.items():
            seqs = [r.seq for r in leg_rows]
            if seqs != list(range(1, len(seqs) + 1)):
                self.add(
                    "legs_out_of_order", train_id, leg_rows[0].resource, leg_rows[0].start,
                    leg_rows[-1].end,
                    f"Train {train_id}'s leg {k} has seq numbers {', '.join(map(str, seqs))}; "
                    "expected 1, 2, 3, ...",
                )  # fmt: skip
            nxt = legs.get(k + 1)
            if nxt is not None and 1 <= k < len(train.stops):
                self._check_leg_boundary(train_id, k, leg_rows[-1], nxt[0])
            if k >= 2:
                self._check_loading(train_id, k, leg_rows)

    def _check_leg_boundary(self, train_id: str, k: int, last: _Row, nxt: _Row) -> None:
        """Leg k must end at stops[k-1], and leg k+1 must start where leg k ended."""
        stop = self.trains[train_id].stops[k - 1]
        if last.to_node != stop:
            self.add(
                "legs_out_of_order", train_id, last.to_node, last.end, nxt.start,
                f"Train {train_id}'s leg {k} ends at {last.to_node} at {_t(last.end)} min, "
                f"not at its stop {stop}, yet leg {k + 1} follows.",
            )  # fmt: skip
        if nxt.from_node != last.to_node:
            self.add(
                "legs_out_of_order", train_id, nxt.from_node, last.end, nxt.start,
                f"Train {train_id}'s leg {k + 1} starts at {nxt.from_node} at "
                f"{_t(nxt.start)} min, but leg {k} ended at {last.to_node}.",
            )  # fmt: skip

    def _check_loading(self, train_id: str, k: int, leg_rows: list[_Row]) -> None:
        """A leg k >= 2 starting at a load-out loads there before it runs away."""
        place = leg_rows[0].from_node
        node = self.nodes.get(place)
        if node is None or node.kind != "loadout":
            return
        for r in leg_rows:
            if r.activity == "load" and r.resource == place:
                return
            if r.activity == "run":
                self.add(
                    "missing_load", train_id, place, leg_rows[0].start, r.start,
                    f"Train {train_id}'s leg {k} leaves load-out {place} at {_t(r.start)} "
                    "min without loading there.",
                )  # fmt: skip
                return

    def _gather_visits(self, train_id: str, rows: list[_Row]) -> None:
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
                if r.to_node:  # empty: still on the link at the horizon's end
                    at(r.to_node, r.end, r.end, stay=False)
        for node, arrive, depart in visits:
            self.visits[node].append((arrive, depart, train_id))

    # ---- shared resources --------------------------------------------------------

    def check_links(self) -> None:
        """Opposing trains, capacity and possessions, link by link."""
        closed: dict[str, list[tuple[float, float]]] = defaultdict(list)
        for p in self.s.possessions:
            closed[p.link].append((p.start_min, p.end_min))
        for link_id, runs in self.runs.items():
            link = self.links[link_id]
            self._opposing(link_id, runs)
            if link.kind == "siding":
                groups = {"in either direction": [(s, e, t) for s, e, _, t in runs]}
            else:
                groups = {
                    f"from {a} to {b}": [(s, e, t) for s, e, d, t in runs if d == sign]
                    for sign, a, b in ((1, link.from_, link.to), (-1, link.to, link.from_))
                }
            for how, intervals in groups.items():
                for lo, hi, trains in _overloads(intervals, link.capacity, closed=False):
                    self.add(
                        "link_capacity", ",".join(trains), link_id, lo, hi,
                        f"{len(trains)} trains ({_names(trains)}) are on link {link_id} "
                        f"{how} {_span(lo, hi)}; its capacity is "
                        f"{link.capacity}.",
                    )  # fmt: skip
            for p_start, p_end in closed.get(link_id, []):
                for s, e, _, t in runs:
                    if s < p_end and e > p_start:
                        self.add(
                            "possession", t, link_id, max(s, p_start), min(e, p_end),
                            f"Train {t} runs on link {link_id} during {_t(s)}-{_t(e)} min, "
                            f"but the link is closed {_t(p_start)}-{_t(p_end)} min.",
                        )  # fmt: skip

    def _opposing(self, link_id: str, runs: list[tuple[float, float, int, str]]) -> None:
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
                    self.add(
                        "opposing_trains", ",".join(pair), link_id, lo, hi,
                        f"Trains {other} ({_t(s2)}-{_t(e2)} min) and {train} "
                        f"({_t(s)}-{_t(e)} min) are on link {link_id} in opposite directions "
                        f"{_span(lo, hi)}.",
                    )  # fmt: skip
            active[d].add(i)

    def check_nodes(self) -> None:
        """Station tracks, junctions, load-out loops and loaders."""
        for node_id, visits in self.visits.items():
            node = self.nodes.get(node_id)
            if node is None:
                continue  # reported as unknown_resource or not_a_link_path
            if node.kind == "station":
                kind, cap, what = "station_capacity", node.tracks, f"station {node_id}"
            elif node.kind == "junction":
                kind, cap, what = "junction_capacity", 1, f"junction {node_id}"
            else:
                kind, cap, what = "loop_capacity", node.loop_capacity, f"load-out {node_id}"
            for lo, hi, trains in _overloads(visits, cap, closed=True):
                self.add(
                    kind, ",".join(trains), node_id, lo, hi,
                    f"{len(trains)} trains ({_names(trains)}) are at {what} at once "
                    f"{_span(lo, hi)}; it holds {cap}.",
                )  # fmt: skip
        for node_id, loads in self.loads.items():
            for lo, hi, trains in _overloads(loads, 1, closed=False):
                self.add(
                    "loader_capacity", ",".join(trains), node_id, lo, hi,
                    f"Trains {_names(trains)} load at load-out {node_id} at the same time "
                    f"{_span(lo, hi)}; it loads one train at a time.",
                )  # fmt: skip


def validate(scenario: Scenario, schedule: pd.DataFrame) -> ValidationReport:
    """Replay `schedule` against `scenario` and report every violation found."""
    v = _Validator(scenario)
    by_train: dict[str, list[_Row]] = defaultdict(list)
    for r in _rows(schedule):
        by_train[r.train].append(r)
    for train_id, rows in by_train.items():
        v.check_train(train_id, rows)
    v.check_links()
    v.check_nodes()
    v.out.sort(key=lambda x: (x.start_min, x.end_min, x.kind, x.train, x.resource))
    return ValidationReport(v.out)


def read_schedule(schedule_csv: str | Path) -> pd.DataFrame:
    """Read a schedule CSV, keeping ids as text; ValueError if columns are missing."""
    df = pd.read_csv(
        schedule_csv,
        dtype={c: str for c in _STRING_COLUMNS},
        keep_default_na=False,
        skipinitialspace=True,
    )
    df.columns = [str(c).strip() for c in df.columns]
    check_columns(df)
    return df


def validate_file(scenario: Scenario, schedule_csv: str | Path) -> ValidationReport:
    """Validate a `schedule.csv` file against `scenario`."""
    return validate(scenario, read_schedule(schedule_csv))
