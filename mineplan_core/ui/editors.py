"""Column settings of the dashboard's table editors (Streamlit column configs)."""

from __future__ import annotations

import hashlib

import streamlit as st

from . import state
from .tables import LABELS, as_text, from_clock, to_clock, typed
from .text import md

NODE_KINDS = ("station", "junction", "loadout")
LINK_KINDS = ("main", "siding", "crossover")


def _num(field: str, help: str, width=None):
    """A number cell as a right-aligned text cell: whatever is typed reaches the
    validator (which names a non-number), where a number cell would drop it."""
    return st.column_config.TextColumn(LABELS[field], help=help, width=width, alignment="right")


def _text(field: str, help: str, width=None, required: bool = False):
    return st.column_config.TextColumn(LABELS[field], help=help, width=width, required=required)


def _pick(field: str, options, help: str, width=None):
    return st.column_config.SelectboxColumn(
        LABELS[field], options=list(options), help=help, width=width
    )


def _clock(field: str, help: str, clock: bool):
    if clock:
        return st.column_config.TimeColumn(LABELS[field], help=help, format="HH:mm", step=60)
    return _num(field, help + " (minutes from the horizon start)")


def node_columns() -> dict:
    return {
        "id": _text("id", "Unique name of the place", required=True),
        "kind": _pick("kind", NODE_KINDS, "station (trains wait here), junction, load-out"),
        "tracks": _num("tracks", "Trains a station holds at once"),
        "loading_min": _num("loading_min", "Loading time at a load-out (min)"),
        "loop_capacity": _num("loop_capacity", "Trains a load-out loop holds at once"),
        "km": _num("km", "Position along the line, for the diagrams"),
    }


def link_columns(node_ids: list[str]) -> dict:
    return {
        "id": _text("id", "Unique name of the track section", required=True),
        "from": _pick("from", node_ids, "One end of the link"),
        "to": _pick("to", node_ids, "The other end"),
        "kind": _pick("kind", LINK_KINDS, "main line, siding (passing loop) or crossover"),
        "capacity": _num("capacity", "Trains at once in the same direction"),
        "run_min": _num("run_min", "Running time from → to (min)"),
        "run_min_back": _num("run_min_back", "Running time to → from; empty: same"),
    }


def possession_columns(link_ids: list[str], clock: bool) -> dict:
    return {
        "link": _pick("link", link_ids, "The link closed for maintenance"),
        "start_min": _clock("start_min", "Closed from", clock),
        "end_min": _clock("end_min", "Closed until", clock),
    }


def train_columns(start_ids: list[str], clock: bool, class_ids: list[str] = ()) -> dict:
    after = "after 09:30" if clock else "after 210"
    return {
        "id": _text("id", "Unique train name", required=True),
        "depart_node": _pick("depart_node", start_ids, "Station or load-out it starts from"),
        "depart_min": _clock("depart_min", "Earliest departure", clock),
        "stops": _text(
            "stops",
            "Places to visit in order, separated by arrows or commas, e.g. 'North Yard → A' "
            "or 'North Yard, A' (spaces belong to a name). A hold at a stop in brackets: "
            f"'North Yard → B ({after}, dwell 5) → A' — the train leaves B no earlier than "
            f"{after.removeprefix('after ')} and stands there at least 5 min",
            width="large",
        ),
        "class": _pick("class", class_ids, "Train class (Network page); empty: the links' times"),
        "priority": _num("priority", "Weight of this train's delay (2: counts twice); empty: 1"),
    }


def class_columns() -> dict:
    return {
        "id": _text("id", "Unique name of the train class", required=True),
        "run_factor": _num("run_factor", "Run time × this on every link; empty: 1"),
        "loading_factor": _num("loading_factor", "Loading time × this; empty: 1"),
        "delay_weight": _num("delay_weight", "Weight of its trains' delay; empty: 1"),
    }


def class_link_columns(class_ids: list[str], link_ids: list[str]) -> dict:
    return {
        "class": _pick("class", class_ids, "The class these run times are for"),
        "link": _pick("link", link_ids, "The link"),
        "run_min": _num("run_min", "This class's running time from → to (min)"),
        "run_min_back": _num("run_min_back", "Running time to → from; empty: same"),
    }


def fingerprint(*parts) -> str:
    """A short tag that changes when the editor's options change (new editor then)."""
    return hashlib.sha1(repr(parts).encode()).hexdigest()[:8]


#: px of the editors' header and rows (Streamlit's defaults), and the cap of `fit`
HEADER_PX, ROW_PX, MAX_FIT_PX = 38, 35, 600


def table_editor(ss, name: str, columns: dict, *, shift=None, clock: bool = False, fit=False):
    """An editable table bound to the session's table `name`; returns the edited table.

    Every edit is stored (valid or not) and revalidated; the table's problems are
    listed under it, each naming its row and column. `fit`: tall enough for every
    row and a few new ones. The height comes from the editor's starting table, never
    from the rows as edited: an editor whose height changes is a new editor to
    Streamlit, which then drops the edits made in it (a new row would vanish).
    """

    def view(df):
        return as_text(name, to_clock(name, df, shift) if clock else df)

    tag = fingerprint(sorted((k, repr(v)) for k, v in columns.items()), clock, str(shift))
    key, base = state.editor_base(ss, name, view, tag=tag)
    height = min(MAX_FIT_PX, HEADER_PX + ROW_PX * (len(base) + 4)) if fit else "auto"
    edited = st.data_editor(
        base,
        key=key,
        column_config=columns,
        num_rows="dynamic",
        hide_index=True,
        width="stretch",
        height=height,
        placeholder="—",
    )
    table = typed(name, from_clock(name, edited, shift) if clock else edited)
    if not table.equals(ss["tables"][name]):
        state.set_table(ss, name, table)
    show_problems(state.problems_for(ss, name))
    return table


def show_problems(problems) -> None:
    """One red box listing problems (nothing when there are none)."""
    if problems:
        st.error("\n".join(f"- {md(p.text)}" for p in problems), icon=":material/error:")


def show_problems_elsewhere(ss, page: str) -> None:
    """The problems of tables on other pages, so every problem the sidebar counts is
    listed on the page as well."""
    for where, problems in state.problems_elsewhere(ss, page).items():
        st.warning(
            f"On the **{where}** page:\n" + "\n".join(f"- {md(p.text)}" for p in problems),
            icon=":material/error:",
        )
