"""Real signals to real commands: Ctrl-C keeps the best validated plan (exit 130), a
signalled sweep leaves no process behind, and no command prints a traceback."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil  # installed with distributed (requirements.txt)
import pytest

from mineplan_core.model.generate import generate_scenario

#: how long a signalled command may take to end (generous: the machine is shared)
BOUNDED_S = 60


@pytest.fixture(scope="module")
def congested(tmp_path_factory) -> Path:
    """24 trains on a single track: the search improves for many seconds."""
    path = tmp_path_factory.mktemp("scenario") / "s.json"
    path.write_text(generate_scenario(trains=24, hours=8, seed=3).to_json())
    return path


def start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "mineplan_core", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def wait_for_line(proc: subprocess.Popen, needle: str) -> list[str]:
    """stderr lines up to and including the first containing `needle`."""
    lines = []
    while True:
        line = proc.stderr.readline()
        assert line, f"ended before {needle!r}: {''.join(lines)}"
        lines.append(line)
        if needle in line:
            return lines


def descendants(proc: subprocess.Popen) -> list[psutil.Process]:
    return psutil.Process(proc.pid).children(recursive=True)


def gone_soon(procs: list[psutil.Process]) -> list[psutil.Process]:
    """Those of `procs` still running after a bounded wait."""
    _, alive = psutil.wait_procs(procs, timeout=BOUNDED_S)
    return [p for p in alive if p.status() != psutil.STATUS_ZOMBIE]


def test_ctrl_c_during_a_solve_writes_the_best_validated_plan_and_exits_130(congested, tmp_path):
    out = tmp_path / "out"
    proc = start("solve", str(congested), "--out", str(out), "--time-limit", "120")
    before = wait_for_line(proc, "improve:")  # a plan exists: prioritised planning's
    time.sleep(1.0)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=BOUNDED_S)
    assert proc.returncode == 130, "".join(before) + stderr
    assert "Traceback" not in stderr
    assert time.monotonic() - sent < BOUNDED_S  # ended by the signal, not its 120-s limit
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["status"] != "time_limit"
    assert summary["validation"]["ok"] and summary["trains_cancelled"] < 24
    assert "interrupted" in stderr and "wrote" in stdout
    check = subprocess.run(
        [sys.executable, "-m", "mineplan_core", "validate", str(congested),
         str(out / "schedule.csv")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert check.returncode == 0, check.stdout


def test_an_uninterrupted_solve_says_so(tmp_path):
    from tests.helpers import ROOT_DATA

    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "mineplan_core", "solve", str(ROOT_DATA / "paper_case2.json"),
         "--out", str(out), "--quiet"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "summary.json").read_text())["interrupted"] is False


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signalled_sweep_ends_its_workers_and_writes_nothing(congested, tmp_path, signum, code):
    """The caller's pipes close within a bounded wait: no forkserver or worker is left
    holding them (a SIGTERM'd sweep used to leave both running for minutes)."""
    out = tmp_path / "sweep"
    proc = start("sweep", str(congested), "--vary", "trains.count=20,22,24", "--out", str(out),
                 "--time-limit", "120", "--workers", "2")  # fmt: skip
    wait_for_line(proc, "variants of")
    deadline = time.monotonic() + BOUNDED_S
    while len(descendants(proc)) < 4 and time.monotonic() < deadline:  # forkserver, workers
        time.sleep(0.2)
    children = descendants(proc)
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=BOUNDED_S)  # returns once every pipe is closed
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr and "nothing written" in stderr
    assert gone_soon(children) == []
    assert not out.exists()


def test_a_killed_sweep_leaves_no_worker_behind(congested, tmp_path):
    """SIGKILL cannot be handled: the forkserver and its workers end with the sweep."""
    proc = start("sweep", str(congested), "--vary", "trains.count=20,22", "--out",
                 str(tmp_path / "sweep"), "--time-limit", "120", "--workers", "2")  # fmt: skip
    wait_for_line(proc, "variants of")
    deadline = time.monotonic() + BOUNDED_S
    while len(descendants(proc)) < 4 and time.monotonic() < deadline:
        time.sleep(0.2)
    children = descendants(proc)
    assert children
    proc.kill()
    proc.communicate(timeout=BOUNDED_S)
    assert gone_soon(children) == []


def test_ctrl_c_during_a_replay_exits_130_without_a_traceback(tmp_path):
    from tests.helpers import DATA

    out = tmp_path / "replay"
    proc = start("replay", str(DATA / "online_line.json"), "--out", str(out), "--cycle", "2")
    wait_for_line(proc, "cycle")
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=BOUNDED_S)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "nothing written" in stderr
    assert not out.exists()
