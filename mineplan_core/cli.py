"""The command line: solve, validate, generate (a contract other tools script against)."""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

from . import interrupt
from .cliargs import COUNT, MINUTES, SECONDS, SEED, OneLineParser, number
from .experiments import cli as experiments_cli
from .model.scenario import ScenarioError, load_scenario
from .online import cli as online_cli
from .store import cli as store_cli

#: exit codes (README): 0 a valid plan written, 1 validate found violations,
#: 2 bad input, 3 no plan that passes validation could be made; 130 / 143 ended by
#: SIGINT / SIGTERM (`interrupt.py`)
EXIT_OK, EXIT_VIOLATIONS, EXIT_BAD_INPUT, EXIT_NO_VALID_PLAN = 0, 1, 2, 3
#: the store ($MINEPLAN_DB) cannot be opened, read or written (store/faults.py)
EXIT_STORE = 4


def _prog() -> str:
    """The command as it was called: the `mineplan` script or `python -m mineplan_core`."""
    name = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else ""
    return "mineplan" if name == "mineplan" else "python -m mineplan_core"


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog=_prog(), description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    s = sub.add_parser("solve", help="plan a scenario and write schedule, trains and summary")
    s.add_argument("scenario")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--time-limit", type=SECONDS, default=None, help="seconds (default: scenario)")
    s.add_argument("--method", choices=["auto", "mip", "lp_guided", "heuristic"], default=None)
    s.add_argument("--band", type=number(above=0), default=None, help="delay band in minutes (> 0)")
    s.add_argument(
        "--quiet", action="store_true", help="no progress on stderr (stdout is unchanged)"
    )
    v = sub.add_parser("validate", help="check a schedule.csv against a scenario")
    v.add_argument("scenario")
    v.add_argument("schedule")
    v.add_argument(
        "--trains", default=None, help="trains.csv with the statuses (default: beside schedule)"
    )
    _add_score(sub)
    g = sub.add_parser("generate", help="print a generated scenario as JSON")
    g.add_argument("--trains", type=COUNT, default=5)
    g.add_argument("--hours", type=MINUTES, default=4)
    g.add_argument("--step", type=MINUTES, default=1)
    g.add_argument("--loops", type=number(at_least=0, integer=True), default=3)
    g.add_argument("--loadouts", type=COUNT, default=2)
    g.add_argument("--cycles", type=COUNT, default=1)
    g.add_argument("--interval", type=MINUTES, default=None, help="minutes between departures")
    g.add_argument(
        "--congestion",
        type=number(above=0),
        default=None,
        help="departures this many times faster than the single track clears them "
        "(uneven sections, fast and slow load-outs); --interval overrides the spacing",
    )
    g.add_argument("--seed", type=SEED, default=0)
    _register_optional(sub)
    return p


def _add_score(sub) -> None:
    """`score SCENARIO SCHEDULE [--trains]`: validate a schedule, map it onto the model
    and print its objective by parts (`results/score.py`)."""
    c = sub.add_parser("score", help="price a schedule by the model's objective, by its parts")
    c.add_argument("scenario")
    c.add_argument("schedule")
    c.add_argument(
        "--trains", default=None, help="trains.csv with the statuses (default: beside schedule)"
    )
    c.set_defaults(func=_score)


def _score(args) -> int:
    from .results.score import score_command

    return score_command(args.scenario, args.schedule, args.trains)


def _register_optional(sub) -> None:
    """Commands that live with their feature: `replay` (online/), `sweep` (experiments/),
    `roles` and `audit` (store/).

    Each such module has `register(subparsers)` adding its parser with
    `set_defaults(func=handler)`, handler(args) -> exit code.
    """
    for module in (online_cli, experiments_cli, store_cli):
        module.register(sub)


