"""Roles in the core and the audit trail, on SQLite and a real PostgreSQL (tests/pg.py)."""

from __future__ import annotations

import csv
import io
import json
from datetime import UTC, datetime, timedelta
from types import SimpleNamespace

import pytest
from sqlalchemy import inspect, text

from mineplan_core.online.publish.authority import movement_authorities, publish_authorities
from mineplan_core.solve import plan_scenario
from mineplan_core.store import Store, audit_csv
from mineplan_core.store.access import AccessDenied, Role, User
from mineplan_core.store.models import SCHEMA_VERSION
from tests.helpers import paper_case

VIEWER = User("vera@mine.test", Role.VIEWER, "Vera")
PLANNER = User("pat@mine.test", Role.PLANNER, "Pat")
DISPATCHER = User("dan@mine.test", Role.DISPATCHER, "Dan")
ADMIN = User("ada@mine.test", Role.ADMIN, "Ada")


@pytest.fixture(scope="module")
def solved():
    """Paper case 3 solved once (three trains)."""
    return plan_scenario(paper_case(3), time_limit_s=20)


def variant(solved, index=1):
    """One solved variant of an experiment, as `save_experiment` takes it."""
    return SimpleNamespace(
        index=index, status="optimal", reason="", row={"variant": index},
        scenario=solved.scenario, schedule=solved.schedule, trains=solved.trains,
        summary=solved.summary,
    )  # fmt: skip


def trail(store) -> list[tuple]:
    """(actor, role, action, object type, object name) of every audit row, oldest first."""
    t = store.audit_log(user=ADMIN)
    rows = t[["actor", "actor_role", "action", "object_type", "object_name"]]
    return [tuple(r) for r in rows.itertuples(index=False)][::-1]


def test_every_change_records_who_and_when(store, solved):
    """Versions, plans, experiments, renames, publications, deletions and role
    changes each leave one audit row naming the user, their role and the time."""
    before = datetime.now(UTC) - timedelta(seconds=1)
    ref = store.save_scenario(solved.scenario, name="Line 1", user=PLANNER)
    edited = solved.scenario.model_copy(update={"horizon_min": 30.0})
    store.save_scenario(edited, scenario_id=ref.id, base_version=1, user=PLANNER)
    store.save_scenario(edited, scenario_id=ref.id, base_version=2, user=PLANNER)  # unchanged
    plan_id = store.save_plan(solved, version_id=ref.version_id, name="p1", user=PLANNER)
    store.rename_plan(plan_id, "issued", user=PLANNER)
    exp_id = store.save_experiment(
        "sidings", base_version_id=ref.version_id, params=[], settings={},
        variants=[variant(solved)], user=PLANNER,
    )  # fmt: skip
    pub = publish_authorities(store, solved.scenario, solved.schedule, 0.0, user=DISPATCHER)
    store.delete_experiment(exp_id, user=ADMIN)
    store.set_role("pat@mine.test", Role.DISPATCHER, user=ADMIN)
    after = datetime.now(UTC) + timedelta(seconds=1)

    assert trail(store) == [
        ("pat@mine.test", "planner", "save", "scenario", "Line 1"),
        ("pat@mine.test", "planner", "save", "scenario", "Line 1"),
        ("pat@mine.test", "planner", "save", "plan", "p1"),
        ("pat@mine.test", "planner", "rename", "plan", "issued"),
        ("pat@mine.test", "planner", "save", "experiment", "sidings"),
        ("dan@mine.test", "dispatcher", "publish", "publication", solved.scenario.name),
        ("ada@mine.test", "admin", "delete", "experiment", "sidings"),
        ("ada@mine.test", "admin", "assign_role", "user", "pat@mine.test"),
    ]
    log = store.audit_log(user=ADMIN)
    assert log["at"].between(before, after).all() and (log["source"] == "oidc").all()
    details = list(log["detail"][::-1])
    assert [d["version"] for d in details[:2]] == [1, 2]
    assert details[3]["old_name"] == "p1"
    assert details[4]["variants"] == 1 and details[4]["plans"] == 1
    assert details[5]["trains"] == 3
    assert details[7] == {"old_role": None, "role": "dispatcher"}
    issued = store.load_publication(pub)
    want = movement_authorities(solved.scenario, solved.schedule, 0.0)
    assert issued["published_by"] == "dan@mine.test"
    assert sum(len(t["authorities"]) for t in issued["document"]["trains"]) == len(want)
    assert len(issued["schedule"]) == len(solved.schedule)


