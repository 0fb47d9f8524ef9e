"""The rows of `bench/replay.py`: shifts of several shapes, each planned offline and online.

A row is one shift shape (`Shape`): a generated line (`generate_scenario`: depots A
and Z, passing loops, load-outs on spurs) whose trains start from both ends, or
from A only, and one in `from_loadout` of them starts at its load-out and runs
home loaded (G -> depot); the departures come `density` times as fast as the
single track clears them; 1-, 2- or 5-min steps; 10 to 36 trains; a lookahead
of its own (one row's is shorter than a round trip). Default weights throughout.

For each row (`measure`): the offline plan, that plan executed by the simulator
with no disturbance, the online loop with no disturbance, the online loop with the
bench's disturbance script, and the offline plan with perfect knowledge of that
script's late departures and closures. Each is scored by one timetable objective
(`timetable_objective`) and counted: trains dispatched, completed, never departed.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class Shape:
    """One row's shift and how it is replayed."""

    name: str
    trains: int
    hours: float
    step_min: float
    loops: int
    loadouts: int
    density: float
    lookahead_min: float
    cycle_min: float = 10.0
    one_end: bool = False
    from_loadout: int = 3  # every n-th train starts at its load-out (0: none)
    seed: int = 1


SHAPES = [
    Shape("x1, 2-min steps, both ends", 10, 4, 2, 4, 1, 1.0, 90),
    Shape("x2, 1-min steps, both ends", 16, 4, 1, 6, 2, 2.0, 120),
    Shape("x3, 5-min steps, both ends", 24, 4, 5, 4, 2, 3.0, 90),
    Shape("x1, 2-min, one end, lookahead < round trip", 12, 4, 2, 3, 1, 1.0, 30, one_end=True),
    Shape("x2, 2-min steps, 36 trains", 36, 8, 2, 8, 2, 2.0, 120),
]
QUICK = [SHAPES[0], SHAPES[2], SHAPES[3]]


def build(shape: Shape):
    """The row's scenario."""
    from mineplan_core.model.generate import generate_scenario

    s = generate_scenario(trains=shape.trains, hours=shape.hours, step_min=shape.step_min,
                          loops=shape.loops, loadouts=shape.loadouts, seed=shape.seed,
                          congestion=shape.density)  # fmt: skip
    trains = []
    for k, t in enumerate(s.trains):
        depot = "A" if shape.one_end else t.stop_nodes[-1]
        load_out = t.stop_nodes[0]
        if shape.from_loadout and k % shape.from_loadout == shape.from_loadout - 1:
            trains.append(t.model_copy(update={"depart_node": load_out, "stops": [depot]}))
        else:
            trains.append(t.model_copy(update={"depart_node": depot, "stops": [load_out, depot]}))
    return s.model_copy(update={"trains": trains, "name": f"{s.name}: {shape.name}"})


def disturbances(scenario, seed: int) -> list:
    """The bench's script on any generated line: four late departures, two slow runs on
    a spur, a slow loading per load-out, a closure of a looped section's main line and
    of a spur, all inside the shift's first two thirds."""
    from mineplan_core.online.simulate import events as ev

    rng = np.random.default_rng(seed)
    ids = [t.id for t in scenario.trains]
    end = max(90.0, scenario.horizon_min * 2 / 3)
    out = []
    for tid in rng.choice(ids, size=min(4, len(ids)), replace=False):
        out.append(ev.LateDeparture(train=str(tid), minutes=float(rng.integers(5, 16))))
    spurs = {x.to: x.id for x in scenario.links if x.to.startswith("G")}
    movers = [t for t in scenario.trains if t.stop_nodes[0] in spurs]
    for k in rng.choice(len(movers), size=min(2, len(movers)), replace=False):
        t = movers[int(k)]
        out.append(ev.SlowRun(train=t.id, link=spurs[t.stop_nodes[0]],
                              extra_min=float(rng.integers(2, 6))))  # fmt: skip
    for g in sorted(spurs):
        out.append(ev.SlowLoading(node=g, at_min=float(rng.integers(30, int(end))),
                                  extra_min=float(rng.integers(4, 11))))  # fmt: skip
    looped = [x.id.removesuffix("-loop") for x in scenario.links if x.kind == "siding"]
    for link in [*looped[:1], *list(spurs.values())[:1]]:
        start = float(rng.integers(30, int(end)))
        out.append(ev.CloseLink(link=link, start_min=start, end_min=start + 30))
    return out


def timetable_objective(scenario, schedule: pd.DataFrame, trains: pd.DataFrame) -> float:
    """`results.kpis.timetable_objective`: the paper's weights on a timetable (gamma per
    minute running or loading; alpha per minute waiting and beta per minute of late
    departure, both x the train's `delay_factor`; M per train that never departed)."""
    from mineplan_core.results.kpis import timetable_objective as score

    return score(scenario, schedule, trains)


def never_departed(schedule: pd.DataFrame, trains: pd.DataFrame) -> set[str]:
    """Trains with no run in the timetable (whatever their status is called)."""
    from mineplan_core.results.kpis import never_departed as never

    return never(schedule, trains)


@dataclass
class Run:
    """One way of running a row's shift: its score and its trains."""

    objective: float
    dispatched: set[str]
    completed: int
    never: int
    cycle_max_s: float = float("nan")
    cycle_median_s: float = float("nan")
    differs: int = 0  # rows of the plan not executed as planned (offline plan executed)

    def counts(self) -> str:
        return f"{len(self.dispatched)}/{self.completed}/{self.never}"


def _run(scenario, schedule, trains, **kw) -> Run:
    never = never_departed(schedule, trains)
    done = int((trains["status"] == "completed").sum())
    ids = {str(t) for t in trains["train"]}
    obj = timetable_objective(scenario, schedule, trains)
    return Run(obj, ids - never, done, len(never), **kw)


