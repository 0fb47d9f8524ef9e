"""Plan: solver settings, Solve with live progress, then KPIs, diagrams, timetable, downloads."""

import streamlit as st

from mineplan_core.results.export import figure_html_bytes, schedule_csv_bytes
from mineplan_core.results.kpis import fmt_time, plan_kpis, timetable
from mineplan_core.ui import shell, state
from mineplan_core.ui.describe import (
    plain_verdict,
    plan_highlights,
    plan_metrics,
    progress_text,
    route_options,
    scenario_diff,
    status_label,
    train_status_table,
    verdict,
)
from mineplan_core.ui.editors import show_problems, show_problems_elsewhere
from mineplan_core.ui.present import figure_height, sized
from mineplan_core.ui.solving import (
    available_solver_names,
    begin,
    collect,
    current_job,
    excel_cached,
    follow,
    plan_figure,
    png_cached,
    scenario_of,
)

ss = shell.start()
present = ss["presentation"]
shift = state.shift_start(ss)
METHODS = {
    "auto": "auto — heuristic, LP-guided improvement, then MIP",
    "mip": "MIP only (HiGHS branch and bound)",
    "lp_guided": "LP-guided — MIP over the LP's support",
    "heuristic": "heuristic only (fastest)",
}

st.title("Plan")


def settings_form(blocked: bool) -> bool:
    """Solver settings and the Solve button (off while `blocked`); True when pressed.

    Enter in a field only confirms it (no accidental second solve): Solve solves."""
    meta = ss["meta"]
    solver = {"name": "highs", "time_limit_s": 60.0, "mip_rel_gap": 0.0, "method": "auto"}
    solver |= meta.get("solver") or {}
    weights = {"gamma": 1.0, "alpha": 1.0, "beta": 1.0, "rho": 1.0, "cancel": 10000.0}
    weights |= meta.get("weights") or {}
    v = ss["version"]
    names = available_solver_names()
    if solver["name"] not in names:
        names = [*names, solver["name"]]
    with st.form(f"settings_{v}", border=True, enter_to_submit=False):
        c = st.columns([1, 1, 1, 1, 1.3, 2.2])
        step = c[0].number_input(
            "Time step (min)",
            0.01,
            None,
            float(meta.get("time_step_min", 5)),
            step=0.5,
            help="Plans move in whole steps: smaller is finer and slower.",
        )
        horizon = c[1].number_input(
            "Horizon (min)",
            0.01,
            None,
            float(meta.get("horizon_min", 60)),
            step=5.0,
            help="How far ahead to plan, from the shift start.",
        )
        limit = c[2].number_input(
            "Time limit (s)",
            0.01,
            None,
            float(solver["time_limit_s"]),
            step=5.0,
            help="The best plan found by then is shown.",
        )
        gap = c[3].number_input(
            "Gap (%)",
            0.0,
            None,
            100 * float(solver["mip_rel_gap"]),
            step=0.5,
            help="Stop when the plan is provably within this of the best possible.",
        )
        name = c[4].selectbox(
            "Solver",
            names,
            index=names.index(solver["name"]),
            help="Only solvers installed on this machine are listed.",
        )
        method = c[5].selectbox(
            "Method",
            list(METHODS),
            index=list(METHODS).index(solver["method"]),
            format_func=METHODS.get,
        )
        with st.expander("Objective weights (paper §4.1)"):
            w = st.columns(5)
            gamma = w[0].number_input(
                "γ running/loading per min", 0.0, value=float(weights["gamma"])
            )
            alpha = w[1].number_input("α waiting per min", 0.0, value=float(weights["alpha"]))
            beta = w[2].number_input("β late departure per min", 0.0, value=float(weights["beta"]))
            rho = w[3].number_input("ρ left to run at the end", 0.0, value=float(weights["rho"]))
            cancel = w[4].number_input("M per cancelled train", 0.0, value=float(weights["cancel"]))
        b = st.columns([3, 1], vertical_alignment="bottom")
        label = b[0].text_input(
            "Plan name (optional)",
            placeholder="e.g. what-if: loop B–G holds 2",
            key=f"plan_name_{v}",
        )
        pressed = b[1].form_submit_button(
            "Solve", type="primary", icon=":material/play_arrow:", width="stretch",
            disabled=blocked,
        )  # fmt: skip
        st.caption(
            "Enter only confirms a field; **Solve** starts solving. A solve goes on when "
            "you open another page, and its plan is added to this session when it ends."
        )
    if pressed:
        ss["pending_label"] = label
        state.set_meta(
            ss,
            time_step_min=step,
            horizon_min=horizon,
            weights=dict(gamma=gamma, alpha=alpha, beta=beta, rho=rho, cancel=cancel),
            solver=dict(name=name, time_limit_s=limit, mip_rel_gap=gap / 100, method=method),
        )
    return pressed


