"""Benchmark: plan quality against the budget on congested and easy shifts, with baselines.

    python bench/run.py                      # every row, budgets 1 2 5 10 15 60 s (~30 min)
    python bench/run.py --rows "30 trains/12 h x2" --budgets 10 60
    python bench/run.py --quick              # paper cases and two small rows, short budgets
    python bench/run.py --day --budgets 10 30   # the whole-day rows (60/100 trains, 24 h)
    python bench/run.py --rows ROW --budgets 1200 --update-best   # a long run for best_known

Every (row, budget) is its own process (peak memory is that run's own; a second
search process, when the strategy starts one, is counted apart). For each row:
the model (expansion and the trust-region model around the first plan: sizes
and build times), the objective after each budget with the phase timings of the
longest, the bound and which bound it is, loads delivered and trains completed,
the first-come-first-served baseline (`bench/fcfs.py`) and the gap to the best
plan known (`bench/best_known.json`: objective, the command and the time that
found it). The auto rows also report when the plan first came within 1 % / 5 %
of the best known (from the longest run's trajectory).

Congested rows: `generate_scenario(trains, hours, step, loops, loadouts=2, seed=3,
congestion=c)` — departures c times faster than the single track clears them,
from both ends, uneven sections, a fast (5 min) and a slow (15 min) load-out.
"x1" is about what the line can take, "x2" twice, "x3" three times. Two rows are
the issue's own commands (`--interval 6` and `--interval 4`). Easy rows are the
first round's: `generate_scenario(..., step=1, loops=3, loadouts=2, seed=1)`.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
BEST = ROOT / "bench" / "best_known.json"
BUDGETS = (1.0, 2.0, 5.0, 10.0, 15.0, 60.0)


def _congested(trains, hours, step, loops, c):
    return ("gen", dict(trains=trains, hours=hours, step_min=step, loops=loops, loadouts=2,
                        seed=3, congestion=c))  # fmt: skip


ROWS = {
    "paper1": ("paper", 1),
    "paper2": ("paper", 2),
    "paper3": ("paper", 3),
    "paper4": ("paper", 4),
    "easy 10 legs/4 h": (
        "gen",
        dict(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1, interval_min=5),
    ),  # fmt: skip
    "easy 30 legs/12 h": (
        "gen",
        dict(trains=15, hours=12, step_min=1, loops=3, loadouts=2, seed=1),
    ),  # fmt: skip
    "easy 60 legs/24 h": (
        "gen",
        dict(trains=30, hours=24, step_min=1, loops=3, loadouts=2, seed=1),
    ),  # fmt: skip
    "easy 30 legs/12 h dense": (
        "gen",
        dict(trains=15, hours=12, step_min=1, loops=3, loadouts=2, seed=1, interval_min=10),
    ),  # fmt: skip
    "16 trains/8 h every 6 min": (
        "gen",
        dict(trains=16, hours=8, step_min=1, loops=6, loadouts=2, seed=3, interval_min=6),
    ),  # fmt: skip
    "16 trains/8 h every 4 min": (
        "gen",
        dict(trains=16, hours=8, step_min=1, loops=6, loadouts=2, seed=3, interval_min=4),
    ),  # fmt: skip
    "16 trains/8 h x1": _congested(16, 8, 1, 6, 1.0),
    "16 trains/8 h x2": _congested(16, 8, 1, 6, 2.0),
    "16 trains/8 h x3": _congested(16, 8, 1, 6, 3.0),
    "30 trains/12 h x1": _congested(30, 12, 1, 8, 1.0),
    "30 trains/12 h x2": _congested(30, 12, 1, 8, 2.0),
    "30 trains/12 h x3": _congested(30, 12, 1, 8, 3.0),
    "10 trains/4 h 2-min x1": _congested(10, 4, 2, 4, 1.0),
    "10 trains/4 h 2-min x2": _congested(10, 4, 2, 4, 2.0),
    "10 trains/4 h 2-min x3": _congested(10, 4, 2, 4, 3.0),
}


def _day(trains, c):
    """A whole day of a big mine: 12 loops, 3 load-outs, 1-min steps (issue 19)."""
    return ("gen", dict(trains=trains, hours=24, step_min=1, loops=12, loadouts=3, seed=5,
                        congestion=c))  # fmt: skip


ROWS |= {
    "60 trains/24 h x1": _day(60, 1.0),
    "60 trains/24 h x2": _day(60, 2.0),
    "100 trains/24 h x1": _day(100, 1.0),
    "100 trains/24 h x2": _day(100, 2.0),
    # the line: every third train starts loaded at a load-out and runs to the
    # depot; departures every 12 min over the first 12 h (the generator's spacing)
    "60 trains/24 h mixed": (
        "mixed",
        dict(trains=60, hours=24, step_min=1, loops=12, loadouts=3, seed=5),
    ),  # fmt: skip
}
DAY = [r for r in ROWS if "/24 h x" in r or r.endswith("mixed")]
QUICK = ["paper1", "paper2", "paper3", "paper4", "easy 10 legs/4 h", "10 trains/4 h 2-min x2"]


def scenario_for(row: str):
    from mineplan_core.model.generate import generate_scenario
    from mineplan_core.model.scenario import load_scenario

    kind, arg = ROWS[row]
    if kind == "paper":
        return load_scenario(ROOT / "data" / f"paper_case{arg}.json")
    if kind == "mixed":
        return _from_loadouts(generate_scenario(**arg))
    return generate_scenario(**arg)


def _from_loadouts(s):
    """Every third train starts at a load-out (in turn) and runs to its depot."""
    from mineplan_core.model.scenario import parse_scenario

    data = json.loads(s.to_json())
    loadouts = [n["id"] for n in data["nodes"] if n["kind"] == "loadout"]
    for k, t in enumerate(data["trains"]):
        if k % 3 == 2:
            depot = t["depart_node"]
            t["depart_node"], t["stops"] = loadouts[(k // 3) % len(loadouts)], [depot]
    data["name"] += ", every third train from a load-out"
    return parse_scenario(data)


def command_for(row: str, budget: float, seed: int = 0) -> str:
    return f'python bench/run.py --rows "{row}" --budgets {budget:g} --seed {seed}'


# ---- one measurement, in its own process --------------------------------------------


def run_one(row: str, budget: float, seed: int, parallel: bool) -> dict:
    from mineplan_core.results.kpis import plan_kpis
    from mineplan_core.solve import plan_scenario
    from mineplan_core.solve.params import SolveParams

    s = scenario_for(row)
    p = SolveParams.from_scenario(s, time_limit_s=budget).replace(seed=seed, parallel=parallel)
    r = plan_scenario(s, params=p)
    sm = r.summary
    k = plan_kpis(s, r.schedule, r.trains)
    return dict(
        objective=sm["objective"], bound=sm["bound"], bound_kind=sm["bound_kind"],
        region_bound=sm["region_bound"], status=sm["status"], method=sm["method"],
        valid=sm["validation"]["ok"], first_plan_s=sm["first_plan_s"], build_s=sm["build_s"],
        handoff_s=sm["handoff_s"], solve_s=sm["solve_s"] + sm["lp_s"] + sm["heuristic_s"],
        extract_s=sm["extract_s"], validate_s=sm["validate_s"], total_s=sm["total_s"],
        vars=sm["n_vars"], cons=sm["n_constraints"], nnz=sm["n_nonzeros"],
        completed=sm["trains_completed"], cancelled=sm["trains_cancelled"],
        loads=k["loads_delivered"], improvements=sm["improvements"],
        stages=[[st["stage"], st["end_s"], st["objective"]] for st in sm["stages"]],
        budget=budget,
    )  # fmt: skip


def model_sizes(row: str) -> dict:
    """The expansion and the trust-region model around the first plan, built and timed."""
    import numpy as np

    from mineplan_core.model.expansion import expand
    from mineplan_core.model.formulation import build_formulation
    from mineplan_core.model.timespace import build_timespace
    from mineplan_core.solve.prioritised import prioritised_plan
    from mineplan_core.solve.region import region_windows
    from mineplan_core.solve.stages import exact_size

    s = scenario_for(row)
    t0 = time.perf_counter()
    exp = expand(s)
    t1 = time.perf_counter()
    plan = prioritised_plan(exp)
    t2 = time.perf_counter()
    delta = int(np.ceil(s.solver.trust_region_min / s.time_step_min - 1e-9))
    windows = region_windows(exp, plan, np.full(len(exp.legs), delta))
    form = build_formulation(build_timespace(s, expansion=exp, windows=windows))
    t3 = time.perf_counter()
    # the whole model (exact reachability, no band), built when it fits in memory
    whole = None
    if exact_size(exp) <= 3_000_000:
        whole = build_formulation(build_timespace(s, band_min=None, expansion=exp)).n_vars
    return dict(expand_s=t1 - t0, first_plan_s=t2 - t1, region_s=t3 - t2,
                region_vars=form.n_vars, region_cons=form.n_rows, region_nnz=form.nnz,
                whole_vars=whole, trains=len(s.trains))  # fmt: skip


def baseline(row: str) -> dict:
    from bench.fcfs import fcfs

    return fcfs(scenario_for(row))


def _child(job: list[str], timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--one", *job]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"error": f"no answer in {timeout:.0f} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        return {"error": (proc.stderr.strip().splitlines() or ["?"])[-1][:80]}
    return json.loads(lines[-1])


# ---- the table ------------------------------------------------------------------------


def _f(v, spec=".1f") -> str:
    if v is None:
        return "-"
    return format(v, spec) if isinstance(v, float) else str(v)


def _gap(obj, best) -> str:
    if obj is None or best is None or not best:
        return "-"
    return f"{100 * (obj - best) / abs(best):.1f}"


def _first_within(improvements, best, tol) -> str:
    if best is None:
        return "-"
    for t, obj in improvements:
        if obj <= best * (1 + tol) + 1e-9:
            return f"{t:.2f}"
    return "-"


def tables(results: dict, budgets: list[float], best: dict) -> str:
    cols = " | ".join(f"obj @{b:g}s" for b in budgets)
    head = (f"| row | trains | {cols} | best known | gap @10s % | gap @60s % | ≤5 % s | ≤1 % s "
            "| bound (kind) | loads | completed | FCFS obj | FCFS loads | valid |")  # fmt: skip
    lines = [head, "|" + "---|" * (13 + len(budgets))]
    for row, r in results.items():
        runs, m, b = r["runs"], r["model"], r["fcfs"]
        known = best.get(row, {}).get("objective")
        longest = runs.get(str(max(budgets)), {})
        objs = [_f(runs.get(str(x), {}).get("objective")) for x in budgets]
        lines.append("| " + " | ".join([
            row, _f(m.get("trains")), *objs, _f(known),
            _gap(runs.get("10.0", {}).get("objective"), known),
            _gap(runs.get("60.0", {}).get("objective"), known),
            _first_within(longest.get("improvements", []), known, 0.05),
            _first_within(longest.get("improvements", []), known, 0.01),
            f"{_f(longest.get('bound'))} ({longest.get('bound_kind', '-')})",
            _f(longest.get("loads")), _f(longest.get("completed")), _f(b.get("objective")),
            _f(b.get("loads_delivered")),
            "yes" if all(x.get("valid") for x in runs.values()) and b.get("valid") else "NO",
        ]) + " |")  # fmt: skip
    lines += ["", "Model and phases (the longest budget's run; sizes of the trust region "
              "around the first plan):", ""]  # fmt: skip
    lines.append("| row | whole model vars | region vars | cons | nnz | expand s | region "
                 "build s | first plan s | build s | hand-off s | solve s | extract s "
                 "| validate s | total s | peak MB | second process MB | method |")  # fmt: skip
    lines.append("|" + "---|" * 17)
    for row, r in results.items():
        m = r["model"]
        lg = r["runs"].get(str(max(budgets)), {})
        lines.append("| " + " | ".join([
            row, _f(m.get("whole_vars")), _f(m.get("region_vars")), _f(m.get("region_cons")),
            _f(m.get("region_nnz")), _f(m.get("expand_s"), ".2f"), _f(m.get("region_s"), ".2f"),
            _f(lg.get("first_plan_s"), ".2f"), _f(lg.get("build_s"), ".2f"),
            _f(lg.get("handoff_s"), ".2f"), _f(lg.get("solve_s"), ".2f"),
            _f(lg.get("extract_s"), ".2f"), _f(lg.get("validate_s"), ".2f"),
            _f(lg.get("total_s"), ".2f"), _f(lg.get("peak_mb"), ".0f"),
            _f(lg.get("children_mb"), ".0f"), lg.get("method", lg.get("error", "-")),
        ]) + " |")  # fmt: skip
    lines += ["", "Stages (the longest budget's run): each stage's time and what it gained "
              "(objective before minus after; a stage that ends with the deadline shows its "
              "share of it):", ""]  # fmt: skip
    lines.append("| row | first plan s | stages: name time s (gain) | total s | over the "
                 "deadline s |")  # fmt: skip
    lines.append("|---|---|---|---|---|")
    for row, r in results.items():
        lg = r["runs"].get(str(max(budgets)), {})
        lines.append("| " + " | ".join([
            row, _f(lg.get("first_plan_s"), ".2f"), _stages(lg.get("stages", [])),
            _f(lg.get("total_s"), ".2f"),
            _f(lg["total_s"] - lg["budget"], "+.2f") if "budget" in lg else "-",
        ]) + " |")  # fmt: skip
    return "\n".join(lines)


def _stages(stages: list) -> str:
    """'name 1.2 (-345)' per stage: its own time and the objective it took off."""
    out, t_prev, obj_prev = [], 0.0, None
    for name, end_s, obj in stages:
        gain = "" if obj_prev is None else f" ({obj - obj_prev:+.0f})"
        out.append(f"{name} {end_s - t_prev:.2f}{gain}")
        t_prev, obj_prev = end_s, obj
    return "; ".join(out) or "-"


def update_best(results: dict, best: dict, seed: int) -> list[str]:
    """Record every row whose run beat the best known (the command and its time)."""
    changed = []
    for row, r in results.items():
        for budget, run in r["runs"].items():
            obj = run.get("objective")
            if obj is None or not run.get("valid"):
                continue
            if row not in best or obj < best[row]["objective"] - 1e-9:
                best[row] = {
                    "objective": obj,
                    "seconds": float(budget),
                    "command": command_for(row, float(budget), seed),
                    "found": date.today().isoformat(),
                    "method": run["method"],
                }
                changed.append(row)  # fmt: skip
    return changed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--one", nargs="+", help=argparse.SUPPRESS)
    ap.add_argument("--rows", nargs="*", help="subset of: " + "; ".join(ROWS))
    ap.add_argument("--budgets", nargs="*", type=float, default=list(BUDGETS))
    ap.add_argument("--quick", action="store_true", help="paper cases and two small rows")
    ap.add_argument("--day", action="store_true", help="the whole-day rows (60 and 100 trains)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--single-core", action="store_true", help="parallel off (one core)")
    ap.add_argument("--update-best", action="store_true", help="record better plans found")
    ap.add_argument("--json", type=Path, default=ROOT / "bench" / "out" / "run.json")
    args = ap.parse_args()
    if args.one:
        kind, row, *rest = args.one
        if kind == "run":
            out = run_one(row, float(rest[0]), int(rest[1]), rest[2] == "1")
        elif kind == "model":
            out = model_sizes(row)
        else:
            out = baseline(row)
        out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        out["children_mb"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        print(json.dumps(out))
        return 0
    rows = args.rows or (QUICK if args.quick else DAY if args.day else list(ROWS))
    budgets = [1.0, 5.0] if args.quick and args.budgets == list(BUDGETS) else args.budgets
    best = json.loads(BEST.read_text()) if BEST.exists() else {}
    results: dict = {}
    for row in rows:
        if row not in ROWS:
            print(f"error: unknown row {row!r}", file=sys.stderr)
            return 2
        print(f"{row}: model and baseline ...", file=sys.stderr, flush=True)
        results[row] = {"model": _child(["model", row], 600), "fcfs": _child(["fcfs", row], 600),
                        "runs": {}}  # fmt: skip
        for b in budgets:
            print(f"{row}: {b:g} s ...", file=sys.stderr, flush=True)
            job = ["run", row, str(b), str(args.seed), "0" if args.single_core else "1"]
            results[row]["runs"][str(b)] = _child(job, b + 300)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=2))
    if args.update_best:
        changed = update_best(results, best, args.seed)
        BEST.write_text(json.dumps(best, indent=2, sort_keys=True) + "\n")
        print(f"best_known.json: {len(changed)} row(s) improved", file=sys.stderr)
    print(tables(results, budgets, best))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
