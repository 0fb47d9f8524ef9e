"""The scenario: the input file contract, validated on construction.

A scenario is one JSON file with the keys documented in the README. The pydantic
models below are the single source of truth for that format: `load_scenario`
parses it, `scenario_json_schema` exports it as JSON Schema, and every problem
in a file is reported as one `ScenarioError` naming each field and its problem.
"""

from __future__ import annotations

import json
import math
import unicodedata
from collections import deque
from functools import cached_property
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any, Literal, TypeVar

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    model_validator,
)

from .limits import LimitError, check_data, check_size, check_text

NodeKind = Literal["station", "junction", "loadout"]
LinkKind = Literal["main", "siding", "crossover"]
NonNegative = Annotated[float, Field(ge=0)]


#: what a spreadsheet reads as the start of a formula (OWASP, CSV injection)
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _clean_id(value: str, info: ValidationInfo | None) -> str:
    """One rule for every id and every reference to one, in every file MinePlan reads.

    Ids are compared exactly (the schedule CSV, the store, the movement authorities
    all carry them), so an id with edge spaces or a line break would name a
    different thing in a file that trims it: such ids are refused, not trimmed.
    An id is normalised to Unicode NFC, so one name typed in two forms (`Züg` with
    a precomposed or a combining umlaut) is one id; invisible format characters
    (zero-width spaces and joiners, bidirectional overrides: category Cf) would make
    two ids look alike, and an id that starts like a formula would run as one in a
    spreadsheet: both are refused. MinePlan's own scenarios (`internal` in the
    validation context: the online cycle's portals are `@T1`) may start with "@",
    which is also why no user's id can clash with them.
    """
    if value != value.strip():
        raise ValueError("must not start or end with spaces")
    if any(unicodedata.category(ch) == "Cc" for ch in value):
        raise ValueError("must not contain control characters such as a line break")
    invisible = [ch for ch in value if unicodedata.category(ch) == "Cf"]
    if invisible:
        raise ValueError(
            f"must not contain invisible format characters (U+{ord(invisible[0]):04X} "
            f"{unicodedata.name(invisible[0], 'format character')})"
        )
    internal = info is not None and bool((info.context or {}).get("internal"))
    if value.startswith(FORMULA_START) and not (internal and value.startswith("@")):
        raise ValueError(
            f"must not start with {value[0]!r}: a spreadsheet would read it as a formula"
        )
    return unicodedata.normalize("NFC", value)


def clean_id(value: str, field: str) -> str:
    """`value` as an id (see `_clean_id`), or ValueError naming `field`."""
    try:
        return _clean_id(value, None)
    except ValueError as exc:
        raise ValueError(f"{field}: {exc}") from None


#: an id of a node, link or train, or a reference to one
Id = Annotated[str, Field(min_length=1), AfterValidator(_clean_id)]