class _Stderr(logging.StreamHandler):
    """A handler writing to whatever `sys.stderr` is when a record comes."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, _value) -> None:
        pass


def _logging(args) -> None:
    """Log records of the package (the online loop's cycles, say) on stderr: warnings
    only with `--quiet`, everything with `-v`."""
    level = logging.INFO
    if getattr(args, "quiet", False):
        level = logging.WARNING
    elif getattr(args, "verbose", 0):
        level = logging.DEBUG
    logger = logging.getLogger("mineplan_core")
    if not any(isinstance(h, _Stderr) for h in logger.handlers):
        handler = _Stderr()
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        logger.addHandler(handler)
    logger.setLevel(level)


class ProgressLines:
    """`plan_scenario`'s progress as lines on a stream: elapsed time, stage, incumbent,
    bound and gap; at most one a `every_s` seconds, except that a new stage or a
    better incumbent is always shown."""

    def __init__(
        self,
        stream: TextIO,
        every_s: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.stream, self.every_s, self.clock = stream, every_s, clock
        self.started = clock()
        self.shown_at = -math.inf
        self.phase: str | None = None
        self.best = math.inf
        self.last: tuple = ("", math.nan, math.nan, math.nan)
        self.lock = threading.Lock()  # the solver's threads and the heartbeat both report

    def __call__(self, phase: str, message: str, objective, bound, gap) -> None:
        with self.lock:
            self._report(phase, message, objective, bound, gap)

    def _report(self, phase: str, message: str, objective, bound, gap) -> None:
        now = self.clock()
        better = _finite(objective) and objective < self.best - 1e-9
        if better:
            self.best = objective
        if not better and phase == self.phase and now - self.shown_at < self.every_s:
            return
        self.phase, self.shown_at = phase, now
        numbers = " · ".join(
            f"{name} {text}"
            for name, value, text in (
                ("incumbent", objective, f"{objective:.1f}" if _finite(objective) else ""),
                ("bound", bound, f"{bound:.1f}" if _finite(bound) else ""),
                ("gap", gap, f"{100 * gap:.2f} %" if _finite(gap) else ""),
            )
            if _finite(value)
        )
        line = f"[{now - self.started:7.1f} s] {phase}: {message}"
        self.last = (phase, objective, bound, gap)
        print(line + (f" · {numbers}" if numbers else ""), file=self.stream, flush=True)

    def tick(self) -> None:
        """A line saying the stage is still at work, when nothing was said for a while
        (a MIP can be quiet for minutes between better plans)."""
        with self.lock:
            if self.phase is not None and self.clock() - self.shown_at >= self.every_s:
                phase, objective, bound, gap = self.last
                self.shown_at = -math.inf
                self._report(phase, "still working", objective, bound, gap)

    @contextlib.contextmanager
    def heartbeat(self, every_s: float = 5.0):
        """Call `tick` from a background thread every `every_s` seconds meanwhile."""
        stop = threading.Event()

        def beat() -> None:
            while not stop.wait(every_s):
                self.tick()

        worker = threading.Thread(target=beat, name="progress-heartbeat", daemon=True)
        worker.start()
        try:
            yield self
        finally:
            stop.set()
            worker.join()


def _finite(value) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    _logging(args)
    try:
        return _run(args)
    finally:
        interrupt.uninstall()


def _run(args) -> int:
    try:
        if hasattr(args, "func"):
            return args.func(args)
        if args.command == "solve":
            return _solve(args)
        if args.command == "validate":
            return _validate(args)
        return _generate(args)
    except ScenarioError as exc:
        print(f"error: invalid scenario: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except interrupt.Interrupted as exc:
        out = getattr(args, "out", None)
        kept = f"; {out} left as it was" if out else ""
        print(f"error: interrupted ({exc}): nothing written{kept}", file=sys.stderr)
        return interrupt.exit_code()
    except KeyboardInterrupt:  # Ctrl-C in a command without its own handling
        print("error: interrupted (SIGINT)", file=sys.stderr)
        return interrupt.EXIT_SIGINT
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:
        if not _store_fault(exc):
            raise
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_STORE


def _store_fault(exc: Exception) -> bool:
    """Is `exc` a StoreError? Looked up only if the store was imported (a command that
    never opened it cannot have a fault of it), so no command pays for importing it."""
    faults = sys.modules.get("mineplan_core.store.faults")
    return faults is not None and isinstance(exc, faults.StoreError)


def _solve(args) -> int:
    from .results.writers import check_output_folder, write_outputs
    from .solve import plan_scenario

    check_output_folder(args.out, "solve")  # before any work: never over a user's folder
    scenario = load_scenario(args.scenario)
    from .solve.params import KEEP

    band = KEEP if args.band is None else args.band
    progress = None if args.quiet else ProgressLines(sys.stderr)
    interrupt.clear()
    interrupt.install()  # Ctrl-C: the best validated plan so far (see _interrupted)
    with progress.heartbeat() if progress else contextlib.nullcontext():
        result = interrupt.run_interruptible(
            lambda: plan_scenario(
                scenario,
                time_limit_s=args.time_limit,
                method=args.method,
                band_min=band,
                on_progress=progress,
            )
        )
    if result.summary.get("interrupted"):
        return _interrupted(result, args.out)
    out = write_outputs(result, args.out)
    print(result.summary_text())
    print(f"wrote {out / 'schedule.csv'}, {out / 'trains.csv'}, {out / 'summary.json'}")
    rejected = result.summary.get("rejected_plan")
    if rejected:
        print(
            f"warning: the {rejected['method']} plan failed validation "
            f"({len(rejected['violations'])} violation(s)); wrote {result.summary['method']} "
            "instead (see rejected_plan in summary.json)",
            file=sys.stderr,
        )
    if not result.validation.ok:
        print("error: no plan that passes validation could be made", file=sys.stderr)
        return EXIT_NO_VALID_PLAN
    return EXIT_OK


def _interrupted(result, out_dir: str) -> int:
    """A solve ended by Ctrl-C: its plan is written only if it is worth more than the
    output the user already has, i.e. it passed validation and runs a train (the
    all-cancelled plan of last resort is not); otherwise --out is left as it was."""
    from .results.writers import write_outputs

    trains = result.trains
    runs = len(trains) == 0 or bool((trains["status"] != "cancelled").any())
    if result.validation.ok and runs:
        out = write_outputs(result, out_dir)
        print(result.summary_text())
        print(f"wrote {out / 'schedule.csv'}, {out / 'trains.csv'}, {out / 'summary.json'}")
        print(
            "interrupted: wrote the best validated plan found so far "
            '("interrupted": true in summary.json)',
            file=sys.stderr,
        )
    else:
        print(
            f"interrupted before a plan worth writing was found: {out_dir} left as it was",
            file=sys.stderr,
        )
    return interrupt.exit_code()


def _validate(args) -> int:
    from .results.validate import validate_file

    trains = args.trains
    beside = Path(args.schedule).with_name("trains.csv")
    if trains is None and beside.is_file():
        trains = beside
    report = validate_file(load_scenario(args.scenario), args.schedule, trains)
    for v in report.violations:
        print(f"{v.kind}: {v.message}")
    print(report.summary())
    return EXIT_OK if report.ok else EXIT_VIOLATIONS


def _generate(args) -> int:
    from .model.generate import generate_scenario

    scenario = generate_scenario(
        trains=args.trains,
        hours=args.hours,
        step_min=args.step,
        loops=args.loops,
        loadouts=args.loadouts,
        seed=args.seed,
        cycles=args.cycles,
        interval_min=args.interval,
        congestion=args.congestion,
    )
    print(scenario.to_json())
    return 0
