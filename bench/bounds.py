"""Benchmark: how strong a lower bound each method gives, and how long it takes (issue 19).

    python bench/bounds.py                                  # congested and whole-day rows
    python bench/bounds.py --rows "30 trains/12 h x2" --limits 5 30

For each row of `bench/run.py` it prints:

* the *uncoupled* bound (every train on its cheapest route as if alone; what every
  solve reports today) and its time;
* the whole model (exact reachability, no delay band: the problem itself, so its LP
  relaxation is a valid bound): its size, build time and the process's peak memory;
* the LP relaxation of the whole model by HiGHS (simplex/IPM as HiGHS chooses) and by
  its first-order solver PDLP, each with a time limit: the bound it proves and the
  seconds it took.

A solver stopped at its time limit has no optimal LP value, but its row duals still
give a valid bound (a Lagrangian one): for min c.x, lo <= Ax <= hi, 0 <= x <= 1 and
any duals y (y_r > 0 only on rows with a finite lo, y_r < 0 only on a finite hi),

    bound(y) = sum_r (y_r lo_r if y_r > 0 else y_r hi_r) + sum_j min(0, c_j - (A^T y)_j)

so every run's bound is this *safe dual bound* of what it returned, optimal or not.
The gap column is (best known - bound) / best known: how much of the distance to the
best plan known the bound leaves.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

ROWS = [
    "10 trains/4 h 2-min x2",
    "16 trains/8 h x2",
    "30 trains/12 h x1",
    "30 trains/12 h x2",
    "60 trains/24 h x1",
    "100 trains/24 h x1",
]


def safe_dual_bound(form, row_dual: np.ndarray) -> float:
    """The Lagrangian bound of the LP for any row duals (see the module's docstring)."""
    y = np.asarray(row_dual, dtype=np.float64)
    lo, hi = form.row_lo, form.row_hi
    y = np.where((y > 0) & ~np.isfinite(lo), 0.0, y)  # a sign the row cannot use
    y = np.where((y < 0) & ~np.isfinite(hi), 0.0, y)
    lo0, hi0 = np.where(np.isfinite(lo), lo, 0), np.where(np.isfinite(hi), hi, 0)
    rows = np.where(y > 0, y * lo0, y * hi0)
    reduced = form.cost - form.by_column.T @ y
    return float(rows.sum() + np.minimum(reduced, 0).sum())


def lp_bound(form, solver: str, limit: float) -> tuple[float, float, str]:
    """(safe bound, seconds, HiGHS model status) of one LP run."""
    from mineplan_core.solve.backends.highs import HighsOptions, _highs, _model

    h = _highs(HighsOptions(time_limit_s=limit, extra={"solver": solver}))
    h.passModel(_model(form, integer=False))
    t0 = time.perf_counter()
    h.run()
    took = time.perf_counter() - t0
    sol = h.getSolution()
    status = h.modelStatusToString(h.getModelStatus())
    duals = np.asarray(sol.row_dual)
    if len(duals) != form.n_rows:  # nothing returned: any duals bound, but none came
        return -np.inf, took, status
    # valid for any duals, so also for those of a run stopped at its limit (HiGHS then
    # says dual_valid = False: not optimal, but still a bound by the formula above)
    bound = safe_dual_bound(form, np.nan_to_num(duals))
    return bound, took, status


def one(row: str, limits: list[float]) -> dict:
    from bench.run import scenario_for
    from mineplan_core.model.expansion import expand
    from mineplan_core.model.formulation import build_formulation
    from mineplan_core.model.timespace import build_timespace
    from mineplan_core.solve.prioritised import uncoupled_bound

    s = scenario_for(row)
    exp = expand(s)
    t0 = time.perf_counter()
    unc = uncoupled_bound(exp)
    out: dict = {"row": row, "uncoupled": unc, "uncoupled_s": time.perf_counter() - t0}
    t0 = time.perf_counter()
    form = build_formulation(build_timespace(s, band_min=None, expansion=exp))
    out |= {"build_s": time.perf_counter() - t0, "vars": form.n_vars, "rows": form.n_rows}
    for limit in limits:
        for solver in ("choose", "pdlp"):
            bound, took, status = lp_bound(form, solver, limit)
            out[f"{solver}@{limit:g}"] = (bound, took, status)
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def _child(row: str, limits: list[float]) -> dict:
    cmd = [sys.executable, __file__, "--one", row, "--limits", *map(str, limits)]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        return {"row": row, "error": (proc.stderr.strip().splitlines() or ["?"])[-1][:80]}
    return json.loads(lines[-1])


def _gap(bound: float, best: float | None) -> str:
    if best is None or not np.isfinite(bound):
        return "-"
    return f"{100 * (best - bound) / abs(best):.1f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--rows", nargs="+", default=ROWS)
    ap.add_argument("--limits", type=float, nargs="+", default=[10.0, 30.0])
    ap.add_argument("--one", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        print(json.dumps(one(a.one, a.limits)))
        return
    best = json.loads((ROOT / "bench" / "best_known.json").read_text())
    runs = [f"{solver}@{limit:g}" for limit in a.limits for solver in ("choose", "pdlp")]
    head = ["row", "best known", "uncoupled (gap %, s)", "whole model vars", "build s", *[
        f"LP {r} (gap %, s, status)" for r in runs], "peak MB"]  # fmt: skip
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for row in a.rows:
        r = _child(row, a.limits)
        known = best.get(row, {}).get("objective")
        if "error" in r:
            print(f"| {row} | {known} | {r['error']} |", flush=True)
            continue
        cells = [row, f"{known:.0f}" if known else "-",
                 f"{r['uncoupled']:.0f} ({_gap(r['uncoupled'], known)}, {r['uncoupled_s']:.2f})",
                 str(r["vars"]), f"{r['build_s']:.1f}"]  # fmt: skip
        for run in runs:
            bound, took, status = r[run]
            shown = f"{bound:.0f}" if bound is not None and np.isfinite(bound) else "none"
            cells.append(f"{shown} ({_gap(bound, known)}, {took:.1f}, {status})")
        cells.append(f"{r['peak_mb']:.0f}")
        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
