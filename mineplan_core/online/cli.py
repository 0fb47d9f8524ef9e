"""`python -m mineplan_core replay`: a whole shift, re-planned every cycle."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(subparsers) -> None:
    """Add the `replay` command to the main parser."""
    p = subparsers.add_parser(
        "replay",
        help="simulate a shift with disturbances, re-planning every cycle",
        description="Replay a shift: every cycle the railway's state is planned for the "
        "lookahead, warm-started from the last plan, and published; a simulator executes it "
        "with the disturbances. Writes DIR/cycles/NNN/, cycles.csv, executed.csv, trains.csv "
        "and summary.json; progress on stderr. Exit 1 if the executed shift has conflicts.",
    )
    p.add_argument("scenario")
    p.add_argument("--cycle", type=float, default=5.0, help="minutes between cycles")
    p.add_argument("--lookahead", type=float, default=120.0, help="minutes planned ahead")
    p.add_argument("--disturbances", default=None, help="JSON list of events")
    p.add_argument("--seed", type=int, default=0, help="seed of random disturbances")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--freeze", type=float, default=None, help="minutes committed (one cycle)")
    p.add_argument("--budget", type=float, default=None, help="seconds per solve (10%% of cycle)")
    p.add_argument("--gap", type=float, default=0.01, help="relative MIP gap target")
    p.add_argument("--no-warm-start", action="store_true", help="plan each cycle from scratch")
    p.add_argument("--stability-shift", type=float, default=0.25, help="cost per minute moved")
    p.add_argument("--stability-route", type=float, default=3.0, help="cost per link changed")
    p.add_argument("--maintenance", default=None, help="JSON list of maintenance jobs")
    p.add_argument("--make-room", action="store_true", help="feed unplaced jobs to the solve")
    p.set_defaults(func=handle)


def _jobs(path: str | None) -> list:
    from .maintenance import MaintenanceJob

    if path is None:
        return []
    return [MaintenanceJob(**job) for job in json.loads(Path(path).read_text(encoding="utf-8"))]


def handle(args: argparse.Namespace) -> int:
    """Run the replay; 0 if the executed shift validates clean, 1 if not."""
    from ..scenario import load_scenario
    from .cycle import OnlineSettings
    from .events import load_events
    from .outputs import write_cycle, write_replay
    from .replay import ReplaySession

    scenario = load_scenario(args.scenario)
    events = load_events(args.disturbances) if args.disturbances else []
    settings = OnlineSettings(
        cycle_min=args.cycle,
        lookahead_min=args.lookahead,
        freeze_min=args.freeze,
        budget_s=args.budget,
        mip_gap=args.gap,
        warm_start=not args.no_warm_start,
        stability_shift=args.stability_shift,
        stability_route=args.stability_route,
    )
    out = Path(args.out)
    session = ReplaySession(
        scenario,
        settings,
        events=events,
        seed=args.seed,
        maintenance=_jobs(args.maintenance),
        make_room=args.make_room,
    )

    def progress(rec) -> None:
        write_cycle(session, rec, out)
        gap = "-" if rec.gap == float("inf") else f"{100 * rec.gap:.1f} %"
        print(
            f"cycle {rec.cycle:03d} at {rec.now_min:g} min: {rec.solve_s:.2f} s, gap {gap}, "
            f"{rec.trains_changed} trains changed, {rec.loads_done} loads done",
            file=sys.stderr,
            flush=True,
        )

    session.on_cycle = progress
    while not session.done:
        session.step()
    write_replay(session, out)
    summary = session.summary()
    ok = summary["executed_validation"]["ok"]
    print(
        f"{summary['cycles']} cycles, {summary['loads_done']} loads, trains "
        f"{summary['trains']}, solve max {summary['solve_s']['max']:.2f} s / median "
        f"{summary['solve_s']['median']:.2f} s; executed shift "
        f"{'valid' if ok else 'INVALID'}; wrote {out}",
        file=sys.stderr,
    )
    return 0 if ok else 1
