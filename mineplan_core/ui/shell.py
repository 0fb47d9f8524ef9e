"""What every dashboard page shares: the frame (page config, sign-in, session, CSS)
and the sidebar.

`app.py` draws both around `st.navigation`: `frame()` before the page, `sidebar()`
after it (the page may change the scenario, e.g. an edit or a load, that the sidebar
summarises). A page only calls `ss = start(need)`: it returns the session and stops
a user whose role may not use the page. A page file run on its own (as `AppTest`
does with one page) has no `app.py` around it, so `start` draws the frame itself.

`frame` signs the user in when the dashboard is served (`auth.gate`), and a page's
controls ask `can(action)` before they show what the role may not do.
"""

from __future__ import annotations

import streamlit as st

from . import auth, state
from .auth import can, store, user
from .describe import plural, scenario_size
from .present import css
from .solving import collect, current_job

__all__ = ["can", "exit_presentation", "frame", "sidebar", "start", "stop", "store", "user"]


#: set in the session once `app.py` draws the frame around every page (a session's
#: main script never changes, so the flag cannot go stale)
FRAMED = "_frame_by_app"


def frame():
    """Page config, sign-in, the session's state and the CSS; returns `st.session_state`.

    `app.py` calls it before its navigation, on every run."""
    st.session_state[FRAMED] = True
    return _frame()


def start(need: str = "view"):
    """The session (`st.session_state`) for a page; a user whose role may not `need` (an
    `access.ACTIONS` name) sees why, and the page stops."""
    if not st.session_state.get(FRAMED):  # a page file run on its own
        _frame()
    auth.require_page(need)
    return st.session_state


def _frame():
    st.set_page_config(
        page_title="MinePlan — train dispatcher",
        page_icon=":material/train:",
        layout="wide",
        initial_sidebar_state="expanded",
    )
    auth.gate()  # served: sign in first (a sign-in screen and stop); single user: the OS user
    ss = st.session_state
    state.init(ss)
    finished = collect(ss)  # a solve that ended while the user was on another page
    if finished is not None:
        ss["solve_finished"] = finished["label"]
    st.html(css(ss["presentation"]))
    if ss["presentation"]:
        _, right = st.columns([5, 1])
        right.button(
            "Exit presentation",
            key="exit_presentation",
            icon=":material/close_fullscreen:",
            type="tertiary",
            on_click=exit_presentation,
            width="stretch",
        )
    return ss


def exit_presentation() -> None:
    """Back to the working view (the sidebar and its toggle come back)."""
    st.session_state["presentation"] = False
    st.session_state.pop("_presentation", None)


@st.fragment(run_every=2)
def _watch_solve() -> None:
    """While the session's solve runs: say so, and look again every two seconds; when
    it has ended, run the page again (which collects its plan and says so)."""
    job = current_job(st.session_state)
    if job is None:
        return
    if job.done:
        st.rerun()
    st.info(
        f"Solving since {job.started_at} … (the Plan page shows its progress)",
        icon=":material/hourglass_top:",
    )


def _copy(widget_key: str, state_key: str) -> None:
    st.session_state[state_key] = st.session_state[widget_key]


def sidebar() -> None:
    """The current scenario, its problems, the shift start and presentation mode."""
    ss = st.session_state
    with st.sidebar:
        auth.identity()
        scenario = ss["scenario"]
        size = scenario_size(scenario)
        st.markdown(f"**{scenario.name}**")
        st.caption(
            f"{plural(size['nodes'], 'node')} · {plural(size['links'], 'link')} · "
            f"{plural(size['trains'], 'train')} · "
            f"{size['horizon_min']:g} min in {size['time_step_min']:g}-min steps"
        )
        if ss.get("problems"):
            st.warning(
                f"{plural(len(ss['problems']), 'problem')} in your edits (listed on the "
                "Network and Trains pages): Plan solves again once they are fixed; the "
                "pages show the last valid version.",
                icon=":material/warning:",
            )
        if current_job(ss) is not None:
            _watch_solve()
        if ss.get("solve_finished"):
            st.success(f"Solved: {ss.pop('solve_finished')} (see Plan).", icon=":material/check:")
        # widget keys differ from the state keys, so the values survive pages without
        # this sidebar (Streamlit forgets the state of widgets not on the page)
        st.time_input(
            "Shift starts at",
            value=ss["shift_start"],
            key="_shift_start",
            step=900,
            on_change=_copy,
            args=("_shift_start", "shift_start"),
            help="Clock times on every page count from here; the horizon starts then.",
        )
        st.toggle(
            "Presentation mode",
            value=ss["presentation"],
            key="_presentation",
            on_change=_copy,
            args=("_presentation", "presentation"),
            help="Hides the editing controls and enlarges figures and fonts for slides.",
        )
        if ss["plans"]:
            n = len(ss["plans"])
            st.caption(f"{plural(n, 'plan')} solved in this session — see Compare.")


def stop() -> None:
    """End the page here, the sidebar still drawn (`st.stop` would end the whole run,
    `app.py`'s sidebar after the page included)."""
    sidebar()
    st.stop()
