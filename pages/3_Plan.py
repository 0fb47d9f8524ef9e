"""Plan: solver settings, Solve with live progress, then KPIs, diagrams, timetable, downloads."""

import streamlit as st

from mineplan_core.online.publish.explain import why_waits
from mineplan_core.results.kpis import plan_kpis, timetable
from mineplan_core.ui import shell, state
from mineplan_core.ui.describe import (
    plain_verdict,
    plan_highlights,
    route_options,
    train_status_table,
    verdict,
)
from mineplan_core.ui.editors import show_problems, show_problems_elsewhere
from mineplan_core.ui.live import why_table
from mineplan_core.ui.plan_parts import downloads, show_solve, train_table
from mineplan_core.ui.plan_view import (
    ALL_TRAINS,
    CLASS_COLUMNS,
    TIMETABLE_COLUMNS,
    class_table,
    finding_lines,
    metric_rows,
    per_row,
    plan_label,
    plan_notes,
    timetable_for,
    violations_of,
)
from mineplan_core.ui.present import figure_height, sized
from mineplan_core.ui.settings import settings_form
from mineplan_core.ui.solving import begin, current_job, plan_figure, scenario_of
from mineplan_core.ui.text import md

# the page header (imports, shell, shift), parallel by design to 1_Network's and 2_Trains'
ss = shell.start()
present = ss["presentation"]
shift = state.shift_start(ss)
CHART = {"displaylogo": False}

st.title("Plan")

if not present and shell.can("solve"):  # viewers read plans, they do not solve
    job = current_job(ss)
    if settings_form(ss, blocked=job is not None):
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
        show_solve(ss, job)
    if ss.get("solve_error"):
        st.error(md(ss.pop("solve_error")))

plans = ss["plans"]
if not plans:
    st.info(
        "No plan yet. Check the settings and press **Solve**: the plan's KPIs, its "
        "time-distance diagram, the time-space network and the timetable appear here.",
        icon=":material/info:",
    )
else:
    plan = plans[-1]
    if len(plans) > 1 and not present:
        by_id = {p["id"]: p for p in reversed(plans)}  # newest first
        pid = st.selectbox(
            "Show plan",
            list(by_id),
            format_func=lambda i: plan_label(by_id[i]),
            key=f"plan_view_{plans[-1]['id']}",
        )
        plan = state.plan_by_id(ss, pid)
    sc = scenario_of(plan["scenario_json"])
    schedule, trains, summary = plan["schedule"], plan["trains"], plan["summary"]
    violations = violations_of(plan)

    st.subheader(md(plan["label"]))
    for note in plan_notes(plans, plan, ss["scenario"].to_json(), shift, present):
        st.caption(md(note))
    # a manager's slide says whether the plan is checked, not how the solver did
    level, text = (plain_verdict if present else verdict)(summary)
    getattr(st, level)(text)

    kpis = plan_kpis(sc, schedule, trains)
    for row in metric_rows(kpis, summary, present):
        for col, (label, value, hint) in zip(st.columns(per_row(present)), row, strict=False):
            col.metric(label, value, help=hint)

    left, right = st.columns([3, 2])
    with left:
        train_table(train_status_table(trains, kpis, shift), present)
    with right:
        st.markdown("\n".join(f"- {line}" for line in plan_highlights(kpis, trains, shift)))
        if violations:
            st.markdown("**Validator findings** (red crosses in the diagram):")
            st.markdown("\n".join(finding_lines(violations, shift)))

    by_class = class_table(sc, schedule, trains)
    if by_class is not None:
        st.subheader("By train class")
        # a few rows: a plain table (on a slide too)
        st.table(
            by_class.rename(columns=CLASS_COLUMNS).style.format(
                {
                    CLASS_COLUMNS[c]: "{:g}"
                    for c in ("wait_min", "late_departure_min", "mean_delay_min")
                }
            ),
            hide_index=True,
        )
        st.caption(
            "Each class's trains, those that reached their last stop, their loads, and "
            "the minutes they waited on the way and left late (plain minutes: not "
            "weighted by the class's delay weight or the trains' priorities)."
        )

    st.subheader("Why trains wait")
    waits = why_table(why_waits(sc, schedule), shift)
    if waits.empty:
        st.write("No train waits anywhere in this plan.")
    else:
        st.dataframe(waits, hide_index=True, width="stretch")
        st.caption(
            "Every wait in the plan with what it waits for: a train coming the other way, "
            "the train ahead, another train loading, no room at the next stop, a closed link "
            "— or nothing but the plan's choice (it could leave earlier at the same cost)."
        )

    # --- the diagrams -------------------------------------------------------------
    height = figure_height(present)
    routes = route_options(sc)
    route = None
    st.subheader("Time-distance diagram")
    pick, axis = st.columns([1, 2], vertical_alignment="bottom")
    whole = bool(ss.get("whole_shift", False))
    if not present:  # a slide keeps the choice made before
        whole = axis.toggle(
            "Time axis: the whole shift",
            value=whole,
            key="_whole_shift",
            help="Off: the diagrams end just after the plan's last activity; on: they run "
            "to the end of the shift (the horizon).",
        )
        ss["whole_shift"] = whole
    if len(routes) > 1:
        key = f"route_{plan['id']}"
        if present:  # no controls on a slide: the route chosen before, if any
            route = routes.get(ss.get(f"chosen_{key}"), None)
        else:
            choice = pick.selectbox(
                "Route",
                list(routes),
                key=key,
                help="The network branches: draw all places by km, or one route end to end.",
            )
            ss[f"chosen_{key}"] = choice
            route = routes[choice]
    viol = tuple(tuple(sorted(v.items())) for v in violations)
    args = dict(violations=viol, shift_start=shift, presentation=present, whole_shift=whole)
    td = plan_figure("time_distance", plan["scenario_json"], schedule, route=route, **args)
    st.plotly_chart(sized(td, height), key="time_distance", config=CHART)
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
        st.plotly_chart(sized(ts, height), key="time_space", config=CHART)
        st.caption(
            f"The model's view, as in the paper: each row a place, each column a time step "
            f"({sc.time_step_min:g} min, from {shift:%H:%M}); grey arcs are every move "
            "the model could choose, coloured ones the moves each train makes."
        )

    st.subheader("Occupation by resource")
    gantt = plan_figure(
        "gantt", plan["scenario_json"], schedule, shift_start=shift, whole_shift=whole
    )
    st.plotly_chart(
        sized(gantt, max(360, height - 120), presentation=present), key="gantt", config=CHART
    )

    st.subheader("Timetable")
    table = timetable(schedule, shift)
    pick = None
    if not present:
        ids = list(dict.fromkeys(table["train"]))
        pick = st.segmented_control(  # its options are Markdown: the ids escaped
            "Train", [ALL_TRAINS, *ids], default=ALL_TRAINS, key=f"tt_{plan['id']}", format_func=md
        )
    st.dataframe(
        timetable_for(table, pick),
        hide_index=True,
        column_config={
            **TIMETABLE_COLUMNS,
            "duration_min": st.column_config.NumberColumn(
                TIMETABLE_COLUMNS["duration_min"], format="%g"
            ),
        },
    )

    if not present:
        figures = {
            "Time-distance diagram": ("time_distance", td),
            "Time-space network": ("time_space", ts),
            "Occupation by resource": ("gantt", gantt),
            "Network map": ("map", plan_figure("map", plan["scenario_json"], schedule)),
        }
        downloads(ss, plan, shift, figures, route)

shell.end()