def show_solve(job) -> None:
    """The session's solve in a live status box, until it ends; then its plan is kept."""
    log: list[str] = []
    title = {"label": "Solving …"}
    limit = job.scenario.solver.time_limit_s
    with st.status(f"Solving (started {job.started_at}) …", expanded=True) as box:
        lines = st.empty()

        def report(phase, message, objective, bound, gap) -> None:
            line = progress_text(phase, message, objective, bound, gap)
            if not log or log[-1] != line:
                log.append(line)
            title["label"] = status_label(phase, objective, bound, gap)
            box.update(label=f"{title['label']} …", expanded=True)
            lines.markdown("\n".join(f"- {x}" for x in log[-10:]))

        def tick(seconds: float) -> None:
            box.update(
                label=f"{title['label']} — {seconds:.0f} s of at most {limit:g} s …",
                expanded=True,
            )

        try:
            solved, cached = follow(job, report, tick)
        except Exception:  # a solver failure is a message, not a traceback
            box.update(label="The solver failed", state="error", expanded=True)
            collect(ss)
            return
        summary = solved["summary"]
        level, _ = verdict(summary)
        took = f"{summary.get('total_s', 0):.2f} s"
        words = "Served from cache" if cached else f"Solved in {took}"
        box.update(
            label=f"{words}: {summary['status']}, objective {summary['objective']:.1f}",
            state="error" if level == "error" else "complete",
            expanded=False,
        )
        if cached:
            lines.markdown("Same scenario and settings as an earlier solve: plan reused.")
    collect(ss)


if not present and shell.can("solve"):  # viewers read plans, they do not solve
    job = current_job(ss)
    if settings_form(blocked=job is not None):
        if ss.get("problems"):
            st.error("Not solved: the scenario has problems.", icon=":material/error:")
        else:
            job = begin(ss, ss["scenario"], ss.pop("pending_label", None) or None)
    if ss.get("problems"):
        st.warning(
            "Plan solves only a scenario without problems: fix the ones below (or undo "
            "the edit), then press Solve. The other pages show the last valid version.",
            icon=":material/block:",
        )
        show_problems(state.problems_for(ss, None))
        show_problems_elsewhere(ss, "Plan")
    if job is not None:
        show_solve(job)
    if ss.get("solve_error"):
        st.error(ss.pop("solve_error"))

plans = ss["plans"]
if not plans:
    st.info(
        "No plan yet. Check the settings and press **Solve**: the plan's KPIs, its "
        "time-distance diagram, the time-space network and the timetable appear here.",
        icon=":material/info:",
    )
