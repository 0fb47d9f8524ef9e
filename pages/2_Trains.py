"""Trains: the train list (departure as a clock time) and a "fill a shift" helper."""

import pandas as pd
import streamlit as st

from mineplan_core.ui import shell, state
from mineplan_core.ui.editors import (
    show_problems,
    show_problems_elsewhere,
    table_editor,
    train_columns,
)
from mineplan_core.ui.fill import fill_shift
from mineplan_core.ui.tables import clock_ok, minutes_of, to_clock
from mineplan_core.ui.text import md

# the page header of every editing page, parallel by design: each page is its own script
ss = shell.start()
present = ss["presentation"]
shift = state.shift_start(ss)
clock = clock_ok(ss["meta"].get("horizon_min"))

st.title("Trains")
nodes = ss["tables"]["nodes"]
starts = [str(n) for n, k in zip(nodes["id"], nodes["kind"], strict=True) if k != "junction"]
stations = [str(n) for n, k in zip(nodes["id"], nodes["kind"], strict=True) if k == "station"]
loadouts = [str(n) for n, k in zip(nodes["id"], nodes["kind"], strict=True) if k == "loadout"]
classes = [str(c) for c in ss["tables"]["classes"]["id"].dropna()]


def fill() -> None:
    """Create the shift's trains from the helper's inputs (a button callback)."""
    first = minutes_of(ss["fill_first"], shift) if clock else float(ss["fill_first_min"])
    try:
        new = fill_shift(
            int(ss["fill_n"]),
            float(ss["fill_interval"]),
            first,
            list(ss["fill_depots"]),
            list(ss["fill_loadouts"]),
            int(ss["fill_cycles"]),
            existing_ids=[]
            if ss["fill_replace"]
            else [str(x) for x in ss["tables"]["trains"]["id"].dropna()],
        )
    except ValueError as exc:
        ss["fill_error"] = f"Cannot fill the shift: {exc}."
        return
    old = ss["tables"]["trains"]
    table = new if ss["fill_replace"] or old.empty else pd.concat([old, new], ignore_index=True)
    state.replace_table(ss, "trains", table)
    ss["fill_done"] = f"Created {len(new)} trains."


if present or not shell.can("edit"):  # read-only table: slides, or a viewer
    table = ss["tables"]["trains"]
    st.dataframe(
        to_clock("trains", table, shift) if clock else table,
        hide_index=True,
        column_config=train_columns(starts, clock, classes),
    )
else:
    st.caption(
        "Each train starts at its departure place no earlier than its departure time and "
        "visits its stops in order; a stop may hold it, e.g. "
        + ("'B (after 09:30, dwell 5)'. " if clock else "'B (after 210, dwell 5)'. ")
        + (f"Times are clock times; the shift starts at {shift:%H:%M} (sidebar). " if clock else "")
        + "Add a row at the bottom; select rows and press Delete to remove them."
    )
    show_problems(state.problems_for(ss, None))
    show_problems_elsewhere(ss, "Trains")
    table_editor(
        ss,
        "trains",
        train_columns(starts, clock, classes),
        shift=shift,
        clock=clock,
        fit=True,
    )

    with st.expander("Fill a shift: create trains cycling at a fixed interval", expanded=False):
        with st.form("fill_shift", border=False):
            c = st.columns(4)
            c[0].number_input("Number of trains", 1, 100, 6, key="fill_n")
            c[1].number_input("Every (min)", 0.0, 600.0, 15.0, step=5.0, key="fill_interval")
            if clock:
                c[2].time_input("First departure", value=shift.time(), key="fill_first", step=300)
            else:
                c[2].number_input("First departure (min)", 0.0, value=0.0, key="fill_first_min")
            c[3].number_input("Cycles per train", 1, 20, 1, key="fill_cycles")
            d = st.columns([2, 2, 1], vertical_alignment="bottom")
            d[0].multiselect(
                "Depots (taken in turn)", stations, default=stations[:1], key="fill_depots"
            )
            d[1].multiselect(
                "Load-outs (taken in turn)", loadouts, default=loadouts, key="fill_loadouts"
            )
            d[2].checkbox("Replace the current trains", value=True, key="fill_replace")
            st.form_submit_button("Create trains", type="primary", on_click=fill)
        if ss.get("fill_error"):
            st.error(md(ss.pop("fill_error")))
        if ss.get("fill_done"):
            st.success(md(ss.pop("fill_done")), icon=":material/check:")

shell.end()
