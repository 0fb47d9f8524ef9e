"""Scenario (home): choose a bundled, generated or uploaded scenario; see its network."""

import streamlit as st

from mineplan_core.model.generate import departure_span, generate_scenario
from mineplan_core.model.limits import LimitError, check_size
from mineplan_core.model.scenario import ScenarioError, load_scenario, parse_scenario
from mineplan_core.plots import network_map_figure
from mineplan_core.results.kpis import fmt_time
from mineplan_core.ui import shell, state
from mineplan_core.ui.describe import plural, scenario_size, train_lines
from mineplan_core.ui.present import figure_height, sized
from mineplan_core.ui.text import md

MAX_SHOWN_PROBLEMS = 30  # of an upload's problems: the rest are counted
MAX_SHOWN_NAME = 120  # characters of an uploaded file's name

ss = shell.start()
present = ss["presentation"]
shift = state.shift_start(ss)

st.title("Plan the next shift")
if not present:
    st.caption(
        "1 · pick a scenario here → 2 · check the **Network** and **Trains** → "
        "3 · **Plan**: solve and read the diagrams → 4 · **Compare** what-ifs."
    )


def load_bundled() -> None:
    label = ss["bundled_choice"]
    state.load(ss, load_scenario(state.bundled()[label]), f"Bundled: {label}")
    ss["flash"] = f"Loaded {label}."


def load_generated() -> None:
    try:
        n, hours, step = int(ss["gen_trains"]), float(ss["gen_hours"]), float(ss["gen_step"])
        s = generate_scenario(
            n,
            hours,
            step,
            int(ss["gen_loops"]),
            int(ss["gen_loadouts"]),
            int(ss["gen_seed"]),
            name=f"Generated: {plural(n, 'train')}, {hours:g} h, {step:g}-min steps",
            spread=bool(ss.get("gen_spread", True)),
        )
    except (ValueError, ScenarioError) as exc:
        ss["flash_error"] = f"Cannot generate that scenario: {exc}"
    else:
        state.load(ss, s, "Generated")
        first, last = departure_span(s)
        shift = state.shift_start(ss)
        ss["flash"] = (
            f"Loaded {s.name}: departures from {fmt_time(first, shift)} to {fmt_time(last, shift)}."
        )


def upload_key() -> str:
    return f"upload_{ss.get('upload_rev', 0)}"


def load_upload() -> None:
    key = upload_key()
    file = ss.get(key)
    ss["upload_problems"] = None
    if file is None:
        return
    # a fresh uploader next run: this one's file (valid or not) is then released by
    # Streamlit instead of staying in the session's memory
    ss["upload_rev"] = ss.get("upload_rev", 0) + 1
    name = file.name[:MAX_SHOWN_NAME]
    try:
        check_size(file.size)  # before reading it (Streamlit's own cap is the backstop)
        s = parse_scenario(file.getvalue().decode("utf-8", errors="replace"))
    except (LimitError, ScenarioError) as exc:
        shown = exc.problems[:MAX_SHOWN_PROBLEMS]
        if len(exc.problems) > len(shown):
            shown.append(f"… and {len(exc.problems) - len(shown)} more")
        ss["upload_problems"] = (name, shown)
    else:
        state.load(ss, s, f"Uploaded: {name}")
        ss["flash"] = f"Loaded {name}."
    del file


if not present and shell.can("edit"):  # viewers read the current scenario only
    bundled, generated, uploaded = st.tabs(
        ["Bundled scenarios", "Generate a scenario", "Upload a scenario file"]
    )
    with bundled:
        c1, c2 = st.columns([3, 1], vertical_alignment="bottom")
        c1.selectbox("Scenario", list(state.bundled()), key="bundled_choice")
        c2.button(
            "Load", type="primary", key="load_bundled", width="stretch", on_click=load_bundled
        )
    with generated, st.form("generate", border=False):
        c = st.columns(6)
        c[0].number_input("Trains", 1, 60, 6, key="gen_trains")
        c[1].number_input("Hours", 0.5, 24.0, 4.0, step=0.5, key="gen_hours")
        c[2].number_input("Step (min)", 0.5, 30.0, 1.0, step=0.5, key="gen_step")
        c[3].number_input("Passing loops", 0, 12, 3, key="gen_loops")
        c[4].number_input("Load-outs", 1, 8, 2, key="gen_loadouts")
        c[5].number_input("Seed", 0, 10_000, 0, key="gen_seed")
        st.checkbox(
            "Spread the departures over the whole shift",
            value=True,
            key="gen_spread",
            help="Off: a departure at most every 15 min over the first half of the shift "
            "(a busy start); on: spaced so that the last train still finishes its trip.",
        )
        st.form_submit_button("Generate", type="primary", on_click=load_generated)
    with uploaded:
        st.file_uploader(
            "Scenario JSON",
            type=["json"],
            key=upload_key(),
            on_change=load_upload,
            help="The same format as `data/*.json`; problems are listed field by field.",
        )
        if ss.get("upload_problems"):
            name, problems = ss["upload_problems"]
            st.error(
                f"**{md(name)}** is not a valid scenario; the current one is unchanged.\n\n"
                + "\n".join(f"- {md(p)}" for p in problems)
            )
    if ss.get("flash"):
        st.success(md(ss.pop("flash")), icon=":material/check:")
    if ss.get("flash_error"):
        st.error(md(ss.pop("flash_error")))

scenario = ss["scenario"]
size = scenario_size(scenario)
st.subheader(md(scenario.name))
st.caption(f"Source: {md(ss['source'])}")
m = st.columns(6)
m[0].metric("Nodes", size["nodes"], help="Stations, junctions and load-outs")
m[1].metric("Links", size["links"], help=f"{size['sidings']} of them sidings")
m[2].metric("Trains", size["trains"])
m[3].metric("Horizon", f"{size['horizon_min']:g} min")
m[4].metric("Time steps", size["steps"], help=f"{size['time_step_min']:g} min each")
m[5].metric("Possessions", size["possessions"], help="Links closed for maintenance")

fig = network_map_figure(scenario)
st.plotly_chart(
    sized(fig, figure_height(present, "map"), presentation=present),
    key="map",
    config={"displaylogo": False},
)

left, right = st.columns([2, 1])
with left:
    st.markdown("**Trains**")
    lines = train_lines(scenario, shift)
    st.markdown("\n".join(f"- {md(line)}" for line in lines) or "_No trains yet._")
with right:
    if ss.get("problems"):
        st.warning(
            "Your edits on the Network or Trains page have problems; this page and the "
            "download show the last valid version."
        )
    if not present:
        st.download_button(
            "Download scenario JSON",
            scenario.to_json,  # made on click: no lingering /media file
            file_name=f"{scenario.name.replace(' ', '_')}.json",
            mime="application/json",
            icon=":material/download:",
            on_click="ignore",
            key="download_scenario",
        )

shell.end()
