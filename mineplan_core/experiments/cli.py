"""`python -m mineplan_core sweep BASE.json --vary SPEC [--vary SPEC] --out DIR`.

Writes DIR/results.csv (one row per variant) and DIR/variants/NNN/ (each variant's
scenario.json and, when solved, schedule.csv, trains.csv, summary.json); progress
goes to stderr. Exit codes: 0 every variant solved, 1 some variants failed or timed
out (recorded with their reason in results.csv), 2 bad arguments or base scenario.
"""

from __future__ import annotations

import argparse
import signal
import sys

from .. import interrupt
from ..cliargs import COUNT, SECONDS
from .params import VaryError, parse_varies
from .runner import VariantOutcome

VARY_HELP = (
    "WHAT=V1,V2,... (integer ranges A..B too), WHAT one of: link:ID.capacity, "
    "link:ID.run_min, node:ID.tracks, node:ID.loading_min, node:ID.loop_capacity, "
    "trains.count, trains.interval, siding:A-B (number of passing sidings between "
    "adjacent nodes A and B), time_step; give once or twice"
)


def register(sub) -> None:
    """Add the `sweep` command to the CLI's subparsers."""
    p = sub.add_parser("sweep", help="what-if experiment: solve a scenario over varied values")
    p.add_argument("scenario", help="base scenario JSON")
    p.add_argument("--vary", action="append", required=True, metavar="SPEC", help=VARY_HELP)
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--workers", type=COUNT, default=None, help="local processes (default: cores)")
    p.add_argument("--time-limit", type=SECONDS, default=None, help="seconds per solve")
    p.add_argument("--timeout", type=SECONDS, default=None, help="hard seconds per variant")
    p.add_argument("--method", choices=["auto", "mip", "lp_guided", "heuristic"], default=None)
    p.add_argument(
        "--seeds",
        type=COUNT,
        default=1,
        help="solve every variant with this many solver seeds (the scenario's and the ones "
        "after it), each with the full time limit; results.csv adds each KPI's spread",
    )
    p.add_argument(
        "--scheduler", default=None, help="Dask scheduler address ($MINEPLAN_DASK_SCHEDULER)"
    )
    p.add_argument("--save", action="store_true", help="also save in the store ($MINEPLAN_DB)")
    p.add_argument("--name", default=None, help="experiment name when saving")
    p.set_defaults(func=sweep_command)


def _progress(outcome: VariantOutcome, done: int, total: int) -> None:
    values = " ".join(f"{k}={v:g}" for k, v in outcome.values.items())
    row = outcome.row
    if outcome.ok:
        text = f"{outcome.status}, {row['loads_total']} loads, {row['solve_s']:.1f} s"
    else:
        text = f"{outcome.status}: {outcome.reason}"
    print(f"[{done}/{total}] {values}: {text}", file=sys.stderr, flush=True)


def sweep_command(args: argparse.Namespace) -> int:
    from ..model.scenario import load_scenario
    from ..results.writers import check_output_folder
    from .sweep import run_sweep, write_sweep

    check_output_folder(args.out, "sweep")  # before any work: never over a user's folder
    interrupt.clear()
    # Ctrl-C / SIGTERM: the workers are ended and nothing is written (exit 130 / 143)
    interrupt.install((signal.SIGINT, signal.SIGTERM))
    base = load_scenario(args.scenario)
    try:
        params = parse_varies(args.vary, base)
    except VaryError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    n = 1
    for p in params:
        n *= len(p.values)
    print(f"sweep: {n} variants of {base.name!r}", file=sys.stderr, flush=True)
    result = run_sweep(
        base,
        params,
        workers=args.workers,
        scheduler=args.scheduler,
        time_limit_s=args.time_limit,
        method=args.method,
        timeout_s=args.timeout,
        seeds=args.seeds,
        on_result=_progress,
    )
    out = write_sweep(result, args.out)
    bad = [o for o in result.outcomes if not o.ok]
    print(
        f"wrote {out / 'results.csv'} and {out / 'variants'}: {len(result.outcomes)} variants, "
        f"{len(bad)} failed or timed out, {result.wall_s:.1f} s on {result.engine}"
    )
    if args.save:
        from ..store import default_store
        from ..store.access import os_user
        from .persist import save_sweep

        store = default_store().as_user(os_user())  # recorded in the audit trail
        exp_id = save_sweep(store, result, name=args.name or f"Sweep of {base.name}")
        print(f"saved as experiment {exp_id} in {store.url}")
    return 1 if bad else 0