def _known(scenario, events):
    """The scenario knowing the script's late departures and closures."""
    from mineplan_core.model.scenario import Possession
    from mineplan_core.online.simulate import events as ev

    late = {e.train: e.minutes for e in events if isinstance(e, ev.LateDeparture)}
    trains = [t.model_copy(update={"depart_min": t.depart_min + late.get(t.id, 0)})
              for t in scenario.trains]  # fmt: skip
    closed = [Possession(link=e.link, start_min=e.start_min, end_min=e.end_min)
              for e in events if isinstance(e, ev.CloseLink)]  # fmt: skip
    return scenario.model_copy(
        update={"trains": trains, "possessions": [*scenario.possessions, *closed]}
    )


def _executed_plan(scenario, schedule) -> tuple:
    """The plan executed by the simulator, no disturbance, no re-planning; rows differing."""
    from mineplan_core.online.simulate.simulator import ShiftSimulator
    from mineplan_core.online.state import actions_of, hold_points, moves_of

    sim = ShiftSimulator(scenario, [])
    holds, g = hold_points(scenario), scenario.time_step_min
    sim.publish({t: actions_of(moves_of(r, g), holds) for t, r in schedule.groupby("train")})
    sim.advance(scenario.n_steps + 1)
    executed = sim.executed()
    key = ["train", "resource", "start_min", "end_min", "activity"]
    busy = ["run", "load"]
    planned = set(map(tuple, schedule[schedule["activity"].isin(busy)][key].values.tolist()))
    done = set(map(tuple, executed[executed["activity"].isin(busy)][key].values.tolist()))
    return executed, sim.trains_table(), len(planned ^ done)


def _online(scenario, shape: Shape, budget: float, events, score_on) -> Run:
    from mineplan_core.online import OnlineSettings, run_replay

    settings = OnlineSettings(cycle_min=shape.cycle_min, lookahead_min=shape.lookahead_min,
                              budget_s=budget)  # fmt: skip
    session = run_replay(scenario, settings, events=events)
    times = [r.solve_s for r in session.records] or [0.0]
    ex, trains = session.sim.executed(), session.sim.trains_table()
    return _run(score_on, ex, trains, cycle_max_s=max(times),
                cycle_median_s=statistics.median(times))  # fmt: skip


@dataclass
class Row:
    shape: Shape
    n_trains: int
    offline: Run
    offline_executed: Run
    online: Run
    online_disturbed: Run
    perfect: Run
    wall_s: float


def measure(shape: Shape, budget: float, offline_s: float, seed: int) -> Row:
    """Every way of running one row's shift."""
    from mineplan_core.solve import plan_scenario

    t0 = time.perf_counter()
    scenario = build(shape)
    events = disturbances(scenario, seed)
    known = _known(scenario, events)
    off = plan_scenario(scenario, time_limit_s=offline_s)
    ex, ex_trains, differs = _executed_plan(scenario, off.schedule)
    perfect = plan_scenario(known, time_limit_s=offline_s)
    return Row(
        shape,
        len(scenario.trains),
        _run(scenario, off.schedule, off.trains),
        _run(scenario, ex, ex_trains, differs=differs),
        _online(scenario, shape, budget, [], scenario),
        # late departures are known to the perfect-knowledge plan: charged to neither
        _online(scenario, shape, budget, events, known),
        _run(known, perfect.schedule, perfect.trains),
        time.perf_counter() - t0,
    )


def _pct(a: float, b: float) -> str:
    return f"{100 * (a - b) / b:+.1f} %" if b else "-"


def table(rows: list[Row], budget: float) -> list[str]:
    """The rows as a Markdown table, and the targets met on each."""
    head = ("| shift | trains | offline | executed (rows differ) | online | vs offline | "
            "online disturbed | perfect knowledge | vs perfect | cycle max / median s | "
            "dispatched/completed/never: offline, online, disturbed, perfect | "
            "targets |")  # fmt: skip
    out = [head, "|" + "---|" * 12]
    for r in rows:
        missing = r.offline.dispatched - r.online.dispatched
        hit = [
            "all dispatched" if not missing else f"NOT dispatched: {sorted(missing)}",
            ("<= 5 %" if r.online.objective <= 1.05 * r.offline.objective else "> 5 %"),
            ("<= 15 %" if r.online_disturbed.objective <= 1.15 * r.perfect.objective
             else "> 15 %"),
            ("time ok" if max(r.online.cycle_max_s, r.online_disturbed.cycle_max_s)
             <= budget + 0.5 else "time over"),
        ]  # fmt: skip
        cyc = max(r.online.cycle_max_s, r.online_disturbed.cycle_max_s)
        med = max(r.online.cycle_median_s, r.online_disturbed.cycle_median_s)
        out.append(
            f"| {r.shape.name} (lookahead {r.shape.lookahead_min:g}, cycle "
            f"{r.shape.cycle_min:g}) | {r.n_trains} | {r.offline.objective:.0f} | "
            f"{r.offline_executed.objective:.0f} ({r.offline_executed.differs}) | "
            f"{r.online.objective:.0f} | {_pct(r.online.objective, r.offline.objective)} | "
            f"{r.online_disturbed.objective:.0f} | {r.perfect.objective:.0f} | "
            f"{_pct(r.online_disturbed.objective, r.perfect.objective)} | "
            f"{cyc:.2f} / {med:.2f} | {r.offline.counts()}, {r.online.counts()}, "
            f"{r.online_disturbed.counts()}, {r.perfect.counts()} | {'; '.join(hit)} |"
        )
    return out
