"""The writers: schedule CSV, timetable workbook, JSON without inf/nan, plan folders."""

from __future__ import annotations

import io
import json
from datetime import datetime

import pandas as pd
from openpyxl import load_workbook

from mineplan_core.results.writers import (
    json_text,
    schedule_csv_bytes,
    timetable_excel_bytes,
    write_csv,
    write_json,
)
from tests.helpers import SCHEDULE_COLS, case3_siding, trains_frame


def plan():
    """Paper case 3: Mtest01 runs and loads, Mtest02 takes the siding, Mtest03 cancelled."""
    s, schedule = case3_siding()
    trains = trains_frame(
        [("Mtest01", "completed", 20.0), ("Mtest02", "completed", 20.0),
         ("Mtest03", "cancelled", None)]
    )  # fmt: skip
    return s, schedule, trains


def test_schedule_csv_round_trips():
    """The CSV has the schedule's columns and rows and reads back equal."""
    _, schedule, _ = plan()
    back = pd.read_csv(io.BytesIO(schedule_csv_bytes(schedule)))
    assert list(back.columns) == SCHEDULE_COLS
    pd.testing.assert_frame_equal(back, schedule, check_dtype=False)


def test_excel_has_summary_and_one_sheet_per_train():
    """The workbook has a Summary sheet then one sheet per train with its rows."""
    s, schedule, trains = plan()
    summary = {"status": "optimal", "objective": 35.0, "validation": {"ok": True, "violations": []}}
    summary["trains_completed"] = 2
    data = timetable_excel_bytes(s, schedule, trains, summary, shift_start=datetime(2024, 5, 1, 6))
    wb = load_workbook(io.BytesIO(data))
    assert wb.sheetnames == ["Summary", "All trains", "Mtest01", "Mtest02", "Mtest03"]
    items = {r[0]: r[1] for r in wb["Summary"].iter_rows(min_row=4, values_only=True) if r[0]}
    assert items["status"] == "optimal" and items["objective"] == 35.0
    assert items["validation.ok"] is True
    assert items["trains_completed"] == 2 and items["loads_total"] == 1
    names = [r[0] for r in wb["Summary"].iter_rows(min_row=4, values_only=True)]
    assert names.count("trains_completed") == 1  # summary and KPIs are not listed twice
    rows = list(wb["Mtest01"].iter_rows(min_row=3, values_only=True))
    header, body = rows[0], rows[1:]
    assert header[:3] == ("leg", "seq", "activity")
    assert [r[2] for r in body] == ["run", "run", "load"]
    assert body[0][header.index("start")] == "06:00"
    assert len(list(wb["Mtest03"].iter_rows(min_row=4))) == 0  # cancelled: header only


def test_excel_all_trains_sheet_lists_every_occupation_by_clock_time():
    """The "All trains" sheet has every schedule row once, ordered by start, with the
    train and HH:MM clock times from the shift start."""
    s, schedule, trains = plan()
    data = timetable_excel_bytes(s, schedule, trains, {}, shift_start=datetime(2024, 5, 1, 22, 0))
    wb = load_workbook(io.BytesIO(data))
    rows = list(wb["All trains"].iter_rows(min_row=3, values_only=True))
    header, body = rows[0], rows[1:]
    assert header[:2] == ("train", "leg")
    col = {h: i for i, h in enumerate(header)}
    assert len(body) == len(schedule)
    got = [(r[col["train"]], r[col["start"]], r[col["end"]]) for r in body]
    assert got == [
        ("Mtest01", "22:00", "22:05"),
        ("Mtest01", "22:05", "22:15"),
        ("Mtest02", "22:10", "22:20"),
        ("Mtest01", "22:15", "22:20"),
    ]


