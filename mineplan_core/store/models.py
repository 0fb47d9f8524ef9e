"""The store's tables (SQLAlchemy 2 declarative ORM).

scenarios 1-n scenario_versions 1-n plans; a plan refers to the exact version it was
solved from, and versions are never updated (editing writes a new one). Experiments
own their variant scenarios and plans; deleting a parent deletes what it owns
(ON DELETE CASCADE in the database, so SQLite and PostgreSQL behave the same; an
experiment's variant scenarios are the one link the store deletes itself).

Schema 2 adds, and changes nothing else: `audit_log` (who did what, when),
`tombstones` (what a deletion removed), `user_roles` (roles assigned in the store)
and `publications` (movement authorities issued). These hold no foreign keys, so a
deletion never takes its own record with it. Schema 3 adds `workspaces` (each user's
dashboard work in progress, `workspace.py`).
"""

from __future__ import annotations

from datetime import UTC, datetime

from sqlalchemy import (
    JSON,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.dialects.postgresql import JSONB
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column
from sqlalchemy.types import TypeDecorator

Json = JSON().with_variant(JSONB(), "postgresql")


class UtcDateTime(TypeDecorator):
    """A UTC time stamp that comes back time-zone aware from SQLite too."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_result_value(self, value, dialect):
        if value is not None and value.tzinfo is None:
            value = value.replace(tzinfo=UTC)
        return value


def now() -> datetime:
    return datetime.now(UTC)


class Base(DeclarativeBase):
    pass


#: bump on any change to the tables (and add a migration); checked when a store opens
SCHEMA_VERSION = 3
#: older schemas this code upgrades in place when it opens them: version -> what changed
#: (only added tables: `create_all` adds them, nothing existing is touched)
UPGRADES = {
    1: "added audit_log, tombstones, user_roles and publications",
    2: "added workspaces",
}


class MetaRow(Base):
    """Store-wide settings: the schema version the tables were created with."""

    __tablename__ = "mineplan_meta"
    key: Mapped[str] = mapped_column(String(40), primary_key=True)
    value: Mapped[str] = mapped_column(String(200))


class ScenarioRow(Base):
    """A named scenario; `head` is the number of its latest version."""

    __tablename__ = "scenarios"
    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    head: Mapped[int] = mapped_column(Integer, default=1)
    # set for the variant scenarios an experiment owns (hidden from the scenario list);
    # no foreign key, which would make a cycle: the store deletes them with the experiment
    experiment_id: Mapped[int | None] = mapped_column(Integer, index=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)


class VersionRow(Base):
    """One immutable version of a scenario: the scenario JSON as a dict."""

    __tablename__ = "scenario_versions"
    __table_args__ = (UniqueConstraint("scenario_id", "number"),)
    id: Mapped[int] = mapped_column(primary_key=True)
    scenario_id: Mapped[int] = mapped_column(ForeignKey("scenarios.id", ondelete="CASCADE"))
    number: Mapped[int] = mapped_column(Integer)
    data: Mapped[dict] = mapped_column(Json)
    digest: Mapped[str] = mapped_column(String(64), index=True)  # sha256 of the data
    note: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)


class PlanRow(Base):
    """A solved plan: settings, tables (split-orient JSON), KPIs, summary, validation."""

    __tablename__ = "plans"
    id: Mapped[int] = mapped_column(primary_key=True)
    version_id: Mapped[int] = mapped_column(
        ForeignKey("scenario_versions.id", ondelete="CASCADE"), index=True
    )
    name: Mapped[str] = mapped_column(String(200))
    settings: Mapped[dict] = mapped_column(Json)
    schedule: Mapped[dict] = mapped_column(Json)
    trains: Mapped[dict] = mapped_column(Json)
    kpis: Mapped[dict] = mapped_column(Json)
    summary: Mapped[dict] = mapped_column(Json)
    validation: Mapped[dict] = mapped_column(Json)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)


# parallel to PlanRow by design: each table spells out its own columns (the schema)
class ExperimentRow(Base):
    """A what-if experiment: the base version, the varied parameters and run settings."""

    __tablename__ = "experiments"
    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    base_version_id: Mapped[int] = mapped_column(
        ForeignKey("scenario_versions.id", ondelete="CASCADE"), index=True
    )
    params: Mapped[list] = mapped_column(Json)
    settings: Mapped[dict] = mapped_column(Json)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)


class VariantRow(Base):
    """One variant of an experiment: its values, outcome, result row and plan (if any)."""

    __tablename__ = "experiment_variants"
    __table_args__ = (UniqueConstraint("experiment_id", "idx"),)
    id: Mapped[int] = mapped_column(primary_key=True)
    experiment_id: Mapped[int] = mapped_column(ForeignKey("experiments.id", ondelete="CASCADE"))
    idx: Mapped[int] = mapped_column(Integer)
    status: Mapped[str] = mapped_column(String(40))
    reason: Mapped[str] = mapped_column(Text, default="")
    row: Mapped[dict] = mapped_column(Json)
    plan_id: Mapped[int | None] = mapped_column(ForeignKey("plans.id", ondelete="SET NULL"))


class RunRow(Base):
    """A replay (online simulation) run of a scenario version: settings, summary, tables.

    Nothing writes these any more (replays go to folders, `online/publish/outputs.py`);
    the table stays so that stores holding runs keep their schema, and deleting a
    scenario still names its runs in the tombstone."""

    __tablename__ = "replay_runs"
    id: Mapped[int] = mapped_column(primary_key=True)
    version_id: Mapped[int] = mapped_column(
        ForeignKey("scenario_versions.id", ondelete="CASCADE"), index=True
    )
    name: Mapped[str] = mapped_column(String(200))
    settings: Mapped[dict] = mapped_column(Json)
    summary: Mapped[dict] = mapped_column(Json)
    tables: Mapped[dict] = mapped_column(Json)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)


class AuditRow(Base):
    """One thing someone did to the store: who (id, role, how identified), what, when.

    `action` is save, rename, delete, publish or assign_role; the object is named by
    kind (scenario, plan, experiment, replay_run, publication, user), id and name;
    `detail` holds the rest (version number, old and new name, tombstone id ...).
    """

    __tablename__ = "audit_log"
    __table_args__ = (Index("ix_audit_object", "object_type", "object_id"),)
    id: Mapped[int] = mapped_column(primary_key=True)
    at: Mapped[datetime] = mapped_column(UtcDateTime, default=now, index=True)
    actor: Mapped[str] = mapped_column(String(200), index=True)
    actor_role: Mapped[str] = mapped_column(String(20))
    source: Mapped[str] = mapped_column(String(20))  # oidc | local | cli
    action: Mapped[str] = mapped_column(String(40))
    object_type: Mapped[str] = mapped_column(String(40))
    object_id: Mapped[str] = mapped_column(String(200))
    object_name: Mapped[str] = mapped_column(String(200), default="")
    detail: Mapped[dict] = mapped_column(Json, default=dict)


class TombstoneRow(Base):
    """What a deletion removed: the object's own rows as JSON, who and when."""

    __tablename__ = "tombstones"
    id: Mapped[int] = mapped_column(primary_key=True)
    object_type: Mapped[str] = mapped_column(String(40))
    object_id: Mapped[int] = mapped_column(Integer)
    name: Mapped[str] = mapped_column(String(200))
    deleted_by: Mapped[str] = mapped_column(String(200))
    deleted_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)
    content: Mapped[dict] = mapped_column(Json)


