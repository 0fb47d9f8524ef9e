"""The rolling-horizon loop over a whole shift: simulate, re-plan every cycle, publish.

`ReplaySession` holds one shift: the simulator (`simulator.py`) and the last
published plan. Each `step()` is one cycle at `now`:

1. the simulator has run up to `now`; what is due now happens;
2. the previous plan's movements due within the freeze window are committed
   (booked: authorities issued, they will not be re-planned);
3. maintenance jobs due within the window are committed as possessions;
4. the cycle is planned and published (`cycle.plan_cycle`);
5. the simulator executes the new plan until the next cycle.

`run_replay` steps until every train is home or the shift ends.
"""

from __future__ import annotations

import logging
import statistics
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..model.scenario import Scenario
from ..results.validate import validate
from .replan.cycle import CycleOutcome, OnlineSettings, Published, plan_cycle
from .replan.maintenance import MaintenanceJob, allocate_maintenance
from .simulate import events as ev
from .simulate.simulator import ShiftSimulator
from .state import to_steps

#: trains_not_departed: the trains already due with no executed departure at the cycle
CYCLE_COLUMNS = ["cycle", "now_min", "solve_s", "gap", "trains_changed", "loads_done",
                 "trains_not_departed", "budget_used", "bound_kind", "method"]  # fmt: skip
log = logging.getLogger(__name__)


@dataclass
class CycleRecord:
    """One cycle's KPI row and everything it produced."""

    cycle: int
    now_min: float
    solve_s: float
    gap: float
    trains_changed: int
    loads_done: int
    outcome: CycleOutcome
    trains_not_departed: int = 0
    #: the cycle's time (`solve_s`) as a share of its budget (1: all of it)
    budget_used: float = 0.0
    #: what `gap` is measured to (`solve.params.BoundKind`), and what found the plan
    bound_kind: str = ""
    method: str = ""

    def row(self) -> list:
        return [getattr(self, k) for k in CYCLE_COLUMNS]


