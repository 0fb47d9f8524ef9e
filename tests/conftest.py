"""Suite-wide settings: the store and anything a test starts use a throw-away database."""

import os
import tempfile

import pytest

# the real PostgreSQL server and the store on both backends (tests/pg.py), for any test
from tests.pg import pg_server, store  # noqa: F401


@pytest.fixture(autouse=True, scope="session")
def _throwaway_store():
    """MINEPLAN_DB points at a temporary SQLite file, never the repository's var/."""
    with tempfile.TemporaryDirectory(prefix="mineplan-test-") as tmp:
        old = os.environ.get("MINEPLAN_DB")
        os.environ["MINEPLAN_DB"] = os.path.join(tmp, "test.db")
        yield
        if old is None:
            os.environ.pop("MINEPLAN_DB", None)
        else:
            os.environ["MINEPLAN_DB"] = old
