"""Suite-wide settings: the store and anything a test starts use a throw-away database."""

import os
import tempfile

import pytest
from hypothesis import settings

# the real PostgreSQL server and the store on both backends (tests/pg.py), for any test
from tests.pg import pg_server, store  # noqa: F401


@pytest.fixture(autouse=True, scope="session")
def _throwaway_store():
    """MINEPLAN_DB points at a temporary SQLite file, never the repository's var/; and
    the dashboard keeps no work between sessions (`MINEPLAN_KEEP_WORK=0`): every test's
    session is the same local user, and would otherwise open on the last test's work.
    The tests of kept work turn it on for themselves."""
    with tempfile.TemporaryDirectory(prefix="mineplan-test-") as tmp:
        old = {k: os.environ.get(k) for k in ("MINEPLAN_DB", "MINEPLAN_KEEP_WORK")}
        os.environ["MINEPLAN_DB"] = os.path.join(tmp, "test.db")
        os.environ["MINEPLAN_KEEP_WORK"] = "0"
        yield
        for key, value in old.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


# Property tests (tests/pipeline/test_properties.py): a few dozen examples in `make test`,
# many more under `make fuzz` (HYPOTHESIS_PROFILE=fuzz). No deadline: solve times
# vary with the machine's load, and tests never fail on wall-clock time.
settings.register_profile("default", max_examples=25, deadline=None, print_blob=True)
settings.register_profile(
    "fuzz", max_examples=int(os.environ.get("FUZZ_EXAMPLES", 1000)), deadline=None, print_blob=True
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
