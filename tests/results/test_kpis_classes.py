"""KPIs per train class and the objective's per-train delay weights (issue 21), on a
hand-made plan.

A -10- B -10- G (load-out, loading 5), 5-min steps. E (class `empty`) runs A -> G and
waits 5 min at B; L (class `loaded`: 1.5x slower, loads 2x longer, delay_weight 1.5,
priority 2) leaves G 30 min late, loads 10 min and runs home in 15 + 15 min; N (no
class) is cancelled.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import pandas as pd
import pytest

from mineplan_core.model.scenario import Scenario, parse_scenario
from mineplan_core.results.columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from mineplan_core.results.kpis import NO_CLASS, class_kpis, timetable_objective, with_classes
from mineplan_core.results.plan import Plan
from mineplan_core.results.validate import validate
from mineplan_core.results.writers import write_plan_files
from tests.helpers import abg_line


def scenario(classes: bool = True) -> Scenario:
    loaded = {"class": "loaded", "priority": 2} if classes else {}
    return parse_scenario(abg_line(**{
        "train_classes": [{"id": "empty"},
                          {"id": "loaded", "run_factor": 1.5, "loading_factor": 2,
                           "delay_weight": 1.5}] if classes else [],
        "trains": [{"id": "E", "depart_node": "A", "stops": ["G"],
                    **({"class": "empty"} if classes else {})},
                   {"id": "L", "depart_node": "G", "stops": ["A"], **loaded},
                   {"id": "N", "depart_node": "A", "stops": ["B"]}],
    }))  # fmt: skip


def plan() -> Plan:
    rows = [("E", 1, 1, "A-B", "A", "B", 0, 10, "run"),
            ("E", 1, 2, "B", "B", "B", 10, 15, "wait"),
            ("E", 1, 3, "B-G", "B", "G", 15, 25, "run"),
            ("L", 1, 1, "G", "G", "G", 30, 40, "load"),
            ("L", 1, 2, "B-G", "G", "B", 40, 55, "run"),
            ("L", 1, 3, "A-B", "B", "A", 55, 70, "run")]  # fmt: skip
    schedule = pd.DataFrame(rows, columns=SCHEDULE_COLUMNS).astype(
        {"start_min": float, "end_min": float}
    )
    trains = pd.DataFrame([("E", "completed", 25.0), ("L", "completed", 70.0),
                           ("N", "cancelled", None)], columns=TRAINS_COLUMNS)  # fmt: skip
    return Plan(schedule, pd.DataFrame(), trains)


def test_the_hand_made_plan_is_valid_in_class_times():
    p = plan()
    assert validate(scenario(), p.schedule, p.trains).ok


def test_class_kpis_one_row_per_class_and_no_class():
    table = class_kpis(scenario(), plan()).set_index("class")
    assert list(table.index) == ["empty", "loaded", NO_CLASS]
    assert table.loc["empty"].tolist() == [1, 0, 1, 5.0, 0.0, 5.0]
    assert table.loc["loaded"].tolist() == [1, 1, 1, 0.0, 30.0, 30.0]
    assert table.loc[NO_CLASS].tolist() == [1, 0, 0, 0.0, 0.0, 0.0]
    p = plan()  # a schedule and trains table beside it read alike
    assert class_kpis(scenario(), p.schedule, p.trains).equals(class_kpis(scenario(), p))


def test_a_class_without_trains_has_no_mean_delay():
    data = json.loads(scenario().to_json())
    data["train_classes"].append({"id": "crew"})
    table = class_kpis(parse_scenario(data), plan()).set_index("class")
    assert table.loc["crew", "trains"] == 0 and pd.isna(table.loc["crew", "mean_delay_min"])


def test_the_delay_factor_weights_waiting_and_late_departure_only():
    p = plan()
    # running and loading 20 + 40 = 60 unweighted; E waits 5 x 1; L is 30 min late
    # x priority 2 x delay_weight 1.5; N cancelled: M = 10000 unweighted
    assert timetable_objective(scenario(), p.schedule, p.trains) == pytest.approx(
        60 + 5 + 30 * 3 + 10000
    )
    assert timetable_objective(scenario(classes=False), p.schedule, p.trains) == pytest.approx(
        60 + 5 + 30 + 10000
    )


def test_summary_json_has_classes_only_with_train_classes(tmp_path):
    p = plan()
    summary = {"status": "optimal", "objective": 1.0}
    assert with_classes(scenario(classes=False), summary, p.schedule, p.trains) is summary
    result = SimpleNamespace(scenario=scenario(), schedule=p.schedule, trains=p.trains,
                             summary=summary)  # fmt: skip
    write_plan_files(result, tmp_path)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["status"] == "optimal" and written["objective"] == 1.0
    assert [c["class"] for c in written["classes"]] == ["empty", "loaded", NO_CLASS]
    assert written["classes"][1]["late_departure_min"] == 30.0
    assert "classes" not in summary  # the result's own summary is left as it was
