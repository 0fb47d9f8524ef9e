"""Benchmark: one what-if sweep of 24 variants on 1 and 2 local processes and on Dask.

    python bench/sweep.py                    # about 3 minutes on 2 idle cores
    python bench/sweep.py --methods auto     # only the product's default solve method

The base is the 10-leg, 4-hour scenario of bench/run.py's generator
(`generate_scenario(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1)`);
the 24 variants are 0-2 passing sidings X2-X3 times 8 loading times at G1. The same
sweep runs three times in this one process: 1 local worker, 2 local workers, and a
local Dask cluster (`LocalCluster(n_workers=2, processes=True, threads_per_worker=1)`,
started before timing). Wall time includes starting the local worker processes.
Peak memory is each worker process's own peak RSS (getrusage in the worker).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SPECS = ["siding:X2-X3=0,1,2", "node:G1.loading_min=5,6,7,8,9,10,11,12"]


def run_all(time_limit_s: float, method: str | None = None) -> list[dict]:
    """The three runs of the same sweep; one summary dict each."""
    from distributed import LocalCluster

    from mineplan_core.experiments import parse_varies, run_sweep
    from mineplan_core.model.generate import generate_scenario

    base = generate_scenario(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1)
    params = parse_varies(SPECS, base)
    runs = []
    for label, kwargs in (
        ("local, 1 worker", {"workers": 1}),
        ("local, 2 workers", {"workers": 2}),
    ):
        print(f"running {label} …", file=sys.stderr, flush=True)
        result = run_sweep(base, params, time_limit_s=time_limit_s, method=method, **kwargs)
        runs.append(summarise(label, result))
    t0 = time.perf_counter()
    with LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=None,
        host="127.0.0.1",
    ) as cluster:
        started = time.perf_counter() - t0
        print(f"running Dask (cluster up in {started:.1f} s) …", file=sys.stderr, flush=True)
        result = run_sweep(
            base,
            params,
            scheduler=cluster.scheduler_address,
            time_limit_s=time_limit_s,
            method=method,
        )
        runs.append(summarise("Dask LocalCluster, 2 workers", result))
    return runs


def summarise(label: str, result) -> dict:
    table = result.table()
    solved = table[table["status"].isin(["optimal", "feasible", "time_limit"])]
    peaks = table.groupby("worker")["peak_rss_mb"].max()
    return {
        "label": label,
        "wall_s": result.wall_s,
        "variants": len(table),
        "solved": len(solved),
        "solve_sum_s": float(table["solve_s"].sum()),
        "cpu_sum_s": float(table["cpu_s"].sum()),
        "workers_used": int(table["worker"].nunique()),
        "peak_min": float(peaks.min()),
        "peak_max": float(peaks.max()),
        "loads": tuple(table["loads_total"]),
        "objectives": tuple(round(x, 6) for x in table["objective"]),
    }


def print_table(runs: list[dict]) -> None:
    one = runs[0]["wall_s"]
    print(
        "| run | variants solved | wall time (s) | speed-up vs 1 worker | sum of solve times (s) "
        "| CPU time of the solves (s) | workers used | peak RSS per worker (MB) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in runs:
        peak = (
            f"{r['peak_min']:.0f}"
            if r["peak_min"] == r["peak_max"]
            else (f"{r['peak_min']:.0f}–{r['peak_max']:.0f}")
        )
        print(
            f"| {r['label']} | {r['solved']}/{r['variants']} | {r['wall_s']:.1f} | "
            f"{one / r['wall_s']:.2f}× | {r['solve_sum_s']:.1f} | {r['cpu_sum_s']:.1f} | "
            f"{r['workers_used']} | {peak} |"
        )
    same_loads = len({r["loads"] for r in runs}) == 1
    same_obj = len({r["objectives"] for r in runs}) == 1
    print(
        f"\nratio wall(1 worker) / wall(2 workers) = {one / runs[1]['wall_s']:.2f}; "
        f"same loads in every run: {'yes' if same_loads else 'no'}; "
        f"same objectives: {'yes' if same_obj else 'no (time-limited solves may differ)'}"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--time-limit", type=float, default=20.0, help="seconds per solve")
    p.add_argument(
        "--methods",
        default="auto,heuristic",
        help="solve methods, one block each (auto: the product default, which itself runs "
        "the LP and a two-seed MIP race on two threads; heuristic: one thread)",
    )
    args = p.parse_args(argv)
    for method in args.methods.split(","):
        load0 = os.getloadavg()[0]
        runs = run_all(args.time_limit, method)
        print(
            f"\n### method {method}: {os.cpu_count()} cores, load average {load0:.2f} "
            f"before and {os.getloadavg()[0]:.2f} after\n"
        )
        print_table(runs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
