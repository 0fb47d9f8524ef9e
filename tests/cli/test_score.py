"""`mineplan score`: the real command in a temporary folder, on its exit codes."""

import json
import re
import subprocess
import sys

import pandas as pd

from tests.helpers import DATA, ROOT_DATA


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mineplan_core", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)  # fmt: skip


def _objective(stdout: str) -> dict[str, float]:
    """The parts of 'objective X = running A + waiting B + ...' as numbers."""
    line = next(x for x in stdout.splitlines() if x.startswith("objective "))
    total = float(line.split()[1])
    parts = dict(re.findall(r"(running|waiting|late departure|still to run at the end|"
                            r"cancellations) ([0-9.]+)", line))  # fmt: skip
    return {"total": total, **{k: float(v) for k, v in parts.items()}}


def test_score_of_a_solved_plan_is_its_objective_by_parts(tmp_path):
    """score on solve's own files (trains.csv found beside the schedule) exits 0 and
    prints the objective summary.json reports, with the same parts."""
    scenario = str(ROOT_DATA / "paper_case4.json")
    assert _cli("solve", scenario, "--out", str(tmp_path / "out"), "--quiet").returncode == 0
    proc = _cli("score", scenario, str(tmp_path / "out" / "schedule.csv"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    got = _objective(proc.stdout)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert abs(got["total"] - summary["objective"]) < 0.05
    parts = summary["objective_parts"]
    assert abs(got["running"] - parts["running"]) < 0.05
    assert abs(got["late departure"] - parts["late_departure"]) < 0.05
    assert abs(got["cancellations"] - parts["cancellations"]) < 0.05


def test_score_of_a_broken_schedule_exits_1_with_its_violations(tmp_path):
    """A schedule the validator rejects is not scored: exit 1, the violations printed."""
    scenario = str(ROOT_DATA / "paper_case2.json")
    assert _cli("solve", scenario, "--out", str(tmp_path / "out"), "--quiet").returncode == 0
    bad = pd.read_csv(tmp_path / "out" / "schedule.csv")
    bad["resource"] = bad["resource"].replace("B-G-loop", "B-G")  # both on the main track
    bad.to_csv(tmp_path / "bad.csv", index=False)
    trains = str(tmp_path / "out" / "trains.csv")
    proc = _cli("score", scenario, str(tmp_path / "bad.csv"), "--trains", trains)
    assert proc.returncode == 1
    assert "opposing_trains" in proc.stdout and "objective" not in proc.stdout


def test_a_valid_schedule_the_model_cannot_represent_is_a_model_gap(tmp_path):
    """Times off the 5-min step grid (Mtest01 leaves 2.5 min late) are valid but not a
    plan of the model: exit 5, naming the first row it cannot map and why."""
    rows = ["train,leg,seq,resource,from_node,to_node,start_min,end_min,activity",
            "Mtest01,1,1,A-B,A,B,2.5,7.5,run", "Mtest01,1,2,B-G,B,G,7.5,17.5,run"]  # fmt: skip
    (tmp_path / "s.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "t.csv").write_text("train,status,finish_min\nMtest01,completed,17.5\n")
    scenario = str(ROOT_DATA / "paper_case1.json")
    assert _cli("validate", scenario, str(tmp_path / "s.csv"), "--trains",
                str(tmp_path / "t.csv")).returncode == 0  # fmt: skip
    proc = _cli("score", scenario, str(tmp_path / "s.csv"), "--trains", str(tmp_path / "t.csv"))
    assert proc.returncode == 5, proc.stdout + proc.stderr
    assert "model gap: train Mtest01 leg 1 row 1" in proc.stdout
    assert "step grid" in proc.stdout


def test_score_runs_through_a_one_step_siding(tmp_path):
    """The 5-min siding at 5-min steps (tests/data/one_step_siding.json): a valid plan
    through it in 5 min scores 25 (it was a model gap: the model ran a siding in two
    steps at least)."""
    rows = ["train,leg,seq,resource,from_node,to_node,start_min,end_min,activity",
            "Mtest01,1,1,A-B,A,B,5,10,run", "Mtest01,1,2,B-G,B,G,10,20,run",
            "Mtest02,1,1,B-G-loop,G,B,0,5,run"]  # fmt: skip
    (tmp_path / "s.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "trains.csv").write_text("train,status,finish_min\nMtest01,completed,20\n"
                                         "Mtest02,completed,5\n")  # fmt: skip
    proc = _cli("score", str(DATA / "one_step_siding.json"), str(tmp_path / "s.csv"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    got = _objective(proc.stdout)
    assert got == {"total": 25.0, "running": 20.0, "waiting": 0.0, "late departure": 5.0,
                   "still to run at the end": 0.0, "cancellations": 0.0}  # fmt: skip
