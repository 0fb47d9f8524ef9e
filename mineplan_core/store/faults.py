"""A store that cannot be used says so in one line: which store, what is wrong.

Every fault below the store's API — a file that is no database, a folder, a read-only
file, a URL of no known database, a server that does not answer, a schema of another
version — reaches the caller as `StoreError` naming the store (its password hidden)
and the problem; the command line answers it with exit code 4 (README, "Exit codes").
Faults of the caller's own making (a stale save, a missing record) are not faults of
the store and pass through unchanged.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError, IntegrityError, NoSuchModuleError, SQLAlchemyError


class StoreError(RuntimeError):
    """The store (`MINEPLAN_DB`) cannot be opened, read or written."""


def shown(url: str) -> str:
    """The URL as it may be printed: without its password."""
    try:
        return make_url(url).render_as_string(hide_password=True)
    except ArgumentError:
        return url


def check_sqlite_path(url: str) -> None:
    """Refuse, before SQLite answers vaguely, a path that cannot be a database file."""
    try:
        parsed = make_url(url)
    except ArgumentError:
        return
    if parsed.get_backend_name() != "sqlite" or parsed.database in (None, "", ":memory:"):
        return
    path = Path(parsed.database)
    if path.is_dir():
        raise StoreError(f"store {shown(url)}: {path} is a folder, not a database file")


def _problem(exc: BaseException) -> str:
    if isinstance(exc, NoSuchModuleError):
        return (
            "no database of that kind is known (MINEPLAN_DB: a file path, "
            "sqlite:///FILE or postgresql+psycopg://...)"
        )
    if isinstance(exc, SQLAlchemyError):
        inner = getattr(exc, "orig", None) or exc
        text = str(inner).strip().splitlines()
        return text[0] if text else type(inner).__name__
    if isinstance(exc, OSError):
        return exc.strerror or str(exc)
    return str(exc)


@contextlib.contextmanager
def store_faults(url: str) -> Iterator[None]:
    """Inside, a database or file-system fault becomes a `StoreError` naming `url`."""
    try:
        yield
    except StoreError:
        raise
    except IntegrityError:  # a rule of the data (the caller's concern), not a fault
        raise
    except (SQLAlchemyError, OSError) as exc:
        raise StoreError(f"store {shown(url)}: {_problem(exc)}") from exc
