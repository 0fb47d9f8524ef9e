"""The scenario: the input file contract, validated on construction.

A scenario is one JSON file with the keys documented in the README. The pydantic
models here, with the trains' in `trains.py` and the shared building blocks in
`base.py` (cross-references are checked in `checks.py`), are the single source of
truth for that format: `load_scenario`
parses it, `scenario_json_schema` exports it as JSON Schema, and every problem
in a file is reported as one `ScenarioError` naming each field and its problem.
"""

from __future__ import annotations

import json
import math
from functools import cached_property
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any, Literal

from pydantic import Field, TypeAdapter, ValidationError, model_validator

from .base import (
    FORMULA_START,
    Id,
    LinkKind,
    NodeKind,
    NonNegative,
    ScenarioError,
    _Frozen,
    clean_id,
    end_after_start,
)
from .checks import cross_check
from .limits import LimitError, check_data, check_size, check_text
from .trains import _STOP_TAGS, ClassLink, Stop, StopEntry, Train, TrainClass

__all__ = [
    "FORMULA_START", "ClassLink", "Id", "Link", "Node", "NonNegative", "Possession",
    "Scenario", "ScenarioError", "SolverSettings", "Stop", "StopEntry", "Train",
    "TrainClass", "Weights", "clean_id", "cross_check", "end_after_start", "load_scenario",
    "parse_scenario", "problems_of", "read_text_file", "save_scenario",
    "scenario_json_schema",
]  # fmt: skip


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
        description="Use the second core: the whole model's MIP (small shifts) or a second "
        "search (large ones) beside the first. "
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
