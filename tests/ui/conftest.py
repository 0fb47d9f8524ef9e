"""The dashboard as a fresh browser session opens it (Streamlit's AppTest)."""

from __future__ import annotations

import pytest
from streamlit.testing.v1 import AppTest

from tests.ui.apptest import APP


@pytest.fixture
def at() -> AppTest:
    """The app run once, on the bundled sample scenario, without an exception."""
    app = AppTest.from_file(str(APP), default_timeout=60).run()
    assert not app.exception
    return app
