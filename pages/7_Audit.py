"""Audit (admins): who saved, renamed, deleted, published or assigned what, and when; roles."""

import streamlit as st

from mineplan_core.results.writers import json_text
from mineplan_core.store import audit_csv
from mineplan_core.store.access import AccessDenied
from mineplan_core.ui import shell
from mineplan_core.ui.audit import OBJECT_KINDS, ROLE_CHOICES, chosen_role, window
from mineplan_core.ui.text import md

ss = shell.start(need="audit")
store = shell.store()

st.title("Audit")
st.caption(
    "Every change to the shared store, with who made it and when (UTC): saved scenario "
    "versions, plans and experiments, renames, deletions (each leaves a tombstone with "
    "what it removed), published movement authorities and role changes."
)
trail, people = st.tabs(["Audit trail", "Roles"])

with trail:
    c = st.columns([2, 1.4, 1.4, 1, 1])
    actors = c[0].multiselect("User", store.audit_actors(), key="audit_users")
    kind = c[1].selectbox(
        "Object", list(OBJECT_KINDS), format_func=OBJECT_KINDS.get, key="audit_kind"
    )
    text = c[2].text_input("Name or id contains", key="audit_text")
    start = c[3].date_input("From", value=None, key="audit_from")
    end = c[4].date_input("Until", value=None, key="audit_until")
    since, until = window(start, end)
    table = store.audit_log(
        actors=actors or None, object_type=kind or None, text=text, since=since, until=until
    )
    st.dataframe(table, hide_index=True, width="stretch", key="audit_table")
    st.download_button(
        "Audit trail (CSV)",
        lambda: audit_csv(table),  # made on click: never a lingering /media file
        "mineplan_audit.csv",
        "text/csv",
        icon=":material/download:",
        # the rerun after the click drops the file made for it: its /media address
        # (which answers without a cookie) is gone once the browser has it
        on_click="rerun",
        key="audit_csv",
    )
    deleted = table[table["action"] == "delete"]
    if len(deleted):
        st.markdown("**Tombstones** — what a deletion removed")
        labels = {
            int(r.detail["tombstone"]): f"{r.object_type} {r.object_name!r} · {r.actor} · {r.at}"
            for r in deleted.itertuples()
        }
        tid = st.selectbox("Deletion", list(labels), format_func=labels.get, key="audit_tomb")
        tomb = store.load_tombstone(tid)
        st.download_button(
            "Tombstone (JSON)",
            lambda: json_text(tomb),
            f"tombstone_{tid}.json",
            "application/json",
            on_click="rerun",  # as the CSV: the file made on click is dropped after
            key="audit_tomb_json",
        )
        st.json(tomb["content"], expanded=False)

with people:
    st.caption(
        "Roles of users who sign in, by e-mail. A role the identity provider puts in the "
        "ID token takes precedence; otherwise this table, otherwise the default role."
    )
    st.dataframe(
        [
            {"user": a.user_id, "role": a.role.label, "by": a.assigned_by, "at": a.assigned_at}
            for a in store.list_roles()
        ],
        hide_index=True,
        width="stretch",
        key="roles_table",
    )
    with st.form("assign_role", border=True):
        c = st.columns([3, 2, 1], vertical_alignment="bottom")
        who = c[0].text_input("User (e-mail)", key="role_user")
        role = c[1].selectbox("Role", list(ROLE_CHOICES), format_func=ROLE_CHOICES.get)
        if c[2].form_submit_button("Assign", type="primary") and who.strip():
            try:
                store.set_role(who, chosen_role(role))
            except (AccessDenied, ValueError) as exc:
                st.error(md(exc))
            else:
                ss["role_flash"] = f"{who.strip().lower()}: {ROLE_CHOICES[role]}."
                st.rerun()
    if ss.get("role_flash"):
        st.success(md(ss.pop("role_flash")), icon=":material/check:")

shell.end()
