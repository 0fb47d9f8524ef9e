"""Experiments: what-if sweeps (KPI curves, click a point for its plan) and the saved library."""

import os
from dataclasses import asdict
from types import SimpleNamespace

import streamlit as st

from mineplan_core.experiments import VaryError, parse_varies, run_sweep
from mineplan_core.experiments.params import suggestions
from mineplan_core.experiments.persist import save_sweep, saved_params
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.scenario import ScenarioError, load_scenario, parse_scenario
from mineplan_core.plots.experiments import (
    curve_figure,
    default_kpi,
    kpi_columns,
    kpi_label,
    param_label,
    results_view,
)
from mineplan_core.store import NotFound, StaleScenario, StoreSchemaError, default_store
from mineplan_core.ui import shell, state
from mineplan_core.ui.describe import plural, vary_words, verdict
from mineplan_core.ui.present import figure_height, sized
from mineplan_core.ui.solving import plan_figure

ss = shell.start()
try:
    store = default_store().as_user(shell.user())  # every change checked and recorded
except StoreSchemaError as exc:
    st.error(f"The scenario store cannot be opened: {exc}", icon=":material/database:")
    st.stop()
CURRENT, GENERATED, UPLOAD = "Current scenario", "Generated: 5 trains, 4 h (bench)", "Upload…"
NONE = "(none)"
SPEC_HELP = (
    "WHAT=V1,V2,… — e.g. siding:B-G=0,1,2 (passing sidings between B and G), "
    "link:B-G-loop.capacity=1,2,3, node:G.loading_min=5,8,10, trains.count=3..6."
)

st.title("Experiments")
st.caption(
    "Vary one or two parameters of a scenario — a passing siding, a loop's capacity, a "
    "loading time — solve every combination in parallel and see the KPIs against them."
)


def store_ref():
    """The stored version the current scenario was opened from, if still current."""
    ref = ss.get("store_ref")
    return ref if ref and ref.get("load") == ss.get("version") else None


def confirm_delete(key: str, what: str, action) -> None:
    """A Delete button that asks once more before calling `action`."""
    if not shell.can("delete"):  # admins only
        return
    if ss.get("confirm") != key:
        if st.button("Delete…", key=f"del_{key}", icon=":material/delete:"):
            ss["confirm"] = key
            st.rerun()
        return
    st.warning(f"Delete {what}? This cannot be undone.", icon=":material/warning:")
    yes, no = st.columns(2)
    if yes.button("Yes, delete", key=f"yes_{key}", type="primary"):
        try:
            action()
        except NotFound as exc:
            st.error(str(exc))
        ss["confirm"] = None
        st.rerun()
    if no.button("Cancel", key=f"no_{key}"):
        ss["confirm"] = None
        st.rerun()


def rename(key: str, current: str, action) -> None:
    if not shell.can("save"):  # planners and up
        return
    c = st.columns([3, 1], vertical_alignment="bottom")
    name = c[0].text_input("Name", current, key=f"name_{key}")
    if c[1].button("Rename", key=f"ren_{key}") and name.strip() and name != current:
        action(name.strip())
        st.rerun()


def choose_base():
    """The base scenario: the current one, a bundled file, the bench's, or an upload."""
    options = [CURRENT, *state.bundled(), GENERATED, UPLOAD]
    pick = st.selectbox("Base scenario", options, key="exp_base")
    if pick == CURRENT:
        return ss["scenario"]
    if pick == GENERATED:
        return generate_scenario(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1)
    if pick == UPLOAD:
        up = st.file_uploader("Scenario JSON", type=["json"], key="exp_upload")
        if up is None:
            return None
        try:
            return parse_scenario(up.getvalue().decode("utf-8"))
        except ScenarioError as exc:
            st.error("Invalid scenario: " + "; ".join(exc.problems[:5]))
            return None
    return load_scenario(state.bundled()[pick])


def new_experiment() -> None:
    base = choose_base()
    if base is None:
        return
    choices = suggestions(base)
    labels = list(choices)
    c = st.columns(2)
    first = c[0].selectbox("Vary", labels, key=f"exp_p1_{base.name}")
    spec1 = c[0].text_input("as", choices[first], key=f"exp_s1_{base.name}_{first}", help=SPEC_HELP)
    second = c[1].selectbox("and (optional)", [NONE, *labels], key=f"exp_p2_{base.name}")
    spec2 = ""
    if second != NONE:
        spec2 = c[1].text_input("as", choices[second], key=f"exp_s2_{base.name}_{second}")
    c = st.columns([1, 1, 2, 1], vertical_alignment="bottom")
    cores = os.cpu_count() or 1
    workers = c[0].number_input("Worker processes", 1, max(cores, 1) * 2, min(2, cores))
    limit = c[1].number_input("Time limit per variant (s)", 0.5, 3600.0, 10.0, step=5.0)
    name = c[2].text_input("Experiment name", f"{first} — {base.name}")
    if not c[3].button("Run", type="primary", icon=":material/play_arrow:", width="stretch"):
        return
    try:
        params = parse_varies([s for s in (spec1, spec2) if s], base)
    except VaryError as exc:
        st.error(vary_words(str(exc)))
        return
    bar = st.progress(0.0, text="starting the workers …")

    def progress(outcome, done, total) -> None:
        bar.progress(done / total, text=f"{done}/{total} variants · last: {outcome.status}")

    result = run_sweep(
        base, params, workers=int(workers), time_limit_s=float(limit), on_result=progress
    )
    ss["exp_open"] = save_sweep(store, result, name=name)  # base: found or saved anew
    bar.progress(1.0, text=f"done in {result.wall_s:.1f} s on {result.engine}; saved")


