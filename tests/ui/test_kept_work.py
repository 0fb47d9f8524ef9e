"""The user's work survives a new browser session (a reload): AppTest sessions on one store."""

from __future__ import annotations

import pytest
from streamlit.testing.v1 import AppTest

from mineplan_core.store import default_store
from tests.ui.apptest import APP, edit, go, load_case, solve, texts


@pytest.fixture
def keeping(monkeypatch, tmp_path):
    """Kept work on (the suite turns it off), in a store of this test's own."""
    monkeypatch.setenv("MINEPLAN_KEEP_WORK", "1")
    monkeypatch.setenv("MINEPLAN_DB", str(tmp_path / "kept.db"))


def new_session() -> AppTest:
    at = AppTest.from_file(str(APP), default_timeout=60).run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def test_edits_and_plans_come_back_in_a_new_session(keeping):
    """Load case 2, raise a capacity, solve twice; a new session (a reload) opens on the
    edited scenario with both plans, the sidebar saying it restored them."""
    at = new_session()
    load_case(at, 2)
    go(at, "Network")
    edit(at, "links", {0: {"capacity": 3}})
    go(at, "Plan")
    solve(at)
    solve(at)
    before = at.session_state["plans"]
    assert "Your work is kept" in texts(at.sidebar.caption)

    again = new_session()
    ss = again.session_state
    assert ss["scenario"].name.startswith("Paper test case 2")
    assert ss["scenario"].link("A-B").capacity == 3
    assert [p["label"] for p in ss["plans"]] == [p["label"] for p in before]
    assert ss["plans"][-1]["schedule"][["train", "resource", "start_min"]].equals(
        before[-1]["schedule"][["train", "resource", "start_min"]]
    )
    assert "Restored your work from" in texts(again.sidebar.info)
    assert "2 plans" in texts(again.sidebar.info)
    go(again, "Plan")
    assert "No plan yet" not in texts(again.info)
    solve(again)  # the next plan's number follows the kept ones
    assert again.session_state["plans"][-1]["id"] == before[-1]["id"] + 1


def test_an_invalid_edit_comes_back_with_its_problem(keeping):
    """A bad cell is kept as typed, its problem named again; the valid version stays."""
    at = new_session()
    load_case(at, 2)
    go(at, "Network")
    edit(at, "links", {1: {"run_min": 0}})
    again = new_session()
    assert again.session_state["tables"]["links"]["run_min"].tolist()[1] == 0
    assert again.session_state["scenario"].link("B-G").run_min == 10
    assert "problem" in texts(again.sidebar.warning)


def test_unreadable_kept_work_starts_afresh_and_says_so(keeping):
    default_store().save_workspace(new_session().session_state["user"].id, {"format": 99})
    again = new_session()
    assert again.session_state["source"].startswith("Bundled: Sample")
    assert "could not be restored" in texts(again.sidebar.warning)


def test_nothing_is_kept_when_turned_off(monkeypatch, tmp_path):
    monkeypatch.setenv("MINEPLAN_DB", str(tmp_path / "off.db"))  # MINEPLAN_KEEP_WORK=0
    at = new_session()
    load_case(at, 3)
    assert default_store().load_workspace(at.session_state["user"].id) is None
    assert new_session().session_state["source"].startswith("Bundled: Sample")


def test_served_users_each_get_their_own_work_back(keeping, monkeypatch):
    """Served with sign-in: a planner's edit comes back to her in a new session, and a
    second planner opens on the bundled sample, not on her work."""
    monkeypatch.setenv("MINEPLAN_SERVE", "1")
    from tests.ui.test_roles_app import app, signed_in

    ana = app(signed_in("planner", email="ana@mine.test"))
    load_case(ana, 3)
    assert default_store().load_workspace("ana@mine.test") is not None
    again = app(signed_in("planner", email="ana@mine.test"))
    assert again.session_state["scenario"].name.startswith("Paper test case 3")
    assert "Restored your work from" in texts(again.sidebar.info)
    ben = app(signed_in("planner", email="ben@mine.test"))
    assert ben.session_state["source"].startswith("Bundled: Sample")
