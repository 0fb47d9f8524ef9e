"""Who may do what: users, the four roles and the permission check the core applies.

Roles are ordered, each allowed everything the ones below it are:

    viewer < planner < dispatcher < admin

- viewer: reads plans, Compare, presentation mode;
- planner: edits scenarios, solves, runs sweeps, saves (and renames) to the store;
- dispatcher: runs Live, publishes plans and movement authorities;
- admin: deletes from the store, assigns roles, reads the audit trail.

`require(user, action)` raises `AccessDenied` (a `PermissionError`) with a plain
sentence; the store's mutating methods and the movement-authority publication call
it, so a page, a script or a future API cannot bypass it.

Who acts when nobody is named (`default_user()`): on a single-user installation
(the default, `make run`) the operating-system user with full rights; on a served
installation (`MINEPLAN_SERVE=1`, `make serve`) nobody, so a call that does not
name the signed-in user is refused.
"""

from __future__ import annotations

import getpass
import os
from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum

SERVE_ENV = "MINEPLAN_SERVE"


class Role(IntEnum):
    """The roles, in order: a higher role may do everything a lower one may."""

    VIEWER = 1
    PLANNER = 2
    DISPATCHER = 3
    ADMIN = 4

    @property
    def label(self) -> str:
        return self.name.lower()

    @classmethod
    def parse(cls, text: str) -> Role:
        """A role from its name ('planner', 'Planner'); ValueError naming the four."""
        try:
            return cls[str(text).strip().upper()]
        except KeyError:
            names = ", ".join(r.label for r in cls)
            raise ValueError(f"unknown role {text!r} (roles: {names})") from None


#: action -> (the least role allowed, what it is in words)
ACTIONS: dict[str, tuple[Role, str]] = {
    "view": (Role.VIEWER, "read plans"),
    "edit": (Role.PLANNER, "edit scenarios"),
    "solve": (Role.PLANNER, "solve plans"),
    "sweep": (Role.PLANNER, "run experiments"),
    "save": (Role.PLANNER, "save or rename in the store"),
    "run_live": (Role.DISPATCHER, "run the Live shift"),
    "publish": (Role.DISPATCHER, "publish plans and movement authorities"),
    "delete": (Role.ADMIN, "delete from the store"),
    "assign_roles": (Role.ADMIN, "assign roles"),
    "audit": (Role.ADMIN, "read the audit trail"),
}


class AccessDenied(PermissionError):
    """The acting user's role does not allow the action (nothing was done)."""

    def __init__(self, message: str, user: User | None = None, action: str = ""):
        super().__init__(message)
        self.user, self.action = user, action


@dataclass(frozen=True)
class User:
    """Someone acting: a stable id (e-mail, or the OS user), a display name, a role.

    `source` says how they were identified: "oidc" (signed in), "local" (the
    single-user dashboard) or "cli" (the command line).
    """

    id: str
    role: Role
    name: str = ""
    source: str = "oidc"

    @property
    def label(self) -> str:
        return self.name or self.id


def can(user: User | None, action: str) -> bool:
    """Whether `user` may do `action` (False for nobody)."""
    least, _ = _action(action)
    return user is not None and user.role >= least


def require(user: User | None, action: str) -> User:
    """`user` if their role allows `action`, else `AccessDenied` saying why."""
    least, what = _action(action)
    if user is None:
        raise AccessDenied(f"Nobody is signed in: signing in is needed to {what}.", None, action)
    if user.role < least:
        raise AccessDenied(
            f"{user.label} ({user.role.label}) may not {what}: that needs the "
            f"{least.label} role or higher.",
            user,
            action,
        )
    return user


def _action(action: str) -> tuple[Role, str]:
    try:
        return ACTIONS[action]
    except KeyError:
        raise ValueError(f"unknown action {action!r} (known: {', '.join(ACTIONS)})") from None


