"""Driving the dashboard in Streamlit's AppTest: pages, data editors, the Solve button,
and what a page shows (figures, metrics, texts)."""

from __future__ import annotations

import json
import re
import string
from pathlib import Path

from streamlit.testing.v1 import AppTest

from mineplan_core.ui.text import JOINER

ROOT = Path(__file__).resolve().parents[2]
APP = ROOT / "app.py"
PAGES = {
    "Network": "pages/1_Network.py",
    "Trains": "pages/2_Trains.py",
    "Plan": "pages/3_Plan.py",
    "Compare": "pages/4_Compare.py",
}
_ESCAPE = re.compile(r"\\([" + re.escape(string.punctuation) + "])")
NO_EDIT = {"edited_rows": {}, "added_rows": [], "deleted_rows": []}


def go(at: AppTest, page: str) -> AppTest:
    at.switch_page(PAGES[page]).run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def load_case(at: AppTest, n: int) -> None:
    at.switch_page("pages/0_Scenario.py").run()
    at.selectbox(key="bundled_choice").set_value(f"Paper case {n}")
    at.button(key="load_bundled").click().run()
    assert at.session_state["scenario"].name.startswith(f"Paper test case {n}")


def editor_key(at: AppTest, table: str) -> str:
    keys = [e.key for e in at.data_editor if e.key and e.key.startswith(f"editor_{table}_")]
    assert len(keys) == 1, keys
    return keys[0]


def edit(at: AppTest, table: str, edited_rows: dict, **changes) -> AppTest:
    """Set a data editor's edit state, the way the browser sends it, and rerun."""
    at.session_state[editor_key(at, table)] = {**NO_EDIT, "edited_rows": edited_rows, **changes}
    at.run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def solve(at: AppTest) -> AppTest:
    [button] = [b for b in at.button if b.label == "Solve"]
    button.click().run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def charts(at: AppTest) -> dict[str, dict]:
    """Plotly figures on the page by key, as the JSON Streamlit sends the browser."""
    return {c.key: json.loads(c.proto.spec) for c in at.get("plotly_chart")}


def train_traces(fig: dict) -> list[str]:
    return [t["name"] for t in fig["data"] if t.get("meta") == "train"]


def metrics(at: AppTest) -> dict[str, str]:
    return {m.label: m.value for m in at.metric}


def shown(markdown: str) -> str:
    """Markdown source as a reader sees it: the pages escape user text (`ui.text.md`),
    and an escaped character renders as itself."""
    return _ESCAPE.sub(r"\1", markdown).replace(JOINER, "")


def texts(elements) -> str:
    """The elements' text as shown (escapes undone)."""
    return "\n".join(shown(e.value) for e in elements)


def upload(at: AppTest, name: str, data: bytes, mime: str = "application/json") -> AppTest:
    """Scenario page: drop a file on the uploader (its key changes after each upload, so
    the file is released) and rerun."""
    [uploader] = [u for u in at.get("file_uploader") if u.key and u.key.startswith("upload_")]
    at.file_uploader(key=uploader.key).set_value((name, data, mime)).run()
    return at
