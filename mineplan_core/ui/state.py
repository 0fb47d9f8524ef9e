"""Each user's dashboard session, kept in `st.session_state` (passed in as `ss`).

Keys (all per session, nothing at module level):

- `scenario`: the last valid `Scenario`, what Solve uses and the figures show;
- `meta`, `tables`: the scenario as edited, possibly invalid (meta: name, time step,
  horizon, weights, solver; tables: nodes, links, possessions, trains, classes and
  class_links (`tables.ALL_TABLES`), times in minutes); `problems`: where the edits
  do not validate (`tables.Problem`);
- `source`: where the scenario came from; `version`: bumps on every load;
- `editor_bases`, `editor_rev`: the table each data editor was started from (see
  `editor_base`);
- `plans`: solved plans of this session, oldest first (at most `MAX_PLANS`);
- `shift_start` (`datetime.time`) and `presentation` belong to the sidebar widgets.

`workspace.py` keeps the scenario, tables, plans and shift start in the store per
user and brings them back in the user's next session (a reload, a server restart).
"""

from __future__ import annotations

from collections.abc import Callable, MutableMapping
from datetime import date, datetime, time
from pathlib import Path
from types import MappingProxyType

import pandas as pd

from ..model.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from .tables import join_tables, locate_problems, separator_problems, split_scenario, typed

DATA = Path(__file__).resolve().parents[2] / "data"
MAX_PLANS = 12
DEFAULT_SHIFT = time(6, 0)


def bundled() -> dict[str, Path]:
    """The scenarios shipped in `data/`: label -> file."""
    out = {"Sample network (one train)": DATA / "paper_sample.json"}
    for i in range(1, 5):
        out[f"Paper case {i}"] = DATA / f"paper_case{i}.json"
    # loaded and empty trains (train classes), holds at the load-outs, priorities
    out["Ore line with train classes"] = DATA / "ore_line_classes.json"
    return {label: path for label, path in out.items() if path.exists()}


def init(ss: MutableMapping) -> None:
    """Start a session on the bundled sample (once per session)."""
    if "scenario" not in ss:
        label, path = next(iter(bundled().items()))
        load(ss, load_scenario(path), f"Bundled: {label}")
    ss.setdefault("plans", [])
    ss.setdefault("plan_seq", 0)
    ss.setdefault("shift_start", DEFAULT_SHIFT)
    ss.setdefault("presentation", False)


def load(ss: MutableMapping, scenario: Scenario, source: str) -> None:
    """Make `scenario` the current one; the editors start again from it."""
    meta, tables = split_scenario(scenario.model_dump(by_alias=True))
    ss["meta"], ss["tables"] = meta, tables
    ss["scenario"] = scenario
    ss["problems"] = []
    ss["source"] = source
    ss["version"] = ss.get("version", 0) + 1
    ss["editor_bases"] = {}
    ss["editor_rev"] = {}


def shift_start(ss: MutableMapping) -> datetime:
    """The shift start as a datetime (today), for clock times."""
    return datetime.combine(date.today(), ss.get("shift_start") or DEFAULT_SHIFT)


def rebuild(ss: MutableMapping) -> bool:
    """Validate meta + tables; a valid result replaces `scenario`, else `problems` say why."""
    data, rows, cells = join_tables(ss["meta"], ss["tables"])
    try:
        separators = separator_problems(data)
        if separators:
            raise ScenarioError(separators)
        scenario = parse_scenario(data)
        if cells:  # a hold that is none was left out of `data`: the rest is checked still
            raise ScenarioError([])
    except ScenarioError as exc:
        found = locate_problems([*cells, *exc.problems], ss["tables"], rows)
        # one problem said twice (by two checks) is one problem, on the page and in the count
        ss["problems"] = list({p.text: p for p in found}.values())
        return False
    ss["scenario"], ss["problems"] = scenario, []
    return True


def set_table(ss: MutableMapping, name: str, df: pd.DataFrame) -> bool:
    """Store an edited table (kept even when invalid) and revalidate."""
    ss["tables"] = {**ss["tables"], name: typed(name, df)}
    return rebuild(ss)


def replace_table(ss: MutableMapping, name: str, df: pd.DataFrame) -> bool:
    """Like `set_table`, and the table's editor starts afresh from `df`."""
    revs = dict(ss.get("editor_rev", {}))
    revs[name] = revs.get(name, 0) + 1
    ss["editor_rev"] = revs
    return set_table(ss, name, df)


def set_meta(ss: MutableMapping, **changes) -> bool:
    """Change scenario-level fields (dict values such as `weights` are merged)."""
    meta = dict(ss["meta"])
    for key, value in changes.items():
        if isinstance(value, dict):
            meta[key] = {**(meta.get(key) or {}), **value}
        else:
            meta[key] = value
    ss["meta"] = meta
    return rebuild(ss)


def editor_base(
    ss: MutableMapping,
    name: str,
    display: Callable[[pd.DataFrame], pd.DataFrame],
    tag: str = "",
) -> tuple[str, pd.DataFrame]:
    """(widget key, table to hand to `st.data_editor`) for table `name`.

    A data editor returns its input table with the user's edits applied, and keeps
    those edits under its key while it is on screen. So its input must stay the
    same while the key lives: it is taken from `tables` (which hold every edit made
    so far) only when the key is new or Streamlit dropped it (the user was on
    another page). `tag` (e.g. the shift start) starts a new editor when it changes.
    """
    rev = ss.get("editor_rev", {}).get(name, 0)
    key = f"editor_{name}_{ss['version']}_{rev}_{tag}"
    bases = dict(ss.get("editor_bases", {}))
    base = bases.get(name)
    if base is None or base[0] != key or key not in ss:
        base = (key, display(ss["tables"][name]))
        bases[name] = base
        ss["editor_bases"] = bases
    return base


def problems_for(ss: MutableMapping, table: str | None) -> list:
    """The current problems of one table (None: those of the scenario as a whole)."""
    return [p for p in ss.get("problems", []) if p.table == table]


#: the page whose editor holds each table (None: the scenario as a whole)
TABLE_PAGE = MappingProxyType(
    {
        "nodes": "Network",
        "links": "Network",
        "possessions": "Network",
        "classes": "Network",
        "class_links": "Network",
        "trains": "Trains",
    }
)


def problems_elsewhere(ss: MutableMapping, page: str) -> dict[str, list]:
    """The problems of tables edited on other pages than `page`, by page."""
    out: dict[str, list] = {}
    for p in ss.get("problems", []):
        where = TABLE_PAGE.get(p.table)
        if where is not None and where != page:
            out.setdefault(where, []).append(p)
    return out


def add_plan(ss: MutableMapping, scenario: Scenario, solved: dict, **extra) -> dict:
    """Keep a solved plan in the session (the oldest go beyond `MAX_PLANS`)."""
    ss["plan_seq"] = ss.get("plan_seq", 0) + 1
    n = ss["plan_seq"]
    label = extra.pop("label", None) or f"#{n} {scenario.name}"
    if not label.startswith("#"):
        label = f"#{n} {label}"
    plan = {
        "id": n,
        "label": label,
        "scenario_json": scenario.to_json(),
        "scenario_name": scenario.name,
        "schedule": solved["schedule"],
        "trains": solved["trains"],
        "summary": solved["summary"],
        "solved_at": datetime.now().strftime("%H:%M:%S"),
        **extra,
    }
    ss["plans"] = [*ss.get("plans", []), plan][-MAX_PLANS:]
    return plan


def plan_by_id(ss: MutableMapping, plan_id: int) -> dict | None:
    return next((p for p in ss.get("plans", []) if p["id"] == plan_id), None)
