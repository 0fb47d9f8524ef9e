"""The scenario half of the store: immutable scenario versions and optimistic saves.

Every public method is one transaction. Saving an edited scenario names the version
it was based on; if another session saved a newer version meanwhile, the save fails
with `StaleScenario` (nothing written, the edits kept on the exception) — an atomic
`UPDATE ... WHERE head = base` makes this hold under truly concurrent writers too.
Changes take the acting user (`user=`, see `audit.py`), are refused unless their role
allows them, and are recorded in the audit trail in the same transaction.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from contextlib import contextmanager

from sqlalchemy import delete, func, inspect, select, update
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session

from ..model.scenario import Scenario, parse_scenario
from .access import User
from .audit import Audited, row_data
from .db import WRITE, make_engine, resolve_url
from .faults import StoreError, check_sqlite_path, shown, store_faults
from .models import (
    SCHEMA_VERSION,
    UPGRADES,
    Base,
    ExperimentRow,
    MetaRow,
    PlanRow,
    RunRow,
    ScenarioRow,
    VersionRow,
    now,
)
from .records import (
    NotFound,
    ScenarioInfo,
    ScenarioRef,
    StaleScenario,
    StoredScenario,
    StoreSchemaError,
    to_json_safe,
)


def scenario_data(scenario: Scenario) -> dict:
    """The scenario as stored: its JSON file form as a dict."""
    return to_json_safe(scenario.model_dump(mode="json", by_alias=True, exclude_none=True))


def digest(data: dict) -> str:
    """A content hash of stored scenario data (finds identical versions quickly)."""
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def upgradable(version: str) -> bool:
    """Whether this code upgrades a store of schema `version` in place (tables added)."""
    try:
        have = int(version)
    except ValueError:
        return False
    return have < SCHEMA_VERSION and all(v in UPGRADES for v in range(have, SCHEMA_VERSION))


class StoreBase(Audited):
    """Engine, sessions and the scenario half of the store API."""

    def __init__(self, db: str | None = None):
        self.url = resolve_url(db)
        check_sqlite_path(self.url)
        with store_faults(self.url):
            self.engine = make_engine(self.url)
        try:
            with store_faults(self.url):
                try:
                    self._create()
                except (StoreError, DBAPIError) as exc:
                    cause = exc.__cause__ if isinstance(exc, StoreError) else exc
                    if not isinstance(cause, DBAPIError):
                        raise
                    self._create()  # another process created the tables at the same moment
        except Exception:
            self.engine.dispose()
            raise

    def _create(self) -> None:
        """Create missing tables; upgrade an older schema that only lacks tables (see
        `models.UPGRADES`); refuse any other schema version."""
        names = set(inspect(self.engine).get_table_names())
        with self._tx(write=True) as s:
            found = s.get(MetaRow, "schema_version") if "mineplan_meta" in names else None
            if (found is None and "scenarios" in names) or (
                found is not None
                and found.value != str(SCHEMA_VERSION)
                and not upgradable(found.value)
            ):
                have = found.value if found is not None else "unversioned (pre-release)"
                raise StoreSchemaError(
                    f"store {shown(self.url)}: it has schema {have}, this MinePlan needs "
                    f"{SCHEMA_VERSION}: migrate it, or point MINEPLAN_DB at a new file"
                )
        Base.metadata.create_all(self.engine)
        with self._tx(write=True) as s:
            row = s.get(MetaRow, "schema_version")
            if row is None:
                s.add(MetaRow(key="schema_version", value=str(SCHEMA_VERSION)))
            elif row.value != str(SCHEMA_VERSION):  # upgraded: the missing tables were added
                row.value = str(SCHEMA_VERSION)

    def close(self) -> None:
        self.engine.dispose()

    @contextmanager
    def _tx(self, write: bool = False) -> Iterator[Session]:
        """One transaction: committed on success, rolled back on any error."""
        bind = self.engine.execution_options(**{WRITE: True}) if write else self.engine
        with (
            store_faults(self.url),
            Session(bind, expire_on_commit=False) as session,
            session.begin(),
        ):
            yield session

    # ---- scenarios -------------------------------------------------------------

    def save_scenario(
        self,
        scenario: Scenario,
        *,
        name: str | None = None,
        scenario_id: int | None = None,
        base_version: int | None = None,
        note: str = "",
        user: User | None = None,
    ) -> ScenarioRef:
        """Save a new scenario (no `scenario_id`) or a new version of one.

        An edit names the version it started from (`base_version`); if that is no
        longer the latest, raise `StaleScenario`. Saving a scenario identical to the
        latest version writes nothing and returns that version.
        """
        actor = self._allow(user, "save")
        with self._tx(write=True) as s:
            return self._save_scenario(s, actor, scenario, name, scenario_id, base_version, note)

    def _save_scenario(
        self, s: Session, actor: User, scenario: Scenario, name, scenario_id, base_version,
        note="",
    ) -> ScenarioRef:  # fmt: skip
        data = scenario_data(scenario)
        if scenario_id is None:
            row = ScenarioRow(name=name or scenario.name, head=1)
            s.add(row)
            s.flush()
            return self._saved(s, actor, self._add_version(s, row.id, row.name, 1, data, note))
        if base_version is None:
            raise ValueError("saving a new version needs the base_version it was edited from")
        row = s.get(ScenarioRow, scenario_id)
        if row is None:
            raise NotFound(f"scenario {scenario_id} does not exist (deleted?)")
        if row.head == base_version and name in (None, row.name):
            last = self._version(s, scenario_id, base_version)
            if last.data == data:  # unchanged: write nothing
                return ScenarioRef(scenario_id, row.name, base_version, last.id)
        moved = s.execute(
            update(ScenarioRow)
            .where(ScenarioRow.id == scenario_id, ScenarioRow.head == base_version)
            .values(head=base_version + 1, updated_at=now(), **({"name": name} if name else {}))
            .execution_options(synchronize_session=False)
        ).rowcount
        if moved != 1:  # read the head as committed now, not as first seen
            current = s.scalar(select(ScenarioRow.head).where(ScenarioRow.id == scenario_id))
            raise StaleScenario(scenario_id, row.name, base_version, current or 0, scenario)
        ref = self._add_version(s, row.id, name or row.name, base_version + 1, data, note)
        return self._saved(s, actor, ref)

    def _saved(self, s: Session, actor: User, ref: ScenarioRef) -> ScenarioRef:
        """Record a new scenario version in the audit trail."""
        self._record(
            s, actor, "save", "scenario", ref.id, ref.name,
            version=ref.version, version_id=ref.version_id,
        )  # fmt: skip
        return ref

    @staticmethod
    def _add_version(s: Session, sid: int, name: str, number: int, data, note) -> ScenarioRef:
        version = VersionRow(
            scenario_id=sid, number=number, data=data, digest=digest(data), note=note
        )
        s.add(version)
        s.flush()
        return ScenarioRef(sid, name, number, version.id)

    @staticmethod
    def _version(s: Session, scenario_id: int, number: int | None = None) -> VersionRow:
        q = select(VersionRow).where(VersionRow.scenario_id == scenario_id)
        q = q.where(VersionRow.number == number) if number is not None else q
        version = s.scalars(q.order_by(VersionRow.number.desc()).limit(1)).first()
        if version is None:
            raise NotFound(f"scenario {scenario_id} has no version {number or ''}".strip())
        return version

    def open_scenario(self, scenario_id: int, version: int | None = None) -> StoredScenario:
        """A scenario version (default: the latest) with its reference and current head."""
        with self._tx() as s:
            row = s.get(ScenarioRow, scenario_id)
            if row is None:
                raise NotFound(f"scenario {scenario_id} does not exist (deleted?)")
            v = self._version(s, scenario_id, version)
            ref = ScenarioRef(row.id, row.name, v.number, v.id)
            return StoredScenario(ref, parse_scenario(v.data), row.head)

    def find_version(self, scenario: Scenario) -> ScenarioRef | None:
        """The newest saved version (of a listed scenario) identical to `scenario`, if any."""
        data = scenario_data(scenario)
        q = (
            select(VersionRow, ScenarioRow)
            .join(ScenarioRow, VersionRow.scenario_id == ScenarioRow.id)
            .where(VersionRow.digest == digest(data), ScenarioRow.experiment_id.is_(None))
            .order_by(VersionRow.id.desc())
        )
        with self._tx() as s:
            for v, sc in s.execute(q):
                if v.data == data:
                    return ScenarioRef(sc.id, sc.name, v.number, v.id)
        return None

    def list_scenarios(self) -> list[ScenarioInfo]:
        """Saved scenarios (not experiment variants), most recently changed first."""
        n_plans = (
            select(func.count(PlanRow.id))
            .join(VersionRow, PlanRow.version_id == VersionRow.id)
            .where(VersionRow.scenario_id == ScenarioRow.id)
            .scalar_subquery()
        )
        q = (
            select(ScenarioRow, n_plans)
            .where(ScenarioRow.experiment_id.is_(None))
            .order_by(ScenarioRow.updated_at.desc(), ScenarioRow.id.desc())
        )
        with self._tx() as s:
            return [
                ScenarioInfo(r.id, r.name, r.head, r.updated_at, int(n)) for r, n in s.execute(q)
            ]

    def versions(self, scenario_id: int) -> list[ScenarioRef]:
        """Every version of a scenario, oldest first."""
        with self._tx() as s:
            row = s.get(ScenarioRow, scenario_id)
            if row is None:
                raise NotFound(f"scenario {scenario_id} does not exist (deleted?)")
            q = select(VersionRow).where(VersionRow.scenario_id == scenario_id)
            return [
                ScenarioRef(row.id, row.name, v.number, v.id)
                for v in s.scalars(q.order_by(VersionRow.number))
            ]

    def rename_scenario(self, scenario_id: int, name: str, *, user: User | None = None) -> None:
        """Rename a scenario (its label only: versions and plans are unchanged)."""
        self._rename(ScenarioRow, "scenario", scenario_id, name, user)

    def delete_scenario(self, scenario_id: int, *, user: User | None = None) -> int:
        """Delete a scenario with its versions, their plans and experiments based on them.

        Its tombstone keeps the scenario, every version's JSON and the ids and names
        of the plans, experiments and replay runs that went with it; returns its id.
        """
        actor = self._allow(user, "delete")
        with self._tx(write=True) as s:
            row = s.get(ScenarioRow, scenario_id)
            if row is None:
                raise NotFound(f"scenario {scenario_id} does not exist (deleted?)")
            versions = s.scalars(
                select(VersionRow).where(VersionRow.scenario_id == scenario_id)
            ).all()
            ids = [v.id for v in versions]
            short = ("id", "name", "version_id", "created_at")
            content = {
                "scenario": row_data(row),
                "versions": [row_data(v) for v in versions],
                "plans": [
                    row_data(p, short)
                    for p in s.scalars(select(PlanRow).where(PlanRow.version_id.in_(ids)))
                ],
                "experiments": [
                    row_data(e, ("id", "name", "base_version_id", "created_at"))
                    for e in s.scalars(
                        select(ExperimentRow).where(ExperimentRow.base_version_id.in_(ids))
                    )
                ],
                "replay_runs": [
                    row_data(r, short)
                    for r in s.scalars(select(RunRow).where(RunRow.version_id.in_(ids)))
                ],
            }
            self._drop_variants(s, [e["id"] for e in content["experiments"]])
            if s.execute(delete(ScenarioRow).where(ScenarioRow.id == scenario_id)).rowcount != 1:
                raise NotFound(f"scenario {scenario_id} does not exist (deleted?)")
            return self._bury(s, actor, "scenario", scenario_id, row.name, content)

    @staticmethod
    def _drop_variants(s: Session, experiment_ids: list[int]) -> None:
        """Delete the variant scenarios (and so their plans) of these experiments."""
        if experiment_ids:
            s.execute(delete(ScenarioRow).where(ScenarioRow.experiment_id.in_(experiment_ids)))

    def _rename(self, model, kind: str, row_id: int, name: str, user: User | None) -> None:
        actor = self._allow(user, "save")
        if not name.strip():
            raise ValueError("a name cannot be empty")
        with self._tx(write=True) as s:
            old = s.scalar(select(model.name).where(model.id == row_id))
            if s.execute(update(model).where(model.id == row_id).values(name=name)).rowcount != 1:
                raise NotFound(f"{model.__tablename__} {row_id} does not exist (deleted?)")
            self._record(s, actor, "rename", kind, row_id, name, old_name=old)

    def _delete(self, model, kind: str, row_id: int, user: User | None, extra=None) -> int:
        """Delete one row (and what cascades from it), leaving its tombstone; its id.

        `extra(s, row)` adds to the tombstone what belongs to the row (an
        experiment's variants)."""
        actor = self._allow(user, "delete")
        with self._tx(write=True) as s:
            row = s.get(model, row_id)
            if row is None:
                raise NotFound(f"{model.__tablename__} {row_id} does not exist (deleted?)")
            content = {kind: row_data(row), **(extra(s, row) if extra else {})}
            name = row.name
            if s.execute(delete(model).where(model.id == row_id)).rowcount != 1:
                raise NotFound(f"{model.__tablename__} {row_id} does not exist (deleted?)")
            return self._bury(s, actor, kind, row_id, name, content)
