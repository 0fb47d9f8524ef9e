"""`python -m mineplan_core roles` and `audit`: the store's people and its trail.

Both act as the operating-system user (full rights: whoever runs a shell on the
server owns the store anyway) and record that user in the audit trail, so the first
admin of a served installation is assigned here.
"""

from __future__ import annotations

import argparse
import sys
from datetime import UTC, datetime


def register(subparsers) -> None:
    """Add the `roles` and `audit` commands to the main parser."""
    r = subparsers.add_parser(
        "roles",
        help="list or assign the roles of signed-in users (in $MINEPLAN_DB)",
        description="Roles kept in the store for users who sign in (by e-mail): viewer, "
        "planner, dispatcher, admin. A role the ID token names takes precedence.",
    )
    what = r.add_subparsers(dest="roles_command", required=True)
    what.add_parser("list", help="every assigned role")
    s = what.add_parser("set", help="assign a role")
    s.add_argument("user", help="the user's e-mail (or subject)")
    s.add_argument("role", help="viewer, planner, dispatcher or admin")
    d = what.add_parser("remove", help="take a user's assigned role away")
    d.add_argument("user")
    r.set_defaults(func=roles)

    a = subparsers.add_parser(
        "audit",
        help="write the audit trail as CSV (who saved, deleted, published, assigned what)",
    )
    a.add_argument("--out", default="-", help="CSV file (default: standard output)")
    a.add_argument("--user", action="append", default=None, help="only this user (repeat)")
    a.add_argument("--object", default=None, help="only this kind: scenario, plan, ...")
    a.add_argument("--since", default=None, help="ISO date or time (UTC unless given)")
    a.set_defaults(func=audit)


def _store():
    from . import default_store
    from .access import os_user

    return default_store().as_user(os_user())


def roles(args: argparse.Namespace) -> int:
    from .access import Role

    store = _store()
    if args.roles_command == "list":
        for a in store.list_roles():
            print(f"{a.user_id}\t{a.role.label}\t{a.assigned_by}\t{a.assigned_at:%Y-%m-%d %H:%M}")
        return 0
    role = Role.parse(args.role) if args.roles_command == "set" else None
    store.set_role(args.user, role)
    done = f"is now {role.label}" if role else "has no assigned role now"
    print(f"{args.user.strip().lower()} {done} (recorded as {store.actor.id})", file=sys.stderr)
    return 0


def audit(args: argparse.Namespace) -> int:
    from .audit import audit_csv

    since = None
    if args.since:
        since = datetime.fromisoformat(args.since)
        since = since if since.tzinfo else since.replace(tzinfo=UTC)
    table = _store().audit_log(actors=args.user, object_type=args.object, since=since)
    data = audit_csv(table)
    if args.out == "-":
        sys.stdout.write(data.decode("utf-8"))
    else:
        with open(args.out, "wb") as f:
            f.write(data)
        print(f"wrote {len(table)} audit rows to {args.out}", file=sys.stderr)
    return 0
