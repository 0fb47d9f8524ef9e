"""A train's stops as the Trains table's one text cell, holds included (issue 21).

A stop is its node id; a stop with a hold carries it in brackets after the name:
`North Yard → G1 (after 09:30, dwell 5) → North Yard`. `after` is the earliest time
the train may leave the stop (a clock time where the editors show clock times, else
minutes from the horizon start), `dwell` the minimum minutes it stands there. Either
may be left out, in either order; `;` separates them as well as `,`, and `min` may
follow a number.

Brackets belong to a name unless they start with `after` or `dwell`: a place called
`Yard (north)` stays a place. Stops are separated by arrows or commas outside
brackets. The table holds minutes (`after 90`); `stops_to_clock` / `stops_from_clock`
turn the `after` times into clock times for the editors and back, leaving every other
character as typed, so a bad hold is shown and named as typed.
"""

from __future__ import annotations

import re
from datetime import datetime

from .clock import as_time, clock_of, minutes_of

#: what separates the stops in the cell (outside brackets): an arrow or a comma
STOP_SEPARATORS = ("→", ",")
_SEPARATOR = re.compile("|".join(map(re.escape, STOP_SEPARATORS)))
#: a hold: a bracket at the end of a stop whose text starts with `after` or `dwell`
_HOLD = re.compile(r"^(?P<node>.*?)\s*\((?P<terms>\s*(?:after|dwell)\b[^()]*)\)\s*$", re.I)
_TERM = re.compile(r"^(after|dwell)\s+(.+?)(?:\s*min)?$", re.I)
_AFTER = re.compile(r"(\(\s*(?:after|dwell)\b[^()]*\))", re.I)
_AFTER_VALUE = re.compile(r"(\bafter\s+)([^,;()]+?)(\s*(?:min)?\s*(?:[,;)]|$))", re.I)
#: a hold's term name -> the stop object's field
TERMS = {"after": "earliest_min", "dwell": "dwell_min"}
HOLD_HINT = "write e.g. 'G1 (after 09:30, dwell 5)'"


def split_segments(text: str) -> list[str]:
    """The stops of the cell, as typed (trimmed): split at separators outside brackets
    (where brackets do not pair up, at every separator)."""
    out, depth, start = [], 0, 0
    text = str(text)
    if text.count("(") != text.count(")"):
        return [s.strip() for s in _SEPARATOR.split(text) if s.strip()]
    for i, ch in enumerate(text):
        depth += (ch == "(") - (ch == ")")
        if depth == 0 and ch in STOP_SEPARATORS:
            out.append(text[start:i])
            start = i + 1
    out.append(text[start:])
    return [s.strip() for s in out if s.strip()]


def _number(value: str) -> float | str:
    try:
        return float(value.strip().replace("\u2212", "-"))
    except ValueError:
        return value.strip()  # the validator names it: not a number


def parse_stop(segment: str) -> tuple[str | dict, str | None]:
    """(stop, problem): a node id, or `{"node", "earliest_min"?, "dwell_min"?}` for the
    scenario; `problem` names what in the brackets is no hold (None: all of it is).

    A value that is no number is passed on as text, for the validator to name."""
    m = _HOLD.match(segment)
    if m is None:
        return segment, None
    stop: dict = {"node": m["node"].strip()}
    for term in (t.strip() for t in re.split("[,;]", m["terms"])):
        if not term:
            continue
        t = _TERM.match(term)
        if t is None:
            return stop, f"{term!r} is not a hold: {HOLD_HINT}"
        field = TERMS[t[1].lower()]
        if field in stop:
            return stop, f"{t[1].lower()!r} is given twice"
        stop[field] = _number(t[2])
    return stop, None


def parse_stops(text) -> tuple[list, list[tuple[int, str]]]:
    """(stops, problems) of a cell: each stop as `parse_stop` reads it; problems as
    (stop index, problem)."""
    if isinstance(text, list | tuple):
        return [s.strip() if isinstance(s, str) else s for s in text], []
    stops, problems = [], []
    for j, segment in enumerate(split_segments(text)):
        stop, problem = parse_stop(segment)
        stops.append(stop)
        if problem:
            problems.append((j, problem))
    return stops, problems


def _minutes_text(value: float) -> str:
    return f"{float(value):g}"


def format_stop(stop) -> str:
    """One stop of a scenario dict as the cell's text (minutes from the horizon start);
    a stop object without a hold is just its node."""
    if not isinstance(stop, dict):
        return str(stop)
    terms = []
    if stop.get("earliest_min") is not None:
        terms.append(f"after {_minutes_text(stop['earliest_min'])}")
    if stop.get("dwell_min"):
        terms.append(f"dwell {_minutes_text(stop['dwell_min'])}")
    node = str(stop.get("node"))
    return f"{node} ({', '.join(terms)})" if terms else node


def format_stops(stops) -> str:
    return " → ".join(format_stop(s) for s in stops or [])


def _clock_text(minutes: float, shift_start: datetime) -> str:
    t = clock_of(minutes, shift_start)
    return f"{t:%H:%M:%S}" if t.second else f"{t:%H:%M}"


def _each_after(text, convert) -> str:
    """`text` with each hold's `after` value replaced by `convert(value)` (None: kept)."""
    if not isinstance(text, str):
        return text

    def value(m: re.Match) -> str:
        new = convert(m[2].strip())
        return m[0] if new is None else f"{m[1]}{new}{m[3]}"

    return _AFTER.sub(lambda hold: _AFTER_VALUE.sub(value, hold[0]), text)


def stops_to_clock(text, shift_start: datetime):
    """The cell with its `after` minutes as clock times (text as typed elsewhere)."""

    def convert(v: str) -> str | None:
        n = _number(v.removesuffix("min").strip())
        return _clock_text(n, shift_start) if isinstance(n, float) and n >= 0 else None

    return _each_after(text, convert)


def stops_from_clock(text, shift_start: datetime):
    """Inverse of `stops_to_clock`: clock times after `after` back to minutes (a number
    typed there stays minutes, as in the departure column)."""

    def convert(v: str) -> str | None:
        t = as_time(v)
        return None if t is None else _minutes_text(minutes_of(t, shift_start))

    return _each_after(text, convert)
