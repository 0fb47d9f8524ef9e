"""`python -m mineplan_core replay`: a whole shift, re-planned every cycle."""

from __future__ import annotations

import argparse
import logging
import signal
from pathlib import Path

from .. import interrupt
from ..cliargs import MINUTES, NON_NEGATIVE, SECONDS, SEED

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    """Add the `replay` command to the main parser."""
    p = subparsers.add_parser(
        "replay",
        help="simulate a shift with disturbances, re-planning every cycle",
        description="Replay a shift: every cycle the railway's state is planned for the "
        "lookahead, warm-started from the last plan, and published; a simulator executes it "
        "with the disturbances. Writes DIR/cycles/NNN/, cycles.csv, executed.csv, trains.csv "
        "and summary.json; progress is logged on stderr (--quiet: warnings only, -v: every "
        "plan change). Exit 1 if the executed shift has conflicts. Time: each cycle may use "
        "its whole --budget (default 10 % of the cycle: 30 s at 5-min cycles, 60 s at 10-min "
        "cycles), so a whole shift takes up to budget x shift / cycle (an 8-h shift at the "
        "defaults: 96 cycles, up to 48 min; a cycle proven within --gap ends sooner); "
        "--budget 2 replays it in a few minutes.",
    )
    p.add_argument("scenario")
    p.add_argument("--cycle", type=MINUTES, default=5.0, help="minutes between cycles")
    p.add_argument("--lookahead", type=MINUTES, default=120.0,
                   help="minutes planned ahead; longer when a train's next hop would not fit "
                   "(at least freeze + cycle + 2 x the longest hop + the longest loading; "
                   "said on stderr and in summary.json)")  # fmt: skip
    p.add_argument("--disturbances", default=None, help="JSON list of events")
    p.add_argument("--seed", type=SEED, default=0, help="seed of random disturbances")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--freeze", type=NON_NEGATIVE, default=None,
                   help="minutes committed (one cycle)")  # fmt: skip
    p.add_argument("--budget", type=SECONDS, default=None,
                   help="seconds per cycle, all of it (default 10%% of the cycle: 30 s at "
                   "5-min cycles; a shift takes up to budget x its cycles)")  # fmt: skip
    p.add_argument("--gap", type=NON_NEGATIVE, default=0.01, help="relative MIP gap target")
    p.add_argument("--no-warm-start", action="store_true", help="plan each cycle from scratch")
    p.add_argument("--stability-shift", type=NON_NEGATIVE, default=0.25,
                   help="cost per minute moved")  # fmt: skip
    p.add_argument("--stability-route", type=NON_NEGATIVE, default=3.0,
                   help="cost per link changed")  # fmt: skip
    p.add_argument("--maintenance", default=None, help="JSON list of maintenance jobs")
    p.add_argument("--make-room", action="store_true", help="feed unplaced jobs to the solve")
    p.add_argument("--quiet", action="store_true", help="log warnings only")
    p.add_argument("-v", "--verbose", action="count", default=0, help="log every plan change")
    p.set_defaults(func=handle)


def handle(args: argparse.Namespace) -> int:
    """Run the replay; 0 if the executed shift validates clean, 1 if not."""
    from ..model.scenario import load_scenario
    from ..results.writers import atomic_folder, check_output_folder
    from .publish.outputs import write_cycle, write_replay
    from .replan.cycle import OnlineSettings
    from .replan.maintenance import load_jobs
    from .replay import ReplaySession
    from .simulate.events import load_events

    check_output_folder(args.out, "replay")  # before any work: never over a user's folder
    scenario = load_scenario(args.scenario)
    events = load_events(args.disturbances, scenario) if args.disturbances else []
    jobs = load_jobs(args.maintenance, scenario) if args.maintenance else []
    # one keyword a flag, parallel to `_generate` in ../cli.py: flag names are the CLI contract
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
    # one keyword an input; model_path's HighsOptions(...) shares only the shape of the call
    session = ReplaySession(
        scenario,
        settings,
        events=events,
        seed=args.seed,
        maintenance=jobs,
        make_room=args.make_room,
    )

    # the files are made in a fresh folder that replaces --out only when the replay is
    # complete: a crash leaves the previous run (or nothing), never a mix of two
    out = Path(args.out)
    interrupt.clear()
    interrupt.install((signal.SIGINT,))  # Ctrl-C: the cycle's solve stops, nothing written
    with atomic_folder(out, "replay") as tmp:
        session.on_cycle = lambda rec: write_cycle(session, rec, tmp)  # the loop logs each
        while not session.done:
            interrupt.check()
            session.step()
        write_replay(session, tmp)
    summary = session.summary()
    ok = summary["executed_validation"]["ok"]
    (log.info if ok else log.warning)(
        "%d cycles, %d loads, trains %s, %d never departed, solve max %.2f s / median %.2f s; "
        "executed shift %s; wrote %s", summary["cycles"], summary["loads_done"],
        summary["trains"], summary["never_departed"], summary["solve_s"]["max"],
        summary["solve_s"]["median"], "valid" if ok else "INVALID", out,
    )  # fmt: skip
    return 0 if ok else 1
