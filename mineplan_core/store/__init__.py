"""The scenario store: scenarios (immutable versions), plans, experiments.

SQLAlchemy 2 over an SQLite file by default (`MINEPLAN_DB`, default `var/mineplan.db`)
or any SQLAlchemy URL (PostgreSQL is tested). `Store(db)` opens one; `default_store()`
opens the configured one; `list_plans()` / `load_plan(id)` read it directly.
Every change is checked against the acting user's role and recorded in the audit
trail (`audit.py`); `store.as_user(user)` binds the acting user.
"""

from __future__ import annotations

from .audit import AUDIT_COLUMNS, audit_csv
from .db import resolve_url
from .faults import StoreError
from .people import PeopleStore, PublicationInfo, RoleAssignment
from .records import (
    ExperimentInfo,
    NotFound,
    PlanInfo,
    SavedExperiment,
    SavedPlan,
    ScenarioInfo,
    ScenarioRef,
    StaleScenario,
    StoredScenario,
    StoreSchemaError,
)
from .sweeps import SweepStore
from .workspace import SavedWorkspace, WorkspaceStore


class Store(SweepStore, PeopleStore, WorkspaceStore):
    """The whole store API; every method is one transaction. See docs/store.md."""


_OPEN: dict[str, Store] = {}


def default_store() -> Store:
    """The store `MINEPLAN_DB` names (created on first use), shared per URL."""
    url = resolve_url()
    if url not in _OPEN:
        _OPEN[url] = Store(url)
    return _OPEN[url]


def list_plans(scenario_id: int | None = None) -> list[PlanInfo]:
    """Saved plans of the default store, newest first (experiment variants left out)."""
    return default_store().list_plans(scenario_id)


def load_plan(plan_id: int) -> SavedPlan:
    """One saved plan of the default store: scenario, schedule, trains, summary, KPIs."""
    return default_store().load_plan(plan_id)


__all__ = [
    "AUDIT_COLUMNS",
    "ExperimentInfo",
    "NotFound",
    "PlanInfo",
    "PublicationInfo",
    "RoleAssignment",
    "SavedExperiment",
    "SavedPlan",
    "SavedWorkspace",
    "ScenarioInfo",
    "ScenarioRef",
    "StaleScenario",
    "Store",
    "StoreError",
    "StoreSchemaError",
    "StoredScenario",
    "audit_csv",
    "default_store",
    "list_plans",
    "load_plan",
]
