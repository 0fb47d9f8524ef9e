"""Benchmark: train classes and holds (issue 21) against the same shift without them.

    python bench/classes.py                     # both rows, budgets 2 5 10 s
    python bench/classes.py --budgets 5 30 --trains 30 --hours 12

The row is a generated congested shift (`generate_scenario(trains, hours, step 1,
loops 6, loadouts 2, seed 3, congestion 1)`: trains from both depots to a load-out
and back). Its variant with classes:

* two classes, `empty` (the links' own times) and `loaded`, 1.4x slower on the climb
  (every main line's from -> to direction, its own per-link times) and loading 1.2x
  slower; every other train is `loaded`;
* a hold at the intermediate stop (the load-out) for every third train: it may not
  leave before its departure + 90 min, and stands there at least 15 min (a timetable
  slot at the port end, an inspection);
* priority 2 on every fifth train.

Each (variant, budget) runs in its own process, so timings are that run's own. The
table prints the model's size, the phase timings (first plan, build, hand-off,
solve, extract, validate), the objective, completed and cancelled trains, and
whether the plan validates.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def base_scenario(trains: int, hours: float):
    from mineplan_core.model.generate import generate_scenario

    return generate_scenario(
        trains=trains, hours=hours, step_min=1, loops=6, loadouts=2, seed=3, congestion=1.0
    )


def with_classes(s):
    """The same shift with the two classes, the holds and the priorities above."""
    from mineplan_core.model.scenario import parse_scenario

    data = json.loads(s.to_json())
    climb = [
        {"link": x["id"], "run_min": round(1.4 * x["run_min"], 3), "run_min_back": x.get(
            "run_min_back") or x["run_min"]}
        for x in data["links"] if x.get("kind", "main") == "main"
    ]  # fmt: skip
    data["train_classes"] = [
        {"id": "empty"},
        {"id": "loaded", "loading_factor": 1.2, "links": climb},
    ]
    for k, t in enumerate(data["trains"]):
        t["class"] = "loaded" if k % 2 else "empty"
        if k % 3 == 0 and len(t["stops"]) > 1:
            t["stops"][0] = {
                "node": t["stops"][0],
                "earliest_min": min(t["depart_min"] + 90, data["horizon_min"]),
                "dwell_min": 15,
            }
        if k % 5 == 0:
            t["priority"] = 2
    data["name"] = data["name"] + " with classes"
    return parse_scenario(data)


def one(variant: str, budget: float, trains: int, hours: float) -> dict:
    from mineplan_core.solve import plan_scenario
    from mineplan_core.solve.params import SolveParams

    s = base_scenario(trains, hours)
    if variant == "classes":
        s = with_classes(s)
    p = SolveParams.from_scenario(s, time_limit_s=budget).replace(seed=0)
    r = plan_scenario(s, params=p)
    sm = r.summary
    return dict(
        variant=variant, budget=budget, objective=sm["objective"], valid=sm["validation"]["ok"],
        first_plan_s=sm["first_plan_s"], build_s=sm["build_s"], handoff_s=sm["handoff_s"],
        solve_s=sm["solve_s"] + sm["lp_s"] + sm["heuristic_s"], extract_s=sm["extract_s"],
        validate_s=sm["validate_s"], total_s=sm["total_s"],
        completed=sm["trains_completed"], cancelled=sm["trains_cancelled"],
        method=sm["method"],
    )  # fmt: skip


def _child(args: list[str]) -> dict:
    proc = subprocess.run(
        [sys.executable, __file__, "--one", *args], capture_output=True, text=True, cwd=ROOT
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        return {"error": (proc.stderr.strip().splitlines() or ["?"])[-1][:80]}
    return json.loads(lines[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--budgets", type=float, nargs="+", default=[2.0, 5.0, 10.0])
    ap.add_argument("--trains", type=int, default=16)
    ap.add_argument("--hours", type=float, default=8)
    ap.add_argument("--one", nargs=4, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        variant, budget, trains, hours = a.one
        print(json.dumps(one(variant, float(budget), int(trains), float(hours))))
        return
    cols = ("variant", "budget", "first_plan_s", "build_s", "handoff_s", "solve_s",
            "extract_s", "validate_s", "total_s", "objective", "completed", "cancelled",
            "valid", "method")  # fmt: skip
    print(f"{a.trains} trains / {a.hours:g} h, congestion x1 (bench/classes.py)\n")
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for budget in a.budgets:
        for variant in ("plain", "classes"):
            r = _child([variant, str(budget), str(a.trains), str(a.hours)])
            cells = [r.get("error", "")] if "error" in r else [
                f"{r[c]:.2f}" if isinstance(r.get(c), float) and c.endswith("_s")
                else f"{r[c]:.1f}" if c == "objective" else str(r.get(c, "-"))
                for c in cols
            ]  # fmt: skip
            print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
