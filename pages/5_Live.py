"""Live: replay a shift with a clock, re-planning every cycle; inject delays, close links, pin."""

from datetime import timedelta

import streamlit as st

from mineplan_core.model.generate import generate_scenario
from mineplan_core.online import OnlineSettings, PinDeparture, PinMeet, ReplaySession, find_meets
from mineplan_core.online.publish.authority import (
    authorities_document,
    movement_authorities,
    publish_authorities,
)
from mineplan_core.online.publish.explain import why_waits
from mineplan_core.plots.live import cycle_figure, live_figure
from mineplan_core.results.kpis import fmt_time
from mineplan_core.results.writers import json_text
from mineplan_core.ui import shell, state
from mineplan_core.ui.describe import plural
from mineplan_core.ui.live import (
    authorities_view,
    closure_note,
    cycles_view,
    minutes_into_shift,
    pin_words,
    trains_headline,
    why_table,
)
from mineplan_core.ui.present import figure_height, sized
from mineplan_core.ui.text import md

ss = shell.start(need="run_live")  # dispatchers (and admins) only
LIVE_DEFAULTS = dict(
    source="Generated shift", trains=8, hours=6.0, seed=1, cycle=5.0, lookahead=120.0, budget=5.0
)
present = ss["presentation"]
shift = state.shift_start(ss)

st.title("Live")
st.caption(
    "A shift replayed minute by minute: every cycle the planner takes the railway as it is, "
    "re-plans the lookahead from the last plan and publishes; the simulator executes it while "
    "things go wrong. Executed movements are solid, the published plan dashed."
)


def new_session() -> None:
    """Start a replay from the settings form."""
    f = ss["live_form"]
    if f["source"] == "Generated shift":
        scenario = generate_scenario(
            trains=f["trains"], hours=f["hours"], step_min=1, loops=3, loadouts=2, seed=f["seed"]
        )
    else:
        scenario = ss["scenario"]
    settings = OnlineSettings(
        cycle_min=f["cycle"], lookahead_min=f["lookahead"], budget_s=f["budget"]
    )
    ss["live"] = ReplaySession(scenario, settings)
    ss["live_closures"] = []  # the closure notes of this shift


# the form starts from the shift on screen (Streamlit forgets a widget's value when the
# user visits another page, and the form showed 8 trains / 6 h beside a 30-train run)
was = {**LIVE_DEFAULTS, **ss.get("live_form", {})}
if not present:  # a slide shows the shift, not its settings
    with st.form("live_settings", border=True):
        c = st.columns([1.6, 0.8, 0.8, 0.8, 0.9, 0.9, 0.9])
        sources = ["Generated shift", "Current scenario"]
        source = c[0].radio(
            "Shift", sources, index=sources.index(was["source"]), horizontal=True,
            key="live_source",
        )  # fmt: skip
        trains = c[1].number_input("Trains", 1, 30, was["trains"], key="live_trains")
        hours = c[2].number_input("Hours", 1.0, 24.0, was["hours"], step=1.0, key="live_hours")
        seed = c[3].number_input("Seed", 0, 999, was["seed"], key="live_seed")
        cycle = c[4].number_input(
            "Cycle (min)", 1.0, 60.0, was["cycle"], step=1.0, key="live_cycle"
        )
        lookahead = c[5].number_input("Lookahead (min)", 10.0, 600.0, was["lookahead"], step=10.0)
        budget = c[6].number_input(
            "Budget (s)", 0.5, 60.0, was["budget"], step=0.5, key="live_budget"
        )
        submitted = st.form_submit_button("Start the shift", type="primary")
else:
    submitted = False
if submitted:
    ss["live_form"] = dict(
        source=source, trains=int(trains), hours=float(hours), seed=int(seed),
        cycle=float(cycle), lookahead=float(lookahead), budget=float(budget),
    )  # fmt: skip
    new_session()

session: ReplaySession | None = ss.get("live")
if session is None:
    if present:
        st.info("No shift is running: leave presentation mode to start one.")
    else:
        st.info("Choose a shift and press **Start the shift**.")
    shell.stop()
session.wait()  # a click mid-cycle reruns the page at once: the cycle ends first

scenario = session.scenario
g = scenario.time_step_min

