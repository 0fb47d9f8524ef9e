"""`--out` replaces only a previous output of the same command, or an empty folder."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from mineplan_core.results import outfolder
from mineplan_core.results.writers import MARKER_NAME, atomic_folder
from tests.helpers import ROOT_DATA

CASE = ROOT_DATA / "paper_case2.json"


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", *args],
        capture_output=True, text=True, timeout=180, cwd=cwd,
    )  # fmt: skip


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under `folder` with its content."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def user_folder(tmp_path: Path) -> Path:
    """A mine's folder: the scenario and a note of the user's."""
    mine = tmp_path / "mine"
    mine.mkdir()
    shutil.copy(CASE, mine / "s.json")
    (mine / "notes.txt").write_text("my notes")
    return mine


def test_solve_into_the_scenarios_own_folder_is_refused_and_keeps_every_file(tmp_path):
    mine = user_folder(tmp_path)
    before = tree(mine)
    proc = cli("solve", str(mine / "s.json"), "--out", str(mine))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(mine) in lines[0] and "s.json" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert tree(mine) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]  # nothing temporary left


@pytest.mark.parametrize("out", [".", ""])
def test_the_working_folder_is_never_replaced(tmp_path, out):
    mine = user_folder(tmp_path)
    before = tree(mine)
    proc = cli("solve", "s.json", "--out", out, cwd=mine)
    assert proc.returncode == 2 and "--out" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert tree(mine) == before


def test_replay_and_sweep_refuse_a_users_folder_before_working(tmp_path):
    mine = user_folder(tmp_path)
    before = tree(mine)
    replay = cli("replay", str(mine / "s.json"), "--out", str(mine), "--quiet")
    sweep = cli("sweep", str(mine / "s.json"), "--vary", "node:G.loading_min=5,8",
                "--out", str(mine))  # fmt: skip
    for proc in (replay, sweep):
        assert proc.returncode == 2, proc.stderr
        assert str(mine) in proc.stderr and "Traceback" not in proc.stderr
    assert "variants of" not in sweep.stderr  # refused before the sweep began
    assert tree(mine) == before


def test_sweep_out_a_file_is_refused_before_solving(tmp_path):
    target = tmp_path / "results.txt"
    target.write_text("keep me")
    proc = cli("sweep", str(CASE), "--vary", "node:G.loading_min=5,8", "--out", str(target))
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"error: --out: {target} exists and is not a folder"
    assert target.read_text() == "keep me"


def test_a_previous_output_is_replaced_whole_and_its_mode_kept(tmp_path):
    out = tmp_path / "run"
    first = cli("solve", str(CASE), "--out", str(out))
    assert first.returncode == 0, first.stderr
    names = ["schedule.csv", "summary.json", "trains.csv"]
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER_NAME, *names])
    marker = json.loads((out / MARKER_NAME).read_text())
    assert marker == {"command": "solve", "files": names}
    os.chmod(out, 0o750)
    second = cli("solve", str(CASE), "--out", str(out))
    assert second.returncode == 0, second.stderr
    assert stat.S_IMODE(out.stat().st_mode) == 0o750
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_new_folder_gets_the_umasks_mode_not_0700(tmp_path):
    out = tmp_path / "new"
    assert cli("solve", str(CASE), "--out", str(out)).returncode == 0
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~umask


def test_a_file_put_into_an_output_folder_stops_the_next_run(tmp_path):
    out = tmp_path / "run"
    assert cli("solve", str(CASE), "--out", str(out)).returncode == 0
    (out / "s.json").write_text("{}")
    proc = cli("solve", str(CASE), "--out", str(out))
    assert proc.returncode == 2 and "s.json" in proc.stderr
    assert (out / "s.json").read_text() == "{}"


def test_another_commands_output_is_not_replaced(tmp_path):
    out = tmp_path / "run"
    assert cli("solve", str(CASE), "--out", str(out)).returncode == 0
    proc = cli("sweep", str(CASE), "--vary", "node:G.loading_min=5,8", "--out", str(out))
    assert proc.returncode == 2 and "`solve`" in proc.stderr
    assert (out / "schedule.csv").exists()


def test_stale_files_of_the_last_run_go_with_it(tmp_path):
    """A previous run's entries are all replaced: none of the first run stays behind."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "old.csv").write_text("from the last run")
    (out / MARKER_NAME).write_text(json.dumps({"command": "solve", "files": ["old.csv"]}))
    proc = cli("solve", str(CASE), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert not (out / "old.csv").exists() and (out / "schedule.csv").exists()


def test_a_crash_while_writing_leaves_the_old_folder(tmp_path):
    """If writing fails half-way, the folder still holds the last complete run."""
    out = tmp_path / "run"
    with atomic_folder(out, "solve") as tmp:
        (tmp / "schedule.csv").write_text("the last complete run")
    with pytest.raises(RuntimeError), atomic_folder(out, "solve") as tmp:
        (tmp / "schedule.csv").write_text("half")
        raise RuntimeError("disk full")
    assert (out / "schedule.csv").read_text() == "the last complete run"
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no temporary folder left


def test_a_failed_swap_puts_the_old_run_back_and_leaves_nothing_temporary(tmp_path, monkeypatch):
    out = tmp_path / "run"
    with atomic_folder(out, "solve") as tmp:
        (tmp / "schedule.csv").write_text("the last complete run")
    real = Path.rename

    def rename(self, target):
        if self.name.startswith(".run.new-"):  # the new run into place: fails
            raise OSError("simulated: rename failed")
        return real(self, target)

    monkeypatch.setattr(outfolder.Path, "rename", rename)
    with pytest.raises(OSError, match="simulated"), atomic_folder(out, "solve") as tmp:
        (tmp / "schedule.csv").write_text("new")
    assert (out / "schedule.csv").read_text() == "the last complete run"
    assert [p.name for p in tmp_path.iterdir()] == ["run"]
