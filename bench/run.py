"""Benchmark: phase timings, sizes and plan quality of MinePlan's solve, with baselines.

    python bench/run.py            # every size, every column (about 10 minutes on 2 cores)
    python bench/run.py --quick    # paper cases and 10 legs only

Each (scenario, mode) runs in its own process, so peak memory is that run's own.
Modes:
  auto    the product path: prioritised planning -> LP bound -> LP-guided or
          window improvement -> full MIP, 60-minute delay band (the default setting)
  exact   the same with exact reachability pruning only (what the band costs)
  plain   plain HiGHS MIP on the banded model, no heuristic (the issue's baseline)
  naive   Pyomo build of the unpruned model (paper Section 3.3 as written), no solve
A leg is one model train; 30 legs = 15 trains each running depot -> load-out -> depot.
Generated lines: `generate_scenario(..., step_min=1, loops=3, loadouts=2, seed=1)`.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SIZES = {
    "paper1": ("paper", 1),
    "paper2": ("paper", 2),
    "paper3": ("paper", 3),
    "paper4": ("paper", 4),
    # congested: a departure every 5 minutes from alternating ends
    "10 legs/4 h": ("gen", dict(trains=5, hours=4, interval_min=5)),
    # the generator's default spacing (every 15 min, alternating ends)
    "30 legs/12 h": ("gen", dict(trains=15, hours=12)),
    "60 legs/24 h": ("gen", dict(trains=30, hours=24)),
    # a stress row: the 30-leg shift with departures every 10 minutes
    "30 legs/12 h dense": ("gen", dict(trains=15, hours=12, interval_min=10)),
}
LIMIT_S = 60.0
PLAIN_LIMIT_S = 120.0
NAIVE_TIMEOUT_S = 90.0


def scenario_for(name: str):
    from mineplan_core.generate import generate_scenario
    from mineplan_core.scenario import load_scenario

    kind, arg = SIZES[name]
    if kind == "paper":
        return load_scenario(ROOT / "data" / f"paper_case{arg}.json")
    return generate_scenario(step_min=1, loops=3, loadouts=2, seed=1, **arg)


def run_one(name: str, mode: str) -> dict:
    """One measurement, in this process."""
    from mineplan_core.solve import plan_scenario

    s = scenario_for(name)
    if mode == "naive":
        return _naive(s)
    if mode == "plain":
        return _plain(s)
    timeline: list[tuple[float, float, float]] = []
    t0 = time.perf_counter()
    lp_bound = [float("nan")]

    def progress(phase, message, objective, bound, gap):
        now = time.perf_counter() - t0
        if message == "LP bound found":
            lp_bound[0] = bound
        if objective == objective:  # not nan
            timeline.append((now, objective, bound))

    band = -1.0 if mode == "auto" else None
    limit = 5.0 if name.startswith("paper") else LIMIT_S
    r = plan_scenario(s, time_limit_s=limit, method="auto", band_min=band, on_progress=progress)
    sm = r.summary
    out = _common(sm)
    out.update(
        mode=mode,
        first_plan_s=sm["build_s"] + sm["heuristic_s"],
        lp_bound=lp_bound[0],
        within_1pct_s=_time_within(timeline, lp_bound[0], 0.01),
        within_2pct_s=_time_within(timeline, lp_bound[0], 0.02),
        method=sm["method"],
    )
    return out


def _time_within(timeline, bound: float, tol: float) -> float | None:
    if bound != bound:
        return None
    for t, obj, _ in timeline:
        if obj - bound <= tol * abs(obj) + 1e-9:
            return t
    return None


def _common(sm: dict) -> dict:
    return dict(
        vars=sm["n_vars"],
        cons=sm["n_constraints"],
        nnz=sm["n_nonzeros"],
        unpruned=sm["n_vars_unpruned"],
        build_s=sm["build_s"],
        handoff_s=sm["handoff_s"],
        solve_s=sm["solve_s"] + sm["lp_s"] + sm["heuristic_s"],
        validate_s=sm["validate_s"],
        total_s=sm["total_s"],
        objective=sm["objective"],
        bound=sm["bound"],
        gap=sm["gap"],
        status=sm["status"],
        cancelled=sm["trains_cancelled"],
        valid=sm["validation"]["ok"],
    )


def _plain(s) -> dict:
    from mineplan_core.solve import plan_scenario

    r = plan_scenario(s, time_limit_s=PLAIN_LIMIT_S, method="mip")
    out = _common(r.summary)
    out.update(mode="plain")
    return out


def _naive(s) -> dict:
    from mineplan_core.backends.pyomo import build_pyomo_model
    from mineplan_core.formulation import build_formulation
    from mineplan_core.timespace import build_timespace

    t0 = time.perf_counter()
    form = build_formulation(build_timespace(s, prune=False))
    t1 = time.perf_counter()
    build_pyomo_model(form)
    t2 = time.perf_counter()
    return dict(mode="naive", vars=form.n_vars, cons=form.n_rows, nnz=form.nnz, arrays_s=t1 - t0,
                pyomo_s=t2 - t1, build_s=t2 - t0)  # fmt: skip


def _child(name: str, mode: str) -> dict:
    cmd = [sys.executable, __file__, "--one", name, mode]
    timeout = NAIVE_TIMEOUT_S if mode == "naive" else PLAIN_LIMIT_S + 120
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"mode": mode, "timeout": timeout}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        return {"mode": mode, "error": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(lines[-1])


def _fmt(v, spec=".2f") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def table(results: dict[str, dict[str, dict]]) -> str:
    head = (
        "| scenario | vars | cons | nnz | build s | hand-off s | solve s | validate s | total s "
        "| first plan s | ≤1 % of LP s | ≤2 % of LP s | objective | bound | gap % | cancelled "
        "| peak MB | method |"
    )
    lines = [head, "|" + "---|" * 18]
    for name, modes in results.items():
        a = modes.get("auto", {})
        if "vars" not in a:
            lines.append(f"| {name} | {a} |")
            continue
        lines.append(
            "| "
            + " | ".join(
                [
                    name,
                    str(a["vars"]),
                    str(a["cons"]),
                    str(a["nnz"]),
                    _fmt(a["build_s"]),
                    _fmt(a["handoff_s"]),
                    _fmt(a["solve_s"]),
                    _fmt(a["validate_s"]),
                    _fmt(a["total_s"]),
                    _fmt(a["first_plan_s"]),
                    _fmt(a["within_1pct_s"]),
                    _fmt(a["within_2pct_s"]),
                    _fmt(a["objective"], ".1f"),
                    _fmt(a["bound"], ".1f"),
                    _fmt(100 * a["gap"], ".2f"),
                    str(a["cancelled"]),
                    _fmt(a["peak_mb"], ".0f"),
                    a["method"],
                ]
            )
            + " |"  # fmt: skip
        )
    lines += ["", "Baselines, same run:", ""]
    lines.append(
        "| scenario | plain MIP: total s | status | objective | gap % | peak MB "
        "| exact pruning: vars | objective | gap % | band cost % "
        "| naive Pyomo unpruned: vars | build s | peak MB | speed-up build+hand-off |"
    )
    lines.append("|" + "---|" * 14)
    for name, modes in results.items():
        a, p, e, n = (modes.get(k, {}) for k in ("auto", "plain", "exact", "naive"))
        band_cost = None
        if "objective" in e and "objective" in a and e["objective"]:
            band_cost = 100 * (a["objective"] - e["objective"]) / e["objective"]
        naive_s = n.get("build_s")
        ours = (a.get("build_s") or 0) + (a.get("handoff_s") or 0)
        speed = f"{naive_s / ours:.0f}x" if naive_s and ours else _missing(n)
        lines.append(
            "| "
            + " | ".join(
                [
                    name,
                    _fmt(p.get("total_s")) if "total_s" in p else _missing(p),
                    str(p.get("status", "-")),
                    _fmt(p.get("objective"), ".1f"),
                    _fmt(100 * p["gap"], ".2f") if "gap" in p else "-",
                    _fmt(p.get("peak_mb"), ".0f"),
                    str(e.get("vars", _missing(e))),
                    _fmt(e.get("objective"), ".1f"),
                    _fmt(100 * e["gap"], ".2f") if "gap" in e else "-",
                    _fmt(band_cost),
                    str(n.get("vars", "-")),
                    _fmt(naive_s) if naive_s else _missing(n),
                    _fmt(n.get("peak_mb"), ".0f"),
                    speed,
                ]
            )
            + " |"  # fmt: skip
        )
    return "\n".join(lines)


def _missing(d: dict) -> str:
    if "timeout" in d:
        return f"> {d['timeout']:.0f} s"
    if "error" in d:
        return "error: " + d["error"][:40]
    return "-"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--one", nargs=2, metavar=("SCENARIO", "MODE"), help=argparse.SUPPRESS)
    ap.add_argument("--quick", action="store_true", help="paper cases and 10 legs only")
    ap.add_argument("--sizes", nargs="*", help="subset of: " + ", ".join(SIZES))
    ap.add_argument("--modes", nargs="*", default=["auto", "exact", "plain", "naive"])
    ap.add_argument("--json", type=Path, default=ROOT / "bench" / "out" / "run.json")
    args = ap.parse_args()
    if args.one:
        out = run_one(*args.one)
        out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(json.dumps(out))
        return 0
    names = args.sizes or (list(SIZES)[:5] if args.quick else list(SIZES))
    results: dict[str, dict[str, dict]] = {}
    for name in names:
        results[name] = {}
        for mode in args.modes:
            print(f"running {name} / {mode} ...", file=sys.stderr, flush=True)
            results[name][mode] = _child(name, mode)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=2))
    print(table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
