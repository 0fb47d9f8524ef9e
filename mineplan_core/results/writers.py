"""Every output file is written or serialised here: CSV, JSON, the Excel timetable,
whole output folders (the solve's three files are a contract; the replay folder's
files are assembled by `online/publish/outputs.py` and written with these).

A folder that other tools read must never hold half a run or a mix of two runs:
`atomic_folder` (`outfolder.py`) builds the files in a fresh temporary folder and
swaps it into place, and only over a previous output of the same command.
Figures are rendered to PNG/HTML by `plots/export.py`.
"""

from __future__ import annotations

import io
import json
import math
import re
from datetime import datetime
from numbers import Real
from pathlib import Path

import pandas as pd
from openpyxl import Workbook
from openpyxl.styles import Font, PatternFill
from openpyxl.utils import get_column_letter

from ..model.scenario import FORMULA_START, Scenario
from .columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from .kpis import plan_kpis, timetable, with_classes
from .outfolder import MARKER_NAME, OutputFolderError, atomic_folder, check_output_folder

# re-exported: callers write their folders through this module
__all__ = ["MARKER_NAME", "OutputFolderError", "atomic_folder", "check_output_folder"]

HEADER_FILL = PatternFill("solid", fgColor="DDE3EA")
ALL_TRAINS = "All trains"


#: decimals every written number keeps: the step's precision for any step given with at
#: most this many decimals (times are whole steps), and no binary noise (8.399999999999999)
DECIMALS = 9


def neutral(value):
    """A text that a spreadsheet would run as a formula, made plain text with a leading
    apostrophe (OWASP's rule); every other value unchanged. Numbers are not text: a
    negative number stays a number. The one place every workbook and human-facing CSV
    cell passes through (ids cannot start so: the scenario refuses them)."""
    if isinstance(value, str) and value.startswith(FORMULA_START):
        return "'" + value
    return value


def _number(value):
    """A float rounded to `DECIMALS`; anything else unchanged."""
    if isinstance(value, float) and math.isfinite(value):
        return round(value, DECIMALS)
    return value


def safe_table(table: pd.DataFrame) -> pd.DataFrame:
    """`table` as it may be written: text cells neutralised, floats rounded."""
    out = table.copy()
    for column in out.columns:
        col = out[column]
        if pd.api.types.is_float_dtype(col):
            out[column] = col.round(DECIMALS)
        elif col.dtype == object or pd.api.types.is_string_dtype(col):
            out[column] = col.map(lambda v: _number(neutral(v)))
    return out


def csv_bytes(table: pd.DataFrame) -> bytes:
    """A table as UTF-8 CSV without the index, every cell safe (`safe_table`)."""
    return safe_table(table).to_csv(index=False).encode("utf-8")


def _clean(value):
    """JSON has no inf/nan: write them as null; floats rounded to `DECIMALS`."""
    if isinstance(value, float):
        return round(value, DECIMALS) if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def json_text(value) -> str:
    """`value` as indented JSON, inf and nan as null (a summary, authorities, a tombstone)."""
    return json.dumps(_clean(value), indent=2)


def write_json(value, path: Path) -> None:
    """`json_text(value)` and a newline into the file `path`."""
    path.write_text(json_text(value) + "\n", encoding="utf-8")


def write_csv(table: pd.DataFrame, path: Path, columns: list[str] | None = None) -> None:
    """The table (only `columns`, in that order, if given) as CSV without the index,
    every cell safe (`safe_table`)."""
    path.write_bytes(csv_bytes(table if columns is None else table[columns]))


def schedule_csv_bytes(schedule: pd.DataFrame) -> bytes:
    """The schedule table as UTF-8 CSV, without the index (a download)."""
    return csv_bytes(schedule)


def _sheet_title(name: str, taken: set[str]) -> str:
    """A valid, unique Excel sheet name (<= 31 chars, none of []:*?/\\)."""
    base = re.sub(r"[\[\]:*?/\\]", "_", name).strip("'")[:31] or "train"
    title, n = base, 1
    while title.lower() in taken:
        n += 1
        title = f"{base[: 31 - len(str(n)) - 1]}~{n}"
    taken.add(title.lower())
    return title


def _write_table(ws, header: list[str], rows: list[list], start_row: int = 1) -> None:
    for j, h in enumerate(header, start=1):
        cell = ws.cell(row=start_row, column=j, value=h)
        cell.font, cell.fill = Font(bold=True), HEADER_FILL
    for i, row in enumerate(rows, start=start_row + 1):
        for j, v in enumerate(row, start=1):
            _put(ws, i, j, v)