# ---- the clock and its buttons ---------------------------------------------------------
run = st.columns([1, 1, 1, 1, 2])
steps = 0
if run[0].button("Next cycle", disabled=session.done, icon=":material/skip_next:"):
    steps = 1
if run[1].button("Run 6 cycles", disabled=session.done, icon=":material/fast_forward:"):
    steps = 6
if run[2].button("Run to the end", disabled=session.done, icon=":material/last_page:"):
    steps = 10_000
stopped = run[3].button(
    "Stop",
    disabled=session.done,
    icon=":material/stop:",
    help="Stops a run of cycles once the cycle in progress is done.",
)
notice = st.empty()
if stopped:
    notice.info(
        f"Stopped at {fmt_time(session.now * g, shift)} after "
        f"{plural(len(session.records), 'cycle')}.",
        icon=":material/stop_circle:",
    )
kpi_slot, chart_slot, cycles_slot = st.empty(), st.empty(), st.empty()


def closures_drawn() -> list[tuple[str, float, float]]:
    """The links closed on this page, as they happened (a closure waits for the trains
    authorised over it), and as asked for while they have not started yet."""
    happened = list(session.sim.closures)
    ends = {(link, b) for link, _, b in happened}
    asked = [
        (n.link, n.from_min, n.until_min)
        for n in ss.get("live_closures", [])
        if (n.link, n.until_min) not in ends
    ]
    return happened + asked


def draw() -> None:
    """The clock, the KPIs and the two charts of the session as it is now."""
    now_min = session.now * g
    executed = session.sim.executed()
    trains_table = session.sim.trains_table()
    last = session.records[-1] if session.records else None
    loads = int(((executed["activity"] == "load") & (executed["end_min"] <= now_min)).sum())
    with kpi_slot.container():
        k = st.columns(6)
        k[0].metric("Now", fmt_time(now_min, shift))
        k[1].metric("Cycles", len(session.records))
        k[2].metric("Loads done", loads)
        k[3].metric("Trains home", int((trains_table["status"] == "completed").sum()))
        never = session.never_departed()  # already due, not yet left
        k[4].metric("Never departed", len(never), help="Trains already due that have not left.")
        k[5].metric("Last solve", f"{last.solve_s:.2f} s" if last else "–")
    fig = live_figure(
        scenario, executed, session.published, now_min, shift_start=shift, presentation=present,
        ahead_min=session.settings.lookahead_min, closures=closures_drawn(),
    )  # fmt: skip
    chart_slot.plotly_chart(
        sized(fig, figure_height(present)), key=f"live_td_{len(session.records)}",
        config={"displaylogo": False},
    )  # fmt: skip
    cycles = session.cycles_table()
    if not cycles.empty:
        cycles_slot.plotly_chart(
            cycle_figure(cycles, present, shift), key=f"live_cycles_{len(session.records)}"
        )


draw()
if steps:  # the page follows every cycle; Stop (a rerun) ends the run between cycles
    for i in range(steps):
        if session.done:
            break
        notice.info(
            f"Re-planning cycle {len(session.records) + 1} at "
            f"{fmt_time(session.now * g, shift)}"
            + (f" ({i + 1} of {steps})" if steps < 10_000 else " (to the end of the shift)")
            + " … press **Stop** to stop after it.",
            icon=":material/autorenew:",
        )
        session.step()
        draw()
    st.rerun()  # everything below follows the new state

now_min = session.now * g
last = session.records[-1] if session.records else None
if session.done:
    summary = session.summary()
    report = summary["executed_validation"]
    if report["ok"]:
        st.success("Shift over: the executed timetable is conflict-free.", icon=":material/check:")
    else:
        st.error(f"Shift over: {len(report['violations'])} conflicts in the executed timetable.")
    st.text(trains_headline(summary, len(scenario.trains)))

