"""Experiments: what-if sweeps (KPI curves, click a point for its plan) and the saved library."""

import os

import streamlit as st

from mineplan_core.experiments import VaryError, parse_varies, run_sweep
from mineplan_core.experiments.params import suggestions
from mineplan_core.experiments.persist import save_sweep
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.limits import LimitError, check_size
from mineplan_core.model.limits import current as current_limits
from mineplan_core.model.scenario import ScenarioError, load_scenario, parse_scenario
from mineplan_core.store import StaleScenario, StoreSchemaError, default_store
from mineplan_core.ui import shell, state
from mineplan_core.ui.describe import plural, vary_words
from mineplan_core.ui.experiment_view import send_buttons, show_experiment, show_plan_figure
from mineplan_core.ui.library import (
    manage,
    open_scenario,
    remember,
    save_session_plan,
    scenario_lines,
    store_ref,
)
from mineplan_core.ui.text import md

ss = shell.start()
try:
    store = default_store().as_user(shell.user())  # every change checked and recorded
except StoreSchemaError as exc:
    st.error(f"The scenario store cannot be opened: {md(exc)}", icon=":material/database:")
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
            check_size(up.size)  # before reading it
            return parse_scenario(up.getvalue().decode("utf-8", errors="replace"))
        except (LimitError, ScenarioError) as exc:
            st.error("Invalid scenario: " + "; ".join(md(p) for p in exc.problems[:5]))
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
    c = st.columns([1, 1, 1, 2, 1], vertical_alignment="bottom")
    cores = os.cpu_count() or 1
    workers = c[0].number_input("Worker processes", 1, max(cores, 1) * 2, min(2, cores))
    limit = c[1].number_input("Time limit per variant (s)", 0.5, 3600.0, 10.0, step=5.0)
    seeds = c[2].number_input(
        "Seeds per variant",
        1,
        10,
        1,
        help="Every variant is solved with the same time limit and the same seeds; with "
        "more than one, the curve draws the spread over the seeds as a band.",
    )
    n = current_limits().name_chars
    name = c[3].text_input("Experiment name", f"{first} — {base.name}"[:n], max_chars=n)
    if not c[4].button("Run", type="primary", icon=":material/play_arrow:", width="stretch"):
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
        base,
        params,
        workers=int(workers),
        time_limit_s=float(limit),
        seeds=int(seeds),
        on_result=progress,
    )
    ss["exp_open"] = save_sweep(store, result, name=name)  # base: found or saved anew
    bar.progress(1.0, text=f"done in {result.wall_s:.1f} s on {result.engine}; saved")


def save_current() -> None:
    """Save the current scenario: a new version of where it came from, or a new one."""
    ref, scenario = store_ref(ss), ss["scenario"]
    if not shell.can("save"):  # planners and up
        return
    st.markdown(f"**Current scenario:** {md(scenario.name)}")
    c = st.columns(2, vertical_alignment="bottom")
    if ref and ref["scenario"] == scenario:
        c[0].caption(f"Saved as {md(ref['name'])} version {ref['version']}; no unsaved changes.")
        ref = None
    try:
        if ref and c[0].button(f"Save as version {ref['version'] + 1}", type="primary"):
            saved = store.save_scenario(
                scenario, scenario_id=ref["id"], base_version=ref["version"]
            )
            remember(ss, saved, scenario, f"Saved {saved.name} as version {saved.version}.")
        n = current_limits().name_chars
        name = c[1].text_input(
            "New scenario name", scenario.name[:n], key="save_new_name", max_chars=n
        )
        if c[1].button("Save as a new scenario"):
            saved = store.save_scenario(scenario, name=name)
            remember(ss, saved, scenario, f"Saved {saved.name} as version {saved.version}.")
    except StaleScenario as exc:
        st.warning(
            f"{md(exc)}. Save it as a new scenario, or open the latest version (your edits "
            "would then be replaced).",
            icon=":material/sync_problem:",
        )


def open_stored(scenario_id: int) -> None:
    """Open the latest version of a saved scenario."""
    opened = store.open_scenario(scenario_id)
    open_scenario(ss, opened.scenario, opened.ref)


def open_experiment(experiment_id: int) -> None:
    ss["exp_open"] = experiment_id


def library() -> None:
    save_current()
    st.divider()
    scenarios = store.list_scenarios()
    st.markdown("**Saved scenarios**")
    if scenarios:
        lines = scenario_lines(scenarios)
        manage(
            ss,
            "s",
            scenarios,
            label="Scenario",
            describe=lambda s: lines[s.id],
            what=lambda s: (
                f"scenario '{s.name}' with its {plural(s.version, 'version')} and "
                f"{plural(s.n_plans, 'plan')}"
            ),
            on_rename=store.rename_scenario,
            on_delete=store.delete_scenario,
            open_icon=":material/file_open:",
            on_open=open_stored,
        )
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
            try:
                saved = save_session_plan(store, state.plan_by_id(ss, pid), store_ref(ss))
                st.toast(f"Saved with {md(saved.name)} v{saved.version}.")
            except StaleScenario as exc:
                st.warning(md(exc), icon=":material/sync_problem:")
    plans = store.list_plans()
    if not plans:
        st.caption("No saved plans yet.")
        return
    chosen = manage(
        ss,
        "p",
        plans,
        label="Saved plan",
        describe=lambda p: f"{p.name} · {p.scenario.name} v{p.scenario.version} · {p.status}",
        what=lambda p: f"plan '{p.name}'",
        on_rename=store.rename_plan,
        on_delete=store.delete_plan,
    )
    plan = store.load_plan(chosen)
    send_buttons(ss, plan, f"p{chosen}")
    show_plan_figure(ss, plan)


def saved_experiments() -> None:
    exps = store.list_experiments()
    if not exps:
        st.caption("No saved experiments yet.")
        return
    # each call of `manage` is one kind of saved thing: its words and actions differ
    manage(
        ss,
        "e",
        exps,
        label="Experiment",
        describe=lambda e: f"{e.name} · {e.n_variants} variants · {e.created_at:%Y-%m-%d %H:%M}",
        what=lambda e: f"experiment '{e.name}' with the plans of its {e.n_variants} variants",
        on_rename=store.rename_experiment,
        on_delete=store.delete_experiment,
        open_icon=":material/insights:",
        on_open=open_experiment,
    )


if ss.get("flash"):
    st.success(md(ss.pop("flash")), icon=":material/check:")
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
    show_experiment(ss, store, ss["exp_open"])
st.caption(f"Store: {store.url}")

shell.end()
