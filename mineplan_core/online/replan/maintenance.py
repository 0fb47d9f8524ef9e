"""Maintenance allocation (paper Section 5.4): find when a link is free, and book it.

A job needs `duration_min` of possession of one link, starting no earlier than
`earliest_min` and ending by `latest_end_min`. Against a plan, a link is busy
while a train runs on it and while a possession holds it; jobs are placed, most
urgent deadline first, in the earliest free window that fits, each then busy for
the next. What cannot be placed is reported with the longest window there was.
Placed jobs become possessions (`as_possessions`); an unplaced one can be given
to the next solve as a possession so that the plan makes room for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from pydantic import BaseModel, ConfigDict, Field

from ...model.scenario import Id, Possession, Scenario
from ..simulate.inputs import MAX_MIN, InputFileError, parse_items, read_json_list


@dataclass(frozen=True)
class MaintenanceJob:
    """A request for possession of `link` for `duration_min` within a time window."""

    id: str
    link: str
    duration_min: float
    earliest_min: float = 0.0
    latest_end_min: float = float("inf")


class _JobEntry(BaseModel):
    """One job of a maintenance file (`--maintenance`), checked like a scenario item."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)
    id: Id
    link: Id
    duration_min: float = Field(gt=0, le=MAX_MIN)
    earliest_min: float = Field(default=0.0, ge=0, le=MAX_MIN)
    latest_end_min: float | None = Field(default=None, ge=0, le=MAX_MIN)  # None: no deadline


def parse_jobs(data, scenario: Scenario | None = None) -> list[MaintenanceJob]:
    """Validate a list of maintenance jobs (and their links against `scenario`);
    `InputFileError` lists every problem by field (`maintenance[0].link: ...`)."""
    entries, problems = parse_items(data, "maintenance", lambda _: _JobEntry)
    links = None if scenario is None else {x.id for x in scenario.links}
    seen: set[str] = set()
    for i, j in enumerate(entries):
        where = f"maintenance[{i}]"
        if j.id in seen:
            problems.append(f"{where}.id: duplicate job id {j.id!r}")
        seen.add(j.id)
        if links is not None and j.link not in links:
            problems.append(f"{where}.link: unknown link {j.link!r}")
        if j.latest_end_min is not None and j.latest_end_min - j.earliest_min < j.duration_min:
            problems.append(
                f"{where}: the window {j.earliest_min:g}-{j.latest_end_min:g} min is shorter "
                f"than duration_min ({j.duration_min:g})"
            )
    if problems:
        raise InputFileError(problems)
    return [
        MaintenanceJob(j.id, j.link, j.duration_min, j.earliest_min,
                       float("inf") if j.latest_end_min is None else j.latest_end_min)
        for j in entries
    ]  # fmt: skip


def load_jobs(path: str | Path, scenario: Scenario | None = None) -> list[MaintenanceJob]:
    """Read and check a maintenance file (`--maintenance`)."""
    return parse_jobs(read_json_list(path, "maintenance"), scenario)


@dataclass
class Allocation:
    """`placed`: job, link, start_min, end_min; `unplaced`: job, link, reason."""

    placed: pd.DataFrame
    unplaced: pd.DataFrame


def busy(scenario: Scenario, schedule: pd.DataFrame, link: str) -> list[tuple[float, float]]:
    """When `link` is taken: runs of the plan and possessions, merged and sorted."""
    rows = schedule[(schedule["resource"] == link) & (schedule["activity"] == "run")]
    spans = [(float(a), float(b)) for a, b in zip(rows["start_min"], rows["end_min"], strict=True)]
    spans += [(p.start_min, p.end_min) for p in scenario.possessions if p.link == link]
    merged: list[list[float]] = []
    for a, b in sorted(spans):
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return [(a, b) for a, b in merged]


def free_windows(spans: list[tuple[float, float]], lo: float, hi: float) -> list[tuple]:
    """The gaps of sorted busy `spans` inside [lo, hi]."""
    out, t = [], lo
    for a, b in spans:
        if b <= t:
            continue
        if a >= hi:
            break
        if a > t:
            out.append((t, a))
        t = max(t, b)
    if t < hi:
        out.append((t, hi))
    return out


def allocate_maintenance(
    scenario: Scenario, schedule: pd.DataFrame, jobs: list[MaintenanceJob], now_min: float = 0.0
) -> Allocation:
    """Place each job in the earliest free window of its link (earliest deadline first)."""
    taken: dict[str, list[tuple[float, float]]] = {}
    placed, unplaced = [], []
    end_of_plan = max([scenario.horizon_min, *schedule["end_min"].tolist()])
    for job in sorted(jobs, key=lambda j: (j.latest_end_min, j.earliest_min, j.id)):
        spans = sorted(busy(scenario, schedule, job.link) + taken.get(job.link, []))
        lo = max(job.earliest_min, now_min)
        hi = min(job.latest_end_min, end_of_plan)
        windows = free_windows(spans, lo, hi)
        fit = next((w for w in windows if w[1] - w[0] >= job.duration_min - 1e-9), None)
        if fit is None:
            longest = max((b - a for a, b in windows), default=0.0)
            unplaced.append(
                (job.id, job.link,
                 f"no free window of {job.duration_min:g} min on {job.link} between "
                 f"{lo:g} and {hi:g} min (longest free: {longest:g} min)")
            )  # fmt: skip
            continue
        start = fit[0]
        placed.append((job.id, job.link, start, start + job.duration_min))
        taken.setdefault(job.link, []).append((start, start + job.duration_min))
    return Allocation(
        pd.DataFrame(placed, columns=["job", "link", "start_min", "end_min"]),
        pd.DataFrame(unplaced, columns=["job", "link", "reason"]),
    )


def as_possessions(placed: pd.DataFrame) -> list[Possession]:
    """Placed jobs as possessions of their links."""
    return [
        Possession(link=r.link, start_min=float(r.start_min), end_min=float(r.end_min))
        for r in placed.itertuples(index=False)
    ]


def with_possessions(scenario: Scenario, possessions: list[Possession]) -> Scenario:
    """The scenario with more possessions (a job fed back so the next solve makes room)."""
    return scenario.model_copy(update={"possessions": [*scenario.possessions, *possessions]})