else:
    newest_first = list(reversed(plans))
    plan = newest_first[0]
    if len(plans) > 1 and not present:
        pid = st.selectbox(
            "Show plan",
            [p["id"] for p in newest_first],
            format_func={p["id"]: f"{p['label']} · {p['solved_at']}" for p in plans}.get,
            key=f"plan_view_{plans[-1]['id']}",
        )
        plan = state.plan_by_id(ss, pid)
    sc = scenario_of(plan["scenario_json"])
    schedule, trains, summary = plan["schedule"], plan["trains"], plan["summary"]
    violations = (summary.get("validation") or {}).get("violations") or []

    st.subheader(plan["label"])
    earlier = [p for p in plans if p["id"] < plan["id"]]
    notes = []
    if earlier:
        diff = scenario_diff(
            scenario_of(earlier[-1]["scenario_json"]).model_dump(by_alias=True),
            sc.model_dump(by_alias=True),
            shift,
        )
        if diff:
            notes.append(
                f"Changed since {earlier[-1]['label'].split(' ')[0]}: "
                + "; ".join(diff[:8])
                + (f"; … ({len(diff) - 8} more)" if len(diff) > 8 else "")
            )
    if plan["scenario_json"] != ss["scenario"].to_json() and not present:
        notes.append("The scenario has been edited since this plan was solved: solve again.")
    for note in notes:
        st.caption(note)
    # a manager's slide says whether the plan is checked, not how the solver did
    level, text = (plain_verdict if present else verdict)(summary)
    getattr(st, level)(text)

    kpis = plan_kpis(sc, schedule, trains)
    operation, solver = plan_metrics(kpis, summary)
    per_row = 7
    # the operation, then the solver's account (not on a manager's slide)
    for group in (operation,) if present else (operation, solver):
        for i in range(0, len(group), per_row):
            cols = st.columns(per_row)
            for col, (label, value, hint) in zip(cols, group[i : i + per_row], strict=False):
                col.metric(label, value, help=hint)

    left, right = st.columns([3, 2])
    with left:
        per_train = train_status_table(trains, kpis, shift)
        names = {
            "train": "Train",
            "status": "Status",
            "departs": "Departs",
            "late_min": "Late (min)",
            "finishes": "Finishes",
            "waiting_min": "Waiting (min)",
        }
        if present:
            shown = per_train.rename(columns=names)
            st.table(
                shown.style.format({"Waiting (min)": "{:.0f}", "Late (min)": "{:.0f}"}),
                hide_index=True,
            )
        else:
            most = max(1.0, float(per_train[["waiting_min", "late_min"]].max().max() or 0))
            st.dataframe(
                per_train,
                hide_index=True,
                column_config={
                    **names,
                    "late_min": st.column_config.ProgressColumn(
                        names["late_min"], format="%.0f", min_value=0, max_value=most
                    ),
                    "waiting_min": st.column_config.ProgressColumn(
                        names["waiting_min"], format="%.0f", min_value=0, max_value=most
                    ),
                },
            )
    with right:
        st.markdown("\n".join(f"- {line}" for line in plan_highlights(kpis, trains, shift)))
        if violations:
            st.markdown("**Validator findings** (red crosses in the diagram):")
            st.markdown(
                "\n".join(
                    f"- **{v['kind']}** {fmt_time(v['start_min'], shift)}: {v['message']}"
                    for v in violations
                )
            )

    # --- the diagrams -------------------------------------------------------------
    height = figure_height(present)
    routes = route_options(sc)
    route = None
    st.subheader("Time-distance diagram")
    if len(routes) > 1:
        key = f"route_{plan['id']}"
        if present:  # no controls on a slide: the route chosen before, if any
            route = routes.get(ss.get(f"chosen_{key}"), None)
        else:
            pick, _ = st.columns([1, 2])
            choice = pick.selectbox(
                "Route",
                list(routes),
                key=key,
                help="The network branches: draw all places by km, or one route end to end.",
            )
            ss[f"chosen_{key}"] = choice
            route = routes[choice]
    viol = tuple(tuple(sorted(v.items())) for v in violations)
    args = dict(violations=viol, shift_start=shift, presentation=present)
    td = plan_figure("time_distance", plan["scenario_json"], schedule, route=route, **args)
    st.plotly_chart(sized(td, height), key="time_distance", config={"displaylogo": False})
    st.caption(
        "Each line is a train, named where each trip starts: steep where it runs, flat "
        "where it stands. A run on a passing loop is drawn in the loop's panel under the "
        "main line. Thick bars: loading at a load-out; pale bands: waiting; hatched red "
        "blocks: possessions, on the track they close; red crosses: validator findings."
    )

    if not present:  # the model's own view: not for a manager's slides
        st.subheader("Time-space network")
        ts = plan_figure(
            "time_space", plan["scenario_json"], schedule, shift_start=shift, presentation=present
        )
        st.plotly_chart(sized(ts, height), key="time_space", config={"displaylogo": False})
        st.caption(
            f"The model's view, as in the paper: each row a place, each column a time step "
            f"({sc.time_step_min:g} min, from {shift:%H:%M}); grey arcs are every move "
            "the model could choose, coloured ones the moves each train makes."
        )

    st.subheader("Occupation by resource")
    gantt = plan_figure("gantt", plan["scenario_json"], schedule, shift_start=shift)
    st.plotly_chart(
        sized(gantt, max(360, height - 120), presentation=present),
        key="gantt",
        config={"displaylogo": False},
    )

    st.subheader("Timetable")
    table = timetable(schedule, shift)
    ids = list(dict.fromkeys(table["train"]))
    pick = None
    if not present:
        pick = st.segmented_control(
            "Train", ["All trains", *ids], default="All trains", key=f"tt_{plan['id']}"
        )
    if pick and pick != "All trains":
        table = table[table["train"] == pick]
    st.dataframe(
        table[
            ["train", "activity", "resource", "from_node", "to_node", "start", "end"]
            + ["duration_min"]
        ],
        hide_index=True,
        column_config={
            "train": "Train",
            "activity": "Activity",
            "resource": "On",
            "from_node": "From",
            "to_node": "To",
            "start": "Start",
            "end": "End",
            "duration_min": st.column_config.NumberColumn("Minutes", format="%g"),
        },
    )

    if not present:
        st.subheader("Downloads")
        d = st.columns(4)
        tag = f"plan{plan['id']}"
        d[0].download_button(
            "Schedule (CSV)",
            schedule_csv_bytes(schedule),
            file_name=f"schedule_{tag}.csv",
            mime="text/csv",
            icon=":material/table:",
            on_click="ignore",
            key="dl_csv",
        )
        try:
            workbook = excel_cached(plan["scenario_json"], schedule, trains, summary, shift)
        except Exception as exc:  # an export problem must not take the page down
            d[1].warning(f"No timetable workbook: {exc}")
        else:
            d[1].download_button(
                "Timetable (Excel)",
                workbook,
                file_name=f"timetable_{tag}.xlsx",
                mime="application/vnd.openxmlformats-officedocument.spreadsheetml.sheet",
                icon=":material/grid_on:",
                on_click="ignore",
                key="dl_xlsx",
            )
        figures = {
            "Time-distance diagram": ("time_distance", td),
            "Time-space network": ("time_space", ts),
            "Occupation by resource": ("gantt", gantt),
            "Network map": ("map", plan_figure("map", plan["scenario_json"], schedule)),
        }
        st.markdown("**Figures** — standalone HTML (interactive, works offline) or PNG for slides")
        pngs = ss.setdefault("pngs", {})
        for title, (kind, fig) in figures.items():
            row = st.columns([2, 1, 1, 3], vertical_alignment="center")
            row[0].markdown(title)
            row[1].download_button(
                "HTML",
                lambda fig=fig: figure_html_bytes(fig),
                file_name=f"{kind}_{tag}.html",
                mime="text/html",
                icon=":material/code:",
                on_click="ignore",
                key=f"dl_html_{kind}",
            )
            png_key = f"{tag}_{kind}_{route}"
            if png_key in pngs:
                row[2].download_button(
                    "PNG",
                    pngs[png_key],
                    file_name=f"{kind}_{tag}.png",
                    mime="image/png",
                    icon=":material/image:",
                    on_click="ignore",
                    key=f"dl_png_{kind}",
                )
            elif row[2].button("Prepare PNG", key=f"prep_png_{kind}", icon=":material/image:"):
                with row[3], st.spinner("Rendering the PNG (a few seconds) …"):
                    try:
                        pngs[png_key] = png_cached(sized(fig, 900).to_json(), 1600, 900)
                        for old in list(pngs)[:-8]:  # keep the session small
                            del pngs[old]
                    except Exception as exc:  # no browser for kaleido, say
                        row[3].error(f"PNG export failed: {exc}")
                    else:
                        st.rerun()

shell.end()