def show_experiment(exp_id: int) -> None:
    """Results table, the KPI chart (click a point) and the chosen variant's plan."""
    try:
        exp = store.load_experiment(exp_id)
    except NotFound:
        ss["exp_open"] = None
        return
    params = saved_params(exp)
    table = exp.results
    st.subheader(exp.name)
    st.caption(
        f"Base: {exp.base.name} v{exp.base.version} · {len(table)} variants · "
        f"{exp.settings.get('engine', '')} · {exp.settings.get('wall_s', 0):.1f} s"
    )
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
    show_variant(exp, table[table["variant"] == chosen].iloc[0])


def show_variant(exp, row) -> None:
    plan_id = exp.plan_ids.get(int(row["variant"]))
    values = ", ".join(f"{param_label(p)} = {row[p.label]:g}" for p in saved_params(exp))
    if plan_id is None:
        st.error(f"Variant {row['variant']} ({values}): {row['status']} — {row['reason']}")
        return
    plan = store.load_plan(plan_id)
    level, text = verdict(plan.summary)
    getattr(st, level)(f"Variant {row['variant']} ({values}): {text}")
    m = st.columns(4)
    m[0].metric("Loads delivered", plan.kpis.get("loads_total"))
    m[1].metric("Trains completed", plan.kpis.get("trains_completed"))
    m[2].metric("Trains cancelled", plan.kpis.get("trains_cancelled"))
    m[3].metric("Total waiting (min)", f"{plan.kpis.get('total_wait_min', 0):.0f}")
    send_buttons(plan, f"v{plan_id}", variant=True)
    show_plan_figure(plan, f"Variant {row['variant']} ({values})")


def send_buttons(plan, key: str, variant: bool = False) -> None:
    """Send a stored plan to Compare, or make its scenario current (a variant's opens as
    an unsaved scenario: saving it makes a new scenario, not a version of the variant)."""
    c = st.columns(2)
    if c[0].button("Send to Compare", key=f"cmp_{key}", icon=":material/compare_arrows:"):
        solved = {"schedule": plan.schedule, "trains": plan.trains, "summary": plan.summary}
        state.add_plan(ss, plan.scenario, solved, label=plan.name)
        st.toast("Added to this session's plans (see Compare).")
    if c[1].button("Open its scenario", key=f"open_{key}", icon=":material/open_in_new:"):
        open_scenario(plan.scenario, None if variant else plan.ref)


def show_plan_figure(plan, title: str | None = None) -> None:
    """A stored plan's time-distance chart, titled by what it is (a variant keeps its
    base scenario's name, so the base's title would say the wrong size, say)."""
    fig = plan_figure(
        "time_distance",
        plan.scenario.to_json(),
        plan.schedule,
        violations=tuple(tuple(v.items()) for v in plan.validation.get("violations", [])),
        shift_start=state.shift_start(ss),
    )
    fig = sized(fig, figure_height(ss["presentation"]))
    fig.update_layout(title_text=f"{title or plan.name} — time-distance chart")
    st.plotly_chart(fig, key=f"td_{plan.id}")


def open_scenario(scenario, ref) -> None:
    """Make a stored scenario the current one, remembering its version (`ref`, if any)."""
    if ref is None:
        state.load(ss, scenario, "Experiment variant")
        ss["store_ref"] = None
        ss["flash"] = f"Opened the variant's scenario {scenario.name!r} (not yet saved)."
        st.rerun()
    state.load(ss, scenario, f"Store: {ref.name} v{ref.version}")
    ss["store_ref"] = {**asdict(ref), "load": ss["version"], "scenario": scenario}
    ss["flash"] = f"Opened {ref.name} version {ref.version}: it is now the current scenario."
    st.rerun()


def save_current() -> None:
    """Save the current scenario: a new version of where it came from, or a new one."""
    ref, scenario = store_ref(), ss["scenario"]
    if not shell.can("save"):  # planners and up
        return
    st.markdown(f"**Current scenario:** {scenario.name}")
    c = st.columns(2, vertical_alignment="bottom")
    if ref and ref["scenario"] == scenario:
        c[0].caption(f"Saved as {ref['name']} version {ref['version']}; no unsaved changes.")
        ref = None
    try:
        if ref and c[0].button(f"Save as version {ref['version'] + 1}", type="primary"):
            saved = store.save_scenario(
                scenario, scenario_id=ref["id"], base_version=ref["version"]
            )
            open_ref(saved, scenario)
        name = c[1].text_input("New scenario name", scenario.name, key="save_new_name")
        if c[1].button("Save as a new scenario"):
            open_ref(store.save_scenario(scenario, name=name), scenario)
    except StaleScenario as exc:
        st.warning(
            f"{exc}. Save it as a new scenario, or open the latest version (your edits "
            "would then be replaced).",
            icon=":material/sync_problem:",
        )