class ScenarioError(ValueError):
    """A scenario is invalid; `problems` lists every `field: problem` found."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("; ".join(problems))


M = TypeVar("M", bound=BaseModel)


def end_after_start(window: M) -> M:
    """An after-validator for a window model (a possession, a closure): `end_min` after
    `start_min`."""
    if window.end_min <= window.start_min:
        raise ValueError("end_min must be after start_min")
    return window


class _Frozen(BaseModel):
    # numbers must be finite: 1e400 and Infinity are typing mistakes, not horizons
    model_config = ConfigDict(
        frozen=True, extra="forbid", populate_by_name=True, allow_inf_nan=False
    )


class Node(_Frozen):
    """A physical place: a station (waiting on `tracks`), a junction or a load-out."""

    id: Id
    kind: NodeKind
    tracks: int = Field(default=1, ge=1, description="Trains a station holds at once.")
    loading_min: NonNegative = Field(default=0, description="Loading time at a load-out.")
    loop_capacity: int = Field(default=1, ge=1, description="Trains a load-out loop holds.")
    km: float = Field(default=0.0, description="Position along the line, for diagrams.")


class Link(_Frozen):
    """A track between two nodes, usable in both directions."""

    id: Id
    from_: Id = Field(alias="from")
    to: Id
    kind: LinkKind = "main"
    capacity: int = Field(default=1, ge=1, description="Trains at once, same direction.")
    run_min: float = Field(gt=0)
    run_min_back: float | None = Field(default=None, gt=0)

    @property
    def back_min(self) -> float:
        return self.run_min if self.run_min_back is None else self.run_min_back


class Stop(_Frozen):
    """A stop with a hold: the train may not leave it before `earliest_min` (a crew
    change, an inspection, a timetable slot) and stands there at least `dwell_min`
    minutes (a load-out's loading counts towards it)."""

    node: Id
    earliest_min: NonNegative | None = Field(
        default=None, description="The train may not leave this stop before this minute."
    )
    dwell_min: NonNegative = Field(
        default=0, description="Minimum minutes standing at this stop (loading counts)."
    )

    @property
    def holds(self) -> bool:
        return self.earliest_min is not None or self.dwell_min > 0


#: the tags of a stop's two forms; `_field_path` leaves them out of a field's name
_STOP_TAGS = ("node id", "stop object")


def _stop_form(value: Any) -> str:
    return _STOP_TAGS[1] if isinstance(value, dict | Stop) else _STOP_TAGS[0]


#: a stop: a node id, or an object with the node and its hold
StopEntry = Annotated[
    Annotated[Id, Tag(_STOP_TAGS[0])] | Annotated[Stop, Tag(_STOP_TAGS[1])],
    Discriminator(_stop_form),
]


class Train(_Frozen):
    """A real train: departs `depart_node` no earlier than `depart_min`, visits `stops`.

    A stop is a node id, or `{"node": ..., "earliest_min": ..., "dwell_min": ...}` for a
    stop with a hold; `stop_nodes` and `stop_rules` read both forms alike. `class`
    names one of the scenario's `train_classes` (its run, loading and delay weights);
    `priority` multiplies the train's late-departure, waiting and remaining-time terms.
    """

    id: Id
    depart_node: Id
    depart_min: NonNegative = 0
    stops: list[StopEntry] = Field(min_length=1)
    class_: Id | None = Field(
        default=None, alias="class", description="A train class id (train_classes); none: "
        "the links' own times."
    )  # fmt: skip
    priority: float = Field(
        default=1, gt=0, description="Weight factor on this train's late departure, "
        "waiting and remaining-time terms (2 = each of its minutes counts twice)."
    )  # fmt: skip

    @property
    def stop_nodes(self) -> list[str]:
        """The stops' node ids, in order."""
        return [_node_of(x) for x in self.stops]

    @property
    def stop_rules(self) -> list[Stop]:
        """Every stop as a `Stop` (a plain id: no hold)."""
        return [x if isinstance(x, Stop) else Stop(node=x) for x in self.stops]


def _node_of(stop: Any) -> Any:
    """A stop's node id, from either form (None where a lenient part failed)."""
    if isinstance(stop, Stop | SimpleNamespace):
        return getattr(stop, "node", None)
    return stop


class ClassLink(_Frozen):
    """A class's own run times on one link (a loaded train on the climb)."""

    link: Id
    run_min: float = Field(gt=0, description="Minutes from `from` to `to` for this class.")
    run_min_back: float | None = Field(
        default=None, gt=0, description="Minutes back; none: the same as run_min."
    )


class TrainClass(_Frozen):
    """A kind of train: how fast it runs and loads, and how much its delay counts.

    On a link the class runs `links`' own minutes where it names the link, else the
    link's minutes x `run_factor`; it loads in `loading_min` x `loading_factor`;
    `delay_weight` multiplies its trains' late-departure, waiting and remaining-time
    terms (with each train's `priority`).
    """

    id: Id
    run_factor: float = Field(default=1, gt=0, description="Run time x this on every link.")
    loading_factor: float = Field(default=1, gt=0, description="Loading time x this.")
    delay_weight: float = Field(
        default=1, gt=0, description="Weight factor on the class's delay terms."
    )
    links: list[ClassLink] = Field(
        default_factory=list, description="Per-link run times of this class."
    )


class Possession(_Frozen):
    """A link closed for maintenance during [start_min, end_min)."""

    link: Id
    start_min: NonNegative
    end_min: NonNegative

    _ordered = model_validator(mode="after")(end_after_start)


class Weights(_Frozen):
    """Objective weights (paper Section 4.1), all per minute except `cancel`."""

    gamma: NonNegative = Field(default=1, description="Per minute running or loading.")
    alpha: NonNegative = Field(default=1, description="Per minute waiting en route.")
    beta: NonNegative = Field(default=1, description="Per minute of late departure.")
    rho: NonNegative = Field(default=1, description="Per minute still to run at horizon end.")
    cancel: NonNegative = Field(default=10000, description="Penalty M per cancelled train.")


class SolverSettings(_Frozen):
    """How to solve: solver, limits, and the speed-ups of the real-time issue."""

    name: Literal["highs", "pyomo-highs", "gurobi", "cplex", "xpress", "cbc", "heuristic"] = "highs"
    time_limit_s: float = Field(default=60, gt=0)
    mip_rel_gap: float = Field(default=0.0, ge=0)
    method: Literal["auto", "mip", "lp_guided", "heuristic"] = Field(
        default="auto",
        description="auto = prioritised planning, better priority orders, then "
        "large-neighbourhood search on a model around the plan (a small model is solved "
        "whole); mip = the whole MIP alone; lp_guided = LP-guided planning and MIP; "
        "heuristic = prioritised planning only.",
    )
    delay_band_min: float | None = Field(
        default=60,
        gt=0,
        description="Methods mip and lp_guided: no leg is held more than this many minutes "
        "past its earliest possible time at any place (doubled automatically while a train "
        "would not fit, so it must be > 0); null means no band (exact reachability pruning "
        "only).",
    )
    trust_region_min: float = Field(
        default=15,
        gt=0,
        description="Method auto: each leg keeps the model's candidates within this many "
        "minutes of where the current plan puts it (doubled for a leg whose plan sits at "
        "the edge); the model follows the plan instead of the earliest times.",
    )
    threads: int = Field(default=1, ge=1)
    max_model_vars: int = Field(
        default=10_000_000,
        ge=1,
        description="Refuse to build a model estimated to need more binary variables "
        "than this (memory): the message says which setting to change.",
    )
    parallel: bool = Field(
        default=True,
        description="Use the second core: LP beside the heuristics, a raced MIP portfolio. "
        "Sweeps running one variant per core turn it off.",
    )
    seed: int = Field(
        default=0, ge=0, description="Random seed of the search and HiGHS (a whole number >= 0)."
    )


#: the Scenario's lookups, kept in the instance's __dict__ by `cached_property`
_LOOKUPS = ("_links_by_id", "_classes_by_id", "_trains_by_id")


class Scenario(_Frozen):
    """A whole planning problem: network, trains, possessions, weights and settings."""

    name: str = "scenario"
    time_step_min: float = Field(default=5, gt=0)
    horizon_min: float = Field(default=60, gt=0)
    nodes: list[Node] = Field(min_length=1)
    links: list[Link] = Field(default_factory=list)
    trains: list[Train] = Field(default_factory=list)
    train_classes: list[TrainClass] = Field(default_factory=list)
    possessions: list[Possession] = Field(default_factory=list)
    weights: Weights = Field(default_factory=Weights)
    solver: SolverSettings = Field(default_factory=SolverSettings)

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        problems = cross_check(self)
        if problems:
            raise ValueError("\n".join(problems))
        return self

    # Convenience lookups; cheap enough to recompute, and the object is frozen.
    def node(self, node_id: str) -> Node:
        return next(n for n in self.nodes if n.id == node_id)

    def link(self, link_id: str) -> Link:
        return next(link for link in self.links if link.id == link_id)

    # ---- train classes: one reading of a train's own times, for every user -----------

    def model_copy(self, *, update: dict[str, Any] | None = None, deep: bool = False) -> Scenario:
        """A copy; its lookups are rebuilt from its own trains, links and classes (pydantic
        copies the instance's __dict__, where `cached_property` keeps them)."""
        copy = super().model_copy(update=update, deep=deep)
        for key in _LOOKUPS:
            copy.__dict__.pop(key, None)
        return copy

    @cached_property
    def _links_by_id(self) -> dict[str, Link]:
        return {link.id: link for link in self.links}

    @cached_property
    def _classes_by_id(self) -> dict[str, TrainClass]:
        return {c.id: c for c in self.train_classes}

    @cached_property
    def _trains_by_id(self) -> dict[str, Train]:
        return {t.id: t for t in self.trains}

    def train_class(self, train_id: str) -> TrainClass | None:
        """The class of train `train_id` (None: no class, the links' own times)."""
        cls = self._trains_by_id[train_id].class_
        return None if cls is None else self._classes_by_id[cls]

    def class_run_min(self, class_id: str | None, link_id: str, forward: bool) -> float:
        """Minutes a train of class `class_id` (None: no class) takes on a link, along
        its from -> to (`forward`) or back."""
        link = self._links_by_id[link_id]
        cls = None if class_id is None else self._classes_by_id[class_id]
        if cls is None:
            return link.run_min if forward else link.back_min
        own = next((x for x in cls.links if x.link == link_id), None)
        if own is not None:
            back = own.run_min if own.run_min_back is None else own.run_min_back
            return own.run_min if forward else back
        return (link.run_min if forward else link.back_min) * cls.run_factor

    def class_loading_min(self, class_id: str | None, node_id: str) -> float:
        """Minutes a train of class `class_id` loads at load-out `node_id`."""
        minutes = self.node(node_id).loading_min
        if class_id is None:
            return minutes
        return minutes * self._classes_by_id[class_id].loading_factor

    def run_min(self, train_id: str, link_id: str, forward: bool) -> float:
        """Minutes train `train_id` takes on a link (its class's time)."""
        return self.class_run_min(self._trains_by_id[train_id].class_, link_id, forward)

    def loading_min(self, train_id: str, node_id: str) -> float:
        """Minutes train `train_id` loads at load-out `node_id` (its class's time)."""
        return self.class_loading_min(self._trains_by_id[train_id].class_, node_id)

    def delay_factor(self, train_id: str) -> float:
        """What multiplies the train's late-departure, waiting and remaining-time
        terms: its `priority` x its class's `delay_weight`."""
        train = self._trains_by_id[train_id]
        cls = self.train_class(train_id)
        return train.priority * (1.0 if cls is None else cls.delay_weight)

    @property
    def has_classes(self) -> bool:
        """Does any train run at other than the links' own times or weights, or hold?"""
        return bool(self.train_classes) or any(
            t.priority != 1 or t.class_ is not None or any(r.holds for r in t.stop_rules)
            for t in self.trains
        )

    @property
    def n_steps(self) -> int:
        """Whole time steps in the horizon; instants are 0 .. n_steps (paper: |Q| - 1).

        A horizon that is not a multiple of the step is planned up to its last whole
        step (`plan_end_min`): nothing is ever planned past the horizon.
        """
        return int(self.horizon_min // self.time_step_min + 1e-9)

    @property
    def plan_end_min(self) -> float:
        """Where the plan ends: the last whole step at or before `horizon_min`."""
        return self.n_steps * self.time_step_min

    def to_json(self) -> str:
        return self.model_dump_json(by_alias=True, indent=2)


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


def _field_path(loc: tuple[int | str, ...]) -> str:
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        elif part in _STOP_TAGS:
            continue  # which form of a stop pydantic tried: not part of the field's name
        elif part in ("from_", "class_"):
            path += "." + part.rstrip("_")
        else:
            path += f".{part}" if path else str(part)
    return path


def problems_of(error: ValidationError) -> list[str]:
    """Turn pydantic's errors into plain `field: problem` sentences."""
    out: list[str] = []
    for err in error.errors():
        msg = str(err["msg"]).removeprefix("Value error, ")
        path = _field_path(tuple(err["loc"]))
        if err["type"] == "value_error" and not path:
            out.extend(msg.split("\n"))  # cross-check problems already name their field
        elif err["type"] == "extra_forbidden":
            out.append(f"{path}: unknown field")
        else:
            out.append(f"{path}: {msg}" if path else msg)
    return out


def parse_scenario(data: dict | str, *, internal: bool = False) -> Scenario:
    """Validate a scenario from a dict or a JSON string; raise `ScenarioError`.

    `internal`: a scenario MinePlan made itself (an online cycle's), whose portal ids
    start with "@" (see `_clean_id`)."""
    try:  # size, depth, counts and text lengths first (`limits`): one rule for every reader
        if isinstance(data, str):
            data = check_text(data)
        check_data(data)
    except json.JSONDecodeError as exc:
        raise ScenarioError(
            [f"file: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})"]
        ) from exc
    except LimitError as exc:
        raise ScenarioError(exc.problems) from None
    if not isinstance(data, dict):
        raise ScenarioError(["file: a scenario must be a JSON object"])
    try:
        return Scenario.model_validate(data, context={"internal": internal})
    except ValidationError as exc:
        problems = problems_of(exc)
        # field errors stop pydantic before the cross-checks: run those on what parsed
        for extra in cross_check(_lenient(data)):
            if extra not in problems:
                problems.append(extra)
        raise ScenarioError(problems) from exc


def _lenient(data: dict) -> SimpleNamespace:
    """The parts of a raw scenario that validate on their own: whole items, or
    partial items (fields that failed are None) where an item has errors."""

    def each(model, key):
        items = data.get(key, [])
        return [_partial(model, item) for item in (items if isinstance(items, list) else [])]

    def number(key):
        value = data.get(key, Scenario.model_fields[key].default)
        ok = isinstance(value, int | float) and math.isfinite(value) and value > 0
        return value if ok else None

    return SimpleNamespace(
        horizon_min=number("horizon_min"),
        time_step_min=number("time_step_min"),
        nodes=each(Node, "nodes"),
        links=each(Link, "links"),
        trains=each(Train, "trains"),
        train_classes=each(TrainClass, "train_classes"),
        possessions=each(Possession, "possessions"),
    )


def _partial(model: type[_Frozen], item: Any) -> _Frozen | SimpleNamespace | None:
    """`item` as a `model`, or field by field where the whole fails (None: bad field)."""
    try:
        return model.model_validate(item)
    except (ValidationError, TypeError):
        if not isinstance(item, dict):
            return None
    fields = {}
    for name, info in model.model_fields.items():
        raw = item.get(info.alias or name, info.get_default(call_default_factory=True))
        try:
            adapter = TypeAdapter(Annotated[info.annotation, *info.metadata])
            fields[name] = adapter.validate_python(raw, strict=False)
        except (ValidationError, TypeError, ValueError):
            fields[name] = None
    return SimpleNamespace(**fields)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario JSON file."""
    return parse_scenario(read_text_file(path, "file"))


def read_text_file(path: str | Path, field: str = "file") -> str:
    """A UTF-8 text file's contents; `ScenarioError` naming the file and the problem."""
    try:
        check_size(Path(path).stat().st_size, field)  # before reading it into memory
        raw = Path(path).read_bytes()
    except LimitError as exc:
        raise ScenarioError(exc.problems) from None
    except OSError as exc:
        raise ScenarioError([f"{field}: cannot read {path} ({exc.strerror})"]) from exc
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            [
                f"{field}: {path} is not UTF-8 text (byte 0x{raw[exc.start]:02x} at position "
                f"{exc.start}); save it as UTF-8"
            ]
        ) from exc


def save_scenario(scenario: Scenario, path: str | Path) -> None:
    Path(path).write_text(scenario.to_json() + "\n", encoding="utf-8")


def scenario_json_schema() -> dict:
    """The JSON Schema of the scenario file, generated from the models."""
    return Scenario.model_json_schema(by_alias=True)