class RoleRow(Base):
    """A role assigned in the store to a signed-in user (by e-mail or subject)."""

    __tablename__ = "user_roles"
    user_id: Mapped[str] = mapped_column(String(200), primary_key=True)
    role: Mapped[str] = mapped_column(String(20))
    assigned_by: Mapped[str] = mapped_column(String(200))
    assigned_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)


class PublicationRow(Base):
    """Movement authorities issued to the trains: the document, the plan behind it."""

    __tablename__ = "publications"
    id: Mapped[int] = mapped_column(primary_key=True)
    scenario_name: Mapped[str] = mapped_column(String(200))
    # the stored scenario version, when the plan came from one; no foreign key: the
    # record of what trains were told outlives a deleted scenario
    version_id: Mapped[int | None] = mapped_column(Integer)
    issued_min: Mapped[float] = mapped_column(Float)
    document: Mapped[dict] = mapped_column(Json)  # the authorities JSON (authority.py)
    schedule: Mapped[dict] = mapped_column(Json)  # the published plan's timetable
    published_by: Mapped[str] = mapped_column(String(200))
    published_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)


class WorkspaceRow(Base):
    """One user's dashboard work in progress: the scenario as edited and its plans.

    Private scratch, one row per user, overwritten on every save: not a shared record,
    so it is neither versioned nor audited (saving to the library is)."""

    __tablename__ = "workspaces"
    user_id: Mapped[str] = mapped_column(String(200), primary_key=True)
    data: Mapped[dict] = mapped_column(Json)
    digest: Mapped[str] = mapped_column(String(64))  # sha256 of the data: skip equal saves
    saved_at: Mapped[datetime] = mapped_column(UtcDateTime, default=now)
