"""The user's work kept in the store, so that it survives a reload, a lost connection
and a server restart: the scenario as edited (invalid edits too), the last valid
scenario, the session's solved plans and the shift start.

`restore` runs once per browser session, before the pages (in `shell.frame`); `keep`
after every page run (in the sidebar): it writes only when the work changed, and a
plan is turned into JSON once (its id never changes what it holds). Set
`MINEPLAN_KEEP_WORK=0` to start every session on the bundled sample (the test suite
does, so that its sessions do not share one local user's work).
"""

from __future__ import annotations

import json
import os
from collections.abc import MutableMapping
from dataclasses import dataclass
from datetime import datetime, time

from ..model.scenario import parse_scenario
from ..store.records import table_from_json, table_to_json, to_json_safe
from ..store.workspace import WorkspaceStore, workspace_digest
from . import state
from .describe import plural
from .tables import typed

ENV = "MINEPLAN_KEEP_WORK"
#: the document's layout; a kept document of another format is not restored
FORMAT = 1
#: session keys of this module (never shown, never kept themselves)
CHECKED, DIGEST, SAVED_AT, RESTORED, CACHE = (
    "_work_checked", "_work_digest", "_work_saved_at", "_work_restored", "_work_plans",
)  # fmt: skip
#: plan fields that are tables
PLAN_TABLES = ("schedule", "trains")


@dataclass(frozen=True)
class Restored:
    """What `restore` brought back: when it was saved (local time), how much."""

    saved_at: datetime
    n_plans: int
    source: str

    def sentence(self) -> str:
        # no `source` here: the sidebar shows this as Markdown, and a file name is the
        # user's own text
        plans = f", {plural(self.n_plans, 'plan')}" if self.n_plans else ""
        return f"Restored your work from {self.saved_at:%H:%M}{plans}."


def enabled() -> bool:
    """Whether work is kept (`MINEPLAN_KEEP_WORK`, on unless 0/false/no/off)."""
    return os.environ.get(ENV, "1").strip().lower() not in {"0", "false", "no", "off"}


def _plan_doc(plan: dict) -> dict:
    out = {k: v for k, v in plan.items() if k not in PLAN_TABLES}
    for name in PLAN_TABLES:
        out[name] = table_to_json(plan[name])
    return to_json_safe(out)


def _head(ss: MutableMapping) -> dict:
    """The document without its plans: the scenario as edited and the settings."""
    shift = ss.get("shift_start") or state.DEFAULT_SHIFT
    return to_json_safe(
        {
            "format": FORMAT,
            "source": ss.get("source", ""),
            "scenario": json.loads(ss["scenario"].to_json()),
            "meta": ss["meta"],
            "tables": {name: table_to_json(df) for name, df in ss["tables"].items()},
            "plan_seq": ss.get("plan_seq", 0),
            "shift_start": shift.strftime("%H:%M"),
        }
    )


def _plans(ss: MutableMapping) -> list[dict]:
    """The session's plans as JSON, each converted once (a plan never changes)."""
    cache = ss.setdefault(CACHE, {})
    plans = []
    for plan in ss.get("plans", []):
        if plan["id"] not in cache:
            cache[plan["id"]] = _plan_doc(plan)
        plans.append(cache[plan["id"]])
    for gone in set(cache) - {p["id"] for p in ss.get("plans", [])}:
        del cache[gone]
    return plans


def _change_key(head: dict, ss: MutableMapping) -> str:
    """What `keep` compares: the head's digest and the plans' ids (a plan's id names
    its content), so that an unchanged page run costs one small digest."""
    return workspace_digest({"head": head, "plans": [p["id"] for p in ss.get("plans", [])]})


def snapshot(ss: MutableMapping) -> dict:
    """The session's work as a JSON-safe document."""
    return {**_head(ss), "plans": _plans(ss)}


def keep(ss: MutableMapping, store: WorkspaceStore, user_id: str) -> datetime | None:
    """Save the session's work for `user_id` if it changed since the last save; when
    it was last saved (None: never, or keeping work is off)."""
    if not enabled() or "scenario" not in ss:
        return ss.get(SAVED_AT)
    head = _head(ss)
    key = _change_key(head, ss)
    if key != ss.get(DIGEST):
        saved = store.save_workspace(user_id, {**head, "plans": _plans(ss)})
        ss[DIGEST], ss[SAVED_AT] = key, saved.saved_at
    return ss.get(SAVED_AT)


def _plan_from(doc: dict) -> dict:
    plan = dict(doc)
    for name in PLAN_TABLES:
        plan[name] = table_from_json(doc[name])
    return plan


def apply(ss: MutableMapping, doc: dict) -> None:
    """Make the kept document `doc` the session's work (ValueError/KeyError if it is
    not one this code wrote)."""
    if doc.get("format") != FORMAT:
        raise ValueError(f"kept work of format {doc.get('format')!r}, not {FORMAT}")
    scenario = parse_scenario(doc["scenario"])
    plans = [_plan_from(p) for p in doc.get("plans", [])][-state.MAX_PLANS :]
    state.load(ss, scenario, doc.get("source") or "Restored work")
    ss["meta"] = dict(doc["meta"])
    kept = {name: typed(name, table_from_json(t)) for name, t in doc["tables"].items()}
    # work kept before a table existed (the class tables): that table from the scenario
    ss["tables"] = {**ss["tables"], **kept}
    # the problems of invalid edits come back with them; `scenario` stays the last
    # valid version then, as it was before the reload
    state.rebuild(ss)
    ss["plans"] = plans
    ss["plan_seq"] = max([int(doc.get("plan_seq", 0)), *(p["id"] for p in plans)])
    ss["shift_start"] = time.fromisoformat(doc.get("shift_start") or "06:00")


def restore(ss: MutableMapping, store: WorkspaceStore, user_id: str) -> Restored | None:
    """Once per session: bring back `user_id`'s kept work; what came back (None: nothing
    kept, keeping is off, or already checked). Work this code cannot read is left in
    the store and the session starts afresh (`ss["_work_unreadable"]` says why)."""
    if ss.get(CHECKED) or not enabled():
        return None
    ss[CHECKED] = True
    saved = store.load_workspace(user_id)
    if saved is None:
        return None
    try:
        apply(ss, saved.data)
    except Exception as exc:  # noqa: BLE001 - any unreadable document: start afresh
        for key in ("scenario", "plans", "plan_seq"):
            ss.pop(key, None)
        # the class only: the message may quote the user's own names (shown as Markdown)
        ss["_work_unreadable"] = (
            f"Your kept work could not be restored ({type(exc).__name__}): you start on "
            "the bundled sample."
        )
        return None
    ss[DIGEST], ss[SAVED_AT] = _change_key(_head(ss), ss), saved.saved_at
    found = Restored(saved.saved_at.astimezone(), len(ss["plans"]), ss["source"])
    ss[RESTORED] = found
    return found
