"""Disturbances: what goes wrong in a shift, scripted from a file or drawn at random.

A disturbance file is a JSON list of events (times and durations in minutes):

- ``{"type": "late_departure", "train": "T03", "minutes": 7}``: the train is ready
  7 min after its scheduled departure; the dispatcher learns it at that time;
- ``{"type": "hold", "train": "T03", "at_min": 90, "minutes": 5}``: the train's next
  departure at or after `at_min` is 5 min late (learnt at `at_min`);
- ``{"type": "slow_loading", "node": "G", "at_min": 150, "extra_min": 12}``: the
  loading at G in progress at `at_min`, else the next one to start, takes 12 min longer;
- ``{"type": "close_link", "link": "B-G", "start_min": 240, "end_min": 280}``: the
  link is closed, announced only when the closure starts (trains already authorised
  over it clear it first);
- ``{"type": "slow_run", "train": "T05", "link": "A-B", "extra_min": 3}``: the train's
  next run on the link (at or after optional `at_min`) takes 3 min longer; with
  ``"factor": 1.5`` it takes 1.5x the train's own run time there (its class's), plus
  any `extra_min`;
- ``{"type": "random", "late_departure": 0.3, "slow_loading": 0.2, "slow_run": 0.1,
  "close_link": 1}``: draws events with these rates (per train, per load-out and
  hour, per train, closures per shift), seeded by the replay's ``--seed``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ...model.scenario import Id, Scenario, end_after_start
from .inputs import MAX_MIN, InputFileError, parse_items, read_json_list

#: minutes of a disturbance: finite, at most `MAX_MIN`
Minutes = Field(ge=0, le=MAX_MIN)


class _Event(BaseModel):
    # 1e400 and Infinity are typing mistakes, as in a scenario
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class LateDeparture(_Event):
    type: Literal["late_departure"] = "late_departure"
    train: Id
    minutes: float = Minutes


class Hold(_Event):
    type: Literal["hold"] = "hold"
    train: Id
    at_min: float = Minutes
    minutes: float = Minutes


# the event models are parallel by design: each spells out its fields (the file format)
class SlowLoading(_Event):
    type: Literal["slow_loading"] = "slow_loading"
    node: Id
    at_min: float = Minutes
    extra_min: float = Minutes


class CloseLink(_Event):
    type: Literal["close_link"] = "close_link"
    link: Id
    start_min: float = Minutes
    end_min: float = Minutes

    _ordered = model_validator(mode="after")(end_after_start)


class SlowRun(_Event):
    type: Literal["slow_run"] = "slow_run"
    train: Id
    link: Id
    extra_min: float = Field(default=0, ge=0, le=MAX_MIN)
    at_min: float = Field(default=0, ge=0, le=MAX_MIN)
    #: the run takes this x the train's own run time (its class's), plus `extra_min`
    factor: float = Field(default=1, ge=1, le=100)


class RandomRates(_Event):
    type: Literal["random"] = "random"
    late_departure: float = Field(default=0.0, ge=0, le=1)
    slow_loading: float = Field(default=0.0, ge=0, le=100)
    slow_run: float = Field(default=0.0, ge=0, le=1)
    close_link: float = Field(default=0.0, ge=0, le=100)


EVENT_TYPES = {
    m.model_fields["type"].default: m
    for m in (LateDeparture, Hold, SlowLoading, CloseLink, SlowRun, RandomRates)
}
Event = LateDeparture | Hold | SlowLoading | CloseLink | SlowRun | RandomRates


def _model_of(item: dict):
    kind = item.get("type")
    if kind in EVENT_TYPES:
        return EVENT_TYPES[kind]
    known = ", ".join(EVENT_TYPES)
    if kind is None:
        return f".type: missing (one of {known})"
    return f".type: unknown event type {kind!r} (one of {known})"


def parse_events(data: list | str, scenario: Scenario | None = None) -> list[Event]:
    """Validate a list of events (or its JSON text), and their trains, nodes and links
    against `scenario` if given; `InputFileError` lists every problem by field."""
    if isinstance(data, str):
        try:
            data = json.loads(data)
        except json.JSONDecodeError as exc:
            raise InputFileError([f"events: not valid JSON ({exc.msg})"]) from exc
    events, problems = parse_items(data, "events", _model_of)
    if not problems and scenario is not None:
        problems = check_events(scenario, events)
    if problems:
        raise InputFileError(problems)
    return events


def load_events(path: str | Path, scenario: Scenario | None = None) -> list[Event]:
    """Read and check a disturbance file (`--disturbances`)."""
    return parse_events(read_json_list(path, "disturbances"), scenario)


def check_events(scenario: Scenario, events: list) -> list[str]:
    """Problems of events that name trains, nodes or links the scenario lacks."""
    trains = {t.id for t in scenario.trains}
    nodes = {n.id for n in scenario.nodes if n.kind == "loadout"}
    links = {x.id for x in scenario.links}
    out = []
    for i, e in enumerate(events):
        if getattr(e, "train", None) is not None and e.train not in trains:
            out.append(f"events[{i}].train: unknown train {e.train!r}")
        if isinstance(e, SlowLoading) and e.node not in nodes:
            out.append(f"events[{i}].node: {e.node!r} is not a load-out")
        if getattr(e, "link", None) is not None and e.link not in links:
            out.append(f"events[{i}].link: unknown link {e.link!r}")
    return out


def expand_random(scenario: Scenario, events: list, seed: int) -> list:
    """Replace each `random` entry by the events it draws (seeded, reproducible)."""
    rng = np.random.default_rng(seed)
    out = []
    hours = scenario.horizon_min / 60
    loadouts = [n.id for n in scenario.nodes if n.kind == "loadout"]
    for e in events:
        if not isinstance(e, RandomRates):
            out.append(e)
            continue
        for t in scenario.trains:
            if rng.random() < e.late_departure:
                out.append(LateDeparture(train=t.id, minutes=float(rng.integers(3, 16))))
            if rng.random() < e.slow_run:
                places = [t.depart_node, *t.stop_nodes]
                touching = [x.id for x in scenario.links if {x.from_, x.to} & set(places)]
                if touching:
                    link = str(rng.choice(touching))
                    out.append(SlowRun(train=t.id, link=link, extra_min=float(rng.integers(2, 6))))
        for g in loadouts:
            for _ in range(rng.poisson(e.slow_loading * hours)):
                at = float(rng.integers(0, int(scenario.horizon_min)))
                out.append(SlowLoading(node=g, at_min=at, extra_min=float(rng.integers(3, 13))))
        mains = [x.id for x in scenario.links if x.kind == "main"]
        for _ in range(rng.poisson(e.close_link)):
            start = float(rng.integers(0, max(1, int(scenario.horizon_min * 0.6))))
            dur = float(rng.integers(20, 61))
            out.append(CloseLink(link=str(rng.choice(mains)), start_min=start, end_min=start + dur))
    return out