def test_a_viewer_is_refused_by_the_core_with_a_clear_error(store, solved):
    """A viewer calling save, rename, delete, publish or assign gets a PermissionError
    naming the role needed, and nothing is written or recorded."""
    ref = store.save_scenario(solved.scenario, user=PLANNER)
    plan_id = store.save_plan(solved, version_id=ref.version_id, user=PLANNER)
    calls = {
        "save or rename in the store: that needs the planner": [
            lambda: store.save_scenario(solved.scenario, user=VIEWER),
            lambda: store.save_plan(solved, version_id=ref.version_id, user=VIEWER),
            lambda: store.save_solved(solved, user=VIEWER),
            lambda: store.rename_scenario(ref.id, "x", user=VIEWER),
        ],
        "delete from the store: that needs the admin": [
            lambda: store.delete_plan(plan_id, user=VIEWER),
            lambda: store.delete_scenario(ref.id, user=VIEWER),
        ],
        "publish plans and movement authorities: that needs the dispatcher": [
            lambda: publish_authorities(store, solved.scenario, solved.schedule, 0.0, user=VIEWER),
        ],
        "assign roles: that needs the admin": [
            lambda: store.set_role("x@mine.test", Role.ADMIN, user=VIEWER),
        ],
        "read the audit trail": [lambda: store.audit_log(user=VIEWER)],
    }
    for words, fns in calls.items():
        for fn in fns:
            with pytest.raises(PermissionError, match=f"^Vera \\(viewer\\) may not {words}"):
                fn()
    with pytest.raises(AccessDenied, match="that needs the admin role"):
        store.delete_plan(plan_id, user=DISPATCHER)
    with pytest.raises(AccessDenied, match="that needs the dispatcher role"):
        publish_authorities(store, solved.scenario, solved.schedule, 0.0, user=PLANNER)
    assert [p.id for p in store.list_plans()] == [plan_id]
    assert store.list_publications() == [] and store.list_roles() == []
    assert [a for _, _, a, _, _ in trail(store)] == ["save", "save"]  # the planner's two


def test_deleting_leaves_a_tombstone_with_what_it_removed(store, solved):
    """Deleting a plan keeps the whole plan; deleting a scenario keeps every version's
    JSON and names the plans that went with it; each deletion is an audit row."""
    ref = store.save_scenario(solved.scenario, name="Line 1", user=PLANNER)
    keep = store.save_plan(solved, version_id=ref.version_id, name="keep", user=PLANNER)
    gone = store.save_plan(solved, version_id=ref.version_id, name="gone", user=PLANNER)
    plan_stone = store.delete_plan(gone, user=ADMIN)
    tomb = store.load_tombstone(plan_stone, user=ADMIN)
    assert (tomb["object_type"], tomb["name"], tomb["deleted_by"]) == ("plan", "gone", ADMIN.id)
    kept = tomb["content"]["plan"]
    assert kept["schedule"]["columns"][:2] == ["train", "leg"]
    assert len(kept["schedule"]["data"]) == len(solved.schedule)
    scenario_stone = store.delete_scenario(ref.id, user=ADMIN)
    content = store.load_tombstone(scenario_stone, user=ADMIN)["content"]
    from mineplan_core.model.scenario import parse_scenario

    assert parse_scenario(content["versions"][0]["data"]) == solved.scenario
    assert [p["name"] for p in content["plans"]] == ["keep"]
    assert store.list_scenarios() == [] and store.list_plans() == []
    log = store.audit_log(user=ADMIN, actors=[ADMIN.id])
    assert sorted(zip(log["object_type"], log["object_id"], strict=True)) == [
        ("plan", str(gone)), ("scenario", str(ref.id)),
    ]  # fmt: skip
    assert sorted(d["tombstone"] for d in log["detail"]) == sorted([plan_stone, scenario_stone])
    assert keep != gone


def test_a_bound_store_acts_as_its_user_and_served_mode_needs_one(store, solved, monkeypatch):
    """`as_user` records its user; unserved, nobody named is the OS user; served
    (MINEPLAN_SERVE=1), a change that names nobody is refused."""
    monkeypatch.delenv("MINEPLAN_SERVE", raising=False)
    store.as_user(PLANNER).save_scenario(solved.scenario, name="bound")
    store.save_scenario(solved.scenario, name="local")
    with pytest.raises(AccessDenied, match=r"Vera \(viewer\) may not save"):
        store.as_user(VIEWER).save_scenario(solved.scenario)
    monkeypatch.setenv("MINEPLAN_SERVE", "1")
    with pytest.raises(AccessDenied, match="Nobody is signed in"):
        store.save_scenario(solved.scenario, name="anonymous")
    log = store.audit_log(user=ADMIN)[::-1]
    assert list(zip(log["object_name"], log["source"], strict=True)) == [
        ("bound", "oidc"), ("local", "local"),
    ]  # fmt: skip
    assert log["actor"].iloc[0] == PLANNER.id and log["actor_role"].iloc[1] == "admin"
    assert [s.name for s in store.list_scenarios()] == ["local", "bound"]


