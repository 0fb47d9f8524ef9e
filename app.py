"""MinePlan dispatcher dashboard: the entry point, its frame and its navigation.

Run with `make run` (or `.venv/bin/streamlit run app.py`). The pages live in
`pages/`; each lays out one view and calls `mineplan_core`, sharing the user's
session through `mineplan_core.ui.state`. This script draws what every page shares
(`mineplan_core.ui.shell`): the page config, sign-in and CSS before the page, the
sidebar after it (a page Streamlit runs on its own draws them itself, see `shell`).
Served to a team (`make serve`), it signs the user in first and lists only the pages
their role may use (`mineplan_core.ui.auth`).
"""

import streamlit as st

from mineplan_core.store.access import AccessDenied
from mineplan_core.ui import auth, shell
from mineplan_core.ui.text import md

ss = shell.frame()  # served: sign in first (a sign-in screen and stop)
pages = [
    st.Page(
        "pages/0_Scenario.py",
        title="Scenario",
        icon=":material/map:",
        url_path="scenario",
        default=True,
    ),
    st.Page("pages/1_Network.py", title="Network", icon=":material/linear_scale:"),
    st.Page("pages/2_Trains.py", title="Trains", icon=":material/train:"),
    st.Page("pages/3_Plan.py", title="Plan", icon=":material/timeline:"),
    st.Page("pages/4_Compare.py", title="Compare", icon=":material/compare_arrows:"),
]
if auth.can("run_live"):  # only the pages the user's role may use
    pages.append(st.Page("pages/5_Live.py", title="Live", icon=":material/sensors:"))
pages.append(st.Page("pages/6_Experiments.py", title="Experiments", icon=":material/science:"))
if auth.can("audit"):
    pages.append(st.Page("pages/7_Audit.py", title="Audit", icon=":material/policy:"))

# presentation mode hides the sidebar, so the pages are listed along the top then
position = "top" if ss["presentation"] else "sidebar"
try:
    with shell.framing():
        st.navigation(pages, position=position).run()
    shell.sidebar()  # after the page: it may change the scenario the sidebar sums up
except AccessDenied as exc:  # the core refused (a role changed since the page was drawn)
    st.error(md(exc), icon=":material/lock:")
