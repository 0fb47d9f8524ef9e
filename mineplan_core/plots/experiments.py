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
from .text import plot_text, template_text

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


def _gap_text(gap) -> str:
    if gap is None or pd.isna(gap):
        return "no bound"
    return "proven optimal" if gap <= 1e-9 else f"gap {100 * gap:.1f} %"


def proof_note(table: pd.DataFrame) -> str:
    """How sure the curve's points are: '3 of 5 points not proven optimal (gaps 25–31 %):
    a difference smaller than a gap may be the solver's, not the parameter's'."""
    if "gap" not in table or "status" not in table:
        return ""
    solved = table[table["status"].isin(SOLVED)]
    open_ = solved[solved["status"] != "optimal"]
    if open_.empty:
        return f"All {len(solved)} points proven optimal." if len(solved) else ""
    gaps = 100 * open_["gap"].where(open_["gap"] < 1e9).dropna()
    span = (
        f" (gaps {gaps.min():.0f}–{gaps.max():.0f} %)"
        if len(gaps) > 1 and round(gaps.min()) != round(gaps.max())
        else f" (gap {gaps.iloc[0]:.0f} %)"
        if len(gaps)
        else " (no bound)"
    )
    return (
        f"{len(open_)} of {len(solved)} points not proven optimal{span} (open markers): "
        "a difference smaller than a gap may be the solver's, not the parameter's."
    )


def curve_figure(table: pd.DataFrame, params: list[Parameter], kpi: str = "loads_total"):
    """KPI against the first parameter, one line per value of the second (if any).

    A point not proven optimal is an open marker, its gap in its hover text, and the
    figure's subtitle says how many there are and their gaps (`proof_note`). With
    several seeds per variant (`{kpi}_lo`, `{kpi}_hi` columns), the spread over the
    seeds is a band around the line. Failed or timed-out variants appear as grey
    crosses on the x axis with their reason. The labels name the scenario's nodes and
    links (a parameter's target, a load-out's loads): shown as text (`plots.text`).
    """
    x_param = params[0]
    fig = go.Figure()
    groups = [(None, table)]
    if len(params) > 1:
        groups = list(table.groupby(params[1].label, sort=True))
    ok = table["status"].isin(SOLVED) if "status" in table else pd.Series(True, table.index)
    lo, hi = f"{kpi}_lo", f"{kpi}_hi"
    for i, (value, rows) in enumerate(groups):
        rows = rows[ok.loc[rows.index]].sort_values(x_param.label)
        if rows.empty or kpi not in rows:
            continue
        colour = QUALITATIVE[i % len(QUALITATIVE)]
        label = kpi_label(kpi) if value is None else f"{param_label(params[1])} = {value:g}"
        name = plot_text(label)
        if {lo, hi} <= set(rows.columns) and rows[[lo, hi]].notna().all(axis=None):
            seeds = int(rows["seeds"].max()) if "seeds" in rows else 0
            fig.add_trace(
                go.Scatter(
                    x=[*rows[x_param.label], *rows[x_param.label][::-1]],
                    y=[*rows[hi], *rows[lo][::-1]],
                    fill="toself",
                    fillcolor=colour,
                    opacity=0.18,
                    line=dict(width=0),
                    hoverinfo="skip",
                    name=f"{name}: spread over {seeds} seeds" if seeds else f"{name}: spread",
                    meta="spread",
                )
            )
        proven = rows["status"] == "optimal" if "status" in rows else pd.Series(True, rows.index)
        gaps = rows["gap"] if "gap" in rows else pd.Series(None, rows.index)
        fig.add_trace(
            go.Scatter(
                x=rows[x_param.label],
                y=rows[kpi],
                mode="lines+markers",
                name=name,
                customdata=rows["variant"],
                text=[_gap_text(g) for g in gaps],
                marker=dict(
                    size=10,
                    color=colour,
                    symbol=["circle" if p else "circle-open" for p in proven],
                    line=dict(width=2, color=colour),
                ),
                hovertemplate=f"variant %{{customdata}}<br>{template_text(param_label(x_param))}"
                f" = %{{x}}<br>{template_text(kpi_label(kpi))} = %{{y}}<br>%{{text}}"
                f"<extra>{template_text(label)}</extra>",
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
                # a reason quotes the scenario's names
                text=[
                    plot_text(t)
                    for t in bad["status"] + ": " + bad["reason"].fillna("").astype(str)
                ],
                marker=dict(symbol="x", size=11, color="#888"),
                hovertemplate="variant %{customdata}<br>%{text}<extra></extra>",
            )
        )
    apply_layout(fig, plot_text(f"{kpi_label(kpi).capitalize()} vs {param_label(x_param)}"))
    note = proof_note(table)
    if note:
        fig.update_layout(title_subtitle_text=note)
    fig.update_xaxes(title=plot_text(param_label(x_param)), tickvals=list(x_param.values))
    fig.update_yaxes(title=plot_text(kpi_label(kpi)), rangemode="tozero")
    return fig
