"""Each user's kept dashboard work in the store (SQLite and PostgreSQL, tests/pg.py)."""

from __future__ import annotations

import pytest
from sqlalchemy import inspect, text

from mineplan_core.store import Store
from mineplan_core.store.models import SCHEMA_VERSION


def test_work_is_kept_per_user_and_replaced_by_the_next_save(store):
    """Two users' work is kept apart; a save replaces the user's earlier one."""
    assert store.load_workspace("ana@mine.example") is None
    store.save_workspace("ana@mine.example", {"plans": [1], "note": "first"})
    store.save_workspace("ben@mine.example", {"plans": [], "note": "ben's"})
    later = store.save_workspace("Ana@Mine.example", {"plans": [1, 2], "note": "second"})
    got = store.load_workspace("ana@mine.example")
    assert got.data == {"plans": [1, 2], "note": "second"}
    assert got.digest == later.digest and got.saved_at.tzinfo is not None
    assert store.load_workspace("ben@mine.example").data["note"] == "ben's"
    store.clear_workspace("ana@mine.example")
    assert store.load_workspace("ana@mine.example") is None
    assert store.load_workspace("ben@mine.example") is not None


def test_a_blank_or_overlong_user_id_is_refused_naming_the_field(store):
    for bad in ("", "   ", "x" * 201):
        with pytest.raises(ValueError, match="workspace user id"):
            store.save_workspace(bad, {})


def test_a_schema_2_store_gains_the_workspaces_table_when_opened(tmp_path):
    """A store of the previous schema is upgraded in place: the table is added."""
    path = tmp_path / "old.db"
    first = Store(str(path))
    with first.engine.begin() as conn:
        conn.execute(text("DROP TABLE workspaces"))
        conn.execute(text("UPDATE mineplan_meta SET value = '2' WHERE key = 'schema_version'"))
    first.close()
    reopened = Store(str(path))
    try:
        assert "workspaces" in inspect(reopened.engine).get_table_names()
        reopened.save_workspace("local", {"a": 1})
        assert reopened.load_workspace("local").data == {"a": 1}
        with reopened.engine.connect() as conn:
            version = conn.execute(
                text("SELECT value FROM mineplan_meta WHERE key = 'schema_version'")
            ).scalar_one()
        assert version == str(SCHEMA_VERSION) == "3"
    finally:
        reopened.close()
