"""The plan half of the store API: plans of exact scenario versions."""

from __future__ import annotations

from typing import Any

import pandas as pd
from sqlalchemy import select
from sqlalchemy.orm import Session

from ..model.scenario import Scenario, parse_scenario
from ..results.columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from ..results.kpis import plan_kpis
from .access import User
from .models import PlanRow, ScenarioRow, VersionRow
from .records import (
    NotFound,
    PlanInfo,
    SavedPlan,
    ScenarioRef,
    kpis_to_json,
    table_from_json,
    table_to_json,
    to_json_safe,
)
from .store import StoreBase, scenario_data


class PlanStore(StoreBase):
    """Save, list, load, rename and delete plans (a plan refers to one version)."""

    def save_plan(
        self,
        result,
        *,
        version_id: int,
        name: str | None = None,
        settings: dict | None = None,
        user: User | None = None,
    ) -> int:
        """Save a solved plan (a `PlanResult`) of scenario version `version_id`; its id.

        The plan's scenario must be exactly that version: anything else is refused.
        """
        actor = self._allow(user, "save")
        with self._tx(write=True) as s:
            return self._saved_plan(s, actor, self._add_plan(s, result, version_id, name, settings))

    def save_solved(self, result, **options: Any) -> tuple[ScenarioRef, int]:
        """Save a plan (a `PlanResult`) together with its scenario, in one transaction.

        As `save_solved_tables` (whose keyword `options` these are), with the result's
        scenario, tables and summary."""
        return self.save_solved_tables(
            result.scenario, result.schedule, result.trains, result.summary, **options
        )

    # keyword options each None for "the default": run_sweep's share the shape, not the meaning
    def save_solved_tables(
        self,
        scenario: Scenario,
        schedule: pd.DataFrame,
        trains: pd.DataFrame,
        summary: dict,
        *,
        scenario_id: int | None = None,
        base_version: int | None = None,
        scenario_name: str | None = None,
        plan_name: str | None = None,
        settings: dict | None = None,
        user: User | None = None,
    ) -> tuple[ScenarioRef, int]:
        """Save a plan given as its tables (what a dashboard session keeps) with its scenario.

        The scenario is saved as in `save_scenario` (new, a new version, or the
        unchanged version it already is; `StaleScenario` if someone saved meanwhile),
        then the plan against exactly that version. Returns (version ref, plan id).
        """
        actor = self._allow(user, "save")
        with self._tx(write=True) as s:
            ref = self._save_scenario(s, actor, scenario, scenario_name, scenario_id, base_version)
            plan_id = self._add_tables(
                s, scenario, schedule, trains, summary, ref.version_id, plan_name, settings
            )
            return ref, self._saved_plan(s, actor, plan_id)

    def _saved_plan(self, s: Session, actor: User, plan_id: int) -> int:
        """Record a saved plan (with its scenario version) in the audit trail."""
        p = s.get(PlanRow, plan_id)
        v = s.get(VersionRow, p.version_id)
        self._record(
            s, actor, "save", "plan", plan_id, p.name,
            scenario_id=v.scenario_id, version=v.number, status=p.summary.get("status"),
        )  # fmt: skip
        return plan_id

    def _add_plan(self, s: Session, result, version_id, name, settings) -> int:
        return self._add_tables(
            s, result.scenario, result.schedule, result.trains, result.summary,
            version_id, name, settings,
        )  # fmt: skip

    def _add_tables(
        self, s: Session, scenario: Scenario, schedule, trains, summary: dict,
        version_id, name, settings,
    ) -> int:  # fmt: skip
        version = s.get(VersionRow, version_id)
        if version is None:
            raise NotFound(f"scenario version {version_id} does not exist (deleted?)")
        if version.data != scenario_data(scenario):
            raise ValueError(
                f"the plan was not solved from scenario version {version_id}: save the "
                "edited scenario first and save the plan against that version"
            )
        kpis = plan_kpis(scenario, schedule, trains)
        summary = to_json_safe(summary)
        row = PlanRow(
            version_id=version_id,
            name=name or f"{scenario.name}: {summary.get('status', 'plan')}",
            settings=to_json_safe(settings or {}),
            schedule=table_to_json(schedule[SCHEDULE_COLUMNS]),
            trains=table_to_json(trains[TRAINS_COLUMNS]),
            kpis=kpis_to_json(kpis),
            summary=summary,
            validation=summary.get("validation") or {},
        )
        s.add(row)
        s.flush()
        return row.id

    def list_plans(
        self, scenario_id: int | None = None, *, include_variants: bool = False
    ) -> list[PlanInfo]:
        """Saved plans, newest first; experiment variants' plans only if asked."""
        q = (
            select(PlanRow, VersionRow, ScenarioRow)
            .join(VersionRow, PlanRow.version_id == VersionRow.id)
            .join(ScenarioRow, VersionRow.scenario_id == ScenarioRow.id)
            .order_by(PlanRow.created_at.desc(), PlanRow.id.desc())
        )
        if scenario_id is not None:
            q = q.where(ScenarioRow.id == scenario_id)
        if not include_variants:
            q = q.where(ScenarioRow.experiment_id.is_(None))
        with self._tx() as s:
            return [
                PlanInfo(
                    p.id,
                    p.name,
                    ScenarioRef(sc.id, sc.name, v.number, v.id),
                    p.created_at,
                    p.summary.get("status", ""),
                    p.summary.get("objective"),
                    p.kpis.get("loads_total"),
                    sc.experiment_id,
                )
                for p, v, sc in s.execute(q)
            ]

    def load_plan(self, plan_id: int) -> SavedPlan:
        """A saved plan with the exact scenario version it was solved from."""
        with self._tx() as s:
            p, v, ref = self._with_version(s, PlanRow, "plan", plan_id, "version_id")
            return SavedPlan(
                id=p.id,
                name=p.name,
                ref=ref,
                scenario=parse_scenario(v.data),
                schedule=table_from_json(p.schedule),
                trains=table_from_json(p.trains),
                summary=p.summary,
                kpis=p.kpis,
                settings=p.settings,
                validation=p.validation,
                created_at=p.created_at,
            )

    @staticmethod
    def _with_version(
        s: Session, model: type, kind: str, row_id: int, version_column: str
    ) -> tuple[Any, VersionRow, ScenarioRef]:
        """A plan's or an experiment's row, the scenario version row its `version_column`
        names, and that version's ref; `NotFound` if the row is gone."""
        row = s.get(model, row_id)
        if row is None:
            raise NotFound(f"{kind} {row_id} does not exist (deleted?)")
        v = s.get(VersionRow, getattr(row, version_column))
        sc = s.get(ScenarioRow, v.scenario_id)
        return row, v, ScenarioRef(sc.id, sc.name, v.number, v.id)

    def rename_plan(self, plan_id: int, name: str, *, user: User | None = None) -> None:
        self._rename(PlanRow, "plan", plan_id, name, user)

    def delete_plan(self, plan_id: int, *, user: User | None = None) -> int:
        """Delete a plan; its tombstone keeps the whole plan. Returns the tombstone id."""
        return self._delete(PlanRow, "plan", plan_id, user)