# ---- disturbances and pins (nothing left to disturb or pin once the shift is over) -------
if not session.done:
    with st.expander("Make something go wrong now", icon=":material/warning:"):
        d = st.columns([1, 1, 1, 0.2, 1, 1, 1])
        who = d[0].selectbox("Train", [t.id for t in scenario.trains], key="live_delay_train")
        late = d[1].number_input("Minutes", 1.0, 120.0, 10.0, step=1.0, key="live_delay_min")
        if d[2].button("Delay the train"):
            session.delay(who, late)
            st.toast(f"{md(who)} held {late:g} min from {fmt_time(now_min, shift)}")
        link = d[4].selectbox("Link", [x.id for x in scenario.links], key="live_close_link")
        closed = d[5].number_input("Minutes", 5.0, 480.0, 30.0, step=5.0, key="live_close_min")
        if d[6].button("Close the link"):
            note = closure_note(session.sim.executed(), link, now_min, closed)
            session.close_link(link, closed)
            ss["live_closures"] = [*ss.get("live_closures", []), note]
            st.rerun()  # the chart draws the closure
        st.caption("The next cycle learns of it and re-plans.")
    for note in ss.get("live_closures", []):
        if note.until_min > now_min:  # as text: link and train ids are the user's strings
            with st.container(border=True):
                st.text(f"⛔ {note.sentence(shift)}")

planned = session.published
if not session.done:
    with st.expander(f"Pins ({len(session.pins)})", icon=":material/push_pin:"):
        meets = find_meets(scenario, planned)
        meets = meets[(meets["kind"] == "section") & (meets["end_min"] > now_min)]
        p = st.columns([2, 1, 0.2, 1, 1, 1, 1])
        labels = {
            i: f"{r.train_a} × {r.train_b} on {r.place} at {fmt_time(r.start_min, shift)}"
            for i, r in meets.iterrows()
        }
        pick = p[0].selectbox("Meet in the plan", list(labels), format_func=labels.get)
        if p[1].button("Pin this meet", disabled=pick is None):
            r = meets.loc[pick]
            at = max(now_min + g, float(r.start_min))
            session.pins.append(
                PinMeet(train_a=r.train_a, train_b=r.train_b, link=r.place, at_min=at)
            )
            st.rerun()  # the expander's count includes it
        t_pin = p[3].selectbox("Train", [t.id for t in scenario.trains], key="live_pin_train")
        n_pin = p[4].selectbox("Leaves", [n.id for n in scenario.nodes if n.kind != "junction"])
        end = float(scenario.horizon_min)
        default = shift + timedelta(minutes=min(now_min + 10, end))
        clock = p[5].time_input(
            "At", default.time(), step=60, key=f"live_pin_at_{session.now}",
            help=f"A clock time in the shift ({fmt_time(0, shift)} to {fmt_time(end, shift)}).",
        )  # fmt: skip
        m_pin = minutes_into_shift(clock, shift)
        if p[6].button("Pin departure"):
            if m_pin > end:
                st.error(f"At: {clock:%H:%M} is after the shift's end ({fmt_time(end, shift)}).")
            else:
                session.pins.append(PinDeparture(train=t_pin, node=n_pin, at_min=m_pin))
                st.rerun()
        for i, pin in enumerate(list(session.pins)):
            cols = st.columns([5, 1])
            cols[0].text(pin_words(pin, shift))
            if cols[1].button("Remove", key=f"live_unpin_{i}"):
                session.pins.remove(pin)
                st.rerun()
        if last is not None and last.outcome.notes.pins:
            st.warning(md("; ".join(last.outcome.notes.pins)))

# ---- what the plan says, in tables -------------------------------------------------------
why, changes, auth, log = st.tabs(["Why it waits", "Changes", "Movement authorities", "Cycles"])
with why:
    future = planned[planned["end_min"] > now_min]
    st.dataframe(why_table(why_waits(scenario, future), shift), hide_index=True, width="stretch")
with changes:
    if last is None or not last.outcome.changes:
        st.write("No change in the last cycle.")
    else:
        st.dataframe(last.outcome.changes, hide_index=True, width="stretch")
with auth:
    table = movement_authorities(scenario, planned, now_min)
    st.dataframe(authorities_view(table, shift), hide_index=True, width="stretch")
    doc = json_text(authorities_document(table, now_min))
    st.download_button(  # made on click: no lingering /media file
        "Authorities (JSON)", lambda: doc, "authorities.json", "application/json"
    )
    if shell.can("publish") and st.button(
        "Publish to the trains", icon=":material/send:", disabled=table.empty, key="publish"
    ):  # recorded in the store: the authorities, the plan, who and when
        pid = publish_authorities(shell.store(), scenario, planned, now_min)
        st.success(f"Published as #{pid} by {md(shell.user().label)}.", icon=":material/send:")
with log:
    st.dataframe(cycles_view(session.cycles_table(), shift), hide_index=True, width="stretch")

shell.end()
