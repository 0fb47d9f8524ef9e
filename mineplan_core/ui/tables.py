"""A scenario as the dashboard's editable tables, and back; problems located by table row.

`split_scenario` turns a scenario dict (`Scenario.model_dump(by_alias=True)`) into
"meta" (name, time step, horizon, weights, solver) and the tables: nodes, links,
possessions, trains (stops as text, "North Yard → G1 (after 90, dwell 5) → A", see
`stops`; commas work too, spaces are part of a name; class and priority), and the
train classes as two tables, classes and their run times per link (class_links).
`join_scenario` turns possibly
half-edited tables back into a dict for `parse_scenario`, skipping rows left
completely empty, and says which table row each item came from, so
`locate_problems` can turn `links[2].run_min: ...` into "Links row 3 (B-G) ...".
Times are minutes from the horizon start; `to_clock`/`from_clock` show them as
clock times from a shift start for the editors.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from datetime import datetime, time
from types import MappingProxyType

import pandas as pd

# the clock helpers are read from here too (pages, tests)
from .clock import DAY_MIN, as_time, clock_of, clock_ok, minutes_of  # noqa: F401
from .stops import (
    STOP_SEPARATORS,
    format_stops,
    parse_stops,
    split_segments,
    stops_from_clock,
    stops_to_clock,
)

#: the scenario's lists that are one table each
TABLES = ("nodes", "links", "possessions", "trains")
#: the scenario's `train_classes` as two tables: the classes, and their own run times
#: per link (one row per class and link; `class` names the class)
CLASS_TABLES = ("classes", "class_links")
ALL_TABLES = TABLES + CLASS_TABLES
COLUMNS = MappingProxyType(
    {
        "nodes": ("id", "kind", "tracks", "loading_min", "loop_capacity", "km"),
        "links": ("id", "from", "to", "kind", "capacity", "run_min", "run_min_back"),
        "possessions": ("link", "start_min", "end_min"),
        "trains": ("id", "depart_node", "depart_min", "stops", "class", "priority"),
        "classes": ("id", "run_factor", "loading_factor", "delay_weight"),
        "class_links": ("class", "link", "run_min", "run_min_back"),
    }
)
TITLES = MappingProxyType(
    {
        "nodes": "Nodes",
        "links": "Links",
        "possessions": "Possessions",
        "trains": "Trains",
        "classes": "Classes",
        "class_links": "Class run times",
    }
)
LABELS = MappingProxyType(
    {
        "id": "id",
        "kind": "kind",
        "tracks": "tracks",
        "loading_min": "loading (min)",
        "loop_capacity": "loop capacity",
        "km": "km",
        "from": "from",
        "to": "to",
        "capacity": "capacity",
        "run_min": "run (min)",
        "run_min_back": "run back (min)",
        "link": "link",
        "start_min": "closed from",
        "end_min": "closed until",
        "depart_node": "departs from",
        "depart_min": "departs at",
        "stops": "stops",
        "class": "class",
        "priority": "priority",
        "run_factor": "run factor",
        "loading_factor": "loading factor",
        "delay_weight": "delay weight",
    }
)
INTEGER_FIELDS = frozenset({"tracks", "loop_capacity", "capacity"})
NUMBER_FIELDS = frozenset(
    {"loading_min", "km", "run_min", "run_min_back", "start_min", "end_min", "depart_min"}
    | {"priority", "run_factor", "loading_factor", "delay_weight"}
)
#: the time columns of each table (minutes from the horizon start)
TIME_FIELDS = MappingProxyType({"possessions": ("start_min", "end_min"), "trains": ("depart_min",)})
MAX_ROW_ID = 40  # characters of a row's id quoted in a problem


def _missing(value) -> bool:
    if value is None or value is pd.NA or value is pd.NaT:
        return True
    if isinstance(value, float) and math.isnan(value):
        return True
    return isinstance(value, str) and not value.strip()


def _plain(value):
    """numpy/pandas scalars -> Python ones (pydantic wants int, float, str)."""
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        try:
            return value.item()
        except (ValueError, AttributeError):
            return value
    return value


#: the stops of the Trains table's one text cell are separated by an arrow or a comma
#: (`stops.STOP_SEPARATORS`). Not spaces: a stop is a node id, and ids may hold spaces
#: ("North Yard"); so a node id holding a separator cannot be written there
#: (`separator_problems` says so).
_SEPARATOR = re.compile("|".join(map(re.escape, STOP_SEPARATORS)))


def split_stops(text) -> list[str]:
    """'North Yard → A' or 'North Yard, A' -> ['North Yard', 'A'] (spaces around a
    separator are not part of a name; a stop keeps its hold's text, see `stops`)."""
    if isinstance(text, list | tuple):
        return [str(s).strip() for s in text if str(s).strip()]
    return split_segments(str(text))


def separator_problems(data: dict) -> list[str]:
    """`nodes[i].id: ...` for each node id of a joined scenario dict (`join_scenario`)
    that holds a stop separator: the Trains table could not name it as a stop."""
    out = []
    for i, node in enumerate(data.get("nodes") or []):
        value = node.get("id") if isinstance(node, dict) else None
        if isinstance(value, str) and _SEPARATOR.search(value):
            out.append(
                f"nodes[{i}].id: must not contain {' or '.join(map(repr, STOP_SEPARATORS))} "
                "(they separate the stops in the Trains table)"
            )
    return out


def split_scenario(data: dict) -> tuple[dict, dict[str, pd.DataFrame]]:
    """(meta, tables) of a scenario dict: everything but the lists, and the lists as
    tables (`ALL_TABLES`: `train_classes` as the classes and their run times)."""
    meta = {k: v for k, v in data.items() if k not in (*TABLES, "train_classes")}
    lists = {name: data.get(name) or [] for name in TABLES}
    classes = data.get("train_classes") or []
    lists["classes"] = classes
    lists["class_links"] = [{"class": c.get("id"), **x} for c in classes for x in c["links"]]
    tables = {}
    for name in ALL_TABLES:
        cols = COLUMNS[name]
        rows = []
        for item in lists[name]:
            row = {c: item.get(c) for c in cols}
            if name == "trains":
                row["stops"] = format_stops(item.get("stops"))
            rows.append(row)
        tables[name] = typed(name, pd.DataFrame(rows, columns=list(cols)))
    return meta, tables


def typed(name: str, df: pd.DataFrame) -> pd.DataFrame:
    """Column dtypes the editors handle well: nullable ints, floats, text (object).

    A number cell holding text that is no number ("abc", "2.5" for a whole number)
    keeps that text (the column is then of object dtype), so validation names it as
    a problem instead of the cell silently becoming empty, i.e. the default.
    """
    out = df.reset_index(drop=True).copy()
    for c in COLUMNS[name]:
        if c not in out:
            out[c] = None
        if c in INTEGER_FIELDS or (c in NUMBER_FIELDS and not _holds_times(out[c])):
            out[c] = _numbers(out[c], integer=c in INTEGER_FIELDS)
        elif c not in NUMBER_FIELDS:
            out[c] = out[c].astype(object).where(out[c].notna(), None)
    return out[list(COLUMNS[name])]


def _holds_times(col: pd.Series) -> bool:
    return any(isinstance(v, time) for v in col)


def parse_number(value, integer: bool = False):
    """A cell as a number (int for whole-number fields), None when empty, or the cell's
    own text when it is no such number."""
    value = _plain(value)
    if _missing(value):
        return None
    if isinstance(value, str):
        try:
            value = float(value.strip().replace("\u2212", "-"))
        except ValueError:
            return value.strip()
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if integer:
        return int(value) if float(value).is_integer() else _number_text(value)
    return float(value)


def _numbers(col: pd.Series, integer: bool) -> pd.Series:
    values = [parse_number(v, integer) for v in col]
    if any(isinstance(v, str) for v in values):  # keep the text: a named problem
        return pd.Series(values, index=col.index, dtype=object)
    return pd.Series(values, index=col.index, dtype="Int64" if integer else float)


def _number_text(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def as_text(name: str, df: pd.DataFrame) -> pd.DataFrame:
    """The table with its number columns as text, for editors whose number cells are
    text cells: a text cell keeps whatever is typed (a number cell drops letters and
    sends an empty value, which would silently mean "the default")."""
    out = df.copy()
    for c in COLUMNS[name]:
        if c in INTEGER_FIELDS or (c in NUMBER_FIELDS and not _holds_times(out[c])):
            out[c] = pd.Series(
                [None if _missing(v) else _number_text(_plain(v)) for v in out[c]],
                index=out.index,
                dtype=object,
            )
    return out


def _cell(field: str, value):
    value = _plain(value)
    if field in INTEGER_FIELDS and isinstance(value, float) and value.is_integer():
        return int(value)
    if field in NUMBER_FIELDS and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, str):
        return value.strip()
    return value


def join_scenario(meta: dict, tables: dict[str, pd.DataFrame]) -> tuple[dict, dict[str, list]]:
    """(scenario dict, rows): `join_tables` without the cells' own problems."""
    data, rows, _ = join_tables(meta, tables)
    return data, rows


def join_tables(meta: dict, tables: dict[str, pd.DataFrame]) -> tuple[dict, dict, list[str]]:
    """(scenario dict, rows, problems): the dict for `parse_scenario`; per table, the
    table row of each item (`rows["class_links"]`: of each run-times row used, and
    `rows["train_classes.links"][i][j]` that of class i's j-th link); and what the
    cells say that the scenario cannot (a hold that is none, run times of no class),
    as `field: problem` for `locate_problems`. Empty cells are left out (defaults apply,
    required fields are reported missing); rows with every cell empty are skipped."""
    data = dict(meta)
    rows: dict[str, list] = {}
    problems: list[str] = []
    items: dict[str, list[dict]] = {}
    for name in ALL_TABLES:
        df = tables.get(name)
        records = [] if df is None else df.reset_index(drop=True).to_dict("records")
        items[name], rows[name] = [], []
        for i, record in enumerate(records):
            item = {}
            for field in COLUMNS[name]:
                value = record.get(field)
                if _missing(value):
                    continue
                if field == "stops":
                    item[field], bad = parse_stops(value)
                    n = len(items[name])
                    problems += [f"trains[{n}].stops[{j}]: {msg}" for j, msg in bad]
                else:
                    item[field] = _cell(field, value)
            if item:
                items[name].append(item)
                rows[name].append(i)
    for name in TABLES:
        data[name] = items[name]
    if "classes" in tables:  # else (work kept before classes had tables) meta's
        data["train_classes"], rows["train_classes.links"] = _classes(items, problems)
    return data, rows, problems


def _classes(items: dict[str, list[dict]], problems: list[str]) -> tuple[list, list]:
    """The scenario's `train_classes` from the two class tables' items, and the index
    into `items["class_links"]` of each class's links; a run-times row naming no class
    of the Classes table is a problem (its index: `class_links[k]`)."""
    classes = [dict(c, links=[]) for c in items["classes"]]
    first = {}
    for i, c in enumerate(classes):
        first.setdefault(c.get("id"), i)
    where: list[list[int]] = [[] for _ in classes]
    for k, own in enumerate(items["class_links"]):
        cls = own.get("class")
        if cls is None:
            problems.append(f"class_links[{k}].class: missing: the class these times are for")
        elif cls not in first:
            problems.append(f"class_links[{k}].class: no class {cls!r} in the Classes table")
        else:
            classes[first[cls]]["links"].append({f: v for f, v in own.items() if f != "class"})
            where[first[cls]].append(k)
    return classes, where


@dataclass(frozen=True)
class Problem:
    """One scenario problem, placed: table (None: the scenario as a whole), row, field."""

    table: str | None
    row: int | None  # 0-based table row
    field: str | None
    message: str
    text: str  # the sentence shown to the user


_LISTS = "nodes|links|trains|possessions|train_classes|class_links"
_ITEM = re.compile(rf"^({_LISTS})\[(\d+)\](?:\.(\w+)(?:\[(\d+)\])?(?:\.(\w+))?)?: (.*)$")
_TABLE = re.compile(rf"^({_LISTS}): (.*)$")
#: a stop's fields as the Trains table's stops cell names them
_STOP_PARTS = MappingProxyType({"earliest_min": "after", "dwell_min": "dwell"})


def _place(tables, rows, name: str, index: int, field, sub, part) -> tuple[str, int, str | None]:
    """(table, table row, column) of an item's field in the scenario's list `name`."""
    if name == "train_classes" and field == "links" and sub is not None:
        at = (rows or {}).get("train_classes.links") or []
        k = at[index][int(sub)] if index < len(at) and int(sub) < len(at[index]) else None
        links = (rows or {}).get("class_links") or []
        row = links[k] if k is not None and k < len(links) else int(sub)
        return "class_links", row, part
    table = {"train_classes": "classes"}.get(name, name)
    found = (rows or {}).get(table) or []
    return table, found[index] if index < len(found) else index, field


def locate_problems(
    problems: list[str],
    tables: dict[str, pd.DataFrame] | None = None,
    rows: dict[str, list] | None = None,
) -> list[Problem]:
    """Place each `field: problem` of a ScenarioError in its table row and column."""
    out = []
    for p in problems:
        if m := _ITEM.match(p):
            name, index, field, sub, part, msg = m.groups()
            table, row, field = _place(tables, rows, name, int(index), field, sub, part)
            ident = _row_id(tables, table, row)
            label = LABELS.get(field, field) if field else None
            if table == "trains" and field == "stops" and sub is not None:
                extra = _STOP_PARTS.get(part or "")
                label = f"stops (stop {int(sub) + 1}{', ' + extra if extra else ''})"
            where = f"{TITLES[table]} row {row + 1}" + (f" ({ident})" if ident else "")
            text = f"{where}, {label}: {msg}" if label else f"{where}: {msg}"
            out.append(Problem(table, row, field, msg, text))
        elif m := _TABLE.match(p):
            name, msg = m.groups()
            table = {"train_classes": "classes"}.get(name, name)
            out.append(Problem(table, None, None, msg, f"{TITLES[table]}: {msg}"))
        else:
            field, _, msg = p.partition(": ")
            out.append(Problem(None, None, field or None, msg or p, p))
    return out


def _row_id(tables, name: str, row: int) -> str | None:
    if not tables or name not in tables or row >= len(tables[name]):
        return None
    key = {"possessions": "link", "class_links": "class"}.get(name, "id")
    value = tables[name].reset_index(drop=True).iloc[row].get(key)
    if _missing(value):
        return None
    text = str(value)  # a pasted 50 MB id names its row, but is not repeated whole
    return text if len(text) <= MAX_ROW_ID else text[: MAX_ROW_ID - 1] + "…"


# --- clock times -------------------------------------------------------------------


def to_clock(name: str, df: pd.DataFrame, shift_start: datetime) -> pd.DataFrame:
    """The table with its time columns as `datetime.time` values."""
    out = df.copy()
    for c in TIME_FIELDS.get(name, ()):
        out[c] = [None if _missing(v) else clock_of(v, shift_start) for v in out[c]]
        out[c] = out[c].astype(object)
    if name == "trains" and "stops" in out:  # the holds' `after` times
        out["stops"] = [stops_to_clock(v, shift_start) for v in out["stops"]]
    return out


def from_clock(name: str, df: pd.DataFrame, shift_start: datetime) -> pd.DataFrame:
    """Inverse of `to_clock`: time columns back to minutes (numbers pass through)."""
    out = df.copy()
    for c in TIME_FIELDS.get(name, ()):
        if c not in out:
            continue
        out[c] = [v if (t := as_time(v)) is None else minutes_of(t, shift_start) for v in out[c]]
    if name == "trains" and "stops" in out:
        out["stops"] = [stops_from_clock(v, shift_start) for v in out["stops"]]
    return typed(name, out)
