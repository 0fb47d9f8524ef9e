"""MinePlan dispatcher dashboard: the entry point and its navigation.

Run with `make run` (or `.venv/bin/streamlit run app.py`). The pages live in
`pages/`; each lays out one view and calls `mineplan_core`, sharing the user's
session through `mineplan_core.ui.state` (set up by `mineplan_core.ui.shell`).
Served to a team (`make serve`), it signs the user in first and lists only the pages
their role may use (`mineplan_core.ui.auth`).
"""

from pathlib import Path

import streamlit as st

from mineplan_core.store.access import AccessDenied
from mineplan_core.ui import auth, state

PAGES = Path(__file__).resolve().parent / "pages"
NEEDS = {"Live": "run_live", "Audit": "audit"}  # every other page: "view" (every role)

auth.gate()  # served: sign in first (a sign-in screen and stop); single user: the OS user
state.init(st.session_state)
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
# pages other teams add: listed once their files exist
for pattern, title, icon in (
    ("*Live*.py", "Live", ":material/sensors:"),
    ("*Experiment*.py", "Experiments", ":material/science:"),
    ("*Audit*.py", "Audit", ":material/policy:"),
):
    for path in sorted(PAGES.glob(pattern))[:1]:
        if auth.can(NEEDS.get(title, "view")):  # only the pages the user's role may use
            pages.append(st.Page(f"pages/{path.name}", title=title, icon=icon))

# presentation mode hides the sidebar, so the pages are listed along the top then
position = "top" if st.session_state["presentation"] else "sidebar"
try:
    st.navigation(pages, position=position).run()
except AccessDenied as exc:  # the core refused (a role changed since the page was drawn)
    st.error(str(exc), icon=":material/lock:")
