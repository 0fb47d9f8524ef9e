"""Sweeps on a real Dask distributed cluster (LocalCluster, two worker processes)."""

from __future__ import annotations

import os
import time

import pytest

from mineplan_core.experiments import parse_varies, run_sweep
from mineplan_core.experiments.engines import DASK_ENV
from tests.helpers import paper_case


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 single-thread worker processes on 127.0.0.1."""
    from distributed import LocalCluster

    # the cluster bench/sweep.py times, written out here: a test does not import the bench
    local = {"n_workers": 2, "processes": True, "threads_per_worker": 1}
    with LocalCluster(**local, dashboard_address=None, host="127.0.0.1") as c:
        yield c


def test_sweep_runs_on_dask_when_the_scheduler_is_named(cluster, monkeypatch):
    """MINEPLAN_DASK_SCHEDULER sends every variant to the cluster's worker processes."""
    monkeypatch.setenv(DASK_ENV, cluster.scheduler_address)
    base = paper_case(3)
    result = run_sweep(
        base, parse_varies(["siding:B-G=0,1", "node:G.loading_min=5,8"], base), time_limit_s=10
    )
    table = result.table()
    assert result.engine.startswith(f"Dask at {cluster.scheduler_address} (2 workers")
    assert table["variant"].tolist() == [1, 2, 3, 4]
    assert table["trains_completed"].tolist() == [2, 2, 3, 3]
    from distributed import Client

    with Client(cluster.scheduler_address) as client:
        cluster_pids = set(client.run(os.getpid).values())
    assert {int(w.split(":")[-1]) for w in table["worker"]} <= cluster_pids
    assert os.getpid() not in cluster_pids


def test_dask_sweep_records_a_failed_variant_and_goes_on(cluster):
    """An invalid combination is recorded with its reason; the others solve on Dask."""
    base = paper_case(3)
    params = parse_varies(["trains.count=3,4", "trains.interval=5,8"], base)
    result = run_sweep(base, params, scheduler=cluster.scheduler_address, time_limit_s=10)
    table = result.table()
    assert table["status"].tolist()[:3] == ["optimal"] * 3
    assert table["status"][3] == "failed" and "after the horizon" in table["reason"][3]


def test_dask_variant_past_its_timeout_is_recorded_and_its_worker_restarted(cluster):
    """A variant hanging on a Dask worker is recorded as timeout; the rest still solve."""
    from distributed import Client

    from tests.experiments.test_sweep import slow_second

    def pids():
        with Client(cluster.scheduler_address) as client:
            return set(client.run(os.getpid).values())

    before, base, t0 = pids(), paper_case(3), time.monotonic()
    result = run_sweep(
        base,
        parse_varies(["node:G.loading_min=5,6,7"], base),
        scheduler=cluster.scheduler_address,
        time_limit_s=5,
        timeout_s=20,
        runner=slow_second,
    )
    table = result.table()
    assert table["status"].tolist() == ["optimal", "timeout", "optimal"]
    # far below the hung variant's 600 s sleep: the sweep did not wait for it
    assert time.monotonic() - t0 < 300
    after = pids()
    assert len(after) == 2 and len(after - before) == 1  # one worker process was replaced
