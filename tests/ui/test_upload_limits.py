"""Uploads over a limit (size, depth, counts, lengths) are refused on the Scenario page
with the field named, the current scenario stays, and the refused file is released."""

from __future__ import annotations

import json

from streamlit.runtime.uploaded_file_manager import UploadedFile

from tests.helpers import ROOT_DATA
from tests.ui.apptest import texts, upload


def held_uploads(at) -> list[str]:
    """The names of uploaded files the session still holds (widget values included)."""
    state = at.session_state._state.filtered_state  # every key, widgets' by their key
    out = []
    for value in state.values():
        files = value if isinstance(value, list) else [value]
        out += [f.name for f in files if isinstance(f, UploadedFile)]
    return out


def test_a_deep_or_oversized_upload_is_refused_and_released(at):
    """A 10 KB file nested 5000 deep and a 6 MB file: one line each naming the limit, no
    traceback, the sample scenario stays, and no uploaded file stays in the session."""
    before = at.session_state["scenario"]
    deep = ('{"name": ' + "[" * 5000 + "]" * 5000 + "}").encode()
    upload(at, "deep.json", deep)
    assert not at.exception
    error = texts(at.error)
    assert "deep.json" in error
    assert "file: nested deeper than the limit of 16 levels (MINEPLAN_MAX_JSON_DEPTH)" in error
    assert at.session_state["scenario"] == before
    assert held_uploads(at) == []

    data = json.loads((ROOT_DATA / "paper_case2.json").read_text())
    data["name"] = "x" * (6 * 1024 * 1024)
    upload(at, "huge.json", json.dumps(data).encode())
    assert not at.exception
    assert "file: 6.0 MB is larger than the limit of 5 MB (MINEPLAN_MAX_UPLOAD_MB)" in texts(
        at.error
    )
    assert at.session_state["scenario"] == before
    assert held_uploads(at) == []


def test_too_many_trains_and_a_long_name_are_named(at):
    """2001 trains and a 5000-character scenario name: both limits named; nothing of the
    long name is shown back whole."""
    data = json.loads((ROOT_DATA / "paper_case2.json").read_text())
    data["trains"] = [dict(data["trains"][0], id=f"T{i}") for i in range(2001)]
    upload(at, "many.json", json.dumps(data).encode())
    assert "trains: 2001 trains, more than the limit of 2000 (MINEPLAN_MAX_TRAINS)" in texts(
        at.error
    )
    data = json.loads((ROOT_DATA / "paper_case2.json").read_text())
    data["name"] = "N" * 5000
    upload(at, "long.json", json.dumps(data).encode())
    error = texts(at.error)
    assert "name: 5000 characters, longer than the limit of 200 (MINEPLAN_MAX_NAME_CHARS)" in error
    assert "N" * 201 not in error
    assert held_uploads(at) == []
