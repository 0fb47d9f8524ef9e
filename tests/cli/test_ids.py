"""Ids and other text fields: one Unicode form, nothing invisible, nothing a spreadsheet
would run (issue 17 item 12, issue 20), and bad values named by their field."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import unicodedata

import pytest

from mineplan_core.model.scenario import ScenarioError, parse_scenario
from tests.helpers import DATA, ROOT_DATA

CASE = ROOT_DATA / "paper_case2.json"


def case() -> dict:
    return json.loads(CASE.read_text())


def problems(data: dict) -> list[str]:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    return err.value.problems


def cli(*args: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", *args],
        capture_output=True, text=True, timeout=180, env={**os.environ, **env},
    )  # fmt: skip


@pytest.mark.parametrize("start", ["=", "+", "-", "@"])
def test_an_id_that_starts_like_a_formula_is_refused_with_its_field(start):
    data = case()
    data["trains"][0]["id"] = f'{start}HYPERLINK("http://x","y")'
    data["nodes"][0]["id"] = f"{start}cmd|' /C calc'!A0"
    found = problems(data)
    assert f"trains[0].id: must not start with '{start}': a spreadsheet would read it as a " \
        "formula" in found  # fmt: skip
    assert any(p.startswith("nodes[0].id: must not start with") for p in found)


def test_ids_in_two_unicode_forms_are_one_id():
    data = case()
    data["trains"][0]["id"] = unicodedata.normalize("NFC", "Züg")
    data["trains"][1]["id"] = unicodedata.normalize("NFD", "Züg")
    assert problems(data) == ["trains: duplicate id 'Züg'"]
    data["trains"][1]["id"] = "Zug"
    names = [t.id for t in parse_scenario(data).trains]
    assert names[0] == unicodedata.normalize("NFC", "Züg") and len(names[0]) == 3


@pytest.mark.parametrize(("char", "name"), [("\u200b", "ZERO WIDTH SPACE"),
                                            ("\u202e", "RIGHT-TO-LEFT OVERRIDE"),
                                            ("\u2066", "LEFT-TO-RIGHT ISOLATE")])  # fmt: skip
def test_invisible_format_characters_are_refused(char, name):
    data = case()
    data["trains"][0]["id"] = f"T{char}1"
    assert problems(data)[0].startswith(f"trains[0].id: must not contain invisible format "
                                        f"characters (U+{ord(char):04X} {name})")  # fmt: skip


def test_a_disturbance_file_refuses_a_formula_id(tmp_path):
    events = tmp_path / "events.json"
    events.write_text(json.dumps([{"type": "late_departure", "train": "=T1", "minutes": 5}]))
    proc = cli("replay", str(DATA / "online_line.json"), "--disturbances", str(events),
               "--out", str(tmp_path / "o"))  # fmt: skip
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "train: must not start with '='" in proc.stderr, proc.stderr


def test_roles_set_refuses_a_formula_user_id(tmp_path):
    proc = cli("roles", "set", "=HYPERLINK(\"http://x\")", "viewer",
               MINEPLAN_DB=str(tmp_path / "s.db"))  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == "error: user id: must not start with '=': a spreadsheet " \
        "would read it as a formula"  # fmt: skip


@pytest.mark.parametrize("method", ["auto", "mip", "lp_guided", "heuristic"])
def test_a_negative_seed_names_its_field_for_every_method(tmp_path, method):
    data = case()
    data["solver"]["seed"] = -1
    data["solver"]["method"] = method
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    proc = cli("solve", str(path), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "error: invalid scenario: solver.seed: Input should be greater than or equal to 0"
    )


def test_generate_refuses_a_negative_seed():
    proc = cli("generate", "--seed", "-1")
    assert (proc.returncode, proc.stderr.strip()) == (
        2, "error: --seed: must be a whole number >= 0 (got -1)")  # fmt: skip


def test_validate_names_an_empty_file(tmp_path):
    empty = tmp_path / "schedule.csv"
    empty.write_text("")
    proc = cli("validate", str(CASE), str(empty))
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith(f"error: schedule {empty}: the file is empty")


def test_validate_names_a_file_that_is_not_utf8(tmp_path):
    latin = tmp_path / "schedule.csv"
    header = "train,leg,seq,resource,from_node,to_node,start_min,end_min,activity\n"
    latin.write_bytes((header + "Züg,1,1,A-B,A,B,0,5,run\n").encode("latin-1"))
    proc = cli("validate", str(CASE), str(latin))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == (
        f"error: schedule {latin}: not UTF-8 text (byte 0xfc at position {len(header) + 1}); "
        "save it as UTF-8"
    )
