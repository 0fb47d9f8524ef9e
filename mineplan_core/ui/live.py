"""The Live page's tables and notes as a dispatcher reads them: clock times, plain
column names, pins and closures in words.

The files a replay writes (`cycles.csv`, movement authorities) keep their contract
columns; these are only the tables on screen.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime, time, timedelta
from types import MappingProxyType

import pandas as pd

from ..results.kpis import fmt_time

#: why a train waits (`online.explain` causes) in words
CAUSE_WORDS = MappingProxyType(
    {
        "opposing": "a train coming the other way",
        "leader": "the train ahead",
        "loadout_queue": "another train loading",
        "room": "no room at the next stop",
        "possession": "a closed link",
        "hold": "its stop's hold or dwell",
        "none": "nothing: the plan's choice",
    }
)


def _clock(values, shift_start: datetime | None) -> list[str]:
    return ["" if pd.isna(v) else fmt_time(float(v), shift_start) for v in values]


def why_table(waits: pd.DataFrame, shift_start: datetime | None = None) -> pd.DataFrame:
    """`online.explain.why_waits` rows: who waits where, from and until when, for what."""
    return pd.DataFrame(
        {
            "Train": waits["train"],
            "Waits at": waits["place"],
            "From": _clock(waits["start_min"], shift_start),
            "Until": _clock(waits["end_min"], shift_start),
            "Minutes": waits["minutes"].astype(float).round(1),
            "Because of": [CAUSE_WORDS.get(c, str(c)) for c in waits["cause"]],
            "Waits for": waits["other"].fillna(""),
        }
    )


#: the cycles table's short name for what each cycle's gap is measured to
_GAP_TO = {"uncoupled": "every train alone", "lp": "LP relaxation", "mip": "MIP bound",
           "trust region": "trust region", "none": "no bound", "": ""}  # fmt: skip


def bound_label(kind: str) -> str:
    return _GAP_TO.get(str(kind), str(kind))


def cycles_view(cycles: pd.DataFrame, shift_start: datetime | None = None) -> pd.DataFrame:
    """`cycles.csv` rows: each re-planning cycle's clock time, solve time, gap, changes."""
    gap = 100 * cycles["gap"].where(cycles["gap"] < 1e9)
    return pd.DataFrame(
        {
            "Cycle": cycles["cycle"],
            "At": _clock(cycles["now_min"], shift_start),
            "Solve time (s)": cycles["solve_s"].astype(float).round(2),
            "Budget used (%)": (100 * cycles["budget_used"].astype(float)).round(0),
            "Gap (%)": gap.astype(float).round(2),
            "Gap to": cycles["bound_kind"].map(bound_label),
            "Trains changed": cycles["trains_changed"],
            "Loads done": cycles["loads_done"],
        }
    )


def authorities_view(table: pd.DataFrame, shift_start: datetime | None = None) -> pd.DataFrame:
    """Movement authorities: per train, in order, what it may use and when."""
    return pd.DataFrame(
        {
            "Train": table["train"],
            "Order": table["seq"],
            "On": table["resource"],
            "From": table["from_node"],
            "To": table["to_node"].fillna(""),
            "Doing": table["activity"],
            "May enter at": _clock(table["earliest_entry_min"], shift_start),
            "Must leave by": _clock(table["latest_exit_min"], shift_start),
        }
    )


@dataclass(frozen=True)
class ClosureNote:
    """A link the dispatcher closed, and the trains already authorised over it (who
    keep their authority: the closure starts once they have cleared the link)."""

    link: str
    from_min: float
    until_min: float
    #: (train, minute it enters the link, or entered it if already on it), in order
    kept: tuple[tuple[str, float], ...]

    def sentence(self, shift_start: datetime | None = None) -> str:
        head = (
            f"{self.link} closed from {fmt_time(self.from_min, shift_start)} until "
            f"{fmt_time(self.until_min, shift_start)}"
        )
        if not self.kept:
            return f"{head}; no train is authorised over it."
        trains = ", ".join(
            f"{t} at {fmt_time(m, shift_start)}" + (" (on it now)" if m < self.from_min else "")
            for t, m in self.kept
        )
        return (
            f"{head}. Trains already authorised keep their authority: {trains} — the "
            "closure starts once they have cleared the link."
        )


def closure_note(executed: pd.DataFrame, link: str, now_min: float, minutes: float) -> ClosureNote:
    """Who keeps an authority over `link` closed now for `minutes`: the trains whose
    committed movements (`ShiftSimulator.executed`) use it before the closure ends."""
    on = executed[
        (executed["resource"] == link)
        & (executed["end_min"] > now_min)
        & (executed["start_min"] < now_min + minutes)
    ].sort_values("start_min")
    first = on.groupby("train", sort=False)["start_min"].min()
    kept = tuple((str(t), float(m)) for t, m in first.items())
    return ClosureNote(link, now_min, now_min + minutes, kept)


def pin_words(pin, shift_start: datetime | None = None) -> str:
    """A pin in words with its clock time: 'T01 and T02 meet on X2-X3 at 06:40',
    'T03 leaves G at 07:10' (not `PinMeet(...)` in minutes)."""
    at = fmt_time(pin.at_min, shift_start)
    if hasattr(pin, "train_a"):
        return f"{pin.train_a} and {pin.train_b} meet on {pin.link} at {at}"
    return f"{pin.train} leaves {pin.node} at {at}"


def minutes_into_shift(clock: time, shift_start: datetime) -> float:
    """A clock time as minutes from the shift start (a time before the start is the
    next day's: a night shift runs past midnight)."""
    at = datetime.combine(shift_start.date(), clock)
    if at < shift_start:
        at += timedelta(days=1)
    return (at - shift_start).total_seconds() / 60


def trains_headline(summary: dict, total: int) -> str:
    """How the shift's trains ended, as plain text (ids are the user's: shown with
    st.text or escaped): home, on their way, and the never-departed ones by name."""
    counts = summary["trains"]
    never = summary.get("trains_never_departed", [])
    named = f": {', '.join(map(str, never))}" if never else ""
    home, on_way = counts.get("completed", 0), counts.get("en_route", 0)
    left = f"{len(never)} never departed{named}"
    return f"{home} of {total} trains home, {on_way} on their way, {left}."
