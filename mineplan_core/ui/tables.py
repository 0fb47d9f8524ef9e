"""A scenario as the dashboard's editable tables, and back; problems located by table row.

`split_scenario` turns a scenario dict (`Scenario.model_dump(by_alias=True)`) into
"meta" (name, time step, horizon, weights, solver) and four tables: nodes, links,
possessions and trains (stops as text, "North Yard → A"; commas work too, spaces are part
of a name). `join_scenario` turns possibly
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
from datetime import datetime, time, timedelta
from types import MappingProxyType

import pandas as pd

TABLES = ("nodes", "links", "possessions", "trains")
COLUMNS = MappingProxyType(
    {
        "nodes": ("id", "kind", "tracks", "loading_min", "loop_capacity", "km"),
        "links": ("id", "from", "to", "kind", "capacity", "run_min", "run_min_back"),
        "possessions": ("link", "start_min", "end_min"),
        "trains": ("id", "depart_node", "depart_min", "stops"),
    }
)
TITLES = MappingProxyType(
    {"nodes": "Nodes", "links": "Links", "possessions": "Possessions", "trains": "Trains"}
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
    }
)
INTEGER_FIELDS = frozenset({"tracks", "loop_capacity", "capacity"})
NUMBER_FIELDS = frozenset(
    {"loading_min", "km", "run_min", "run_min_back", "start_min", "end_min", "depart_min"}
)
#: the time columns of each table (minutes from the horizon start)
TIME_FIELDS = MappingProxyType({"possessions": ("start_min", "end_min"), "trains": ("depart_min",)})
DAY_MIN = 24 * 60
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


#: what separates the stops in the Trains table's one text cell: an arrow or a comma.
#: Not spaces: a stop is a node id, and ids may hold spaces ("North Yard"); so a node
#: id holding a separator cannot be written there (`separator_problems` says so).
STOP_SEPARATORS = ("→", ",")
_SEPARATOR = re.compile("|".join(map(re.escape, STOP_SEPARATORS)))


def split_stops(text) -> list[str]:
    """'North Yard → A' or 'North Yard, A' -> ['North Yard', 'A'] (spaces around a
    separator are not part of a name)."""
    if isinstance(text, list | tuple):
        return [str(s).strip() for s in text if str(s).strip()]
    return [s.strip() for s in _SEPARATOR.split(str(text)) if s.strip()]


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
    """(meta, tables) of a scenario dict: everything but the four lists, and the lists."""
    meta = {k: v for k, v in data.items() if k not in TABLES}
    tables = {}
    for name in TABLES:
        cols = COLUMNS[name]
        rows = []
        for item in data.get(name) or []:
            row = {c: item.get(c) for c in cols}
            if name == "trains":
                row["stops"] = " → ".join(item.get("stops") or [])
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


def join_scenario(meta: dict, tables: dict[str, pd.DataFrame]) -> tuple[dict, dict[str, list[int]]]:
    """(scenario dict, rows): the dict for `parse_scenario` and, per table, the table
    row of each item. Empty cells are left out (defaults apply, required fields are
    reported missing); rows with every cell empty are skipped."""
    data = dict(meta)
    rows: dict[str, list[int]] = {}
    for name in TABLES:
        df = tables.get(name)
        items, where = [], []
        records = [] if df is None else df.reset_index(drop=True).to_dict("records")
        for i, record in enumerate(records):
            item = {}
            for field in COLUMNS[name]:
                value = record.get(field)
                if _missing(value):
                    continue
                item[field] = split_stops(value) if field == "stops" else _cell(field, value)
            if item:
                items.append(item)
                where.append(i)
        data[name] = items
        rows[name] = where
    return data, rows


@dataclass(frozen=True)
class Problem:
    """One scenario problem, placed: table (None: the scenario as a whole), row, field."""

    table: str | None
    row: int | None  # 0-based table row
    field: str | None
    message: str
    text: str  # the sentence shown to the user


_ITEM = re.compile(r"^(nodes|links|trains|possessions)\[(\d+)\](?:\.(\w+)(?:\[(\d+)\])?)?: (.*)$")
_TABLE = re.compile(r"^(nodes|links|trains|possessions): (.*)$")


def locate_problems(
    problems: list[str],
    tables: dict[str, pd.DataFrame] | None = None,
    rows: dict[str, list[int]] | None = None,
) -> list[Problem]:
    """Place each `field: problem` of a ScenarioError in its table row and column."""
    out = []
    for p in problems:
        if m := _ITEM.match(p):
            name, index, field, sub, msg = m.groups()
            index = int(index)
            row = rows[name][index] if rows and index < len(rows.get(name, [])) else index
            ident = _row_id(tables, name, row)
            label = LABELS.get(field, field) if field else None
            if field == "stops" and sub is not None:
                label = f"stops (stop {int(sub) + 1})"
            where = f"{TITLES[name]} row {row + 1}" + (f" ({ident})" if ident else "")
            text = f"{where}, {label}: {msg}" if label else f"{where}: {msg}"
            out.append(Problem(name, row, field, msg, text))
        elif m := _TABLE.match(p):
            name, msg = m.groups()
            out.append(Problem(name, None, None, msg, f"{TITLES[name]}: {msg}"))
        else:
            field, _, msg = p.partition(": ")
            out.append(Problem(None, None, field or None, msg or p, p))
    return out


def _row_id(tables, name: str, row: int) -> str | None:
    if not tables or name not in tables or row >= len(tables[name]):
        return None
    key = "link" if name == "possessions" else "id"
    value = tables[name].reset_index(drop=True).iloc[row].get(key)
    if _missing(value):
        return None
    text = str(value)  # a pasted 50 MB id names its row, but is not repeated whole
    return text if len(text) <= MAX_ROW_ID else text[: MAX_ROW_ID - 1] + "…"


# --- clock times -------------------------------------------------------------------


def clock_of(minutes: float, shift_start: datetime) -> time:
    """Minutes from the horizon start as the clock time of day."""
    return (shift_start + timedelta(minutes=float(minutes))).time()


def minutes_of(t: time, shift_start: datetime) -> float:
    """A clock time as minutes after the shift start (the next such time within 24 h)."""
    of_day = t.hour * 60 + t.minute + t.second / 60
    start = shift_start.hour * 60 + shift_start.minute + shift_start.second / 60
    return round((of_day - start) % DAY_MIN, 6)


def clock_ok(horizon_min: float | None) -> bool:
    """Clock times are unambiguous when the horizon is shorter than a day."""
    return horizon_min is not None and 0 < float(horizon_min) < DAY_MIN


def to_clock(name: str, df: pd.DataFrame, shift_start: datetime) -> pd.DataFrame:
    """The table with its time columns as `datetime.time` values."""
    out = df.copy()
    for c in TIME_FIELDS.get(name, ()):
        out[c] = [None if _missing(v) else clock_of(v, shift_start) for v in out[c]]
        out[c] = out[c].astype(object)
    return out


_CLOCK_TEXT = re.compile(r"(?:\d{4}-\d\d-\d\d[T ])?(\d{1,2}):(\d\d)(?::(\d\d(?:\.\d*)?))?")


def as_time(value) -> time | None:
    """A cell as a clock time: time, datetime, or text '06:05', '06:05:00' or ISO."""
    if isinstance(value, datetime):
        return value.time()
    if isinstance(value, time):
        return value
    if isinstance(value, str) and (m := _CLOCK_TEXT.fullmatch(value.strip())):
        h, mnt, sec = int(m[1]), int(m[2]), float(m[3] or 0)
        if h < 24 and mnt < 60 and sec < 60:
            return time(h, mnt, int(sec))
    return None


def from_clock(name: str, df: pd.DataFrame, shift_start: datetime) -> pd.DataFrame:
    """Inverse of `to_clock`: time columns back to minutes (numbers pass through)."""
    out = df.copy()
    for c in TIME_FIELDS.get(name, ()):
        if c not in out:
            continue
        out[c] = [v if (t := as_time(v)) is None else minutes_of(t, shift_start) for v in out[c]]
    return typed(name, out)


# --- helpers for the Trains page -----------------------------------------------------


def next_train_ids(existing: list[str], n: int, prefix: str = "T") -> list[str]:
    """n ids `T01`, `T02`, ... not already taken."""
    taken, out, k = set(existing), [], 1
    while len(out) < n:
        tid = f"{prefix}{k:02d}"
        if tid not in taken:
            out.append(tid)
        k += 1
    return out


def fill_shift(
    n: int,
    interval_min: float,
    first_min: float,
    depots: list[str],
    loadouts: list[str],
    cycles: int = 1,
    existing_ids: list[str] | None = None,
) -> pd.DataFrame:
    """A trains table of n trains departing every `interval_min` from `first_min`,
    alternating over `depots`; each runs `cycles` times depot -> load-out -> depot,
    load-outs taken in turn."""
    if n < 1 or not depots or not loadouts or cycles < 1 or interval_min < 0:
        raise ValueError("need at least one train, depot, load-out and cycle")
    ids = next_train_ids(existing_ids or [], n)
    rows = []
    for i, tid in enumerate(ids):
        depot = depots[i % len(depots)]
        stops = []
        for c in range(cycles):
            stops += [loadouts[(i + c) % len(loadouts)], depot]
        rows.append(
            {
                "id": tid,
                "depart_node": depot,
                "depart_min": float(first_min + i * interval_min),
                "stops": " → ".join(stops),
            }
        )
    return typed("trains", pd.DataFrame(rows))
