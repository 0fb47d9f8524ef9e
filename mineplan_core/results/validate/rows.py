"""Reading what is to be checked: schedule rows and train statuses, typed and cleaned."""

from __future__ import annotations

import io
import math
import unicodedata
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from .report import Violation, mins

TOL = 1e-6  # minutes; durations and gaps within this are treated as exact
_DECIMALS = 6  # times are rounded to this many decimals before overlap tests

_STRING_COLUMNS = ["train", "resource", "from_node", "to_node", "activity"]
_NUMBER_COLUMNS = ["leg", "seq", "start_min", "end_min"]


@dataclass(frozen=True)
class Row:
    """One schedule row, cleaned up."""

    train: str
    leg: int
    seq: int
    resource: str
    from_node: str
    to_node: str
    start: float
    end: float
    activity: str

    @property
    def when(self) -> str:
        return f"{mins(self.start)}-{mins(self.end)} min"


def check_columns(schedule: pd.DataFrame) -> None:
    """Raise a ValueError naming every required column the schedule lacks."""
    missing = [c for c in SCHEDULE_COLUMNS if c not in schedule.columns]
    if missing:
        raise ValueError(
            f"schedule is missing column(s) {', '.join(missing)}; "
            f"expected {','.join(SCHEDULE_COLUMNS)}"
        )


def typed_rows(schedule: pd.DataFrame) -> tuple[list[Row], list[Violation]]:
    """Rows of a schedule with typed fields, and a `bad_time` violation per row whose
    start or end is not a finite number (those rows are left out of every other
    check). ValueError on text where a number belongs."""
    check_columns(schedule)
    df = schedule[SCHEDULE_COLUMNS].copy()
    for col in _NUMBER_COLUMNS:
        values = pd.to_numeric(df[col], errors="coerce")
        bad = values.isna()
        if col in ("leg", "seq"):  # whole numbers (infinite times are judged per row)
            finite = values.abs() < math.inf
            bad |= ~finite | (finite & (values != values.round()))
        if bad.any():
            where = ", ".join(str(i) for i in df.index[bad][:5])
            raise ValueError(f"schedule column {col} has non-numeric or bad values (rows {where})")
        df[col] = values
    for col in _STRING_COLUMNS:
        df[col] = df[col].fillna("").astype(str).str.strip()
    rows, bad_times = [], []
    for r in df.itertuples(index=False, name=None):
        start, end = float(r[6]), float(r[7])
        if not (math.isfinite(start) and math.isfinite(end)):
            bad_times.append(
                Violation(
                    "bad_time",
                    r[0],
                    r[3],
                    start,
                    end,
                    f"Train {r[0]}'s {r[8]} row on {r[3]} has a time that is not a finite "
                    f"number ({start:g}-{end:g} min).",
                )  # fmt: skip
            )
            continue
        rows.append(
            Row(
                r[0],
                int(r[1]),
                int(r[2]),
                r[3],
                r[4],
                r[5],
                round(start, _DECIMALS),
                round(end, _DECIMALS),
                r[8],
            )  # fmt: skip
        )
    return rows, bad_times


def _read_csv(path: str | Path, what: str, columns: list[str], **options) -> pd.DataFrame:
    """A CSV file as a table; ValueError naming the file when it is not UTF-8 text,
    empty, or not CSV. Text columns are normalised to NFC, as ids are (scenario.py)."""
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ValueError(f"{what} {path}: cannot read it ({exc.strerror})") from exc
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{what} {path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at position "
            f"{exc.start}); save it as UTF-8"
        ) from exc
    if not text.strip():
        raise ValueError(f"{what} {path}: the file is empty (expected the header "
                         f"{','.join(columns)})")  # fmt: skip
    try:
        df = pd.read_csv(io.StringIO(unicodedata.normalize("NFC", text)), **options)
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise ValueError(f"{what} {path}: not a CSV table ({str(exc).strip()})") from exc
    return df


def read_schedule(schedule_csv: str | Path) -> pd.DataFrame:
    """Read a schedule CSV, keeping ids as text; ValueError if columns are missing."""
    df = _read_csv(
        schedule_csv,
        "schedule",
        SCHEDULE_COLUMNS,
        dtype={c: str for c in _STRING_COLUMNS},
        keep_default_na=False,
        skipinitialspace=True,
    )
    df.columns = [str(c).strip() for c in df.columns]
    check_columns(df)
    return df


def read_trains(trains_csv: str | Path) -> pd.DataFrame:
    """Read a trains.csv (train, status, finish_min); ValueError if columns are missing."""
    df = _read_csv(trains_csv, "trains file", TRAINS_COLUMNS,
                   dtype={"train": str, "status": str}, keep_default_na=False)  # fmt: skip
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in TRAINS_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(
            f"trains file is missing column(s) {', '.join(missing)}; "
            f"expected {','.join(TRAINS_COLUMNS)}"
        )
    return df


def statuses(trains: pd.DataFrame | None) -> dict[str, tuple[str, float | None]] | None:
    """train -> (status, finish_min or None) from a trains table; None without one."""
    if trains is None:
        return None
    out = {}
    for r in trains[TRAINS_COLUMNS].itertuples(index=False, name=None):
        finish = pd.to_numeric(pd.Series([r[2]]), errors="coerce").iloc[0]
        out[str(r[0]).strip()] = (str(r[1]).strip(), None if pd.isna(finish) else float(finish))
    return out
