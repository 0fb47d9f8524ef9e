"""Suite-wide settings: the store and anything a test starts use a throw-away database."""

import os
import tempfile

import pytest
from hypothesis import settings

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


# Property tests (tests/pipeline/test_properties.py): a few dozen examples in `make test`,
# many more under `make fuzz` (HYPOTHESIS_PROFILE=fuzz). No deadline: solve times
# vary with the machine's load, and tests never fail on wall-clock time.
settings.register_profile("default", max_examples=25, deadline=None, print_blob=True)
settings.register_profile(
    "fuzz", max_examples=int(os.environ.get("FUZZ_EXAMPLES", 1000)), deadline=None, print_blob=True
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
