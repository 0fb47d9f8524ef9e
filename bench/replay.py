"""Benchmark of online re-planning: shifts of several shapes, planned offline and online.

    python bench/replay.py --budget 2             # the rows (bench/replay_rows.py), a few
                                                  # minutes per row on 2 cores
    python bench/replay.py --budget 2 --quick     # three small rows
    python bench/replay.py --offline-limit 60     # the offline plans at the issue's 60 s
    python bench/replay.py --shift                # one shift in detail (below)
    python bench/replay.py --shift --budget 30    # the product's default budget (10 % of a cycle)
    python bench/replay.py --shift --no-shadow    # the product only (about 2 minutes)
    python bench/replay.py --shift --congested --no-shadow   # a congested shift (bench/run.py's
                                           # "30 trains/12 h x2": departures twice as
                                           # fast as the single track clears them)
    python bench/replay.py --shift --congested --no-shadow --undisturbed --budget 2 \
        --lookahead 240                    # the same without disturbances, another
                                           # budget and lookahead

The rows (default): see `replay_rows.py` for the shapes and what is measured: per
row the offline plan, that plan executed undisturbed (and how many of its rows the
execution changed), the online loop undisturbed and with the disturbance script,
the perfect-knowledge offline plan, all scored by one timetable objective, with
trains dispatched / completed / never departed and the cycle times; then the
targets met on each row. The offline plans get `--offline-limit` seconds (default
10, so that the rows finish in minutes; the issue's figure is 60).

`--shift`, one shift in detail:
Scenario: `generate_scenario(trains=15, hours=12, step_min=1, loops=3, loadouts=2,
seed=1)` (15 trains depot -> load-out -> depot = 30 legs). Disturbances: a script
drawn with `--seed` over the busy first five hours (late departures, slow runs,
slow loadings, two link closures), printed below the table.

Each cycle solves within an 8-second budget (the issue's target is a maximum under
10 s; the product's default, 10 % of a 5-minute cycle, is 30 s: `--budget 30`).

Measured:
* per-cycle time of the whole cycle (state -> cycle scenario -> solve -> publish ->
  validate), max / median / mean, warm-started from the last plan (the product);
* the same cycle states planned other ways, in the same budget ("shadow" solves,
  not executed): the product's pipeline cold (no warm start), the plain MIP cold
  (the paper's re-solve), the plain MIP given the repaired warm start; time and
  objective, paired with the product's;
* the executed shift: validated by the core validator (conflict-free or not);
* the executed shift's objective next to the offline plan's, both scored the same way
  on their timetables (`timetable_objective`: the paper's weights on running, waiting,
  late departures and cancellations; trains not home by the shift's end are counted);
* loads delivered and when the trains got home, against the offline plan with
  perfect knowledge of the late departures and closures (slow runs and loadings
  cannot be expressed in a scenario file), solved once for the whole shift, and
  that offline plan executed without re-planning.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
OUT = ROOT / "bench" / "out"


def script(scenario, seed: int) -> list:
    """The seeded disturbance script (busy first five hours)."""
    from mineplan_core.online.simulate import events as ev

    rng = np.random.default_rng(seed)
    trains = [t.id for t in scenario.trains]
    out = []
    for tid in rng.choice(trains, size=4, replace=False):
        out.append(ev.LateDeparture(train=str(tid), minutes=float(rng.integers(5, 16))))
    for tid in rng.choice(trains, size=2, replace=False):
        t = scenario.trains[trains.index(str(tid))]
        spur = next(x.id for x in scenario.links if t.stop_nodes[0] in (x.from_, x.to))
        out.append(ev.SlowRun(train=str(tid), link=spur, extra_min=float(rng.integers(2, 6))))
    for g in ("G1", "G2"):
        at = float(rng.integers(60, 240))
        out.append(ev.SlowLoading(node=g, at_min=at, extra_min=float(rng.integers(4, 11))))
    for link in ("X2-X3", "X1-G1"):  # a looped section's main line, a load-out's spur
        start = float(rng.integers(60, 200))
        out.append(ev.CloseLink(link=link, start_min=start, end_min=start + 30))
    return out


def offline(scenario, events, limit_s: float):
    """The whole shift planned once knowing the late departures and closures."""
    from mineplan_core.model.scenario import Possession
    from mineplan_core.online.simulate import events as ev
    from mineplan_core.solve import plan_scenario

    late = {e.train: e.minutes for e in events if isinstance(e, ev.LateDeparture)}
    trains = [
        t.model_copy(update={"depart_min": t.depart_min + late.get(t.id, 0)})
        for t in scenario.trains
    ]
    closed = [
        Possession(link=e.link, start_min=e.start_min, end_min=e.end_min)
        for e in events
        if isinstance(e, ev.CloseLink)
    ]
    known = scenario.model_copy(
        update={"trains": trains, "possessions": [*scenario.possessions, *closed]}
    )
    return known, plan_scenario(known, time_limit_s=limit_s)


def execute_offline(scenario, events, plan_schedule):
    """The offline plan executed by the simulator with the real disturbances, no re-planning."""
    from mineplan_core.online.simulate.simulator import ShiftSimulator
    from mineplan_core.online.state import actions_of, hold_points, moves_of
    from mineplan_core.results.validate import validate

    sim = ShiftSimulator(scenario, events)
    holds = hold_points(scenario)
    g = scenario.time_step_min
    actions = {
        t: actions_of(moves_of(rows, g), holds) for t, rows in plan_schedule.groupby("train")
    }
    sim.publish(actions)
    sim.advance(scenario.n_steps + 1)
    executed = sim.executed()
    trains = sim.trains_table()
    # what happened: a disturbed run really took longer than its run time
    report = validate(sim.executed_scenario(), executed, trains, runs_may_be_slow=True)
    return executed, trains, report


def timetable_objective(scenario, schedule, trains) -> tuple[float, int]:
    """`replay_rows.timetable_objective` (one score for every way of running a shift), and
    the trains not home by the shift's end (neither completed nor never departed)."""
    from replay_rows import never_departed
    from replay_rows import timetable_objective as score

    never = never_departed(schedule, trains)
    done = set(trains.loc[trains["status"] == "completed", "train"])
    open_ = sum(1 for t in trains["train"] if t not in done and t not in never)
    return score(scenario, schedule, trains), open_


