"""Properties of the command line itself, on railways nobody designed (tests/shapes.py):

* no file outside the output folder changes, whatever `--out` names (a new folder,
  a previous output, the scenario's own folder, the working folder);
* the exit code agrees with the summary: 0 a valid plan, 3 none could be made (the
  summary says why), 2 refused before any work (no summary written).

Each example runs the real command, so `make test` runs only a few; `make fuzz`
(HYPOTHESIS_PROFILE=fuzz) runs its profile's many.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from tests.shapes import railways

FUZZ = os.environ.get("HYPOTHESIS_PROFILE") == "fuzz"
#: a few real commands in `make test`, a twentieth of the fuzz profile's count in `make fuzz`
CLI = settings(
    max_examples=max(3, settings().max_examples // 20) if FUZZ else 3,  # 50 of 1000: ~10 min
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    # no shrinking: every step is a real command (seconds); the failing example is shown
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
)
TARGETS = ("new", "previous output", "scenario folder", "working folder")


def snapshot(root: Path, skip: Path | None) -> dict[str, tuple[bytes, int]]:
    """Every file and folder under `root` except `skip`: content (files) and mode."""
    seen = {}
    for p in sorted(root.rglob("*")):
        if skip is not None and (p == skip or skip in p.parents):
            continue
        seen[str(p.relative_to(root))] = (p.read_bytes() if p.is_file() else b"", p.stat().st_mode)
    return seen


def solve(scenario: Path, out: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", "solve", str(scenario), "--out", out,
         "--time-limit", "1", "--quiet"],
        capture_output=True, text=True, timeout=300, cwd=cwd,
    )  # fmt: skip


def setting_up(tmp: Path, data: dict, target: str) -> tuple[Path, str, Path | None]:
    """A mine's folder with the scenario and a note, and the --out the target names:
    (scenario file, --out as typed, the output folder that may change or None)."""
    shutil.rmtree(tmp, ignore_errors=True)
    mine = tmp / "mine"
    mine.mkdir(parents=True)
    scenario = mine / "s.json"
    scenario.write_text(json.dumps(data))
    (mine / "notes.txt").write_text("the dispatcher's notes")
    if target == "scenario folder":
        return scenario, str(mine), None
    if target == "working folder":
        return scenario, ".", None
    out = tmp / "out"
    if target == "previous output":
        first = solve(scenario, str(out), tmp)
        assert first.returncode in (0, 3), first.stderr
    return scenario, str(out), out


@CLI
@given(data=railways(max_trains=3), target=st.sampled_from(TARGETS))
def test_no_file_outside_the_output_folder_changes(tmp_path_factory, data, target):
    tmp = tmp_path_factory.getbasetemp() / "cli-property-files"
    scenario, out, folder = setting_up(tmp, data, target)
    before = snapshot(tmp, folder)
    proc = solve(scenario, out, cwd=scenario.parent if target == "working folder" else tmp)
    assert "Traceback" not in proc.stderr, proc.stderr
    assert snapshot(tmp, folder) == before
    if folder is None:  # a user's folder: refused
        assert proc.returncode == 2, proc.stderr


@CLI
@given(data=railways(max_trains=3), target=st.sampled_from(TARGETS))
def test_the_exit_code_agrees_with_the_summary(tmp_path_factory, data, target):
    tmp = tmp_path_factory.getbasetemp() / "cli-property-codes"
    scenario, out, folder = setting_up(tmp, data, target)
    old = (folder / "summary.json").read_bytes() if folder and folder.exists() else None
    proc = solve(scenario, out, cwd=scenario.parent if target == "working folder" else tmp)
    assert proc.returncode in (0, 2, 3), proc.stderr
    if proc.returncode == 2:
        assert folder is None or (folder / "summary.json").read_bytes() == old
        assert len(proc.stderr.strip().splitlines()) == 1 and "error:" in proc.stderr
        return
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["interrupted"] is False
    assert (proc.returncode == 0) == summary["validation"]["ok"]
    assert (proc.returncode == 3) == (summary["status"] == "invalid")
