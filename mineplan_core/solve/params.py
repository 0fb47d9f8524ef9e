"""What a solve is asked to do, and what it says it did: typed, with defaults in one place.

`SolveParams` is built from the scenario's solver settings (the file contract)
with the caller's overrides; every stage reads it and nothing else. `SolveStatus`
is how a solve ended. The JSON summary keeps its contract keys (`summary.json`);
the typed `SolveSummary` writes them.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field
from types import MappingProxyType

from ..model.scenario import Scenario


class Method(enum.StrEnum):
    """How to plan (the scenario's `solver.method`, the CLI's `--method`)."""

    AUTO = "auto"  # first plan, better priority orders, then large-neighbourhood search
    MIP = "mip"  # the paper's method as is: the whole MIP, HiGHS (or Pyomo) alone
    LP_GUIDED = "lp_guided"  # the LP relaxation guides prioritised planning and a MIP
    HEURISTIC = "heuristic"  # prioritised planning only (fastest)


class SolveStatus(enum.StrEnum):
    """How a solve ended (summary.json `status`)."""

    OPTIMAL = "optimal"  # proven within mip_rel_gap of the bound
    FEASIBLE = "feasible"  # a valid plan, stopped before the deadline
    TIME_LIMIT = "time_limit"  # a valid plan, the best found by the deadline
    INVALID = "invalid"  # no plan that passes the validator could be made


class BoundKind(enum.StrEnum):
    """Which lower bound the summary reports (summary.json `bound_kind`)."""

    UNCOUPLED = "uncoupled"  # every train alone: weak under congestion, instant
    LP = "lp"  # the LP relaxation of the whole model
    MIP = "mip"  # the MIP solver's own dual bound on the whole model
    REGION = "trust region"  # the MIP's bound on the trust region: holds inside it only
    NONE = "none"


#: what each bound is, in a dispatcher's words (CLI text, progress, dashboard): a gap
#: to the uncoupled bound measures how much trains wait for each other, not how far
#: the plan is from the best one
BOUND_WORDS = MappingProxyType({
    "uncoupled": "every train alone on the railway: no train waits for another, so on a "
                 "busy line it lies far below any real plan",
    "lp": "the whole model's LP relaxation",
    "mip": "the MIP's proven bound on the whole model",
    "trust region": "the MIP's bound inside the trust region only",
    "none": "no bound known",
})  # fmt: skip


def bound_words(kind: str) -> str:
    """`BOUND_WORDS` for a `bound_kind` (itself if unknown)."""
    return BOUND_WORDS.get(str(kind), str(kind))


#: keep the scenario's setting (distinct from None, which means "no band")
KEEP = object()


@dataclass(frozen=True)
class SolveParams:
    """Everything a solve reads; `from_scenario` fills it from the file's settings."""

    time_limit_s: float = 60.0
    method: Method = Method.AUTO
    solver: str = "highs"
    mip_rel_gap: float = 0.0
    seed: int = 0
    threads: int = 1
    #: the second core: a whole-model MIP (small models) or LP bound beside the search
    parallel: bool = True
    #: methods mip and lp_guided: the model of record keeps each leg within this many
    #: minutes of its earliest times (None: exact reachability only)
    band_min: float | None = 60.0
    #: auto: each leg keeps the candidates within this many minutes of where the
    #: current plan puts it; doubled for a leg whose plan sits at the edge
    trust_region_min: float = 15.0
    #: auto: a model this small is solved whole (it proves its optimum quickly)
    whole_model_vars: int = 60_000
    #: large-neighbourhood search: trains re-planned at once, smallest and largest
    lns_trains: tuple[int, int] = (2, 12)
    #: a move is kept while the plan stays within this fraction above the best plan...
    lns_threshold: float = 0.01
    #: ...a threshold that halves every this many moves
    lns_half_life: float = 400.0
    #: back to the best plan after this many moves that found nothing better
    lns_restart: int = 300
    #: stop the search after this many moves (None: at the deadline) — a work limit
    #: that makes a run repeatable on any machine (tests, benchmarks)
    max_moves: int | None = None
    #: the share of moves that are neighbourhood MIPs at first (adapts to their success)
    lns_mip_rate: float = 0.05
    #: trains set free in one neighbourhood MIP at most
    mip_trains: int = 4
    #: branch-and-bound nodes per neighbourhood MIP: a work limit, not a time limit,
    #: so a longer budget replays the shorter one's steps exactly (anytime, monotone)
    sub_mip_nodes: int = 300
    sub_mip_time_s: float = 3.0

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        *,
        time_limit_s: float | None = None,
        method: str | Method | None = None,
        band_min=KEEP,
    ) -> SolveParams:
        st = scenario.solver
        name = st.name
        m = Method(method if method is not None else st.method)
        if name == "heuristic":
            m, name = Method.HEURISTIC, "highs"
        return cls(
            time_limit_s=st.time_limit_s if time_limit_s is None else float(time_limit_s),
            method=m,
            solver=name,
            mip_rel_gap=st.mip_rel_gap,
            seed=st.seed,
            threads=st.threads,
            parallel=st.parallel,
            band_min=st.delay_band_min if band_min is KEEP else band_min,
            trust_region_min=st.trust_region_min,
        )

    def replace(self, **changes) -> SolveParams:
        return dataclasses.replace(self, **changes)


@dataclass
class StageRecord:
    """One stage's work: what it was, when it ended, and the objective after it."""

    stage: str
    end_s: float
    objective: float
    improved: int = 0


@dataclass
class SolveSummary:
    """What a solve did, written as summary.json (contract keys, plus additions)."""

    scenario: str
    status: SolveStatus
    method: str
    objective: float
    bound: float
    gap: float
    bound_kind: BoundKind
    n_vars: int
    n_constraints: int
    n_nonzeros: int
    n_vars_unpruned: int
    vars_removed_by_pruning: int
    delay_band_min: float | None
    trust_region_min: float | None
    trains_completed: int
    trains_cancelled: int
    trains_en_route: int
    validation: dict
    #: trains that have not left their departure node by the plan's end
    trains_not_departed: int = 0
    #: the plan's objective by its terms (`model.routes.ObjectiveParts.to_dict`): what
    #: `mineplan score` prints for the same schedule
    objective_parts: dict | None = None
    #: methods mip and lp_guided: the bound of the delay-band model, which holds inside
    #: the band only (`bound` is then the problem's: every train alone)
    band_bound: float | None = None
    build_s: float = 0.0
    heuristic_s: float = 0.0
    lp_s: float = 0.0
    handoff_s: float = 0.0
    solve_s: float = 0.0
    extract_s: float = 0.0
    validate_s: float = 0.0
    total_s: float = 0.0
    first_plan_s: float = 0.0
    plan_end_min: float = 0.0
    #: the best bound of the trust-region MIP: a plan at it is optimal within the region
    region_bound: float | None = None
    rejected_plan: dict | None = None
    stages: list[StageRecord] = field(default_factory=list)
    #: (seconds since the start, objective) each time the plan improved
    improvements: list[tuple[float, float]] = field(default_factory=list)
    #: a user's interrupt (Ctrl-C) ended the solve early: the plan is the best found so
    #: far, its status never "time_limit" (README, "Exit codes")
    interrupted: bool = False

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["status"] = self.status.value
        d["bound_kind"] = self.bound_kind.value
        return d
