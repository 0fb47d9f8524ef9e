"""The command line contract: file names, columns and exit codes other tools rely on."""

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd

from tests.helpers import DATA, ROOT_DATA, SCHEDULE_COLS, TRAINS_COLS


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
    # the columns as tests/helpers.py states them, independent of mineplan_core's own list
    assert list(schedule.columns) == SCHEDULE_COLS
    trains = pd.read_csv(out / "trains.csv")
    assert list(trains.columns) == TRAINS_COLS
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
    from mineplan_core.model.scenario import parse_scenario

    s = parse_scenario(proc.stdout)
    assert len(s.trains) == 4 and s.horizon_min == 180
    assert sum(1 for link in s.links if link.kind == "siding") == 2
    assert sum(1 for n in s.nodes if n.kind == "loadout") == 2


def test_solve_reports_progress_on_stderr_and_keeps_stdout_to_its_result(tmp_path):
    """During a solve, stderr gets progress lines (elapsed, stage, incumbent, bound,
    gap); stdout holds only the result lines, never the HiGHS banner; --quiet keeps
    stderr empty and stdout the same."""
    import re

    scenario = tmp_path / "shift.json"
    gen = _cli("generate", "--trains", "6", "--hours", "3", "--seed", "1")
    scenario.write_text(gen.stdout)
    loud = _cli("solve", str(scenario), "--out", str(tmp_path / "a"), "--time-limit", "5")
    assert loud.returncode == 0, loud.stderr
    out = loud.stdout.splitlines()
    assert len(out) == 2 and out[1].startswith("wrote ") and "Running HiGHS" not in loud.stdout
    lines = loud.stderr.splitlines()
    progress = [line for line in lines if re.match(r"^\[\s*\d+\.\d s\] \w+: ", line)]
    assert progress == lines  # nothing else on stderr
    stages = [re.match(r"^\[[^]]*\] (\w+):", line)[1] for line in progress]
    assert stages[0] == "build" and stages[-1] == "done" and "heuristic" in stages
    assert any("incumbent" in line for line in progress)
    assert re.search(r"bound [\d.]+ · gap [\d.]+ %", progress[-1])
    quiet = _cli("solve", str(scenario), "--out", str(tmp_path / "b"), "--quiet")
    assert quiet.returncode == 0 and quiet.stderr == ""
    assert quiet.stdout.splitlines()[1] == out[1].replace(str(tmp_path / "a"), str(tmp_path / "b"))


def test_progress_lines_are_throttled_but_never_drop_a_better_plan_or_a_new_stage():
    """At most one line a second per stage; a better incumbent and a new stage always
    get one; a quiet stage gets a 'still working' line from the heartbeat's tick."""
    import io
    import math

    from mineplan_core.cli import ProgressLines

    now = [0.0]
    out = io.StringIO()
    p = ProgressLines(out, every_s=1.0, clock=lambda: now[0])
    nan = math.nan
    p("mip", "started", 100.0, 80.0, 0.2)
    now[0] = 0.3
    p("mip", "node", 100.0, 81.0, 0.19)  # same incumbent, too soon: dropped
    now[0] = 0.4
    p("mip", "better", 95.0, 81.0, 0.15)  # better: shown
    now[0] = 0.5
    p("windows", "window 1", nan, nan, nan)  # new stage: shown
    now[0] = 0.6
    p.tick()  # said something 0.1 s ago: nothing
    now[0] = 2.0
    p.tick()
    lines = out.getvalue().splitlines()
    assert [line.split("] ")[1].split(" ·")[0] for line in lines] == [
        "mip: started", "mip: better", "windows: window 1", "windows: still working"
    ]  # fmt: skip
    assert lines[1].endswith("incumbent 95.0 · bound 81.0 · gap 15.00 %")
    assert lines[0].startswith("[    0.0 s]") and lines[3].startswith("[    2.0 s]")


def test_replay_logs_each_cycle_on_stderr_unless_quiet(tmp_path):
    """`replay` logs one INFO line per cycle through `logging` on stderr (stdout stays
    empty); --quiet leaves only warnings."""
    args = ["replay", str(DATA / "online_line.json"), "--cycle", "5", "--lookahead", "60",
            "--budget", "1"]  # fmt: skip
    loud = _cli(*args, "--out", str(tmp_path / "a"))
    assert loud.returncode == 0, loud.stderr
    logged = "INFO mineplan_core.online.replay"
    cycles = [line for line in loud.stderr.splitlines() if logged in line]
    n = len(pd.read_csv(tmp_path / "a" / "cycles.csv"))
    assert len(cycles) == n and "cycle 000 at 0 min" in cycles[0]
    assert loud.stdout == ""
    quiet = _cli(*args, "--out", str(tmp_path / "b"), "--quiet")
    assert quiet.returncode == 0 and "INFO" not in quiet.stderr and quiet.stdout == ""


def test_help_names_the_command_as_it_was_called():
    """`mineplan --help` (the installed script) and `python -m mineplan_core --help` each
    show their own command in the usage line, so a copied example runs as shown."""
    script = Path(sys.executable).parent / "mineplan"
    assert script.exists(), "make test installs the project, with its `mineplan` script"
    as_script = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert as_script.returncode == 0 and as_script.stdout.startswith("usage: mineplan ")
    as_module = _cli("--help")
    assert as_module.returncode == 0
    assert as_module.stdout.startswith("usage: python -m mineplan_core ")
