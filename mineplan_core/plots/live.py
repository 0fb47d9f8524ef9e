"""Figures of a live replay (pure functions, Plotly): the string-line with a clock, cycle KPIs.

`live_figure` composes the core time-distance chart (`plots.time_distance_figure`):
what has happened drawn solid, the published plan from now on dashed, and a
"now" line; `cycle_figure` shows each cycle's solve time, gap and plan changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ..model.scenario import Possession, Scenario
from . import time_distance_figure
from .style import NOW_COLOR, apply_layout, scale, to_x
from .text import plot_text


def split_at(schedule: pd.DataFrame, now_min: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(what has happened by now, cut at now; what is still to come)."""
    past = schedule[schedule["start_min"] < now_min].copy()
    running = past["end_min"] > now_min
    past.loc[running & (past["activity"] == "run"), "to_node"] = None
    past.loc[running, "end_min"] = now_min
    future = schedule[schedule["end_min"] > now_min].copy()
    return past.reset_index(drop=True), future.reset_index(drop=True)


def live_figure(
    scenario: Scenario,
    executed: pd.DataFrame,
    planned: pd.DataFrame,
    now_min: float,
    *,
    shift_start: datetime | None = None,
    presentation: bool = False,
    ahead_min: float = 120.0,
    closures: Sequence[tuple[str, float, float]] = (),
) -> go.Figure:
    """Executed movements solid, the published plan dashed, and a line at `now_min`.

    Every train of the plan is in the legend (a train that has not moved yet by its
    dashed line), and the time axis runs from the shift start to the plan's end, at
    least `ahead_min` past now (before the first cycle: the first `ahead_min`).
    `closures` (link, from, until in minutes: the links the dispatcher closed) are
    drawn as the scenario's possessions are, hatched on the track they close."""
    if closures:
        extra = [Possession(link=li, start_min=a, end_min=b) for li, a, b in closures]
        scenario = scenario.model_copy(update={"possessions": [*scenario.possessions, *extra]})
    done, _ = split_at(executed, now_min)
    fig = time_distance_figure(scenario, done, shift_start=shift_start, presentation=presentation)
    listed = {t.name for t in fig.data if t.meta == "train"}
    if not planned.empty:
        plan = time_distance_figure(
            scenario, planned, shift_start=shift_start, presentation=presentation
        )
        for trace in plan.data:
            if trace.meta in ("train", "train_loop", "load", "wait"):
                first = trace.meta == "train" and trace.name not in listed
                trace.update(
                    line=dict(color=trace.line.color, width=trace.line.width, dash="dash"),
                    opacity=0.55,
                    showlegend=first,
                    name=trace.name if first else f"{trace.name} (plan)",
                    legendgroup=trace.legendgroup,
                    meta=f"plan_{trace.meta}",
                )
                if trace.mode and "markers" in trace.mode:
                    trace.mode = "lines+text" if first else "lines"
                fig.add_trace(trace)
        fig.add_trace(  # the key to the dashes
            go.Scatter(
                x=[None], y=[None], mode="lines", name="published plan (dashed)",
                line=dict(color="#6b7580", dash="dash", width=2), meta="plan_key",
                legendrank=1500,
            )
        )  # fmt: skip
    x = to_x(now_min, shift_start)
    fig.add_shape(
        type="line", x0=x, x1=x, y0=0, y1=1, yref="paper",
        line=dict(color=NOW_COLOR, width=2 * scale(presentation)),
    )  # fmt: skip
    fig.add_annotation(
        x=x, y=1, yref="paper", text="now", showarrow=False, xanchor="left", yanchor="top",
        font=dict(color=NOW_COLOR),
    )  # fmt: skip
    ends = [now_min + ahead_min, *planned.get("end_min", pd.Series(dtype=float)).tolist()]
    ends += executed["end_min"].tolist()
    end = min(max(ends), max(scenario.horizon_min, *ends[1:], now_min))
    fig.update_xaxes(range=[to_x(0, shift_start), to_x(end, shift_start)])
    fig.update_layout(title=f"{plot_text(scenario.name)} — live")
    return fig


def cycle_figure(
    cycles: pd.DataFrame, presentation: bool = False, shift_start: datetime | None = None
) -> go.Figure:
    """Per cycle: solve time (bars), gap in % and trains changed (lines, right axis);
    x is the cycle's clock time with a shift start."""
    fig = make_subplots(specs=[[{"secondary_y": True}]])
    at = [to_x(m, shift_start) for m in cycles["now_min"]]
    fig.add_trace(
        go.Bar(x=at, y=cycles["solve_s"], name="solve (s)", meta="solve"),
        secondary_y=False,
    )
    gap = 100 * cycles["gap"].where(cycles["gap"] < 1e9)
    fig.add_trace(
        go.Scatter(x=at, y=gap, name="gap (%)", mode="lines+markers", meta="gap"),
        secondary_y=True,
    )
    fig.add_trace(
        go.Scatter(
            x=at, y=cycles["trains_changed"], name="trains changed",
            mode="markers", marker=dict(symbol="diamond", size=9), meta="changed",
        ),
        secondary_y=True,
    )  # fmt: skip
    apply_layout(fig, "Cycles: solve time, gap, plan changes", presentation)
    fig.update_xaxes(
        title="Cycle at" if shift_start else "Cycle at (min from the shift start)",
        type="date" if shift_start else "linear",
        tickformat="%H:%M" if shift_start else None,
    )
    fig.update_yaxes(title="Solve time (s)", secondary_y=False)
    fig.update_yaxes(title="Gap (%) · trains changed", secondary_y=True, rangemode="tozero")
    fig.update_layout(height=280 * scale(presentation), bargap=0.2)
    return fig