def test_json_has_no_inf_or_nan_and_csv_keeps_the_columns_asked_for(tmp_path):
    """JSON output writes inf and nan as null (JSON has neither) and ends with a newline;
    a CSV written with columns has exactly those, in that order."""
    value = {"gap": float("inf"), "bound": float("nan"), "legs": (1, 2.5), "ok": True}
    want = {"gap": None, "bound": None, "legs": [1, 2.5], "ok": True}
    assert json.loads(json_text(value)) == want
    write_json(value, tmp_path / "summary.json")
    text = (tmp_path / "summary.json").read_text(encoding="utf-8")
    assert text.endswith("}\n") and "Infinity" not in text and "NaN" not in text
    _, schedule, _ = plan()
    write_csv(schedule, tmp_path / "s.csv", ["activity", "train"])
    back = pd.read_csv(tmp_path / "s.csv")
    assert list(back.columns) == ["activity", "train"] and len(back) == len(schedule)


HOSTILE = '=HYPERLINK("http://attacker.example/x","click")'


def test_excel_timetable_has_no_formula_cell_whatever_the_names():
    """Issue 20: a scenario named like a formula (names are free text) and a note in the
    summary that starts with "+" become plain text cells, never formulas."""
    s, schedule, trains = plan()
    s = s.model_copy(update={"name": HOSTILE})
    summary = {"method": "+cmd|' /C calc'!A0", "objective": -12.5, "note": "@SUM(A1)"}
    book = load_workbook(io.BytesIO(timetable_excel_bytes(s, schedule, trains, summary)))
    texts = []
    for ws in book.worksheets:
        for row in ws.iter_rows():
            for cell in row:
                assert cell.data_type != "f", (ws.title, cell.coordinate, cell.value)
                if isinstance(cell.value, str):
                    texts.append(cell.value)
    assert "'" + HOSTILE in texts and "'+cmd|' /C calc'!A0" in texts and "'@SUM(A1)" in texts
    assert not [t for t in texts if t.startswith(("=", "+", "-", "@"))]
    values = {ws.cell(r, 1).value: ws.cell(r, 2).value for ws in book.worksheets[:1]
              for r in range(1, ws.max_row + 1)}  # fmt: skip
    assert values["objective"] == -12.5  # a negative number stays a number


def test_csv_cells_are_neutralised_but_numbers_stay_numbers(tmp_path):
    table = pd.DataFrame({"variant": [1, 2], "reason": ["-5 trains late", "fine"],
                          "objective": [-3.5, 2.0], "note": ["=1+1", "@x"]})  # fmt: skip
    write_csv(table, tmp_path / "t.csv")
    back = pd.read_csv(tmp_path / "t.csv")
    assert back["reason"].tolist() == ["'-5 trains late", "fine"]
    assert back["note"].tolist() == ["'=1+1", "'@x"]
    assert back["objective"].tolist() == [-3.5, 2.0]  # numbers, not text
    assert schedule_csv_bytes(table) == (tmp_path / "t.csv").read_bytes()


def test_the_audit_csv_neutralises_names_and_notes(tmp_path):
    from mineplan_core.store import Store, audit_csv
    from tests.helpers import paper_case

    store = Store(str(tmp_path / "audit.db"))
    scenario = paper_case(2).model_copy(update={"name": HOSTILE})
    store.save_scenario(scenario, note="-10 minutes at G")
    text = audit_csv(store.audit_log()).decode("utf-8")
    cells = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    every = [c for column in cells.columns for c in cells[column]]
    assert every and not [c for c in every if c.startswith(("=", "+", "-", "@"))]
    assert any(HOSTILE in c for c in every)
    store.close()


def test_times_are_written_without_binary_noise(tmp_path):
    """A 0.7-min step: 12 steps are 8.399999999999999 in floating point; files say 8.4."""
    schedule = pd.DataFrame({"train": ["T"], "start_min": [12 * 0.7], "end_min": [13 * 0.7]})
    assert schedule["start_min"][0] != 8.4  # the noise is real
    write_csv(schedule, tmp_path / "s.csv")
    assert (tmp_path / "s.csv").read_text().splitlines()[1] == "T,8.4,9.1"
    assert json.loads(json_text({"t": 12 * 0.7})) == {"t": 8.4}
