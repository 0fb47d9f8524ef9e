"""The experiment half of the store API (mixed into `Store`)."""

from __future__ import annotations

from collections.abc import Iterable

import pandas as pd
from sqlalchemy import func, select

from .access import User
from .audit import row_data
from .models import ExperimentRow, ScenarioRow, VariantRow, VersionRow
from .plans import PlanStore
from .records import ExperimentInfo, NotFound, SavedExperiment, ScenarioRef, to_json_safe
from .store import scenario_data


class SweepStore(PlanStore):
    """Experiments (with their variant scenarios and plans)."""

    def save_experiment(
        self,
        name: str,
        *,
        base_version_id: int,
        params: list[dict],
        settings: dict,
        variants: Iterable,
        user: User | None = None,
    ) -> int:
        """Save an experiment and every variant in one transaction; the experiment id.

        Each variant has `index`, `status`, `reason`, `row` (its results-table row) and,
        when it produced a plan, `scenario`, `schedule`, `trains` and `summary`; such a
        variant's scenario is stored as a version owned by the experiment, and its plan
        refers to that version.
        """
        actor = self._allow(user, "save")
        with self._tx(write=True) as s:
            if s.get(VersionRow, base_version_id) is None:
                raise NotFound(f"scenario version {base_version_id} does not exist (deleted?)")
            exp = ExperimentRow(
                name=name,
                base_version_id=base_version_id,
                params=to_json_safe(params),
                settings=to_json_safe(settings),
            )
            s.add(exp)
            s.flush()
            n_variants = n_plans = 0
            for v in variants:
                plan_id = None
                if getattr(v, "schedule", None) is not None and v.scenario is not None:
                    label = f"{name} #{v.index}"
                    sc = ScenarioRow(name=label, head=1, experiment_id=exp.id)
                    s.add(sc)
                    s.flush()
                    ref = self._add_version(s, sc.id, label, 1, scenario_data(v.scenario), "")
                    plan_id = self._add_plan(s, v, ref.version_id, label, settings)
                s.add(
                    VariantRow(
                        experiment_id=exp.id,
                        idx=v.index,
                        status=v.status,
                        reason=v.reason,
                        row=to_json_safe(v.row),
                        plan_id=plan_id,
                    )
                )
                n_variants, n_plans = n_variants + 1, n_plans + (plan_id is not None)
            self._record(
                s, actor, "save", "experiment", exp.id, name,
                base_version_id=base_version_id, variants=n_variants, plans=n_plans,
            )  # fmt: skip
            return exp.id

    def list_experiments(self) -> list[ExperimentInfo]:
        """Saved experiments with their base version and number of variants, newest first."""
        n_variants = (
            select(func.count(VariantRow.id))
            .where(VariantRow.experiment_id == ExperimentRow.id)
            .scalar_subquery()
        )
        q = (
            select(ExperimentRow, VersionRow, ScenarioRow, n_variants)
            .join(VersionRow, ExperimentRow.base_version_id == VersionRow.id)
            .join(ScenarioRow, VersionRow.scenario_id == ScenarioRow.id)
            .order_by(ExperimentRow.created_at.desc(), ExperimentRow.id.desc())
        )
        with self._tx() as s:
            return [
                ExperimentInfo(
                    e.id, e.name, ScenarioRef(sc.id, sc.name, v.number, v.id), int(n), e.created_at
                )
                for e, v, sc, n in s.execute(q)
            ]

    def load_experiment(self, experiment_id: int) -> SavedExperiment:
        """An experiment with its results table (one row per variant, with `plan_id`)."""
        with self._tx() as s:
            e, _, base = self._with_version(
                s, ExperimentRow, "experiment", experiment_id, "base_version_id"
            )
            rows = s.scalars(
                select(VariantRow)
                .where(VariantRow.experiment_id == experiment_id)
                .order_by(VariantRow.idx)
            ).all()
            table = pd.DataFrame([{**r.row, "plan_id": r.plan_id} for r in rows])
            return SavedExperiment(
                id=e.id,
                name=e.name,
                base=base,
                params=e.params,
                settings=e.settings,
                results=table,
                created_at=e.created_at,
                plan_ids={r.idx: r.plan_id for r in rows},
            )

    def rename_experiment(self, experiment_id: int, name: str, *, user: User | None = None) -> None:
        self._rename(ExperimentRow, "experiment", experiment_id, name, user)

    def delete_experiment(self, experiment_id: int, *, user: User | None = None) -> int:
        """Delete an experiment with its variants, their scenarios and plans.

        Its tombstone keeps the experiment and every variant's outcome and results
        row (the variants' plans go); returns its id."""

        def variants(s, exp) -> dict:
            rows = s.scalars(select(VariantRow).where(VariantRow.experiment_id == exp.id))
            kept = {"variants": [row_data(r) for r in rows]}
            self._drop_variants(s, [exp.id])  # variant scenarios and so their plans
            return kept

        return self._delete(ExperimentRow, "experiment", experiment_id, user, variants)