def finish_stats(trains) -> tuple[float, float]:
    done = trains["finish_min"].dropna()
    return (float(done.mean()) if len(done) else float("nan"), float(done.max()))


def stats(xs: list[float]) -> str:
    return f"{max(xs):.2f} / {statistics.median(xs):.2f} / {statistics.fmean(xs):.2f}"


def rows_main(args) -> int:
    """The rows: every shape, or the quick ones."""
    import replay_rows

    shapes = replay_rows.QUICK if args.quick else replay_rows.SHAPES
    if args.only:
        shapes = [replay_rows.SHAPES[int(k)] for k in args.only.split(",")]
    rows = []
    for shape in shapes:
        row = replay_rows.measure(shape, args.budget, args.offline_limit, args.seed)
        rows.append(row)
        print(f"{shape.name}: {row.wall_s:.0f} s", file=sys.stderr, flush=True)
    print(f"budget {args.budget:g} s per cycle, offline plans {args.offline_limit:g} s, "
          f"disturbance seed {args.seed}")  # fmt: skip
    print("\n".join(replay_rows.table(rows, args.budget)))
    print("(objectives: timetable objective; counts: trains dispatched/completed/never "
          "departed; cycle times over both online runs)")  # fmt: skip
    return 0


def main() -> int:
    from mineplan_core.model.generate import generate_scenario
    from mineplan_core.online import OnlineSettings, ReplaySession
    from mineplan_core.online.replan.cycle import plan_cycle

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--budget", type=float, default=None,
                   help="s per cycle (default: 2 for the rows, 8 for --shift)")  # fmt: skip
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--shift", action="store_true", help="one shift in detail, not the rows")
    p.add_argument("--quick", action="store_true", help="rows: three small shapes only")
    p.add_argument("--only", default=None, help="rows: these rows only (0-based, e.g. 0,3)")
    p.add_argument("--no-shadow", action="store_true", help="skip the paired cold solves")
    p.add_argument("--offline-limit", type=float, default=None,
                   help="s per offline plan (10 for the rows, 60 for --shift)")  # fmt: skip
    p.add_argument(
        "--congested", action="store_true",
        help="30 trains over 12 h on 8 loops, departures twice as fast as the line clears",
    )  # fmt: skip
    p.add_argument("--lookahead", type=float, default=120.0, help="min (default 120)")
    p.add_argument("--undisturbed", action="store_true", help="no disturbance script")
    args = p.parse_args()
    if not args.shift:
        args.budget = 2.0 if args.budget is None else args.budget
        args.offline_limit = 10.0 if args.offline_limit is None else args.offline_limit
        return rows_main(args)
    args.budget = 8.0 if args.budget is None else args.budget
    args.offline_limit = 60.0 if args.offline_limit is None else args.offline_limit

    if args.congested:  # bench/run.py's "30 trains/12 h x2"
        scenario = generate_scenario(
            trains=30, hours=12, step_min=1, loops=8, loadouts=2, seed=3, congestion=2.0
        )
    else:
        scenario = generate_scenario(trains=15, hours=12, step_min=1, loops=3, loadouts=2, seed=1)
    events = [] if args.undisturbed else script(scenario, args.seed)
    settings = OnlineSettings(cycle_min=5, lookahead_min=args.lookahead, budget_s=args.budget)
    shadows = {  # the same cycle states planned other ways (not executed)
        "auto, cold": OnlineSettings(**{**settings.__dict__, "warm_start": False}),
        "plain MIP, cold": OnlineSettings(
            **{**settings.__dict__, "warm_start": False, "method": "mip"}
        ),
        "plain MIP, repaired warm start": OnlineSettings(**{**settings.__dict__, "method": "mip"}),
    }
    session = ReplaySession(scenario, settings, events=events)
    pairs: dict[str, list] = {k: [] for k in shadows}  # (s, objective) per cycle with trains
    product: list[tuple[float, float]] = []
    t0 = time.perf_counter()
    while not session.done:
        rec = session.step()
        line = f"cycle {rec.cycle:3d} at {rec.now_min:4.0f} min: {rec.solve_s:5.2f} s"
        if not args.no_shadow and rec.outcome.model.scenario.trains:
            product.append((rec.solve_s, float(rec.outcome.result.summary["objective"])))
            for name, other in shadows.items():
                out = plan_cycle(scenario, settings=other, **session.last_inputs)
                pairs[name].append((out.solve_s, float(out.result.summary["objective"])))
                line += f" | {name}: {out.solve_s:5.2f} s {pairs[name][-1][1]:.0f}"
        print(line, file=sys.stderr, flush=True)
    wall = time.perf_counter() - t0
    summary = session.summary()
    executed = session.sim.executed()
    times = [r.solve_s for r in session.records]
    busy = [r.solve_s for r in session.records if r.outcome.model.scenario.trains]

    t1 = time.perf_counter()
    known, off = offline(scenario, events, args.offline_limit)
    off_s = time.perf_counter() - t1
    off_exec, off_trains, off_report = execute_offline(scenario, events, off.schedule)
    off_loads = int((off.schedule["activity"] == "load").sum())
    on_mean, on_last = finish_stats(session.sim.trains_table())
    plan_mean, plan_last = finish_stats(off.trains)
    ex_mean, ex_last = finish_stats(off_trains)
    on_obj, on_open = timetable_objective(known, executed, session.sim.trains_table())
    # late departures are known to the offline plan (`known`): not charged to either
    off_obj, off_open = timetable_objective(known, off.schedule, off.trains)
    ex_obj, ex_open = timetable_objective(known, off_exec, off_trains)

    rows = [
        (f"cycles (5 min, lookahead {args.lookahead:g} min)",
         f"{len(times)} ({len(busy)} with trains to plan)"),
        ("budget per cycle", f"{settings.budget:g} s, gap target {100 * settings.mip_gap:g} %"),
        ("cycle time, warm start: max / median / mean", stats(times) + " s"),
        ("  cycles with trains only", stats(busy) + " s"),
    ]  # fmt: skip
    # each cycle's gap to its own (uncoupled) bound: how much search fitted in the budget
    gaps = [100 * float(r.outcome.result.summary["gap"]) for r in session.records
            if r.outcome.model.scenario.trains]  # fmt: skip
    if gaps:
        rows.append(("cycle gap to its own bound: max / median / mean (%)", stats(gaps)))
    if product:
        wo = [o for _, o in product]
        rows.append(("  objective, sum over cycles (product)", f"{sum(wo):.0f}"))
        for name, got in pairs.items():
            cs, co = [s_ for s_, _ in got], [o for _, o in got]
            better = sum(1 for a, b in zip(wo, co, strict=True) if a < b - 1e-6)
            worse = sum(1 for a, b in zip(wo, co, strict=True) if a > b + 1e-6)
            cancels = sum(1 for o in co if o >= scenario.weights.cancel)
            rows += [
                (f"same cycles, {name}: max / median / mean", stats(cs) + " s"),
                ("  objective sum; product better / equal / worse; plans cancelling",
                 f"{sum(co):.0f}; {better} / {len(co) - better - worse} / {worse}; {cancels}"),
            ]  # fmt: skip
    ok = summary["executed_validation"]["ok"]
    n_viol = len(summary["executed_validation"]["violations"])
    rows += [
        ("executed movements (rows) / violations", f"{len(executed)} / {n_viol}"
         f" ({'conflict-free' if ok else 'CONFLICTS'})"),
        ("loads delivered online", f"{summary['loads_done']}"),
        ("loads in the offline plan (perfect knowledge)", f"{off_loads} ({off.summary['method']}"
         f", gap {100 * off.summary['gap']:.2f} %, {off_s:.0f} s)"),
        ("online / offline loads", f"{summary['loads_done'] / max(off_loads, 1):.1%}"),
        ("timetable objective: executed online (trains not home)", f"{on_obj:.0f} ({on_open})"),
        ("  offline plan (model objective)", f"{off_obj:.0f} ({off_open}; "
         f"{off.summary['objective']:.0f})"),
        ("  offline plan executed, no re-planning", f"{ex_obj:.0f} ({ex_open})"),
        ("trains home: mean / last finish (min), online", f"{on_mean:.1f} / {on_last:g}"),
        ("  offline plan", f"{plan_mean:.1f} / {plan_last:g}"),
        ("  offline plan executed, no re-planning", f"{ex_mean:.1f} / {ex_last:g} "
         f"({'valid' if off_report.ok else 'INVALID'}, "
         f"{int((off_exec['activity'] == 'load').sum())} loads)"),
        ("wall time of the replay", f"{wall:.0f} s"),
    ]  # fmt: skip
    width = max(len(r[0]) for r in rows)
    print(f"| {'measure'.ljust(width)} | value |")
    print(f"|{'-' * (width + 2)}|-------|")
    for k, v in rows:
        print(f"| {k.ljust(width)} | {v} |")
    print(f"\ndisturbance script (seed {args.seed}):")
    for e in events:
        print("  " + json.dumps(e.model_dump()))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "replay.json").write_text(
        json.dumps(
            {"rows": rows, "product": product, "shadows": pairs, "summary": summary},
            indent=2,
            default=str,
        )
    )
    executed.to_csv(OUT / "replay_executed.csv", index=False)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
