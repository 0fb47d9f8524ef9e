"""A sweep scaled out the way the README says: `dask scheduler`, `dask worker` and the
`mineplan` command as separate processes of the venv, started from an unrelated folder
with no PYTHONPATH, so the project is found only because it is installed."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import pytest

from mineplan_core.experiments.engines import DASK_ENV
from mineplan_core.model.scenario import load_scenario
from mineplan_core.results.validate import validate_file

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent  # the venv's bin: python, dask, mineplan
N_WORKERS = 2
#: how long a process may take to come up before the fixture gives up (never asserted)
START_S = 60


@dataclass
class Cluster:
    """The scheduler's address, the folder everything runs in and its environment."""

    address: str
    folder: Path
    env: dict[str, str]
    processes: list[subprocess.Popen] = field(default_factory=list)


def _plain_env() -> dict[str, str]:
    """This environment without anything pointing at the checkout or at a cluster."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", DASK_ENV)}
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _start(cmd: list[str], folder: Path, env: dict[str, str], log: str) -> subprocess.Popen:
    """A process in its own session, so stopping it takes its children (nanny's worker)."""
    with open(folder / log, "wb") as out:
        return subprocess.Popen(
            cmd, cwd=folder, env=env, stdin=subprocess.DEVNULL, stdout=out,
            stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip


def _stop(proc: subprocess.Popen) -> None:
    """SIGTERM to the process's group (a nanny closes its worker), SIGKILL if it lingers;
    then SIGKILL to what is left of the group (a worker whose nanny died first)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=15)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def _scheduler_address(path: Path, proc: subprocess.Popen, log: Path) -> str:
    deadline = time.monotonic() + START_S
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"dask scheduler exited with {proc.returncode}:\n{log.read_text()}")
        if path.is_file():
            try:
                return json.loads(path.read_text())["address"]
            except (ValueError, KeyError):  # being written
                pass
        time.sleep(0.2)
    pytest.fail(f"dask scheduler wrote no {path.name} in {START_S} s:\n{log.read_text()}")


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[Cluster]:
    """A scheduler on a free port of 127.0.0.1 and two single-thread workers, all
    `dask` processes of the venv started in tmp_path; stopped whatever the test does."""
    env = _plain_env()
    found = subprocess.run(
        [str(BIN / "python"), "-c", "import mineplan_core; print(mineplan_core.__file__)"],
        cwd=tmp_path, env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert found.returncode == 0, f"mineplan is not installed in the venv (make):\n{found.stderr}"
    where = Path(found.stdout.strip()).resolve()
    assert where.is_relative_to(ROOT), f"the venv's mineplan is {where}, not this checkout (make)"

    info = tmp_path / "scheduler.json"
    cluster = Cluster("", tmp_path, env)
    try:
        scheduler = _start(
            [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--no-dashboard", "--scheduler-file", str(info)],
            tmp_path, env, "scheduler.log",
        )  # fmt: skip
        cluster.processes.append(scheduler)
        cluster.address = _scheduler_address(info, scheduler, tmp_path / "scheduler.log")
        for n in range(1, N_WORKERS + 1):
            worker = [str(BIN / "dask"), "worker", cluster.address, "--name", f"w{n}",
                      "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1",
                      "--local-directory", str(tmp_path / f"w{n}"),
                      "--death-timeout", "60"]  # fmt: skip
            cluster.processes.append(_start(worker, tmp_path, env, f"worker{n}.log"))
        yield cluster
    finally:
        for proc in reversed(cluster.processes):  # workers first, then the scheduler
            _stop(proc)


def _worker_pids(address: str) -> dict[str, int]:
    """Each connected worker's name and process id, asked through the scheduler."""
    from distributed import Client

    with Client(address, timeout="30s") as client:
        client.wait_for_workers(N_WORKERS, timeout=START_S)
        pids = client.run(os.getpid)
        names = {a: w["name"] for a, w in client.scheduler_info()["workers"].items()}
    return {names[a]: pid for a, pid in pids.items()}


def test_mineplan_sweep_runs_on_separately_started_dask_workers(cluster: Cluster):
    """`mineplan sweep` with MINEPLAN_DASK_SCHEDULER solves every variant on the workers
    of a cluster started by hand, each plan valid, none in the sweep's own process."""
    workers = _worker_pids(cluster.address)
    assert sorted(workers) == ["w1", "w2"]
    out = cluster.folder / "sweep"
    base = ROOT / "data" / "paper_case3.json"
    done = subprocess.run(
        [str(BIN / "mineplan"), "sweep", str(base), "--vary", "siding:B-G=0,1",
         "--vary", "node:G.loading_min=5,8", "--time-limit", "10", "--out", str(out)],
        cwd=cluster.folder, env={**cluster.env, DASK_ENV: cluster.address},
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert f"on Dask at {cluster.address} ({N_WORKERS} workers, {N_WORKERS} threads)" in (
        done.stdout
    )

    table = pd.read_csv(out / "results.csv")
    assert table["variant"].tolist() == [1, 2, 3, 4]
    assert table["status"].isin(["optimal", "feasible", "time_limit"]).all(), table["reason"]
    assert table["trains_completed"].tolist() == [2, 2, 3, 3]  # as on the LocalCluster
    for variant in table["variant"]:
        folder = out / "variants" / f"{variant:03d}"
        report = validate_file(
            load_scenario(folder / "scenario.json"), folder / "schedule.csv", folder / "trains.csv"
        )
        assert report.ok, (variant, report.summary())

    ran_on = {int(w.rsplit(":", 1)[1]) for w in table["worker"]}
    # two variants in flight at a time, one per idle worker: both workers took some
    assert ran_on == set(workers.values())
    assert os.getpid() not in ran_on