def _put(ws, row: int, column: int, value):
    """One cell of a workbook, safe: openpyxl stores a text starting with "=" as a formula."""
    if not isinstance(value, str | list | dict) and pd.isna(value):
        value = None
    return ws.cell(row=row, column=column, value=_number(neutral(value)))


def _autosize(ws) -> None:
    for col in ws.columns:
        width = max((len(str(c.value)) for c in col if c.value is not None), default=8)
        ws.column_dimensions[get_column_letter(col[0].column)].width = min(60, width + 2)


def _scalar(v) -> bool:
    return v is None or isinstance(v, str | bool | Real)


def timetable_excel_bytes(
    scenario: Scenario,
    schedule: pd.DataFrame,
    trains: pd.DataFrame,
    summary: dict,
    *,
    shift_start: datetime | None = None,
) -> bytes:
    """An .xlsx workbook: a "Summary" sheet (solver summary, KPIs, train status), an
    "All trains" sheet (every occupation of every train by start time, clock times
    from `shift_start`), then one sheet per train with its timetable."""
    wb = Workbook()
    ws = wb.active
    ws.title = "Summary"
    taken = {"summary", ALL_TRAINS.lower()}
    _put(ws, 1, 1, scenario.name).font = Font(bold=True, size=14)
    kpis = plan_kpis(scenario, schedule, trains)
    pairs: list[list] = []
    for source in (summary, kpis):
        for key, value in source.items():
            if isinstance(value, dict):
                pairs += [[f"{key}.{k}", v] for k, v in value.items() if _scalar(v)]
            elif _scalar(value):
                pairs.append([key, value])
    first: dict = {}
    for item, v in pairs:
        first.setdefault(item, v)  # the solver summary's value wins over a recomputed KPI
    pairs = [[item, v] for item, v in first.items()]
    _write_table(ws, ["Item", "Value"], pairs, start_row=3)
    row = len(pairs) + 6
    waits = kpis["wait_by_train"].set_index("train")["wait_min"]
    status_rows = [
        [r.train, r.status, r.finish_min, float(waits.get(r.train, 0.0))]
        for r in trains.itertuples()
    ]
    _write_table(ws, ["Train", "Status", "Finish (min)", "Wait (min)"], status_rows, row)
    _autosize(ws)
    table = timetable(schedule, shift_start)
    cols = ["leg", "seq", "activity", "resource", "from_node", "to_node", "start", "end"]
    cols += ["duration_min", "start_min", "end_min"]
    everyone = wb.create_sheet(ALL_TRAINS)
    _put(everyone, 1, 1, f"{scenario.name} — every train, by time").font = Font(bold=True, size=13)
    by_time = table.sort_values(["start_min", "train", "leg", "seq"], kind="stable")
    _write_table(everyone, ["train", *cols], by_time[["train", *cols]].values.tolist(), 3)
    everyone.freeze_panes = "B4"
    everyone.auto_filter.ref = f"A3:{get_column_letter(len(cols) + 1)}{len(by_time) + 3}"
    _autosize(everyone)
    ids = list(dict.fromkeys([*trains["train"], *(t.id for t in scenario.trains)]))
    status = dict(zip(trains["train"], trains["status"], strict=True))
    for tid in ids:
        sheet = wb.create_sheet(_sheet_title(str(tid), taken))
        _put(sheet, 1, 1, f"Train {tid} — {status.get(tid, 'not in plan')}").font = Font(
            bold=True, size=13
        )
        mine = table[table["train"] == tid]
        _write_table(sheet, cols, mine[cols].values.tolist(), start_row=3)
        sheet.freeze_panes = "A4"
        _autosize(sheet)
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()


def write_plan_files(result, folder: Path) -> None:
    """A `PlanResult` as schedule.csv, trains.csv and summary.json in `folder`."""
    write_csv(result.schedule, folder / "schedule.csv", SCHEDULE_COLUMNS)
    write_csv(result.trains, folder / "trains.csv", TRAINS_COLUMNS)
    summary = result.summary
    if getattr(result, "scenario", None) is not None:  # a `classes` key with train classes
        summary = with_classes(result.scenario, summary, result.schedule, result.trains)
    write_json(summary, folder / "summary.json")


def write_outputs(result, out_dir: str | Path) -> Path:
    """Write a `PlanResult` as DIR/schedule.csv, DIR/trains.csv and DIR/summary.json,
    replacing DIR's previous solve output (atomically; see `outfolder.py`)."""
    with atomic_folder(out_dir, "solve") as tmp:
        write_plan_files(result, tmp)
    return Path(out_dir)
