"""A store that cannot be used: one line naming the store and the problem, exit 4,
never a traceback and never exit 1 (that is "conflicts")."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

EXIT_STORE = 4


def roles(db: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", "roles", *(args or ("list",))],
        capture_output=True, text=True, timeout=120, env={**os.environ, "MINEPLAN_DB": db},
    )  # fmt: skip


def a_good_store(tmp_path: Path) -> Path:
    path = tmp_path / "good.db"
    assert roles(str(path), "set", "first@mine.example", "admin").returncode == 0
    return path


def refused(proc: subprocess.CompletedProcess, shown: str, problem: str) -> None:
    assert proc.returncode == EXIT_STORE, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"error: store {shown}") and problem in lines[0], lines[0]


@pytest.mark.parametrize(
    ("content", "problem"),
    [(os.urandom(4096), "file is not a database"), (b"hello, not a database\n",
      "file is not a database")],
)  # fmt: skip
def test_a_file_that_is_no_database(tmp_path, content, problem):
    path = tmp_path / "store.db"
    path.write_bytes(content)
    refused(roles(str(path)), f"sqlite:///{path}", problem)


def test_a_truncated_database(tmp_path):
    good = a_good_store(tmp_path)
    cut = tmp_path / "cut.db"
    cut.write_bytes(good.read_bytes()[:2048])
    refused(roles(str(cut)), f"sqlite:///{cut}", "malformed")


def test_a_folder(tmp_path):
    refused(roles(str(tmp_path)), f"sqlite:///{tmp_path}", "is a folder")


def test_a_read_only_store_on_write(tmp_path):
    good = a_good_store(tmp_path)
    url = f"sqlite:///file:{good}?mode=ro&uri=true"
    assert roles(url).returncode == 0  # reading works
    refused(roles(url, "set", "second@mine.example", "viewer"), "sqlite:///file", "readonly")


def test_an_unknown_kind_of_url():
    refused(roles("foo://somewhere/db"), "foo://somewhere/db", "no database of that kind")


def test_an_unreachable_postgresql_hides_the_password():
    proc = roles("postgresql+psycopg://planner:s3cret@127.0.0.1:1/mineplan")
    refused(proc, "postgresql+psycopg://planner:***@127.0.0.1:1/mineplan", "Connection refused")
    assert "s3cret" not in proc.stderr


def test_a_schema_newer_than_the_code(tmp_path):
    good = a_good_store(tmp_path)
    with sqlite3.connect(good) as db:
        db.execute("UPDATE mineplan_meta SET value = '999' WHERE key = 'schema_version'")
    refused(roles(str(good)), f"sqlite:///{good}", "schema 999")
