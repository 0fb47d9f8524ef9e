"""Minutes from the horizon start as clock times from a shift start, and back."""

from __future__ import annotations

import re
from datetime import datetime, time, timedelta

DAY_MIN = 24 * 60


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
