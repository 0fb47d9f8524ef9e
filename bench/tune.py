"""HiGHS option tuning on the benchmark set (paper Section 5.2: "solver tuning from offline data").

    python bench/tune.py [--limit 60]

For each option set, the full MIP is solved from the heuristic's plan (the
situation the product's last step is in) with two seeds; the table gives the
time to a proven optimum (or the gap left at the limit). The winner, if any
clearly beats the defaults, belongs in `mineplan_core/solve/backends/highs.py`.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from mineplan_core.model.formulation import build_formulation  # noqa: E402
from mineplan_core.model.generate import generate_scenario  # noqa: E402
from mineplan_core.model.timespace import build_timespace  # noqa: E402
from mineplan_core.solve.backends.highs import HighsOptions, solve_mip  # noqa: E402
from mineplan_core.solve.greedy import greedy_plan  # noqa: E402

OPTION_SETS = {
    "defaults": {},
    "heuristic effort 0.3": {"mip_heuristic_effort": 0.3},
    "no symmetry detection": {"mip_detect_symmetry": False},
    "no restarts": {"mip_allow_restart": False},
    "presolve off": {"presolve": "off"},
}
CASES = {
    "10 legs/4 h dense": dict(trains=5, hours=4, interval_min=5),
    "30 legs/12 h": dict(trains=15, hours=12),
}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=float, default=60.0)
    args = ap.parse_args()
    print("| case | options | seed | time s | status | objective | gap % |")
    print("|---|---|---|---|---|---|---|")
    for case, kw in CASES.items():
        s = generate_scenario(step_min=1, loops=3, loadouts=2, seed=1, **kw)
        form = build_formulation(build_timespace(s, band_min=60))
        x0 = greedy_plan(form)
        for name, options in OPTION_SETS.items():
            for seed in (0, 1):
                t = time.perf_counter()
                opts = HighsOptions(time_limit_s=args.limit, seed=seed, extra=options)
                r = solve_mip(form, opts, warm_start=x0)
                print(
                    f"| {case} | {name} | {seed} | {time.perf_counter() - t:.1f} | {r.status} "
                    f"| {r.objective:.1f} | {100 * r.gap:.2f} |",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
