"""Downloads of a plan: schedule CSV, timetable workbook, figure PNG and HTML.

PNG export uses kaleido 1.x, which drives a Chromium-family browser through
choreographer. We never download a browser: when `BROWSER_PATH` is unset we
point it at the system's Chromium (Debian: /usr/bin/chromium), and MathJax is
switched off so the page loads nothing from the network.
"""

from __future__ import annotations

import io
import os
import re
import shutil
from datetime import datetime
from numbers import Real

import pandas as pd
import plotly.graph_objects as go
from openpyxl import Workbook
from openpyxl.styles import Font, PatternFill
from openpyxl.utils import get_column_letter

from ..model.scenario import Scenario
from .kpis import plan_kpis, timetable

SYSTEM_BROWSERS = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")
HEADER_FILL = PatternFill("solid", fgColor="DDE3EA")
ALL_TRAINS = "All trains"


def schedule_csv_bytes(schedule: pd.DataFrame) -> bytes:
    """The schedule table as UTF-8 CSV, without the index."""
    return schedule.to_csv(index=False).encode("utf-8")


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
            ws.cell(row=i, column=j, value=None if pd.isna(v) else v)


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
    ws["A1"] = scenario.name
    ws["A1"].font = Font(bold=True, size=14)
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
    everyone["A1"] = f"{scenario.name} — every train, by time"
    everyone["A1"].font = Font(bold=True, size=13)
    by_time = table.sort_values(["start_min", "train", "leg", "seq"], kind="stable")
    _write_table(everyone, ["train", *cols], by_time[["train", *cols]].values.tolist(), 3)
    everyone.freeze_panes = "B4"
    everyone.auto_filter.ref = f"A3:{get_column_letter(len(cols) + 1)}{len(by_time) + 3}"
    _autosize(everyone)
    ids = list(dict.fromkeys([*trains["train"], *(t.id for t in scenario.trains)]))
    status = dict(zip(trains["train"], trains["status"], strict=True))
    for tid in ids:
        sheet = wb.create_sheet(_sheet_title(str(tid), taken))
        sheet["A1"] = f"Train {tid} — {status.get(tid, 'not in plan')}"
        sheet["A1"].font = Font(bold=True, size=13)
        mine = table[table["train"] == tid]
        _write_table(sheet, cols, mine[cols].values.tolist(), start_row=3)
        sheet.freeze_panes = "A4"
        _autosize(sheet)
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()


def ensure_browser() -> str | None:
    """Point kaleido at a system Chromium (via BROWSER_PATH) unless one is set already."""
    if os.environ.get("BROWSER_PATH"):
        return os.environ["BROWSER_PATH"]
    for path in (*SYSTEM_BROWSERS, shutil.which("chromium"), shutil.which("google-chrome")):
        if path and os.path.isfile(path) and os.access(path, os.X_OK):
            os.environ["BROWSER_PATH"] = path
            return path
    return None


def figure_png_bytes(fig: go.Figure, width: int = 1600, height: int = 900, scale: int = 2) -> bytes:
    """Render a figure to PNG with kaleido and the system Chromium, fully offline."""
    import kaleido  # imported here: only PNG export needs it

    ensure_browser()
    opts = dict(format="png", width=width, height=height, scale=scale)
    return kaleido.calc_fig_sync(fig, opts=opts, kopts=dict(mathjax=False))


def figure_html_bytes(fig: go.Figure) -> bytes:
    """A standalone HTML page of the figure, plotly.js included inline (works offline)."""
    return fig.to_html(include_plotlyjs=True, full_html=True).encode("utf-8")
