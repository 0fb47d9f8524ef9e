"""Every bad input gets one clear answer naming the field, never a traceback or a crash."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from mineplan_core.model.scenario import ScenarioError, load_scenario, parse_scenario
from mineplan_core.model.timespace import ModelTooLarge
from mineplan_core.solve import plan_scenario
from tests.helpers import ROOT_DATA


def case(k: int = 2) -> dict:
    return json.loads((ROOT_DATA / f"paper_case{k}.json").read_text())


def problems(data) -> list[str]:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    return err.value.problems


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", *args], capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize("value", ["1e400", "Infinity", "-Infinity", "NaN"])
def test_non_finite_numbers_are_named(value):
    """1e400, Infinity and NaN in a number field are refused, naming the field."""
    text = (ROOT_DATA / "paper_case2.json").read_text()
    text = text.replace('"horizon_min": 20', f'"horizon_min": {value}', 1)
    assert problems(text) == ["horizon_min: Input should be a finite number"]
    data = case()
    data["links"][0]["run_min"] = float("inf")
    assert "links[0].run_min: Input should be a finite number" in problems(data)


@pytest.mark.parametrize("bad", [" A", "A ", "A\nB", "\tA"])
def test_ids_with_edge_spaces_or_line_breaks_are_refused(bad):
    """One rule for ids everywhere: no edge spaces, no control characters (a CSV reader
    that trims would otherwise name a different train)."""
    data = case()
    data["trains"][0]["id"] = bad
    data["nodes"][0]["id"] = bad
    found = problems(data)
    assert any(p.startswith("trains[0].id: must not") for p in found)
    assert any(p.startswith("nodes[0].id: must not") for p in found)


def test_a_bad_field_brings_no_false_follow_on_errors():
    """`tracks: 0` on node A is the one problem: A is still the node links and trains name."""
    data = case()
    data["nodes"][0]["tracks"] = 0
    assert problems(data) == ["nodes[0].tracks: Input should be greater than or equal to 1"]
    data = case()
    data["links"][0]["run_min"] = -1  # a broken link still joins A and B
    assert problems(data) == ["links[0].run_min: Input should be greater than 0"]


def test_a_real_follow_on_error_is_still_reported():
    """Partial items keep what is checkable: a bad node plus a truly unknown stop are both named."""
    data = case()
    data["nodes"][0]["tracks"] = 0
    data["trains"][0]["stops"] = ["Q"]
    found = problems(data)
    assert "nodes[0].tracks: Input should be greater than or equal to 1" in found
    assert any(p.startswith("trains[0].stops[0]: unknown node 'Q'") for p in found)


def test_file_that_is_not_utf8(tmp_path):
    """A Latin-1 file is named with the offending byte, as a scenario error."""
    path = tmp_path / "latin.json"
    path.write_bytes(json.dumps(case()).replace("Mtest01", "Mtést01").encode("latin-1"))
    with pytest.raises(ScenarioError, match=r"latin\.json is not UTF-8 text \(byte 0xe9"):
        load_scenario(path)


def test_a_model_too_large_is_refused_before_it_is_built():
    """A 1e-6-minute step is refused with the estimated size and the settings to change."""
    data = case()
    data["time_step_min"] = 1e-6
    with pytest.raises(ModelTooLarge, match=r"raise time_step_min \(now 1e-06\)"):
        plan_scenario(parse_scenario(data))


def test_huge_finite_run_time_does_not_overflow():
    """A 1e300-minute run is longer than any horizon: the link is unusable, nothing overflows."""
    data = case(1)
    for link in data["links"]:
        link["run_min"] = 1e300
    result = plan_scenario(parse_scenario(data))
    assert result.validation.ok and result.summary["trains_completed"] == 0


# deliberately parallel to the replay flags' table in tests/online/test_bad_input.py:
# each command's flags pin their own messages, case by case
@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--band", "-5"], "error: --band: must be a number > 0 (got -5)"),
        (["--time-limit", "0"], "error: --time-limit: must be a number > 0 (got 0)"),
        (["--time-limit", "nan"], "error: --time-limit: must be a number > 0 (got nan)"),
        (["--band", "abc"], "error: --band: must be a number > 0 (got 'abc')"),
        (["--band", "0"], "error: --band: must be a number > 0 (got 0)"),  # 0 doubled is 0
    ],
)
def test_bad_solve_flags_get_one_line(tmp_path, flags, message):
    """Every bad flag is one line on stderr naming it, exit code 2, nothing written."""
    proc = cli("solve", str(ROOT_DATA / "paper_case2.json"), "--out", str(tmp_path / "o"), *flags)
    assert proc.returncode == 2
    assert proc.stderr.strip() == message
    assert not (tmp_path / "o").exists()


def test_bad_generate_flags_get_one_line():
    """generate refuses zero trains and fractional counts in one line."""
    proc = cli("generate", "--trains", "0")
    assert (proc.returncode, proc.stderr.strip()) == (
        2, "error: --trains: must be a whole number >= 1 (got 0)")  # fmt: skip
    proc = cli("generate", "--loops", "1.5")
    assert proc.returncode == 2 and "--loops: must be a whole number" in proc.stderr


def test_a_delay_band_of_0_is_refused_not_widened_forever(tmp_path):
    """Band 0 used to loop for ever ("widening it to 0 min"): the scenario refuses it,
    naming the field; null is the way to say "no band"."""
    data = case()
    data.setdefault("solver", {})["delay_band_min"] = 0
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    proc = cli("solve", str(path), "--out", str(tmp_path / "o"), "--method", "mip")
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: invalid scenario: solver.delay_band_min: Input should be greater than 0"
    ]
    data["solver"]["delay_band_min"] = None
    path.write_text(json.dumps(data))
    proc = cli("solve", str(path), "--out", str(tmp_path / "o"), "--method", "mip")
    assert proc.returncode == 0, proc.stderr


def test_the_library_refuses_a_band_of_0_too():
    with pytest.raises(ValueError, match="delay band: must be > 0"):
        plan_scenario(parse_scenario(case()), method="mip", band_min=0, time_limit_s=5)
