"""KPI-versus-parameter figures of a sweep (pure Plotly; no dashboard code), and its
results table in words for people (`results_view`; results.csv keeps its columns).

Each point carries its variant number as `customdata`, so a dashboard can open the
plan of the point a user clicks.
"""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go

from ..experiments.params import Parameter
from .style import QUALITATIVE, apply_layout

KPI_LABELS = {
    "loads_total": "loads delivered in the shift",
    "trains_completed": "trains completed",
    "trains_cancelled": "trains cancelled",
    "mean_cycle_min": "mean train cycle time (min)",
    "total_wait_min": "total waiting (min)",
    "departure_delay_min": "late departures (min)",
    "trains_departed_late": "trains leaving late",
    "solve_s": "solve time (s)",
    "gap": "gap (%)",
    "objective": "objective",
}
SOLVED = {"optimal", "feasible", "time_limit"}


def kpi_columns(table: pd.DataFrame) -> list[str]:
    """The KPI columns a results table has, headline (loads) first."""
    loads = sorted(c for c in table.columns if c.startswith("loads_") and c != "loads_total")
    order = ["loads_total", *loads, *(k for k in KPI_LABELS if k != "loads_total")]
    return [c for c in order if c in table.columns]


def default_kpi(table: pd.DataFrame) -> str:
    """The first KPI (loads first) that differs between solved variants, else the first."""
    columns = kpi_columns(table)
    solved = table[table["status"].isin(SOLVED)] if "status" in table else table
    for column in columns:
        if solved[column].nunique(dropna=True) > 1:
            return column
    return columns[0] if columns else "loads_total"


def kpi_label(column: str) -> str:
    if column.startswith("loads_") and column != "loads_total":
        return f"loads at {column.removeprefix('loads_')}"
    return KPI_LABELS.get(column, column)


def param_label(param: Parameter) -> str:
    """An axis title for a parameter, e.g. 'passing sidings B–G'."""
    if param.kind == "siding":
        return f"passing sidings {param.ends[0]}–{param.ends[1]}"
    if param.kind in ("link", "node"):
        return f"{param.target} {param.field.replace('_', ' ')}"
    if param.kind == "trains":
        return "number of trains" if param.field == "count" else "departure interval (min)"
    return "time step (min)"


STATUS_WORDS = {"time_limit": "time limit", "failed": "failed", "timeout": "timed out"}


def results_view(table: pd.DataFrame, params: list[Parameter]) -> pd.DataFrame:
    """The results table as a person reads it: the varied parameters and the KPIs
    under their names, numbers rounded, the gap in percent, statuses in words, and
    the workers' internals (host, memory, CPU time) left out."""
    kpis = kpi_columns(table)
    cols = ["variant", *(p.label for p in params), "status", *kpis, "reason"]
    out = table[[c for c in cols if c in table]].copy()
    if "gap" in out:
        out["gap"] = 100 * out["gap"].where(out["gap"] < 1e9)
    for c in kpis:
        if pd.api.types.is_float_dtype(out[c]):
            out[c] = out[c].round(1)
    if "status" in out:
        out["status"] = out["status"].map(lambda x: STATUS_WORDS.get(x, x))
    names = {"variant": "variant", "status": "status", "reason": "note"}
    names |= {p.label: param_label(p) for p in params} | {k: kpi_label(k) for k in kpis}
    return out.rename(columns=names)


def curve_figure(table: pd.DataFrame, params: list[Parameter], kpi: str = "loads_total"):
    """KPI against the first parameter, one line per value of the second (if any).

    Failed or timed-out variants appear as grey crosses on the x axis with their reason.
    """
    x_param = params[0]
    fig = go.Figure()
    groups = [(None, table)]
    if len(params) > 1:
        groups = list(table.groupby(params[1].label, sort=True))
    ok = table["status"].isin(SOLVED) if "status" in table else pd.Series(True, table.index)
    for i, (value, rows) in enumerate(groups):
        rows = rows[ok.loc[rows.index]].sort_values(x_param.label)
        if rows.empty or kpi not in rows:
            continue
        name = kpi_label(kpi) if value is None else f"{param_label(params[1])} = {value:g}"
        fig.add_trace(
            go.Scatter(
                x=rows[x_param.label],
                y=rows[kpi],
                mode="lines+markers",
                name=name,
                customdata=rows["variant"],
                marker=dict(size=10, color=QUALITATIVE[i % len(QUALITATIVE)]),
                hovertemplate=f"variant %{{customdata}}<br>{param_label(x_param)} = %{{x}}<br>"
                f"{kpi_label(kpi)} = %{{y}}<extra>{name}</extra>",
            )
        )
    bad = table[~ok]
    if len(bad):
        fig.add_trace(
            go.Scatter(
                x=bad[x_param.label],
                y=[0] * len(bad),
                mode="markers",
                name="failed / timed out",
                customdata=bad["variant"],
                text=bad["status"] + ": " + bad["reason"].fillna("").astype(str),
                marker=dict(symbol="x", size=11, color="#888"),
                hovertemplate="variant %{customdata}<br>%{text}<extra></extra>",
            )
        )
    apply_layout(fig, f"{kpi_label(kpi).capitalize()} vs {param_label(x_param)}")
    fig.update_xaxes(title=param_label(x_param), tickvals=list(x_param.values))
    fig.update_yaxes(title=kpi_label(kpi), rangemode="tozero")
    return fig
