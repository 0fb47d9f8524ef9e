"""Benchmark: does the deadline hold? `mineplan solve` end to end on the whole-day rows.

    python bench/deadline.py                       # the 24-h rows, --time-limit 5 10 30
    python bench/deadline.py --rows "100 trains/24 h x2" --limits 5

Each (row, limit) runs the command line as a user does — `python -m mineplan_core solve
day.json --out out --time-limit L` in a subprocess — and times it from its first
progress line (the scenario is read, the solve begins: what the limit covers) to its
"wrote" line (schedule.csv, trains.csv and summary.json are written). The promise
(README, docs/solve.md "The deadline") is that this ends within the limit + 0.5 s at
any size. Reported per run: the limit, the wall time to output written, the overrun
(wall - limit), the summary's own total_s, the objective, trains cancelled, the last
stage record (what was running when time ran out) and the whole process's wall time
(imports and the second core's exit included: not part of the promise).

Wall times depend on the machine's load: print `uptime` with the table (the script does).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench.run import DAY, scenario_for  # noqa: E402

LIMITS = (5.0, 10.0, 30.0)
#: the product's promise: output written within the limit plus this
PROMISE_S = 0.5


def run_cli(scenario_json: str, limit: float) -> dict:
    """One `mineplan solve` in a subprocess, timed from its first progress line."""
    with tempfile.TemporaryDirectory(prefix="mineplan-deadline-") as tmp:
        work = Path(tmp)
        (work / "day.json").write_text(scenario_json)
        env = {**os.environ, "PYTHONUNBUFFERED": "1",
               "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH"))
                                             if p)}  # fmt: skip
        t_launch = time.monotonic()
        proc = subprocess.Popen(
            [sys.executable, "-m", "mineplan_core", "solve", "day.json", "--out", "out",
             "--time-limit", f"{limit:g}"],
            cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        )  # fmt: skip
        first: list[float] = []
        errors: list[str] = []

        def read_progress() -> None:
            for line in proc.stderr:
                first.append(time.monotonic())
                errors.append(line)

        reader = threading.Thread(target=read_progress, daemon=True)
        reader.start()
        wrote = None
        for line in proc.stdout:
            if line.startswith("wrote ") and wrote is None:
                wrote = time.monotonic()
        proc.wait()
        t_exit = time.monotonic()
        reader.join(timeout=10)
        if proc.returncode != 0 or wrote is None or not first:
            return {"limit": limit, "error": (errors or ["?"])[-1].strip()[:100]}
        summary = json.loads((work / "out" / "summary.json").read_text())
        stages = summary.get("stages") or []
        last = stages[-1] if stages else {}
        wall = wrote - first[0]
        return dict(
            limit=limit,
            wall_s=round(wall, 3),
            overrun_s=round(wall - limit, 3),
            total_s=round(summary["total_s"], 3),
            objective=summary["objective"],
            cancelled=summary["trains_cancelled"],
            valid=summary["validation"]["ok"],
            last_stage=f"{last.get('stage', '')} @ {last.get('end_s', float('nan')):.2f} s",
            stages=[[st["stage"], st["end_s"]] for st in stages],
            process_s=round(t_exit - t_launch, 3),
        )


def table(rows: list[tuple[str, dict]]) -> str:
    head = ("| row | limit s | wall to output s | overrun s | total_s | objective | cancelled "
            "| last stage | process s |")  # fmt: skip
    out = [head, "|" + "---|" * 9]
    for row, r in rows:
        if "error" in r:
            out.append(f"| {row} | {r['limit']:g} | error: {r['error']} |||||||")
            continue
        flag = "" if r["overrun_s"] <= PROMISE_S else " **over**"
        out.append(
            f"| {row} | {r['limit']:g} | {r['wall_s']:.2f} | {r['overrun_s']:+.2f}{flag} | "
            f"{r['total_s']:.2f} | {r['objective']:.0f} | {r['cancelled']} | {r['last_stage']} "
            f"| {r['process_s']:.2f} |"
        )
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--rows", nargs="*", default=DAY, help="subset of: " + "; ".join(DAY))
    ap.add_argument("--limits", nargs="*", type=float, default=list(LIMITS))
    ap.add_argument("--json", type=Path, default=ROOT / "bench" / "out" / "deadline.json")
    args = ap.parse_args()
    results = []
    for row in args.rows:
        scenario_json = scenario_for(row).to_json()
        for limit in args.limits:
            r = run_cli(scenario_json, limit)
            results.append((row, r))
            print(json.dumps({"row": row, **r}), file=sys.stderr, flush=True)
    print(table(results))
    worst = max((r["overrun_s"] for _, r in results if "overrun_s" in r), default=float("nan"))
    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    print(f"\nworst overrun {worst:+.2f} s (promise: +{PROMISE_S} s); {load}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps([{"row": row, **r} for row, r in results], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
