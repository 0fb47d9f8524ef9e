"""Scenario limits: too big, too deep, too many or too long is refused with the field
named, the same in the library, the command line and (tests/ui) the dashboard."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from mineplan_core.model.limits import LimitError, Limits, check_data
from mineplan_core.model.scenario import ScenarioError, load_scenario, parse_scenario
from tests.helpers import ROOT_DATA


def case() -> dict:
    return json.loads((ROOT_DATA / "paper_case2.json").read_text())


def problems(data) -> list[str]:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    return err.value.problems


def cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", *args],
        capture_output=True, text=True, timeout=120, env={**os.environ, **(env or {})},
    )  # fmt: skip


def test_a_json_nested_5000_deep_is_refused_not_a_recursion_error():
    """A 10 KB file nested 5000 deep: one problem naming the depth limit."""
    text = '{"name": ' + "[" * 5000 + "]" * 5000 + "}"
    assert len(text) < 11_000
    assert problems(text) == [
        "file: nested deeper than the limit of 16 levels (MINEPLAN_MAX_JSON_DEPTH); "
        "a scenario nests 4 levels deep"
    ]
    # shallow enough for the parser, too deep for a scenario: the walk names where
    data = case()
    nest: list = []
    data["weights"]["gamma"] = nest
    for _ in range(40):
        nest.append([])
        nest = nest[0]
    [found] = problems(data)
    assert found.startswith("weights.gamma[0][0]") and "nested deeper than the limit" in found


def test_too_many_trains_nodes_or_links_are_counted_before_validation():
    """690k trains are refused by count, at once, not validated one by one."""
    data = case()
    data["trains"] = [dict(data["trains"][0], id=f"T{i}") for i in range(690_000)]
    data["nodes"] = [dict(data["nodes"][0], id=f"N{i}") for i in range(1002)]
    assert problems(data) == [
        "nodes: 1002 nodes, more than the limit of 1000 (MINEPLAN_MAX_NODES)",
        "trains: 690000 trains, more than the limit of 2000 (MINEPLAN_MAX_TRAINS)",
    ]


def test_long_names_and_ids_are_refused_naming_the_field():
    """A 50 MB scenario name and a long train id each get their own line."""
    data = case()
    data["name"] = "x" * 50_000_000
    data["trains"][1]["id"] = "T" * 101
    data["trains"][0]["stops"][0] = "S" * 101
    assert problems(data) == [
        "name: 50000000 characters, longer than the limit of 200 (MINEPLAN_MAX_NAME_CHARS)",
        "trains[0].stops[0]: 101 characters, longer than the limit of 100 (MINEPLAN_MAX_ID_CHARS)",
        "trains[1].id: 101 characters, longer than the limit of 100 (MINEPLAN_MAX_ID_CHARS)",
    ]
    data = case()
    data["trains"][0]["id"] = "T" * 100  # at the limit: fine
    data["name"] = "n" * 200
    assert parse_scenario(data).trains[0].id == "T" * 100


def test_limits_are_configurable_and_a_bad_setting_is_named():
    """MINEPLAN_MAX_<FIELD> overrides a default; a bad value names the variable."""
    env = {"MINEPLAN_MAX_TRAINS": "1", "MINEPLAN_MAX_ID_CHARS": "300"}
    limits = Limits.from_env(env)
    assert (limits.trains, limits.id_chars, limits.nodes) == (1, 300, 1000)
    with pytest.raises(LimitError, match=r"trains: 2 trains, more than the limit of 1"):
        check_data(case(), limits)
    for bad in ("0", "-3", "lots", "2.5"):
        with pytest.raises(LimitError) as err:
            Limits.from_env({"MINEPLAN_MAX_NODES": bad})
        assert err.value.problems == [
            f"MINEPLAN_MAX_NODES: {bad!r} is not a whole number of at least 1"
        ]


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path):
    """A 6 MB file (over the 5 MB default) is refused by its size."""
    big = tmp_path / "big.json"
    data = case()
    data["padding"] = "x" * (6 * 1024 * 1024)
    big.write_text(json.dumps(data))
    with pytest.raises(ScenarioError) as err:
        load_scenario(big)
    assert err.value.problems == [
        "file: 6.0 MB is larger than the limit of 5 MB (MINEPLAN_MAX_UPLOAD_MB)"
    ]


def test_the_command_line_refuses_in_one_line_with_the_same_rule(tmp_path):
    """`solve` on a deep file and on too many trains (a limit set by environment): one
    line on stderr naming the field, the input exit code, nothing written."""
    deep = tmp_path / "deep.json"
    deep.write_text('{"name": ' + "[" * 5000 + "]" * 5000 + "}")
    proc = cli("solve", str(deep), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == (
        "error: invalid scenario: file: nested deeper than the limit of 16 levels "
        "(MINEPLAN_MAX_JSON_DEPTH); a scenario nests 4 levels deep"
    )
    proc = cli(
        "solve", str(ROOT_DATA / "paper_case2.json"), "--out", str(tmp_path / "o"),
        env={"MINEPLAN_MAX_TRAINS": "1"},
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "error: invalid scenario: trains: 2 trains, more than the limit of 1 (MINEPLAN_MAX_TRAINS)"
    )
    proc = cli(
        "solve", str(ROOT_DATA / "paper_case2.json"), "--out", str(tmp_path / "o"),
        env={"MINEPLAN_MAX_TRAINS": "many"},
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip() == (
        "error: invalid scenario: MINEPLAN_MAX_TRAINS: 'many' is not a whole number of at least 1"
    )
    assert not (tmp_path / "o").exists()
