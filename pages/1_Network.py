"""Network: edit nodes, links and possessions; every edit is validated as it is made."""

import streamlit as st

from mineplan_core.plots import network_map_figure
from mineplan_core.ui import shell, state
from mineplan_core.ui.editors import (
    class_columns,
    class_link_columns,
    link_columns,
    node_columns,
    possession_columns,
    show_problems,
    show_problems_elsewhere,
    table_editor,
)
from mineplan_core.ui.present import figure_height, sized
from mineplan_core.ui.tables import clock_ok, to_clock

ss = shell.start()
present = ss["presentation"]
shift = state.shift_start(ss)
clock = clock_ok(ss["meta"].get("horizon_min"))

st.title("Network")
if not present and shell.can("edit"):
    st.caption(
        "Edit a cell and the scenario is checked at once: a problem names its table, row "
        "and column, your other edits stay, and solving uses the last valid version. "
        "Add a row at the bottom of a table; select rows and press Delete to remove them."
    )
general = st.container()  # filled last: edits below may change it
map_slot = st.empty()


def ids(name: str) -> list[str]:
    return [str(x) for x in ss["tables"][name]["id"].dropna()]


tables = ss["tables"]
if present or not shell.can("edit"):  # read-only tables: slides, or a viewer
    node_ids, link_ids = ids("nodes"), ids("links")
    left, right = st.columns(2)
    left.subheader("Nodes")
    left.dataframe(tables["nodes"], hide_index=True, column_config=node_columns())
    right.subheader("Links")
    right.dataframe(tables["links"], hide_index=True, column_config=link_columns(node_ids))
    if len(tables["possessions"]):
        st.subheader("Possessions")
        st.dataframe(
            to_clock("possessions", tables["possessions"], shift)
            if clock
            else tables["possessions"],
            hide_index=True,
            column_config=possession_columns(link_ids, clock),
        )
    if len(tables["classes"]):
        left, right = st.columns(2)
        left.subheader("Classes")
        left.dataframe(tables["classes"], hide_index=True, column_config=class_columns())
        right.subheader("Class run times")
        right.dataframe(
            tables["class_links"],
            hide_index=True,
            column_config=class_link_columns(ids("classes"), link_ids),
        )
else:
    st.subheader("Nodes")
    table_editor(ss, "nodes", node_columns())
    st.subheader("Links")
    table_editor(ss, "links", link_columns(ids("nodes")))
    st.subheader("Train classes")
    st.caption(
        "A class runs each link in the link's time × its run factor, or in its own run "
        "time where the class run times name the link; it loads in the loading time × "
        "its loading factor; its trains' delay counts × its delay weight. Give a train "
        "its class on the Trains page; a train without one runs at the links' times."
    )
    left, right = st.columns([1, 1])
    with left:
        st.markdown("**Classes**")
        table_editor(ss, "classes", class_columns())
    with right:
        st.markdown("**Class run times**")
        table_editor(ss, "class_links", class_link_columns(ids("classes"), ids("links")))
    st.subheader("Possessions")
    st.caption(
        "Links closed for maintenance: no train may be on the link from the first time "
        "until the second" + (f" (clock times; the shift starts {shift:%H:%M})." if clock else ".")
    )
    table_editor(
        ss, "possessions", possession_columns(ids("links"), clock), shift=shift, clock=clock
    )

with general:
    show_problems(state.problems_for(ss, None))
    if not present:
        show_problems_elsewhere(ss, "Network")
map_slot.plotly_chart(
    sized(network_map_figure(ss["scenario"]), figure_height(present, "map"), presentation=present),
    key="network_map",
    config={"displaylogo": False},
)

shell.end()
