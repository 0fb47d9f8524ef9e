"""The audit trail and the acting user of the store (mixed into `Store`).

Every change the store makes is checked against the acting user's role
(`access.require`) and recorded, in the same transaction, as one `audit_log` row:
who (id, role, how identified), when, what (save, rename, delete, publish,
assign_role) and to which object. A deletion also writes a tombstone holding the
object's own rows as JSON, so nothing disappears without a trace.

The acting user is the one a call names (`user=`), else the one the store was bound
to (`store.as_user(u)`, what the dashboard does once per run), else
`access.default_user()`: the local OS user on a single-user installation, nobody
(refused) on a served one.
"""

from __future__ import annotations

import copy
import json
from datetime import date, datetime
from typing import Self

import pandas as pd
from sqlalchemy import func, or_, select
from sqlalchemy.orm import Session

from ..results.writers import csv_bytes
from .access import User, default_user, require
from .models import AuditRow, TombstoneRow
from .records import NotFound, to_json_safe

AUDIT_COLUMNS = ["id", "at", "actor", "actor_role", "source", "action", "object_type"]
AUDIT_COLUMNS += ["object_id", "object_name", "detail"]


def plain(value):
    """A JSON-ready copy: time stamps as ISO text, containers walked."""
    if isinstance(value, datetime | date):
        return value.isoformat()
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


def row_data(row, only: tuple[str, ...] | None = None) -> dict:
    """A table row as a dict of its columns (all, or `only` these)."""
    keys = only or tuple(c.key for c in row.__table__.columns)
    return {k: plain(getattr(row, k)) for k in keys}


class Audited:
    """The acting user, the permission check and the audit records of every change."""

    actor: User | None = None

    def as_user(self, user: User | None) -> Self:
        """This store acting as `user`: the same database, each change checked for them."""
        view = copy.copy(self)
        view.actor = user
        return view

    def acting(self, user: User | None = None) -> User | None:
        """Who acts for a call: `user`, else the bound user, else the installation default."""
        if user is not None:
            return user
        return self.actor if self.actor is not None else default_user()

    def _allow(self, user: User | None, action: str) -> User:
        """The acting user, if their role allows `action` (else `AccessDenied`)."""
        return require(self.acting(user), action)

    @staticmethod
    def _record(
        s: Session, actor: User, action: str, kind: str, object_id, name: str = "", **detail
    ) -> None:
        s.add(
            AuditRow(
                actor=actor.id,
                actor_role=actor.role.label,
                source=actor.source,
                action=action,
                object_type=kind,
                object_id=str(object_id),
                object_name=(name or "")[:200],
                detail=to_json_safe(plain(detail)),
            )
        )

    def _bury(self, s: Session, actor: User, kind: str, object_id: int, name: str, content) -> int:
        """Write the tombstone of a deleted object and its audit row; the tombstone id."""
        tomb = TombstoneRow(
            object_type=kind,
            object_id=object_id,
            name=name[:200],
            deleted_by=actor.id,
            content=to_json_safe(plain(content)),
        )
        s.add(tomb)
        s.flush()
        self._record(s, actor, "delete", kind, object_id, name, tombstone=tomb.id)
        return tomb.id

    # ---- reading the trail (admins) -----------------------------------------------

    def audit_log(
        self,
        *,
        user: User | None = None,
        actors: list[str] | None = None,
        object_type: str | None = None,
        text: str = "",
        since: datetime | None = None,
        until: datetime | None = None,
        limit: int | None = None,
    ) -> pd.DataFrame:
        """The audit trail, newest first, filtered by who, which object and when.

        `actors`: user ids; `object_type`: scenario, plan, experiment, replay_run,
        publication or user; `text`: part of the object's name or id (any case);
        `since` / `until`: time-zone aware bounds (inclusive / exclusive).
        """
        self._allow(user, "audit")
        q = select(AuditRow).order_by(AuditRow.at.desc(), AuditRow.id.desc())
        if actors:
            q = q.where(AuditRow.actor.in_(actors))
        if object_type:
            q = q.where(AuditRow.object_type == object_type)
        if text.strip():
            like = f"%{text.strip().lower()}%"
            q = q.where(
                or_(func.lower(AuditRow.object_name).like(like), AuditRow.object_id.like(like))
            )
        if since is not None:
            q = q.where(AuditRow.at >= since)
        if until is not None:
            q = q.where(AuditRow.at < until)
        if limit:
            q = q.limit(limit)
        with self._tx() as s:
            rows = [row_data(r, tuple(AUDIT_COLUMNS)) for r in s.scalars(q)]
        table = pd.DataFrame(rows, columns=AUDIT_COLUMNS)
        table["at"] = pd.to_datetime(table["at"], utc=True, format="ISO8601")
        return table

    def audit_actors(self, *, user: User | None = None) -> list[str]:
        """Everyone who appears in the audit trail, sorted."""
        self._allow(user, "audit")
        with self._tx() as s:
            return sorted(s.scalars(select(AuditRow.actor).distinct()))

    def load_tombstone(self, tombstone_id: int, *, user: User | None = None) -> dict:
        """What a deletion removed: kind, id, name, who, when and the rows as JSON."""
        self._allow(user, "audit")
        with self._tx() as s:
            tomb = s.get(TombstoneRow, tombstone_id)
            if tomb is None:
                raise NotFound(f"tombstone {tombstone_id} does not exist")
            return row_data(tomb)


def audit_csv(table: pd.DataFrame) -> bytes:
    """The audit table as CSV (UTF-8): time stamps in ISO form, `detail` as JSON text."""
    out = table.copy()
    if not out.empty:
        out["at"] = out["at"].map(lambda t: t.isoformat())
        out["detail"] = out["detail"].map(lambda d: json.dumps(d, sort_keys=True))
    return csv_bytes(out)  # names and notes neutralised: no cell runs as a formula
