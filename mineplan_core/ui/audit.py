"""What the Audit page needs besides layout: filter choices, date windows, role choices."""

from __future__ import annotations

from datetime import UTC, date, datetime, time, timedelta

from ..store.access import Role

#: object kinds in the audit trail, as the filter offers them
OBJECT_KINDS = {
    "": "any object",
    "scenario": "scenarios",
    "plan": "plans",
    "experiment": "experiments",
    "replay_run": "replay runs",
    "publication": "published movement authorities",
    "user": "users (role changes)",
}
#: the role picker: "" takes an assigned role away
ROLE_CHOICES = {r.label: r.label for r in Role} | {"": "(no assigned role)"}


def window(start: date | None, end: date | None) -> tuple[datetime | None, datetime | None]:
    """(since, until) in UTC for the days `start` .. `end`, both included."""
    since = datetime.combine(start, time(0), UTC) if start else None
    until = datetime.combine(end + timedelta(days=1), time(0), UTC) if end else None
    return since, until


def chosen_role(label: str) -> Role | None:
    """The Role a ROLE_CHOICES key names (None: no assigned role)."""
    return Role.parse(label) if label else None