def test_roles_table_assignments_are_an_admins_and_audited(store):
    """Admins assign, change and take away roles; nobody changes their own here."""
    store.set_role(" Pat@Mine.Test ", Role.PLANNER, user=ADMIN)
    assert store.role_of("pat@mine.test") == Role.PLANNER
    store.set_role("pat@mine.test", Role.PLANNER, user=ADMIN)  # unchanged: no record
    store.set_role("pat@mine.test", Role.DISPATCHER, user=ADMIN)
    [a] = store.list_roles()
    assert (a.user_id, a.role, a.assigned_by) == ("pat@mine.test", Role.DISPATCHER, ADMIN.id)
    store.set_role("pat@mine.test", None, user=ADMIN)
    assert store.role_of("pat@mine.test") is None
    with pytest.raises(AccessDenied, match="may not change their own role"):
        store.set_role(ADMIN.id, Role.VIEWER, user=ADMIN)
    with pytest.raises(AccessDenied, match="may not assign roles"):
        store.set_role("x@mine.test", Role.ADMIN, user=DISPATCHER)
    log = store.audit_log(user=ADMIN)[::-1]
    assert [(d["old_role"], d["role"]) for d in log["detail"]] == [
        (None, "planner"), ("planner", "dispatcher"), ("dispatcher", None),
    ]  # fmt: skip


def test_audit_filters_by_user_object_and_time_and_exports_csv(store, solved):
    """The trail filters by user, object kind, name and time window; its CSV has one
    row per entry with the same columns."""
    ref = store.save_scenario(solved.scenario, name="Line 1", user=PLANNER)
    store.save_scenario(paper_case(2), name="Line 2", user=DISPATCHER)
    store.save_plan(solved, version_id=ref.version_id, name="Line 1 plan", user=PLANNER)
    everything = store.audit_log(user=ADMIN)
    assert len(everything) == 3
    assert list(store.audit_log(user=ADMIN, actors=[DISPATCHER.id])["object_name"]) == ["Line 2"]
    assert list(store.audit_log(user=ADMIN, object_type="plan")["object_name"]) == ["Line 1 plan"]
    assert len(store.audit_log(user=ADMIN, text="line 1")) == 2
    assert len(store.audit_log(user=ADMIN, text=str(ref.id), object_type="scenario")) >= 1
    first = everything["at"].min()
    assert len(store.audit_log(user=ADMIN, since=first + timedelta(days=1))) == 0
    assert len(store.audit_log(user=ADMIN, until=first)) == 0
    assert len(store.audit_log(user=ADMIN, since=first, until=first + timedelta(days=1))) == 3
    assert store.audit_actors(user=ADMIN) == sorted([PLANNER.id, DISPATCHER.id])
    rows = list(csv.DictReader(io.StringIO(audit_csv(everything).decode("utf-8"))))
    assert list(rows[0]) == list(everything.columns) and len(rows) == 3
    assert rows[0]["object_name"] == "Line 1 plan" and json.loads(rows[0]["detail"])["version"] == 1
    assert datetime.fromisoformat(rows[0]["at"]).tzinfo is not None


def test_a_schema_1_store_is_upgraded_in_place(store, solved):
    """A store of schema 1 (no audit tables) opens: the tables are added, data kept."""
    ref = store.save_scenario(solved.scenario, name="old", user=PLANNER)
    with store.engine.begin() as conn:
        for table in ("audit_log", "tombstones", "user_roles", "publications"):
            conn.execute(text(f"DROP TABLE {table}"))
        conn.execute(text("UPDATE mineplan_meta SET value = '1' WHERE key = 'schema_version'"))
    reopened = Store(store.url)
    try:
        assert {"audit_log", "tombstones"} <= set(inspect(reopened.engine).get_table_names())
        with reopened.engine.connect() as conn:
            version = conn.execute(text("SELECT value FROM mineplan_meta")).scalar()
        assert version == str(SCHEMA_VERSION)
        assert reopened.open_scenario(ref.id).scenario == solved.scenario
        reopened.delete_scenario(ref.id, user=ADMIN)
        assert list(reopened.audit_log(user=ADMIN)["action"]) == ["delete"]
    finally:
        reopened.close()


def test_the_roles_and_audit_commands_act_as_the_os_user(tmp_path, monkeypatch, capsys):
    """`roles set` assigns as the OS user (recorded with source cli); `audit --out`
    writes the trail as CSV; a bad role is one error line, exit 2."""
    import getpass

    from mineplan_core.cli import main

    monkeypatch.setenv("MINEPLAN_DB", str(tmp_path / "m.db"))
    monkeypatch.setenv("MINEPLAN_SERVE", "1")  # a served installation: the CLI still names its user
    assert main(["roles", "set", "Ada@Mine.Test", "admin"]) == 0
    assert main(["roles", "list"]) == 0
    listed = capsys.readouterr().out.strip().split("\t")
    assert listed[:3] == ["ada@mine.test", "admin", getpass.getuser()]
    assert main(["roles", "set", "x@mine.test", "boss"]) == 2
    assert "unknown role 'boss'" in capsys.readouterr().err
    assert main(["audit", "--out", str(tmp_path / "audit.csv")]) == 0
    with open(tmp_path / "audit.csv", newline="", encoding="utf-8") as f:
        [row] = list(csv.DictReader(f))
    assert (row["actor"], row["actor_role"], row["source"]) == (getpass.getuser(), "admin", "cli")
    assert (row["action"], row["object_id"]) == ("assign_role", "ada@mine.test")
