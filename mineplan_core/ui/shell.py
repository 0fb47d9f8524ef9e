"""What every dashboard page shares: the frame (page config, sign-in, session, CSS)
and the sidebar.

`app.py` draws both around its `st.navigation`: `frame()` before the page, the
sidebar after it (the page may change the scenario, e.g. an edit or a load, that the
sidebar summarises), the page running inside `framing()`. A page starts with
`ss = start(need)` (its session; a user whose role may not `need` is stopped) and
ends with `end()`.

Streamlit also runs a page file on its own, without `app.py`: with a `pages/` folder
it does so for the first request of a fresh server and for `AppTest.switch_page`,
and `AppTest.from_file` may start from one page. Then `start` draws the frame and
`end` the sidebar; inside `framing()` they draw nothing, so each is drawn once.

`frame` signs the user in when the dashboard is served (`auth.gate`), and a page's
controls ask `can(action)` before they show what the role may not do.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

import streamlit as st
from sqlalchemy.exc import SQLAlchemyError

from ..store import default_store
from . import auth, state, workspace
from .auth import can, store, user
from .describe import plural, scenario_size
from .present import css
from .solving import collect, current_job
from .text import md

__all__ = [
    "can", "end", "exit_presentation", "frame", "framing", "sidebar", "start", "stop",
    "store", "user",
]  # fmt: skip

FAVICON = Path(__file__).with_name("favicon.png")
# True while `app.py` runs the page inside its frame; one value per script run (a
# context variable: each session's script runs in its own thread)
_FRAMED: ContextVar[bool] = ContextVar("mineplan_framed", default=False)


def frame(need: str | None = None):
    """Page config, sign-in, the session's state and the CSS; returns `st.session_state`.

    `app.py` calls it before its navigation on every run; a page run on its own, through
    `start`, with its `need` (checked right after sign-in)."""
    st.set_page_config(
        page_title="MinePlan — train dispatcher",
        # a file of the app's own: a Material icon is drawn with a font from a public
        # host, which an offline control room cannot reach
        page_icon=str(FAVICON),
        layout="wide",
        initial_sidebar_state="expanded",
    )
    auth.gate()  # served: sign in first (a sign-in screen and stop); single user: the OS user
    if need is not None:
        auth.require_page(need)
    ss = st.session_state
    _restore(ss)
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


def _restore(ss) -> None:
    """Bring back the user's kept work, once per browser session (see `workspace`)."""
    u = auth.user()
    if u is None:
        return
    try:
        workspace.restore(ss, default_store(), u.id)
    except SQLAlchemyError as exc:  # the store is unreachable: work on, say so
        ss[workspace.CHECKED] = True
        ss["_work_unreadable"] = f"Your kept work could not be read: {exc.__class__.__name__}."


def _keep(ss) -> None:
    """Save the user's work if it changed (after the page: its edits and plans are in),
    and say in the sidebar since when it is kept."""
    u = auth.user()
    if u is None or not workspace.enabled():
        return
    try:
        saved = workspace.keep(ss, default_store(), u.id)
    except SQLAlchemyError as exc:
        st.warning(
            f"Your work could not be kept in the store ({exc.__class__.__name__}): a "
            "reload would lose it. Save to the library, or download the scenario.",
            icon=":material/warning:",
        )
        return
    found = ss.get(workspace.RESTORED)
    if found is not None:
        st.info(found.sentence(), icon=":material/history:")
    if ss.get("_work_unreadable"):
        st.warning(ss["_work_unreadable"], icon=":material/warning:")
    if saved is not None:
        st.caption(
            f":material/save: Your work is kept (saved {saved.astimezone():%H:%M:%S}): "
            "a reload or a server restart brings it back."
        )


@contextmanager
def framing() -> Iterator[None]:
    """`app.py` runs its page in here: the page's `start` and `end` leave the frame to it."""
    token = _FRAMED.set(True)
    try:
        yield
    finally:
        _FRAMED.reset(token)


def start(need: str = "view"):
    """The session (`st.session_state`) for a page; a user whose role may not `need` (an
    `access.ACTIONS` name) sees why, and the page stops."""
    if not _FRAMED.get():  # a page file run on its own: no app.py around it
        return frame(need)
    auth.require_page(need)
    return st.session_state


def end() -> None:
    """The end of a page: the sidebar, unless `app.py` draws it after the page."""
    if not _FRAMED.get():
        sidebar()


def stop() -> None:
    """End the page here, the sidebar still drawn (`st.stop` ends the whole run, so
    `app.py` would not draw it after the page)."""
    sidebar()
    st.stop()


def exit_presentation() -> None:
    """Back to the working view (the sidebar and its toggle come back).

    The toggle comes back under a new key: the browser still holds the old toggle's
    "on" and would send it with the next page change, turning presentation on again."""
    ss = st.session_state
    ss.pop(_toggle_key(ss), None)
    ss["presentation"] = False
    ss["_presentation_rev"] = ss.get("_presentation_rev", 0) + 1


def _toggle_key(ss) -> str:
    return f"_presentation_{ss.get('_presentation_rev', 0)}"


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
        st.markdown(f"**{md(scenario.name)}**")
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
            solved = md(ss.pop("solve_finished"))
            st.success(f"Solved: {solved} (see Plan).", icon=":material/check:")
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
            key=_toggle_key(ss),
            on_change=_copy,
            args=(_toggle_key(ss), "presentation"),
            help="Hides the editing controls and enlarges figures and fonts for slides.",
        )
        if ss["plans"]:
            n = len(ss["plans"])
            st.caption(f"{plural(n, 'plan')} solved in this session — see Compare.")
        _keep(ss)
