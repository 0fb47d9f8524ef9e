"""The saved library's controls on the Experiments page: pick, rename, delete, save.

Scenarios, plans and experiments are each managed the same way (choose one, open
it, rename it, delete it after a second click), so `manage` draws that once for
any of them; `save_session_plan` saves a plan as the session keeps it. The session
remembers which stored version its current scenario came from (`store_ref`), so a
save makes that scenario's next version.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, MutableMapping, Sequence
from dataclasses import asdict
from typing import Protocol, TypeVar

import streamlit as st

from ..model.limits import current as current_limits
from ..model.scenario import parse_scenario
from ..store import NotFound
from ..store.records import ScenarioInfo, ScenarioRef
from . import state
from .auth import can
from .describe import plural
from .text import md


class Named(Protocol):
    """What `manage` lists: a saved scenario's, plan's or experiment's info."""

    id: int
    name: str


T = TypeVar("T", bound=Named)


def confirm_delete(ss: MutableMapping, key: str, what: str, action: Callable[[], object]) -> None:
    """A Delete button that asks once more before calling `action` (admins only)."""
    if not can("delete"):
        return
    if ss.get("confirm") != key:
        if st.button("Delete…", key=f"del_{key}", icon=":material/delete:"):
            ss["confirm"] = key
            st.rerun()
        return
    st.warning(f"Delete {md(what)}? This cannot be undone.", icon=":material/warning:")
    yes, no = st.columns(2)
    if yes.button("Yes, delete", key=f"yes_{key}", type="primary"):
        try:
            action()
        except NotFound as exc:  # someone else deleted it first
            st.error(str(exc))
        ss["confirm"] = None
        st.rerun()
    if no.button("Cancel", key=f"no_{key}"):
        ss["confirm"] = None
        st.rerun()


def rename(key: str, current: str, action: Callable[[str], object]) -> None:
    """A name field and a Rename button (planners and up); a blank or same name is ignored."""
    if not can("save"):
        return
    c = st.columns([3, 1], vertical_alignment="bottom")
    n = current_limits().name_chars  # a name longer than the limit cannot be typed
    name = c[0].text_input("Name", current[:n], key=f"name_{key}", max_chars=n)
    if c[1].button("Rename", key=f"ren_{key}") and name.strip() and name != current:
        action(name.strip())
        st.rerun()


def manage(
    ss: MutableMapping,
    kind: str,
    listed: Sequence[T],
    *,
    label: str,
    describe: Callable[[T], str],
    what: Callable[[T], str],
    on_rename: Callable[[int, str], object],
    on_delete: Callable[[int], object],
    open_icon: str | None = None,
    on_open: Callable[[int], object] | None = None,
) -> int:
    """Choose one of the `listed` infos (each with its `id` and `name`), optionally Open
    it, rename it, delete it; its id.

    `kind` ("s", "p", "e") tells the widgets of one item from another's; `what` says
    what a delete removes, in the question it asks."""
    items = {i.id: i for i in listed}
    chosen = st.selectbox(label, list(items), format_func=lambda i: describe(items[i]))
    info = items[chosen]
    if on_open is not None and st.button("Open", key=f"open_{kind}{chosen}", icon=open_icon):
        on_open(chosen)
    rename(f"{kind}{chosen}", info.name, lambda n: on_rename(chosen, n))
    confirm_delete(ss, f"{kind}{chosen}", what(info), lambda: on_delete(chosen))
    return chosen


def scenario_lines(listed: Sequence[ScenarioInfo]) -> dict[int, str]:
    """How each saved scenario is offered in the library's choice, by id: its name,
    version and plans ('1 plan', '2 plans'); a name two scenarios share also gets when
    each was last saved and its number, so that the two can be told apart."""
    names = Counter(i.name for i in listed)
    out = {}
    for i in listed:
        line = f"{i.name} · v{i.version} · {plural(i.n_plans, 'plan')}"
        if names[i.name] > 1:
            line += f" · saved {i.updated_at.astimezone():%Y-%m-%d %H:%M} · #{i.id}"
        out[i.id] = line
    return out


def save_session_plan(store, plan: Mapping, ref: Mapping | None) -> ScenarioRef:
    """Save a plan of this session (`state.add_plan`) with its scenario; the version saved.

    With `ref` (the stored version the scenario was opened from) the scenario is
    saved as that scenario's next version, or is that version if unchanged;
    `StaleScenario` if someone saved a newer one meanwhile."""
    where = {"scenario_id": ref["id"], "base_version": ref["version"]} if ref else {}
    saved, _ = store.save_solved_tables(
        parse_scenario(plan["scenario_json"]),
        plan["schedule"],
        plan["trains"],
        plan["summary"],
        plan_name=plan["label"],
        **where,
    )
    return saved


def store_ref(ss: MutableMapping) -> dict | None:
    """The stored version the current scenario was opened from, if still current."""
    ref = ss.get("store_ref")
    return ref if ref and ref.get("load") == ss.get("version") else None


def remember(ss: MutableMapping, ref: ScenarioRef, scenario, flash: str) -> None:
    """The current scenario is stored version `ref`; say `flash` after the rerun."""
    ss["store_ref"] = {**asdict(ref), "load": ss["version"], "scenario": scenario}
    ss["flash"] = flash
    st.rerun()


def open_scenario(ss: MutableMapping, scenario, ref: ScenarioRef | None) -> None:
    """Make a stored scenario the current one, remembering its version (`ref`, if any).

    Without `ref` (an experiment's variant) it opens unsaved: saving it makes a new
    scenario, not a version of the variant."""
    if ref is None:
        state.load(ss, scenario, "Experiment variant")
        ss["store_ref"] = None
        ss["flash"] = f"Opened the variant's scenario {scenario.name!r} (not yet saved)."
        st.rerun()
    state.load(ss, scenario, f"Store: {ref.name} v{ref.version}")
    remember(
        ss,
        ref,
        scenario,
        f"Opened {ref.name} version {ref.version}: it is now the current scenario.",
    )
