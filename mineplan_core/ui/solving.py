"""Solving from the dashboard: cached by scenario JSON, with live progress.

The scenario JSON holds every setting (time step, horizon, weights, solver, time
limit, gap, method), so it alone is the cache key. `solve_live` runs the cached
solve in a worker thread and hands each progress event to `report` on the calling
(script) thread, where it may update Streamlit elements; a cache hit reports
nothing and returns at once.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from datetime import datetime

import pandas as pd
import plotly.graph_objects as go
import plotly.io as pio
import streamlit as st
from streamlit.runtime.scriptrunner import add_script_run_ctx, get_script_run_ctx

from ..export import figure_png_bytes, timetable_excel_bytes
from ..plots import gantt_figure, network_map_figure, time_distance_figure, time_space_figure
from ..scenario import Scenario, parse_scenario
from ..solve import plan_scenario


@st.cache_data(max_entries=32, show_spinner=False)
def solve_cached(scenario_json: str, _on_progress: Callable | None = None) -> dict:
    """Solve a scenario given as JSON; {schedule, trains, summary} (cached, bounded)."""
    result = plan_scenario(parse_scenario(scenario_json), on_progress=_on_progress)
    return {"schedule": result.schedule, "trains": result.trains, "summary": result.summary}


def solve_live(
    scenario: Scenario,
    report: Callable[..., None],
    tick: Callable[[float], None] | None = None,
    poll_s: float = 0.05,
    tick_s: float = 0.5,
) -> tuple[dict, bool]:
    """(solved, from_cache). `report(phase, message, objective, bound, gap)` is called
    on this thread for every progress event while the solver works in another, and
    `tick(seconds so far)` every `tick_s` (the solver may be quiet for a while)."""
    events: queue.SimpleQueue = queue.SimpleQueue()
    box: dict = {}
    text = scenario.to_json()

    def work() -> None:
        try:
            box["result"] = solve_cached(text, _on_progress=lambda *e: events.put(e))
        except BaseException as exc:  # handed to the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=work, name="mineplan-solve", daemon=True)
    ctx = get_script_run_ctx(suppress_warning=True)
    if ctx is not None:
        add_script_run_ctx(worker, ctx)
    started = time.perf_counter()
    worker.start()
    fresh, last_tick = False, started
    while True:
        alive = worker.is_alive()
        while not events.empty():
            fresh = True
            report(*events.get())
        if not alive:
            break
        now = time.perf_counter()
        if tick is not None and fresh and now - last_tick >= tick_s:
            tick(now - started)
            last_tick = now
        worker.join(poll_s)
    if "error" in box:
        raise box["error"]
    return box["result"], not fresh


@st.cache_data(max_entries=8, show_spinner=False)
def available_solver_names() -> list[str]:
    """Installed solvers (checking Pyomo's plugins takes a moment, so once)."""
    try:
        from ..backends.pyomo import available_solvers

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
) -> go.Figure:
    """A plan figure, cached: kind is time_distance, time_space, gantt or map."""
    scenario = parse_scenario(scenario_json)
    if kind == "time_distance":
        return time_distance_figure(
            scenario,
            schedule,
            violations=[dict(v) for v in violations] or None,
            shift_start=shift_start,
            route=list(route) if route else None,
            presentation=presentation,
        )
    if kind == "time_space":
        return time_space_figure(scenario, schedule, presentation=presentation)
    if kind == "gantt":
        return gantt_figure(scenario, schedule, shift_start=shift_start)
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
