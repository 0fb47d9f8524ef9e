"""The command line: solve, validate, generate (a contract other tools script against)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .cliargs import COUNT, MINUTES, NON_NEGATIVE, SECONDS, WHOLE, OneLineParser, number
from .scenario import ScenarioError, load_scenario

#: exit codes (README): 0 a valid plan written, 1 validate found violations,
#: 2 bad input, 3 no plan that passes validation could be made
EXIT_OK, EXIT_VIOLATIONS, EXIT_BAD_INPUT, EXIT_NO_VALID_PLAN = 0, 1, 2, 3


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="python -m mineplan_core", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    s = sub.add_parser("solve", help="plan a scenario and write schedule, trains and summary")
    s.add_argument("scenario")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--time-limit", type=SECONDS, default=None, help="seconds (default: scenario)")
    s.add_argument("--method", choices=["auto", "mip", "lp_guided", "heuristic"], default=None)
    s.add_argument("--band", type=NON_NEGATIVE, default=None, help="delay band in minutes")
    v = sub.add_parser("validate", help="check a schedule.csv against a scenario")
    v.add_argument("scenario")
    v.add_argument("schedule")
    v.add_argument(
        "--trains", default=None, help="trains.csv with the statuses (default: beside schedule)"
    )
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
    g.add_argument("--seed", type=WHOLE, default=0)
    _register_optional(sub)
    return p


def _register_optional(sub) -> None:
    """Commands that live with their feature: `replay` (online/), `sweep` (experiments/),
    `roles` and `audit` (store/).

    Each such module has `register(subparsers)` adding its parser with
    `set_defaults(func=handler)`, handler(args) -> exit code.
    """
    import importlib

    for module in (
        "mineplan_core.online.cli",
        "mineplan_core.experiments.cli",
        "mineplan_core.store.cli",
    ):
        try:
            importlib.import_module(module).register(sub)
        except ModuleNotFoundError as exc:
            if exc.name is None or not module.startswith(exc.name):
                raise


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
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
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _solve(args) -> int:
    from .solve import plan_scenario
    from .writers import write_outputs

    scenario = load_scenario(args.scenario)
    band = -1.0 if args.band is None else args.band
    result = plan_scenario(
        scenario, time_limit_s=args.time_limit, method=args.method, band_min=band
    )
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


def _validate(args) -> int:
    from .validate import validate_file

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
    from .generate import generate_scenario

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
