"""The Live page's tables as a dispatcher reads them: clock times, plain column names.

The files a replay writes (`cycles.csv`, movement authorities) keep their contract
columns; these are only the tables on screen.
"""

from __future__ import annotations

from datetime import datetime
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


def cycles_view(cycles: pd.DataFrame, shift_start: datetime | None = None) -> pd.DataFrame:
    """`cycles.csv` rows: each re-planning cycle's clock time, solve time, gap, changes."""
    gap = 100 * cycles["gap"].where(cycles["gap"] < 1e9)
    return pd.DataFrame(
        {
            "Cycle": cycles["cycle"],
            "At": _clock(cycles["now_min"], shift_start),
            "Solve time (s)": cycles["solve_s"].astype(float).round(2),
            "Gap (%)": gap.astype(float).round(2),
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
