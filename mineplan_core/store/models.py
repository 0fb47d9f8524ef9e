"""The store's tables (SQLAlchemy 2 declarative ORM).

scenarios 1-n scenario_versions 1-n plans; a plan refers to the exact version it was
solved from, and versions are never updated (editing writes a new one). Experiments
own their variant scenarios and plans; deleting a parent deletes what it owns
(ON DELETE CASCADE in the database, so SQLite and PostgreSQL behave the same; an
experiment's variant scenarios are the one link the store deletes itself).
"""

from __future__ import annotations

from datetime import UTC, datetime

from sqlalchemy import JSON, DateTime, ForeignKey, Integer, String, Text, UniqueConstraint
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
SCHEMA_VERSION = 1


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
    """A replay (online simulation) run of a scenario version: settings, summary, tables."""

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
