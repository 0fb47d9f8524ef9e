"""The solve's process: no thread or child outlives it, and the exit code is the plan's."""

import json
import subprocess
import sys

from tests.helpers import DATA


def test_a_plan_proven_early_exits_0_with_a_clean_stderr(tmp_path):
    """The railway of issue 17 item 9: the search proves its plan optimal while HiGHS
    still runs on the second core; the process used to abort at exit (134)."""
    for run in range(4):  # the abort came in every run; a few runs make a race visible
        out = tmp_path / f"out{run}"
        proc = subprocess.run(
            [sys.executable, "-m", "mineplan_core", "solve", str(DATA / "abort_at_exit.json"),
             "--out", str(out), "--quiet"],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        assert proc.stderr == ""
        summary = json.loads((out / "summary.json").read_text())
        assert summary["validation"]["ok"]
