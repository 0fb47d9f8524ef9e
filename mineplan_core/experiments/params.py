"""The varied parameters of an experiment: `--vary` specs, checked against the base.

A spec is `WHAT=V1,V2,...` (or an integer range `A..B`), where WHAT is one of

    link:<link>.capacity       trains at once on a link (same direction), integer >= 1
    link:<link>.run_min        run time in minutes, both directions
    node:<station>.tracks      trains a station holds, integer >= 1
    node:<load-out>.loading_min    loading time in minutes
    node:<load-out>.loop_capacity  trains a load-out loop holds, integer >= 1
    trains.count               number of trains (extra trains repeat the base routes)
    trains.interval            minutes between successive departures
    siding:<A>-<B>             number of passing sidings between adjacent nodes A and B
    time_step                  the model's time step in minutes

Every value is applied alone to the base and validated when the spec is parsed, so a
bad spec or value fails at once with one line naming the problem (`VaryError`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

from ..model.scenario import Scenario, ScenarioError, parse_scenario

FIELDS = {
    "link": {"capacity": int, "run_min": float},
    "node": {"tracks": int, "loading_min": float, "loop_capacity": int},
    "trains": {"count": int, "interval": float},
    "siding": {"count": int},
    "time_step": {"time_step_min": float},
}
NODE_KINDS = {"tracks": "station", "loading_min": "loadout", "loop_capacity": "loadout"}
#: the most variants one sweep runs (each is a whole solve); checked before any is built
MAX_VARIANTS = 1000


class VaryError(ValueError):
    """A `--vary` spec that cannot be used; the message is one line naming the problem."""


@dataclass(frozen=True)
class Parameter:
    """One varied parameter: what it changes and the values it takes."""

    kind: str  # link | node | trains | siding | time_step
    target: str  # link id, node id, "A-B" node pair, or ""
    field: str
    values: tuple[float | int, ...]
    ends: tuple[str, str] | None = None  # the two nodes of a siding parameter

    @property
    def label(self) -> str:
        """The spec without its values, e.g. `link:B-G-loop.capacity` (a column name)."""
        if self.kind in ("link", "node"):
            return f"{self.kind}:{self.target}.{self.field}"
        if self.kind == "siding":
            return f"siding:{self.target}"
        return "trains." + self.field if self.kind == "trains" else "time_step"

    @property
    def spec(self) -> str:
        return f"{self.label}={','.join(f'{v:g}' for v in self.values)}"

    def to_dict(self) -> dict:
        """A JSON-ready form (for the store); `from_dict` reads it back."""
        return {
            "label": self.label,
            "kind": self.kind,
            "target": self.target,
            "field": self.field,
            "values": list(self.values),
            "ends": list(self.ends) if self.ends else None,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Parameter:
        ends = tuple(d["ends"]) if d.get("ends") else None
        return cls(d["kind"], d["target"], d["field"], tuple(d["values"]), ends)

    def apply(self, data: dict, value: float | int) -> None:
        """Set this parameter to `value` in a scenario dict (in place)."""
        if self.kind == "link":
            link = next(x for x in data["links"] if x["id"] == self.target)
            link[self.field] = value
            if self.field == "run_min" and link.get("run_min_back") is not None:
                link["run_min_back"] = value
        elif self.kind == "node":
            next(n for n in data["nodes"] if n["id"] == self.target)[self.field] = value
        elif self.kind == "time_step":
            data["time_step_min"] = value
        elif self.field == "count" and self.kind == "trains":
            _set_train_count(data, int(value))
        elif self.kind == "trains":
            _set_interval(data, float(value))
        else:
            _set_sidings(data, *self.ends, int(value))


def parse_vary(spec: str, base: Scenario) -> Parameter:
    """Parse and check one `--vary` spec against the base scenario; raise `VaryError`."""
    what, eq, raw = spec.partition("=")
    what = what.strip()
    if not eq or not raw.strip():
        raise VaryError(f"--vary {spec!r}: expected WHAT=V1,V2,... (e.g. link:A-B.capacity=1,2)")
    kind, target, fld, ends = _what(what, base, spec)
    _count(spec)  # an empty or huge range is refused before its values are built
    cast = FIELDS[kind][fld]
    values = tuple(_values(raw, cast, spec))
    if len(set(values)) != len(values):
        raise VaryError(f"--vary {spec!r}: a value is listed twice")
    param = Parameter(kind, target, fld, values, ends)
    data = scenario_dict(base)
    for value in values:
        trial = copy.deepcopy(data)
        try:
            param.apply(trial, value)
            parse_scenario(trial)
        except ScenarioError as exc:
            raise VaryError(f"--vary {spec!r}: value {value:g} gives {exc.problems[0]}") from exc
    return param


def parse_varies(specs: list[str], base: Scenario) -> list[Parameter]:
    """Parse one or two specs; the same parameter may not be varied twice."""
    if not 1 <= len(specs) <= 2:
        raise VaryError("an experiment varies one or two parameters (give --vary once or twice)")
    counts = [_count(s) for s in specs]  # before any value is tried on the base
    if _product(counts) > MAX_VARIANTS:
        raise VaryError(
            f"--vary: {' x '.join(map(str, counts))} = {_product(counts)} variants; a sweep "
            f"runs at most {MAX_VARIANTS} (vary fewer values)"
        )
    params = [parse_vary(s, base) for s in specs]
    if len({p.label for p in params}) != len(params):
        raise VaryError(f"--vary: {params[0].label} is varied twice")
    return params


def _product(counts: list[int]) -> int:
    out = 1
    for c in counts:
        out *= c
    return out


def _count(spec: str) -> int:
    """How many values a spec lists, counted without building them (ranges included);
    `VaryError` for a range that is empty or alone larger than a sweep may be."""
    _, _, raw = spec.partition("=")
    n = 0
    for item in (x.strip() for x in raw.split(",")):
        lo, dots, hi = item.partition("..")
        try:
            size = int(hi) - int(lo) + 1 if dots else 1
        except ValueError:
            size = 1  # not a range of whole numbers: `_values` names the problem
        if size < 1:
            raise VaryError(f"--vary {spec!r}: the range {item} is empty (A..B needs A <= B)")
        n += size
    if n > MAX_VARIANTS:
        raise VaryError(
            f"--vary {spec!r}: {n} values, so {n} variants; a sweep runs at most "
            f"{MAX_VARIANTS} (vary fewer values)"
        )
    return n


def scenario_dict(scenario: Scenario) -> dict:
    return scenario.model_dump(mode="json", by_alias=True, exclude_none=True)


def _what(what: str, base: Scenario, spec: str) -> tuple[str, str, str, tuple | None]:
    bad = f"--vary {spec!r}"
    if what in ("time_step", "time_step_min"):
        return "time_step", "", "time_step_min", None
    if what.startswith("trains."):
        fld = what.removeprefix("trains.")
        if fld not in FIELDS["trains"]:
            raise VaryError(f"{bad}: trains.{fld} is not variable (use trains.count/interval)")
        return "trains", "", fld, None
    kind, colon, rest = what.partition(":")
    if not colon or kind not in ("link", "node", "siding"):
        raise VaryError(
            f"{bad}: unknown parameter {what!r} (link:ID.FIELD, node:ID.FIELD, siding:A-B, "
            "trains.count, trains.interval, time_step)"
        )
    if kind == "siding":
        return "siding", rest, "count", _pair(rest, base, bad)
    target, dot, fld = rest.rpartition(".")
    if not dot or not target:
        raise VaryError(f"{bad}: expected {kind}:ID.FIELD")
    if fld not in FIELDS[kind]:
        raise VaryError(f"{bad}: {kind} field {fld!r} is not variable ({', '.join(FIELDS[kind])})")
    ids = {x.id: x for x in (base.links if kind == "link" else base.nodes)}
    if target not in ids:
        raise VaryError(f"{bad}: unknown {kind} {target!r} (known: {', '.join(ids)})")
    if kind == "node" and ids[target].kind != NODE_KINDS[fld]:
        raise VaryError(f"{bad}: {fld} applies to {NODE_KINDS[fld]} nodes; {target!r} is not one")
    return kind, target, fld, None


def _pair(text: str, base: Scenario, bad: str) -> tuple[str, str]:
    """Split 'A-B' into two node ids (ids may contain '-'); they must be adjacent."""
    nodes = {n.id for n in base.nodes}
    cuts = [
        (text[:i], text[i + 1 :])
        for i, ch in enumerate(text)
        if ch == "-" and text[:i] in nodes and text[i + 1 :] in nodes
    ]
    if len(cuts) != 1:
        why = "is ambiguous" if cuts else "is not two node ids joined by '-'"
        raise VaryError(f"{bad}: siding:{text} {why}")
    a, z = cuts[0]
    if not any({x.from_, x.to} == {a, z} and x.kind == "main" for x in base.links):
        raise VaryError(f"{bad}: {a} and {z} are not adjacent (no main link joins them)")
    return a, z


def _values(raw: str, cast, spec: str) -> list[float | int]:
    out: list[float | int] = []
    for item in (x.strip() for x in raw.split(",")):
        try:
            if ".." in item and cast is int:
                lo, hi = (int(x) for x in item.split(".."))
                out.extend(range(lo, hi + 1))
                continue
            number = float(item)
        except ValueError:
            raise VaryError(f"--vary {spec!r}: {item!r} is not a number") from None
        if cast is int and not number.is_integer():
            raise VaryError(f"--vary {spec!r}: {item!r} must be a whole number")
        out.append(int(number) if cast is int else number)
    return out


def _set_train_count(data: dict, count: int) -> None:
    """Keep the first `count` trains; beyond the base, repeat routes at the mean interval."""
    if count < 1:
        raise ScenarioError(["trains.count: needs at least one train"])
    base = data["trains"]
    if not base:
        raise ScenarioError(["trains: the base scenario has no train to repeat"])
    departs = [t["depart_min"] for t in base]
    step = (max(departs) - min(departs)) / (len(base) - 1) if len(base) > 1 else 0.0
    step = step or data.get("time_step_min", 5)
    trains = [dict(t) for t in base[:count]]
    for k in range(len(base), count):
        model = base[k % len(base)]
        extra = dict(model, id=f"{model['id']}-{k // len(base) + 1}")
        extra["depart_min"] = max(departs) + (k - len(base) + 1) * step
        trains.append(extra)
    data["trains"] = trains


def _set_interval(data: dict, interval: float) -> None:
    """Departures every `interval` minutes from the first one, in departure order."""
    trains = sorted(data["trains"], key=lambda t: t["depart_min"])
    first = trains[0]["depart_min"] if trains else 0.0
    for j, t in enumerate(trains):
        t["depart_min"] = first + j * interval


def _set_sidings(data: dict, a: str, z: str, count: int) -> None:
    """Make exactly `count` passing sidings between a and z (removing or adding loops).

    An added siding copies an existing siding there, else the main link's run times,
    with capacity 1; possessions of removed sidings go with them.
    """
    if count < 0:
        raise ScenarioError([f"siding:{a}-{z}: the number of sidings cannot be negative"])
    links = data["links"]
    between = [x for x in links if {x["from"], x["to"]} == {a, z} and x["kind"] == "siding"]
    main = next(x for x in links if {x["from"], x["to"]} == {a, z} and x["kind"] == "main")
    removed = {x["id"] for x in between[count:]}
    data["links"] = [x for x in links if x["id"] not in removed]
    data["possessions"] = [p for p in data.get("possessions", []) if p["link"] not in removed]
    taken = {x["id"] for x in data["links"]}
    model = between[0] if between else {**main, "capacity": 1}
    for _ in range(len(between), count):
        n = 1
        while (new_id := f"{a}-{z}-loop" + (str(n) if n > 1 else "")) in taken:
            n += 1
        taken.add(new_id)
        data["links"].append({**model, "id": new_id, "kind": "siding"})


def suggestions(s: Scenario) -> dict[str, str]:
    """What a user may vary in `s`: description -> spec with valid suggested values.

    The headline what-ifs (passing sidings, siding capacity, load-outs) come first;
    suggested values that would make the scenario invalid are left out.
    """
    sidings: dict[frozenset, int] = {}
    for x in s.links:
        if x.kind == "siding":
            key = frozenset((x.from_, x.to))
            sidings[key] = sidings.get(key, 0) + 1
    raw: dict[str, tuple[str, list]] = {}
    for x in s.links:
        if x.kind == "main":
            n = sidings.get(frozenset((x.from_, x.to)), 0)
            raw[f"Passing sidings {x.from_}–{x.to}"] = (
                f"siding:{x.from_}-{x.to}",
                list(range(max(0, n - 1), n + 3)),
            )
    for x in s.links:
        if x.kind == "siding":
            raw[f"Capacity of {x.id}"] = (f"link:{x.id}.capacity", [1, 2, 3])
    for n in s.nodes:
        if n.kind == "loadout":
            lm = n.loading_min
            raw[f"Loading time at {n.id} (min)"] = (
                f"node:{n.id}.loading_min",
                [lm, lm * 1.5, lm * 2],
            )
            raw[f"Loop capacity at {n.id}"] = (f"node:{n.id}.loop_capacity", [1, 2, 3])
    k = len(s.trains)
    raw["Number of trains"] = ("trains.count", list(range(max(1, k - 1), k + 4)))
    raw["Departure interval (min)"] = ("trains.interval", [0, 5, 10, 15, 20])
    for n in s.nodes:
        if n.kind == "station":
            tracks = list(range(max(1, n.tracks - 1), n.tracks + 2))
            raw[f"Tracks at {n.id}"] = (f"node:{n.id}.tracks", tracks)
    for x in s.links:
        if x.kind != "siding":
            raw[f"Capacity of {x.id}"] = (f"link:{x.id}.capacity", [1, 2, 3])
        raw[f"Run time on {x.id} (min)"] = (
            f"link:{x.id}.run_min",
            [x.run_min * f for f in (0.8, 1, 1.2)],
        )
    raw["Time step (min)"] = ("time_step", [s.time_step_min / 2, s.time_step_min])
    out = {}
    for label, (what, values) in raw.items():
        ok = [v for v in values if _valid(f"{what}={v:g}", s)]
        if ok:
            out[label] = f"{what}={','.join(f'{v:g}' for v in ok)}"
    return out


def _valid(spec: str, s: Scenario) -> bool:
    try:
        parse_vary(spec, s)
    except VaryError:
        return False
    return True