def served() -> bool:
    """True when this installation is served to a team (`MINEPLAN_SERVE=1`)."""
    return os.environ.get(SERVE_ENV, "").strip().lower() in ("1", "true", "yes", "on")


def os_user(source: str = "cli") -> User:
    """The operating-system user, with full rights (whoever runs the process owns it)."""
    try:
        name = getpass.getuser()
    except (KeyError, OSError):  # no passwd entry (some containers)
        name = f"uid-{os.getuid()}"
    return User(id=name, role=Role.ADMIN, name=name, source=source)


def default_user() -> User | None:
    """Who acts when a call names nobody: the local OS user, or nobody when served."""
    return None if served() else os_user("local")


# ---- signed-in users: identity and role from the ID token's claims ------------------


@dataclass(frozen=True)
class RoleSettings:
    """Where roles come from (the `[mineplan]` table of `.streamlit/secrets.toml`).

    `roles_claim`: the ID-token claim listing the user's roles (a dotted path such
    as `realm_access.roles` reaches into nested claims); a value names a role when it is
    exactly `role_prefix` + the role's lower-case name (e.g. "mineplan-planner").
    `default_role`: the role of a signed-in user whom neither the claim nor the store's
    roles table names; empty means such a user gets no access.
    """

    roles_claim: str = "roles"
    role_prefix: str = ""
    default_role: str = "viewer"

    @classmethod
    def from_mapping(cls, data: Mapping | None) -> RoleSettings:
        data = dict(data or {})
        out = cls(
            roles_claim=str(data.get("roles_claim", cls.roles_claim)),
            role_prefix=str(data.get("role_prefix", cls.role_prefix)),
            default_role=str(data.get("default_role", cls.default_role)),
        )
        if out.default_role:
            try:  # a typo fails at once, with the four names
                Role.parse(out.default_role)
            except ValueError as exc:
                raise ValueError(f"[mineplan] default_role: {exc}") from None
        return out


def user_id(claims: Mapping) -> str:
    """The stable id of a signed-in user: e-mail, else preferred username, else subject."""
    for key in ("email", "preferred_username", "sub"):
        value = claims.get(key)
        if value:
            return str(value).strip().lower()
    raise ValueError("the identity provider sent no email, preferred_username or sub claim")


def claimed_role(claims: Mapping, settings: RoleSettings) -> Role | None:
    """The highest role the ID token's roles claim names, if it names any.

    A value names a role only when it is exactly `role_prefix` + the role's name
    ("mineplan-admin" with the prefix "mineplan-"): no trimming, no case folding, no
    substring. The claim is a security boundary: "Admin ", "admin-ish" or, with a
    prefix configured, an unprefixed "admin" (another application's role) name none.
    """
    value: object = claims
    for part in settings.roles_claim.split("."):
        value = value.get(part) if isinstance(value, Mapping) else None
    if value is None:
        return None
    values = [value] if isinstance(value, str) else list(value) if isinstance(value, list) else []
    by_claim = {settings.role_prefix + role.label: role for role in Role}
    found = [by_claim[item] for item in values if isinstance(item, str) and item in by_claim]
    return max(found) if found else None


def signed_in_user(
    claims: Mapping, settings: RoleSettings, stored: Role | None
) -> tuple[User, str] | tuple[None, str]:
    """(the user, where the role came from) for a signed-in user's claims.

    The ID token's claim wins (the identity provider is the authority when it says),
    then the store's roles table (`stored`), then `default_role`. No role at all
    gives (None, reason).
    """
    uid = user_id(claims)
    name = str(claims.get("name") or claims.get("preferred_username") or uid)
    role, source = claimed_role(claims, settings), "ID token"
    if role is None and stored is not None:
        role, source = stored, "roles table"
    if role is None and settings.default_role:
        role, source = Role.parse(settings.default_role), "default"
    if role is None:
        return None, f"{uid} has no MinePlan role yet: ask an admin to assign one."
    return User(id=uid, role=role, name=name, source="oidc"), source
