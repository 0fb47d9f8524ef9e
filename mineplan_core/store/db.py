"""Where the store lives: the database URL and an engine configured for it.

`MINEPLAN_DB` is either a SQLAlchemy URL (`postgresql+psycopg://user@/db?host=/run/pg`)
or a file path for SQLite; unset, the store is the SQLite file `var/mineplan.db`.
"""

from __future__ import annotations

import os
from pathlib import Path

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url

DEFAULT_PATH = Path("var") / "mineplan.db"

#: execution option that marks a connection whose transaction will write
WRITE = "mineplan_write"


def resolve_url(db: str | os.PathLike | None = None) -> str:
    """A SQLAlchemy URL from an explicit value, `MINEPLAN_DB`, or the default file."""
    value = os.fspath(db) if db is not None else os.environ.get("MINEPLAN_DB", "")
    if not value:
        value = str(DEFAULT_PATH)
    if "://" in value:
        return value
    return f"sqlite:///{Path(value).expanduser().resolve()}"


def make_engine(url: str) -> Engine:
    """An engine for `url`; SQLite gets foreign keys, WAL and write-locking transactions.

    SQLite write transactions start with BEGIN IMMEDIATE, so two writers queue on the
    database lock (up to 30 s) instead of failing half-way when one upgrades a read.
    """
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite":
        return create_engine(url, pool_pre_ping=True)
    if parsed.database and parsed.database != ":memory:":
        Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
    engine = create_engine(url, connect_args={"timeout": 30})

    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_conn, _record) -> None:
        dbapi_conn.isolation_level = None  # we issue BEGIN ourselves (below)
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA foreign_keys = ON")
        cur.execute("PRAGMA journal_mode = WAL")
        cur.close()

    @event.listens_for(engine, "begin")
    def _on_begin(conn) -> None:
        write = conn.get_execution_options().get(WRITE, False)
        conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

    return engine
