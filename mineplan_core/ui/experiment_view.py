"""A saved experiment or plan on the Experiments page: KPI curve, variants, plan chart.

Each function draws one part for the session `ss` from the store `store` (acting as
the signed-in user); clicking a curve's point picks its variant.
"""

from __future__ import annotations

from collections.abc import MutableMapping

import streamlit as st

from ..experiments.persist import saved_params
from ..plots.experiments import (
    curve_figure,
    default_kpi,
    kpi_columns,
    kpi_label,
    param_label,
    results_view,
)
from ..store import NotFound
from . import state
from .describe import verdict
from .library import open_scenario
from .present import figure_height, sized
from .solving import plan_figure
from .text import md


def show_experiment(ss: MutableMapping, store, exp_id: int) -> None:
    """Results table, the KPI chart (click a point) and the chosen variant's plan."""
    try:
        exp = store.load_experiment(exp_id)
    except NotFound:
        ss["exp_open"] = None
        return
    params = saved_params(exp)
    table = exp.results
    st.subheader(md(exp.name))
    st.caption(
        f"Base: {md(exp.base.name)} v{exp.base.version} · {len(table)} variants · "
        f"{exp.settings.get('engine', '')} · {exp.settings.get('wall_s', 0):.1f} s"
    )
    seeds = exp.settings.get("seeds") or []
    limit = exp.settings.get("time_limit_s")
    if limit is not None:  # equal effort: what makes the variants comparable
        said = (
            f"seeds {seeds[0]}–{seeds[-1]}, the cheapest kept"
            if len(seeds) > 1
            else (f"seed {seeds[0]}" if seeds else "the scenario's seed")
        )
        st.caption(f"Every variant solved with the same effort: {limit:g} s per solve, {said}.")
    kpis = kpi_columns(table)
    if not kpis:
        st.warning("No variant produced a plan; see the reasons below.")
        st.dataframe(results_view(table, params), hide_index=True)
        return
    kpi = st.selectbox(
        "KPI",
        kpis,
        index=kpis.index(default_kpi(table)),
        format_func=kpi_label,
        key=f"kpi_{exp_id}",
    )
    fig = curve_figure(table, params, kpi)
    event = st.plotly_chart(
        sized(fig, 420), on_select="rerun", selection_mode="points", key=f"curve_{exp_id}"
    )
    points = (event or {}).get("selection", {}).get("points", []) if event else []
    clicked = points[0].get("customdata") if points else None
    if isinstance(clicked, list):
        clicked = clicked[0]
    st.dataframe(results_view(table, params), hide_index=True)
    variants = table["variant"].tolist()
    pick_key, last_key = f"variant_{exp_id}", f"clicked_{exp_id}"
    if clicked in variants and clicked != ss.get(last_key):  # a new click wins once
        ss[pick_key] = ss[last_key] = int(clicked)
    chosen = st.selectbox("Variant (or click a point)", variants, key=pick_key)
    show_variant(ss, store, exp, table[table["variant"] == chosen].iloc[0])


def show_variant(ss: MutableMapping, store, exp, row) -> None:
    """One variant of a saved experiment: its verdict, four KPIs, its buttons and chart."""
    plan_id = exp.plan_ids.get(int(row["variant"]))
    values = ", ".join(f"{param_label(p)} = {row[p.label]:g}" for p in saved_params(exp))
    if plan_id is None:
        st.error(f"Variant {row['variant']} ({md(values)}): {row['status']} — {md(row['reason'])}")
        return
    plan = store.load_plan(plan_id)
    level, text = verdict(plan.summary)
    getattr(st, level)(f"Variant {row['variant']} ({md(values)}): {text}")
    m = st.columns(4)
    m[0].metric("Loads delivered", plan.kpis.get("loads_total"))
    m[1].metric("Trains completed", plan.kpis.get("trains_completed"))
    m[2].metric("Trains cancelled", plan.kpis.get("trains_cancelled"))
    m[3].metric("Total waiting (min)", f"{plan.kpis.get('total_wait_min', 0):.0f}")
    send_buttons(ss, plan, f"v{plan_id}", variant=True)
    show_plan_figure(ss, plan, f"Variant {row['variant']} ({values})")


def send_buttons(ss: MutableMapping, plan, key: str, variant: bool = False) -> None:
    """Send a stored plan to Compare, or make its scenario current (a variant's opens as
    an unsaved scenario: saving it makes a new scenario, not a version of the variant)."""
    c = st.columns(2)
    if c[0].button("Send to Compare", key=f"cmp_{key}", icon=":material/compare_arrows:"):
        solved = {"schedule": plan.schedule, "trains": plan.trains, "summary": plan.summary}
        state.add_plan(ss, plan.scenario, solved, label=plan.name)
        st.toast("Added to this session's plans (see Compare).")
    if c[1].button("Open its scenario", key=f"open_{key}", icon=":material/open_in_new:"):
        open_scenario(ss, plan.scenario, None if variant else plan.ref)


def show_plan_figure(ss: MutableMapping, plan, title: str | None = None) -> None:
    """A stored plan's time-distance chart, titled by what it is (a variant keeps its
    base scenario's name, so the base's title would say the wrong size, say)."""
    fig = plan_figure(
        "time_distance",
        plan.scenario.to_json(),
        plan.schedule,
        violations=tuple(tuple(v.items()) for v in plan.validation.get("violations", [])),
        shift_start=state.shift_start(ss),
        title=f"{title or plan.name} — time-distance chart",
    )
    fig = sized(fig, figure_height(ss["presentation"]))
    st.plotly_chart(fig, key=f"td_{plan.id}")