def open_ref(ref, scenario) -> None:
    ss["store_ref"] = {**asdict(ref), "load": ss["version"], "scenario": scenario}
    ss["flash"] = f"Saved {ref.name} as version {ref.version}."
    st.rerun()


def library() -> None:
    save_current()
    st.divider()
    scenarios = store.list_scenarios()
    st.markdown("**Saved scenarios**")
    if scenarios:
        by_id = {s.id: s for s in scenarios}
        sid = st.selectbox(
            "Scenario",
            list(by_id),
            format_func=lambda i: (
                f"{by_id[i].name} · v{by_id[i].version} · {by_id[i].n_plans} plans"
            ),
        )
        info = by_id[sid]
        if st.button("Open", key=f"open_s{sid}", icon=":material/file_open:"):
            opened = store.open_scenario(sid)
            open_scenario(opened.scenario, opened.ref)
        rename(f"s{sid}", info.name, lambda n: store.rename_scenario(sid, n))
        what = (
            f"scenario '{info.name}' with its {plural(info.version, 'version')} and "
            f"{plural(info.n_plans, 'plan')}"
        )
        confirm_delete(f"s{sid}", what, lambda: store.delete_scenario(sid))
    else:
        st.caption("Nothing saved yet.")
    st.divider()
    plans_section()


def plans_section() -> None:
    st.markdown("**Saved plans**")
    session = ss.get("plans", [])
    if session and shell.can("save"):
        labels = {p["id"]: p["label"] for p in session}
        pid = st.selectbox("Plan of this session", list(labels), format_func=labels.get)
        if st.button("Save this plan", icon=":material/save:"):
            p = state.plan_by_id(ss, pid)
            result = SimpleNamespace(
                scenario=parse_scenario(p["scenario_json"]),
                schedule=p["schedule"],
                trains=p["trains"],
                summary=p["summary"],
            )
            ref = store_ref()
            try:
                kw = {"scenario_id": ref["id"], "base_version": ref["version"]} if ref else {}
                saved, _ = store.save_solved(result, plan_name=p["label"], **kw)
                st.toast(f"Saved with {saved.name} v{saved.version}.")
            except StaleScenario as exc:
                st.warning(str(exc), icon=":material/sync_problem:")
    plans = store.list_plans()
    if not plans:
        st.caption("No saved plans yet.")
        return
    by_id = {p.id: p for p in plans}
    chosen = st.selectbox(
        "Saved plan",
        list(by_id),
        format_func=lambda i: (
            f"{by_id[i].name} · {by_id[i].scenario.name} "
            f"v{by_id[i].scenario.version} · {by_id[i].status}"
        ),
    )
    rename(f"p{chosen}", by_id[chosen].name, lambda n: store.rename_plan(chosen, n))
    confirm_delete(f"p{chosen}", f"plan '{by_id[chosen].name}'", lambda: store.delete_plan(chosen))
    plan = store.load_plan(chosen)
    send_buttons(plan, f"p{chosen}")
    show_plan_figure(plan)


def saved_experiments() -> None:
    exps = store.list_experiments()
    if not exps:
        st.caption("No saved experiments yet.")
        return
    by_id = {e.id: e for e in exps}
    eid = st.selectbox(
        "Experiment",
        list(by_id),
        format_func=lambda i: (
            f"{by_id[i].name} · {by_id[i].n_variants} variants · "
            f"{by_id[i].created_at:%Y-%m-%d %H:%M}"
        ),
    )
    if st.button("Open", key=f"open_e{eid}", icon=":material/insights:"):
        ss["exp_open"] = eid
    rename(f"e{eid}", by_id[eid].name, lambda n: store.rename_experiment(eid, n))
    what = f"experiment '{by_id[eid].name}' with the plans of its {by_id[eid].n_variants} variants"
    confirm_delete(f"e{eid}", what, lambda: store.delete_experiment(eid))


if ss.get("flash"):
    st.success(ss.pop("flash"), icon=":material/check:")
# the chosen tab is kept across reruns (a save or delete reruns), and only it runs
TABS = {"New experiment": new_experiment} if shell.can("sweep") else {}
TABS["Saved experiments"] = saved_experiments
TABS["Library"] = library
tabs = st.tabs(list(TABS), key="exp_tab", on_change="rerun")
for tab, show in zip(tabs, TABS.values(), strict=True):
    if tab.open:
        with tab:
            show()
if ss.get("exp_open"):
    st.divider()
    show_experiment(ss["exp_open"])
st.caption(f"Store: {store.url}")
shell.sidebar()
