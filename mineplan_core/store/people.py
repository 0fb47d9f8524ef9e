"""Roles assigned in the store, and published movement authorities (mixed into `Store`).

A signed-in user's role comes from the ID token when the identity provider sends
it (`access.claimed_role`), else from the `user_roles` table kept here. Assigning
a role is an admin's (`assign_roles`) and recorded in the audit trail; so is every
publication of movement authorities (a dispatcher's `publish`).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime

import pandas as pd
from sqlalchemy import delete, select

from ..model.scenario import clean_id
from .access import AccessDenied, Role, User
from .audit import plain
from .models import PublicationRow, RoleRow, now
from .records import NotFound, table_from_json, table_to_json, to_json_safe
from .store import StoreBase


@dataclass(frozen=True)
class RoleAssignment:
    """A role the store assigns to a user id, by whom and when."""

    user_id: str
    role: Role
    assigned_by: str
    assigned_at: datetime


@dataclass(frozen=True)
class PublicationInfo:
    """Movement authorities issued: which plan, for which minute, by whom, when."""

    id: int
    scenario_name: str
    version_id: int | None
    issued_min: float
    published_by: str
    published_at: datetime
    n_trains: int


class PeopleStore(StoreBase):
    """The roles table and the publications of movement authorities."""

    # ---- roles -------------------------------------------------------------------

    def role_of(self, user_id: str) -> Role | None:
        """The role the store assigns to `user_id` (any case), if any."""
        with self._tx() as s:
            row = s.get(RoleRow, user_id.strip().lower())
            return Role.parse(row.role) if row is not None else None

    def list_roles(self) -> list[RoleAssignment]:
        """Every role assigned in the store, by user id."""
        with self._tx() as s:
            rows = s.scalars(select(RoleRow).order_by(RoleRow.user_id))
            return [
                RoleAssignment(r.user_id, Role.parse(r.role), r.assigned_by, r.assigned_at)
                for r in rows
            ]

    def set_role(self, user_id: str, role: Role | None, *, user: User | None = None) -> None:
        """Assign `role` to `user_id` (None: take the assignment away); an admin's.

        Nobody changes their own role here (so the last admin cannot lock everyone
        out by accident); another admin, or the `roles` command on the server, can.
        """
        actor = self._allow(user, "assign_roles")
        uid = user_id.strip().lower()
        if not uid:
            raise ValueError("a user id (e-mail) cannot be empty")
        uid = clean_id(uid, "user id")  # never a formula in the audit CSV, one NFC form
        if uid == actor.id.lower() and actor.source == "oidc":
            raise AccessDenied(
                f"{actor.label} may not change their own role: ask another admin, or use "
                "`python -m mineplan_core roles` on the server.",
                actor,
                "assign_roles",
            )
        with self._tx(write=True) as s:
            row = s.get(RoleRow, uid)
            old = row.role if row is not None else None
            new = role.label if role is not None else None
            if old == new:
                return
            if role is None:
                s.execute(delete(RoleRow).where(RoleRow.user_id == uid))
            elif row is None:
                s.add(RoleRow(user_id=uid, role=new, assigned_by=actor.id))
            else:
                row.role, row.assigned_by, row.assigned_at = new, actor.id, now()
            self._record(s, actor, "assign_role", "user", uid, uid, old_role=old, role=new)

    # ---- publications ------------------------------------------------------------

    # the store's half of online.publish.authority.publish_authorities, hence the like signature
    def publish_authorities(
        self,
        *,
        scenario_name: str,
        document: dict,
        schedule: pd.DataFrame,
        issued_min: float,
        version_id: int | None = None,
        user: User | None = None,
    ) -> int:
        """Record movement authorities issued to the trains (a dispatcher's); the id.

        `document` is the authorities JSON (`online.authority.authorities_document`),
        `schedule` the published plan they were cut from.
        """
        actor = self._allow(user, "publish")
        with self._tx(write=True) as s:
            row = PublicationRow(
                scenario_name=scenario_name[:200],
                version_id=version_id,
                issued_min=float(issued_min),
                document=to_json_safe(plain(document)),
                schedule=table_to_json(schedule),
                published_by=actor.id,
            )
            s.add(row)
            s.flush()
            trains = len(document.get("trains", []))
            self._record(
                s, actor, "publish", "publication", row.id, scenario_name,
                issued_min=float(issued_min), trains=trains, version_id=version_id,
            )  # fmt: skip
            return row.id

    def list_publications(self) -> list[PublicationInfo]:
        """Every publication, newest first."""
        with self._tx() as s:
            rows = s.scalars(select(PublicationRow).order_by(PublicationRow.id.desc()))
            return [
                PublicationInfo(
                    r.id,
                    r.scenario_name,
                    r.version_id,
                    r.issued_min,
                    r.published_by,
                    r.published_at,
                    len(r.document.get("trains", [])),
                )  # fmt: skip
                for r in rows
            ]

    def load_publication(self, publication_id: int) -> dict:
        """A publication: its document, the plan's timetable, who and when."""
        with self._tx() as s:
            r = s.get(PublicationRow, publication_id)
            if r is None:
                raise NotFound(f"publication {publication_id} does not exist")
            return {
                "id": r.id,
                "scenario_name": r.scenario_name,
                "version_id": r.version_id,
                "issued_min": r.issued_min,
                "document": r.document,
                "schedule": table_from_json(r.schedule),
                "published_by": r.published_by,
                "published_at": r.published_at,
            }