@dataclass
class ReplaySession:
    """One shift being replayed, cycle by cycle (the CLI and the Live page drive it)."""

    scenario: Scenario
    settings: OnlineSettings = field(default_factory=OnlineSettings)
    events: list = field(default_factory=list)
    seed: int = 0
    pins: list = field(default_factory=list)
    maintenance: list[MaintenanceJob] = field(default_factory=list)
    make_room: bool = False
    on_cycle: Callable[[CycleRecord], None] | None = None

    def __post_init__(self) -> None:
        problems = ev.check_events(self.scenario, self.events)
        if problems:
            raise ValueError("; ".join(problems))
        self.events = ev.expand_random(self.scenario, list(self.events), self.seed)
        self.sim = ShiftSimulator(self.scenario, self.events)
        self.g = self.scenario.time_step_min
        #: how far the cycles plan: the lookahead asked for, or longer to hold a next hop
        self.lookahead = self.settings.lookahead(self.scenario)
        if self.lookahead.extended:
            log.warning("%s", self.lookahead.sentence())
        self.cycle_steps = max(1, to_steps(self.settings.cycle_min, self.g))
        self.now = 0
        self.previous: Published | None = None
        self.records: list[CycleRecord] = []
        self.jobs_open = list(self.maintenance)
        self.jobs_placed: list[dict] = []
        self._placed: pd.DataFrame | None = None  # the latest allocation of open jobs
        self.requested: list[tuple[str, float, float]] = []
        # Streamlit's fast reruns start a new script run while the old one is still in a
        # cycle: one cycle at a time, and a rerun waits for the one in progress
        self._busy = threading.Lock()

    @property
    def horizon(self) -> int:
        return self.scenario.n_steps

    @property
    def done(self) -> bool:
        finished = all(t.status == "done" for t in self.sim.trains.values())
        return finished or self.now >= self.horizon

    def inject(self, event) -> None:
        """Add a disturbance now (the Live page's buttons)."""
        self.sim.events.append(event)
        if isinstance(event, ev.LateDeparture):
            self.sim.trains[event.train].late += to_steps(event.minutes, self.g)

    def delay(self, train: str, minutes: float) -> None:
        """The dispatcher learns now that `train` cannot move for `minutes`."""
        tr = self.sim.trains[train]
        now_min = self.now * self.g
        if tr.status == "pending" and tr.spec.depart_min > now_min:
            self.inject(ev.LateDeparture(train=train, minutes=minutes))
        else:
            self.inject(ev.Hold(train=train, at_min=now_min, minutes=minutes))

    def close_link(self, link: str, minutes: float) -> None:
        """Close `link` from now for `minutes` (trains authorised over it clear it first)."""
        now_min = self.now * self.g
        self.inject(ev.CloseLink(link=link, start_min=now_min, end_min=now_min + minutes))

    @property
    def published(self) -> pd.DataFrame:
        """The last published plan's timetable (empty before the first cycle)."""
        if self.previous is None:
            return pd.DataFrame(columns=self.sim.executed().columns)
        return self.previous.schedule

    def wait(self) -> None:
        """Until the cycle in progress, if any, has ended."""
        with self._busy:
            pass

    def step(self) -> CycleRecord:
        """Run one cycle at `now`, then simulate until the next one (one call at a time)."""
        with self._busy:
            return self._step()

    def _step(self) -> CycleRecord:
        now, sim = self.now, self.sim
        sim.advance(now)
        sim.settle(now)
        if self.previous is not None:
            sim.book_ahead(now + to_steps(self.settings.freeze, self.g))
        self._commit_maintenance(now)
        self.pins = [p for p in self.pins if p.at_min >= now * self.g]
        #: what this cycle was planned from (a benchmark re-plans it another way)
        self.last_inputs = dict(
            state=sim.state(),
            executed=sim.executed(),
            executed_scenario=sim.executed_scenario(),
            previous=self.previous,
            pins=list(self.pins),
            possessions=list(self.requested),
        )
        outcome = plan_cycle(self.scenario, settings=self.settings, **self.last_inputs)
        plan = outcome.result.trains
        sim.publish(outcome.published.actions, plan.loc[plan["status"] == "cancelled", "train"])
        self.previous = outcome.published
        self._allocate(outcome)
        executed = sim.executed()
        loads = int(
            ((executed["activity"] == "load") & (executed["end_min"] <= now * self.g)).sum()
        )
        gap = float(outcome.result.summary.get("gap", np.inf))
        trains_changed = len({c["train"] for c in outcome.changes})
        record = CycleRecord(
            len(self.records), now * self.g, round(outcome.solve_s, 3), gap, trains_changed,
            loads, outcome, len(self.never_departed()),
            round(outcome.solve_s / self.settings.budget, 3),
            str(outcome.result.summary.get("bound_kind", "")),
            str(outcome.result.summary.get("method", "")),
        )  # fmt: skip
        self.records.append(record)
        log.info(
            "cycle %03d at %g min: %.2f s, gap %s, %d trains changed, %d loads done",
            record.cycle, record.now_min, record.solve_s,
            "-" if not np.isfinite(gap) else f"{100 * gap:.1f} %", trains_changed, loads,
        )  # fmt: skip
        for change in outcome.changes:
            log.debug("cycle %03d: %s %s", record.cycle, change["train"], change["detail"])
        if self.on_cycle is not None:
            self.on_cycle(record)
        self.now = min(now + self.cycle_steps, self.horizon)  # the shift ends there
        sim.advance(self.now)
        sim.settle(self.now)  # arrivals at the next cycle's instant count for `done`
        return record

    def _allocate(self, outcome: CycleOutcome) -> None:
        if not self.jobs_open:
            return
        plan = pd.concat([self.sim.executed(), outcome.published.future], ignore_index=True)
        alloc = allocate_maintenance(self.sim.executed_scenario(), plan, self.jobs_open)
        self._placed = alloc.placed
        self.requested = []
        if self.make_room:
            for r in alloc.unplaced.itertuples(index=False):
                job = next(j for j in self.jobs_open if j.id == r.job)
                start = max(job.earliest_min, (self.now + self.cycle_steps) * self.g)
                if start + job.duration_min <= job.latest_end_min:
                    self.requested.append((job.link, start, start + job.duration_min))

    def _commit_maintenance(self, now: int) -> None:
        placed = self._placed
        if placed is None or placed.empty:
            return
        limit = (now + to_steps(self.settings.freeze, self.g)) * self.g
        for r in placed.itertuples(index=False):
            job = next((j for j in self.jobs_open if j.id == r.job), None)
            if job is None or r.start_min > limit or r.start_min < now * self.g:
                continue
            got = self.sim.close_now(
                job.link, to_steps(r.start_min, self.g), to_steps(r.end_min, self.g)
            )
            if got is not None and (got[1] - got[0]) * self.g >= job.duration_min - 1e-9:
                self.jobs_open.remove(job)
                self.jobs_placed.append(
                    {"job": job.id, "link": job.link, "start_min": got[0] * self.g,
                     "end_min": got[1] * self.g}
                )  # fmt: skip

    def cycles_table(self) -> pd.DataFrame:
        return pd.DataFrame([r.row() for r in self.records], columns=CYCLE_COLUMNS)

    def never_departed(self, executed: pd.DataFrame | None = None,
                       trains: pd.DataFrame | None = None) -> list[str]:  # fmt: skip
        """The trains with no executed departure so far; mid-shift only those already
        due (the others have not had their chance)."""
        upto = self.horizon if self.done else self.now
        executed = self.sim.executed(upto) if executed is None else executed
        trains = self.sim.trains_table() if trains is None else trains
        due = {t.id for t in self.scenario.trains if t.depart_min < upto * self.g}
        return [t for t in never_departed(executed, trains) if self.done or t in due]

    def summary(self) -> dict:
        """The replay's KPIs and the validation of the executed shift."""
        # the shift so far (all of it once over): what happened up to now, judged
        # with the statuses of the trains
        upto = self.horizon if self.done else self.now
        executed = self.sim.executed(upto)
        trains = self.sim.trains_table()
        report = validate(self.sim.executed_scenario(upto), executed, trains,
                          runs_may_be_slow=True)  # fmt: skip
        times = [r.solve_s for r in self.records] or [0.0]
        never = self.never_departed(executed, trains)
        return {
            "scenario": self.scenario.name,
            "cycles": len(self.records),
            "end_min": self.now * self.g,
            "solve_s": {
                "max": max(times),
                "median": statistics.median(times),
                "mean": statistics.fmean(times),
            },
            "loads_done": int((executed["activity"] == "load").sum()),
            "trains": trains["status"].value_counts().to_dict(),
            # no executed departure (once due), whatever the status says (cancelled,
            # not_departed)
            "never_departed": len(never),
            "trains_never_departed": never,
            "lookahead": {
                "asked_min": self.lookahead.asked_min,
                "used_min": self.lookahead.used_min,
                "longest_hop_min": self.lookahead.longest_hop_min,
            },
            "executed_validation": report.to_dict(),
            "possessions_happened": [
                {"link": li, "start_min": a, "end_min": b}
                for li, a, b in self.sim.closures + self.sim.maintenance
            ],
            "maintenance_placed": self.jobs_placed,
            "maintenance_unplaced": [j.id for j in self.jobs_open],
            "events": [e.model_dump() for e in self.events],
            "settings": self.settings.__dict__,
        }


def never_departed(executed: pd.DataFrame, trains: pd.DataFrame) -> list[str]:
    """The trains with no executed run: they never left their origin."""
    ran = set(executed.loc[executed["activity"] == "run", "train"])
    return [str(t) for t in trains["train"] if t not in ran]


def run_replay(scenario: Scenario, settings: OnlineSettings | None = None, **kw) -> ReplaySession:
    """Replay a whole shift; returns the finished session."""
    session = ReplaySession(scenario, settings or OnlineSettings(), **kw)
    while not session.done:
        session.step()
    return session
