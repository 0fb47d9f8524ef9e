"""The permission model: roles in order, plain refusals, who acts, roles from claims."""

from __future__ import annotations

import getpass

import pytest

from mineplan_core.store.access import (
    ACTIONS,
    AccessDenied,
    Role,
    RoleSettings,
    User,
    can,
    claimed_role,
    default_user,
    require,
    signed_in_user,
    user_id,
)

ALLOWED = {
    Role.VIEWER: {"view"},
    Role.PLANNER: {"view", "edit", "solve", "sweep", "save"},
    Role.DISPATCHER: {"view", "edit", "solve", "sweep", "save", "run_live", "publish"},
    Role.ADMIN: set(ACTIONS),
}


@pytest.mark.parametrize("role", list(Role))
def test_each_role_may_do_exactly_its_actions_and_those_below(role):
    """viewer < planner < dispatcher < admin: `can` and `require` agree with the table."""
    u = User(id=f"{role.label}@mine.test", role=role)
    assert {a for a in ACTIONS if can(u, a)} == ALLOWED[role]
    for action in ACTIONS:
        if action in ALLOWED[role]:
            assert require(u, action) is u
        else:
            with pytest.raises(AccessDenied):
                require(u, action)


def test_a_refusal_is_one_plain_sentence_naming_who_what_and_the_role_needed():
    """A viewer publishing is told who they are, what they tried and which role it needs."""
    viewer = User(id="vera@mine.test", role=Role.VIEWER, name="Vera")
    with pytest.raises(PermissionError) as info:
        require(viewer, "publish")
    assert str(info.value) == (
        "Vera (viewer) may not publish plans and movement authorities: that needs the "
        "dispatcher role or higher."
    )
    assert isinstance(info.value, AccessDenied) and info.value.action == "publish"
    with pytest.raises(AccessDenied, match="Nobody is signed in: signing in is needed to delete"):
        require(None, "delete")
    with pytest.raises(ValueError, match="unknown action 'fly'"):
        can(viewer, "fly")
    with pytest.raises(ValueError, match="roles: viewer, planner, dispatcher, admin"):
        Role.parse("boss")


def test_single_user_acts_as_the_os_user_and_served_as_nobody(monkeypatch):
    """Unserved, nobody named means the OS user with full rights; served, it means nobody."""
    monkeypatch.delenv("MINEPLAN_SERVE", raising=False)
    local = default_user()
    assert (local.id, local.role, local.source) == (getpass.getuser(), Role.ADMIN, "local")
    monkeypatch.setenv("MINEPLAN_SERVE", "1")
    assert default_user() is None


def test_roles_come_from_the_claim_then_the_table_then_the_default():
    """The ID token's claim wins, then the store's table, then default_role (or none)."""
    settings = RoleSettings(roles_claim="mineplan_roles")
    claims = {"sub": "u1", "email": "Ann@Mine.Test", "name": "Ann"}
    user, source = signed_in_user(
        {**claims, "mineplan_roles": ["viewer", "dispatcher", "other-app"]}, settings, Role.ADMIN
    )
    assert (user.id, user.name, user.role, source) == (
        "ann@mine.test", "Ann", Role.DISPATCHER, "ID token"
    )  # fmt: skip
    user, source = signed_in_user(claims, settings, Role.PLANNER)
    assert (user.role, source) == (Role.PLANNER, "roles table")
    user, source = signed_in_user(claims, settings, None)
    assert (user.role, source) == (Role.VIEWER, "default")
    nobody, why = signed_in_user(claims, RoleSettings(default_role=""), None)
    assert nobody is None and why.startswith("ann@mine.test has no MinePlan role yet")


def test_a_role_claim_matches_only_exactly():
    """Only prefix + the role's name maps: no trimming, case folding, substring, and with
    a prefix configured an unprefixed role (another application's) names none."""
    plain = RoleSettings()
    for near in ("admin-ish", "Admin ", "Admin", " admin", "ADMIN", "administrator", "xadmin"):
        assert claimed_role({"roles": [near]}, plain) is None, near
    assert claimed_role({"roles": ["admin-ish", "Admin ", "viewer"]}, plain) == Role.VIEWER
    keycloak = RoleSettings(roles_claim="realm_access.roles", role_prefix="mineplan-")
    for near in ("admin", "Mineplan-admin", "mineplan-Admin", "mineplan-admin ", "mineplan-"):
        assert claimed_role({"realm_access": {"roles": [near]}}, keycloak) is None, near
    assert claimed_role({"realm_access": {"roles": ["mineplan-admin"]}}, keycloak) == Role.ADMIN
    assert claimed_role({"roles": [["admin"], {"admin": 1}, 4]}, plain) is None


def test_nested_claims_prefixes_and_ids():
    """Keycloak-style nested claims, prefixed role names, and the id fallbacks."""
    keycloak = {"realm_access": {"roles": ["offline_access", "mineplan-planner"]}}
    settings = RoleSettings(roles_claim="realm_access.roles", role_prefix="mineplan-")
    assert claimed_role(keycloak, settings) == Role.PLANNER
    assert claimed_role({"roles": "admin"}, RoleSettings()) == Role.ADMIN
    assert claimed_role({"roles": ["x"]}, RoleSettings()) is None
    assert user_id({"preferred_username": "Bob", "sub": "s"}) == "bob"
    assert user_id({"sub": "abc"}) == "abc"
    with pytest.raises(ValueError, match="default_role"):
        RoleSettings.from_mapping({"default_role": "boss"})
