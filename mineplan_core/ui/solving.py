"""Solving from the dashboard: cached by scenario JSON, with live progress.

The scenario JSON holds every setting (time step, horizon, weights, solver, time
limit, gap, method), so it alone is the cache key. A `SolveJob` runs the cached
solve in a worker thread kept in the user's session (`begin`): `follow` hands each
progress event to `report` on the calling (script) thread, where it may update
Streamlit elements, and `collect` adds the finished plan to the session's plans,
on whatever page the user is by then. A cache hit reports nothing.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime

import pandas as pd
import plotly.graph_objects as go
import plotly.io as pio
import streamlit as st
from streamlit.runtime.scriptrunner import add_script_run_ctx, get_script_run_ctx

from ..model.scenario import Scenario, parse_scenario
from ..plots import (
    gantt_figure,
    network_map_figure,
    time_distance_figure,
    time_space_figure,
)
from ..plots.export import figure_png_bytes
from ..results.writers import timetable_excel_bytes
from ..solve import plan_scenario
from . import state


@st.cache_data(max_entries=32, show_spinner=False)
def solve_cached(scenario_json: str, _on_progress: Callable | None = None) -> dict:
    """Solve a scenario given as JSON; {schedule, trains, summary} (cached, bounded)."""
    result = plan_scenario(parse_scenario(scenario_json), on_progress=_on_progress)
    return {"schedule": result.schedule, "trains": result.trains, "summary": result.summary}


@dataclass
class SolveJob:
    """A solve running in a worker thread of its own, kept in the user's session.

    It outlives the page that started it: a user who leaves the Plan page mid-solve
    finds the plan in the session's plans when the solve ends (`collect`), and a
    Plan page opened meanwhile follows its progress again (`follow`).
    """

    scenario: Scenario
    label: str | None
    started: float = field(default_factory=time.perf_counter)
    started_at: str = field(default_factory=lambda: datetime.now().strftime("%H:%M:%S"))
    events: queue.SimpleQueue = field(default_factory=queue.SimpleQueue, repr=False)
    #: every progress event so far, (phase, message, objective, bound, gap)
    seen: list = field(default_factory=list, repr=False)
    box: dict = field(default_factory=dict, repr=False)
    thread: threading.Thread | None = field(default=None, repr=False)

    @property
    def done(self) -> bool:
        return self.thread is not None and not self.thread.is_alive()

    @property
    def elapsed_s(self) -> float:
        return time.perf_counter() - self.started

    def drain(self) -> list:
        """Progress events that arrived since the last call."""
        new = []
        while not self.events.empty():
            new.append(self.events.get())
        self.seen += new
        return new


def start_solve(scenario: Scenario, label: str | None = None) -> SolveJob:
    """Start solving `scenario` (cached by its JSON) in a worker thread."""
    job = SolveJob(scenario, label)
    text = scenario.to_json()

    def work() -> None:
        try:
            job.box["result"] = solve_cached(text, _on_progress=lambda *e: job.events.put(e))
        except BaseException as exc:  # handed to the session's thread
            job.box["error"] = exc

    job.thread = threading.Thread(target=work, name="mineplan-solve", daemon=True)
    ctx = get_script_run_ctx(suppress_warning=True)
    if ctx is not None:
        add_script_run_ctx(job.thread, ctx)
    job.thread.start()
    return job


def follow(
    job: SolveJob,
    report: Callable[..., None],
    tick: Callable[[float], None] | None = None,
    poll_s: float = 0.05,
    tick_s: float = 0.5,
) -> tuple[dict, bool]:
    """Wait for `job`: (solved, from_cache). `report(phase, message, objective, bound,
    gap)` is called on this thread for every progress event (the earlier ones too),
    `tick(seconds so far)` every `tick_s`. A Streamlit rerun (the user went to another
    page) interrupts the wait, never the solve."""
    for event in [*job.seen, *job.drain()]:
        report(*event)
    last_tick = 0.0
    while True:
        finished = job.done
        for event in job.drain():
            report(*event)
        if finished:
            break
        if tick is not None and job.elapsed_s - last_tick >= tick_s:
            last_tick = job.elapsed_s
            tick(last_tick)
        job.thread.join(poll_s)
    if "error" in job.box:
        raise job.box["error"]
    return job.box["result"], not job.seen


@st.cache_data(max_entries=8, show_spinner=False)
def available_solver_names() -> list[str]:
    """Installed solvers (checking Pyomo's plugins takes a moment, so once)."""
    try:
        from ..solve.backends.pyomo import available_solvers

        return available_solvers()
    except Exception:  # Pyomo missing or broken: HiGHS directly always works
        return ["highs"]


@st.cache_data(max_entries=16, show_spinner=False)
def png_cached(figure_json: str, width: int, height: int) -> bytes:
    """A figure as PNG (kaleido + system Chromium, a few seconds), cached."""
    return figure_png_bytes(pio.from_json(figure_json), width=width, height=height, scale=2)


@st.cache_data(max_entries=64, show_spinner=False)
def plan_figure(
    kind: str,
    scenario_json: str,
    schedule: pd.DataFrame,
    *,
    violations: tuple = (),
    shift_start: datetime | None = None,
    route: tuple[str, ...] | None = None,
    presentation: bool = False,
    whole_shift: bool = False,
    title: str | None = None,
) -> go.Figure:
    """A plan figure, cached: kind is time_distance, time_space, gantt or map; the time
    axis of the first and the third fits the plan, or `whole_shift` the horizon. A
    time-distance chart's `title` (a user's text: the figure shows it as text) replaces
    its scenario's."""
    scenario = parse_scenario(scenario_json)
    if kind == "time_distance":
        return time_distance_figure(
            scenario,
            schedule,
            violations=[dict(v) for v in violations] or None,
            shift_start=shift_start,
            route=list(route) if route else None,
            presentation=presentation,
            whole_shift=whole_shift,
            title=title,
        )
    if kind == "time_space":
        return time_space_figure(
            scenario, schedule, presentation=presentation, shift_start=shift_start
        )
    if kind == "gantt":
        return gantt_figure(scenario, schedule, shift_start=shift_start, whole_shift=whole_shift)
    if kind == "map":
        return network_map_figure(scenario)
    raise ValueError(f"unknown figure kind {kind!r}")


@st.cache_data(max_entries=64, show_spinner=False)
def scenario_of(scenario_json: str) -> Scenario:
    """The Scenario of a stored plan (parsed once)."""
    return parse_scenario(scenario_json)


@st.cache_data(max_entries=16, show_spinner=False)
def excel_cached(
    scenario_json: str,
    schedule: pd.DataFrame,
    trains: pd.DataFrame,
    summary: dict,
    shift_start: datetime | None = None,
) -> bytes:
    """The timetable workbook of a plan, cached."""
    return timetable_excel_bytes(
        parse_scenario(scenario_json), schedule, trains, summary, shift_start=shift_start
    )


# --- the session's solve ------------------------------------------------------------
JOB_KEY = "solve_job"


def current_job(ss) -> SolveJob | None:
    """The session's solve, running or finished but not yet collected."""
    return ss.get(JOB_KEY)


def begin(ss, scenario: Scenario, label: str | None = None) -> SolveJob:
    """Start the session's solve (one at a time: the Plan page offers Solve only then)."""
    job = start_solve(scenario, label)
    ss[JOB_KEY] = job
    return job


def collect(ss) -> dict | None:
    """Add the plan of the session's finished solve to its plans (once); the plan, or
    None when no solve finished (a failed one leaves its message in `solve_error`)."""
    job = ss.get(JOB_KEY)
    if job is None or not job.done:
        return None
    del ss[JOB_KEY]
    if "error" in job.box:
        ss["solve_error"] = f"The solver stopped with an error: {job.box['error']}"
        return None
    return state.add_plan(
        ss, job.scenario, job.box["result"], label=job.label, from_cache=not job.seen
    )
