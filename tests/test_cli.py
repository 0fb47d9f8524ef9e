"""The command line contract: file names, columns and exit codes other tools rely on."""

import json
import subprocess
import sys

import pandas as pd

from tests.helpers import DATA, ROOT_DATA


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


def test_solve_writes_the_three_files_with_exact_columns(tmp_path):
    """solve writes schedule.csv, trains.csv and summary.json with the documented columns."""
    out = tmp_path / "out"
    proc = _cli(
        "solve", str(ROOT_DATA / "paper_case3.json"), "--out", str(out), "--time-limit", "20"
    )
    assert proc.returncode == 0, proc.stderr
    schedule = pd.read_csv(out / "schedule.csv")
    assert list(schedule.columns) == (
        [
            "train",
            "leg",
            "seq",
            "resource",
            "from_node",
            "to_node",
            "start_min",
            "end_min",
            "activity",
        ]
    )
    trains = pd.read_csv(out / "trains.csv")
    assert list(trains.columns) == ["train", "status", "finish_min"]
    assert set(trains["status"]) == {"completed"}
    summary = json.loads((out / "summary.json").read_text())
    for key in ("status", "objective", "bound", "gap", "build_s", "solve_s", "total_s", "n_vars",
                "n_constraints", "trains_completed", "trains_cancelled", "validation"):  # fmt: skip
        assert key in summary
    assert summary["validation"] == {"ok": True, "violations": []}


def test_validate_exit_codes(tmp_path):
    """validate exits 0 on a clean schedule and 1 (listing violations) on a broken one."""
    out = tmp_path / "out"
    assert _cli("solve", str(ROOT_DATA / "paper_case2.json"), "--out", str(out)).returncode == 0
    ok = _cli("validate", str(ROOT_DATA / "paper_case2.json"), str(out / "schedule.csv"))
    assert ok.returncode == 0 and "no violations" in ok.stdout
    bad = pd.read_csv(out / "schedule.csv")
    bad.loc[bad["train"] == "Mtest02", ["resource"]] = "B-G"  # put both on the main track
    bad.loc[bad["train"] == "Mtest01", ["resource"]] = bad.loc[
        bad["train"] == "Mtest01", "resource"
    ].replace("B-G-loop", "B-G")
    bad.to_csv(tmp_path / "bad.csv", index=False)
    broken = _cli("validate", str(ROOT_DATA / "paper_case2.json"), str(tmp_path / "bad.csv"))
    assert broken.returncode == 1
    assert "opposing_trains" in broken.stdout


def test_bad_scenario_is_one_line_with_the_field(tmp_path):
    """A broken scenario exits non-zero with a one-line reason naming the field."""
    proc = _cli("solve", str(DATA / "broken_unreachable.json"), "--out", str(tmp_path))
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "trains[0].stops[0]" in lines[0]


def test_generate_prints_a_valid_scenario():
    """generate prints JSON that loads as a scenario with the asked-for size."""
    proc = _cli("generate", "--trains", "4", "--hours", "3", "--step", "1", "--loops", "2",
                "--loadouts", "2", "--seed", "7")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    from mineplan_core.scenario import parse_scenario

    s = parse_scenario(proc.stdout)
    assert len(s.trains) == 4 and s.horizon_min == 180
    assert sum(1 for link in s.links if link.kind == "siding") == 2
    assert sum(1 for n in s.nodes if n.kind == "loadout") == 2
