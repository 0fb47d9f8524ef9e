"""What the store hands back (plain dataclasses) and the table <-> JSON conversions."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from datetime import datetime

import pandas as pd

from ..model.scenario import Scenario
from ..results.writers import json_text
from .faults import StoreError


class StaleScenario(Exception):
    """Someone saved the scenario since `base_version` was opened; nothing was written.

    `scenario` holds the caller's unsaved edits, so they are never lost; `current`
    is the version now at the head.
    """

    def __init__(self, scenario_id: int, name: str, base: int, current: int, scenario: Scenario):
        self.scenario_id, self.name, self.base, self.current = scenario_id, name, base, current
        self.scenario = scenario
        super().__init__(
            f"scenario {name!r} (id {scenario_id}) was saved as version {current} by someone "
            f"else since you opened version {base}; your edits were not saved and are kept"
        )


class StoreSchemaError(StoreError):
    """The database holds MinePlan tables of another schema version than this code's."""


class NotFound(LookupError):
    """No such scenario, version, plan, experiment or run (it may have been deleted)."""


@dataclass(frozen=True)
class ScenarioRef:
    """Which scenario version something is: ids, name and version number."""

    id: int
    name: str
    version: int
    version_id: int


@dataclass(frozen=True)
class ScenarioInfo:
    """A scenario in the list: latest version number and when it last changed."""

    id: int
    name: str
    version: int
    updated_at: datetime
    n_plans: int = 0


@dataclass(frozen=True)
class StoredScenario:
    """An opened scenario version: its reference and the validated scenario."""

    ref: ScenarioRef
    scenario: Scenario
    head: int  # the latest version when opened (== ref.version unless opened older)


@dataclass(frozen=True)
class PlanInfo:
    """A saved plan in the list, with the exact scenario version it was solved from."""

    id: int
    name: str
    scenario: ScenarioRef
    created_at: datetime
    status: str
    objective: float | None
    loads_total: int | None
    experiment_id: int | None = None


@dataclass
class SavedPlan:
    """A saved plan in full: scenario (exact version), tables, KPIs, summary, settings."""

    id: int
    name: str
    ref: ScenarioRef
    scenario: Scenario
    schedule: pd.DataFrame
    trains: pd.DataFrame
    summary: dict
    kpis: dict
    settings: dict
    validation: dict
    created_at: datetime


@dataclass(frozen=True)
class ExperimentInfo:
    """A saved experiment in the list."""

    id: int
    name: str
    base: ScenarioRef
    n_variants: int
    created_at: datetime


@dataclass
class SavedExperiment:
    """A saved experiment: base version, parameters, settings and the results table."""

    id: int
    name: str
    base: ScenarioRef
    params: list[dict]
    settings: dict
    results: pd.DataFrame  # one row per variant, incl. `variant`, `status`, `plan_id`
    created_at: datetime
    plan_ids: dict[int, int | None] = field(default_factory=dict)  # variant -> plan id


def to_json_safe(value) -> dict | list:
    """A JSON round trip that turns inf/nan into null (JSON has neither)."""
    return json.loads(json_text(value))


def table_to_json(df: pd.DataFrame) -> dict:
    """A DataFrame as {"columns": [...], "data": [[...], ...]} with NaN as null."""
    return json.loads(df.to_json(orient="split", index=False, date_format="iso"))


def table_from_json(data: dict) -> pd.DataFrame:
    """The inverse of `table_to_json` (missing values come back as None/NaN)."""
    return pd.DataFrame(data.get("data", []), columns=data.get("columns", []))


def kpis_to_json(kpis: dict) -> dict:
    """Plan KPIs without their tables (wait_by_train becomes a {train: minutes} dict)."""
    out = {}
    for key, value in kpis.items():
        if isinstance(value, pd.DataFrame):
            if {"train", "wait_min"} <= set(value.columns):
                value = dict(zip(value["train"], value["wait_min"].astype(float), strict=True))
            else:
                value = table_to_json(value)
        out[key] = value
    return to_json_safe(out)
