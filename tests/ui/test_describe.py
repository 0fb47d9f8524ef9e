"""Words and numbers the dashboard shows: routes, diffs, verdicts, comparisons, axes."""

from __future__ import annotations

import math
from datetime import datetime
from pathlib import Path

import plotly.graph_objects as go

from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.scenario import load_scenario
from mineplan_core.ui.changes import scenario_diff
from mineplan_core.ui.describe import (
    branches,
    comparison_rows,
    number_text,
    progress_text,
    route_options,
    status_label,
    verdict,
)
from mineplan_core.ui.present import same_axes, sized

DATA = Path(__file__).resolve().parents[2] / "data"


def test_routes_only_when_the_network_branches():
    """The paper's line (a siding beside it) is one route; a line with spurs has a route
    between each pair of ends."""
    line = load_scenario(DATA / "paper_case2.json")
    assert not branches(line) and list(route_options(line)) == ["All places (by km)"]
    spurs = generate_scenario(trains=2, hours=1, loops=1, loadouts=2, seed=0)
    routes = route_options(spurs)
    assert branches(spurs)
    ends = {tuple(r[::len(r) - 1]) for r in routes.values() if r}  # fmt: skip
    assert ("A", "Z") in ends and ("G1", "G2") in ends and len(ends) == 6
    a_to_g2 = next(r for r in routes.values() if r and r[0] == "A" and r[-1] == "G2")
    assert a_to_g2[-2] in {lk.from_ for lk in spurs.links if lk.to == "G2"}


def test_scenario_diff_names_each_change():
    """Changed fields by item id, added and removed items, settings; nothing if equal."""
    a = load_scenario(DATA / "paper_case3.json").model_dump(by_alias=True)
    b = load_scenario(DATA / "paper_case3.json").model_dump(by_alias=True)
    assert scenario_diff(a, b) == []
    b["links"][2]["capacity"] = 2
    b["trains"] = b["trains"][:2] + [{**b["trains"][2], "id": "New"}]
    b["solver"]["time_limit_s"] = 5
    diff = scenario_diff(a, b)
    assert "Links B-G-loop · capacity: 1 → 2" in diff
    assert "Trains: removed Mtest03" in diff and "Trains: added New" in diff
    assert "time limit (s): 60 → 5" in diff


def test_scenario_diff_says_times_as_clock_times_in_plain_words():
    """A possession added on B-G 10-30 min reads '06:10–06:30' from a 06:00 shift, a
    moved departure reads as clock times under its column's name; no field ids."""
    a = load_scenario(DATA / "paper_case3.json").model_dump(by_alias=True)
    b = load_scenario(DATA / "paper_case3.json").model_dump(by_alias=True)
    b["possessions"] = [{"link": "B-G", "start_min": 10.0, "end_min": 30.0}]
    b["trains"][0]["depart_min"] = 15.0
    b["horizon_min"] = 40.0
    diff = scenario_diff(a, b, datetime(2026, 1, 5, 6, 0))
    assert "Possessions: added B-G 06:10–06:30" in diff
    assert "Trains Mtest01 · departs at: 06:00 → 06:15" in diff
    assert "horizon (min): 20 → 40" in diff
    assert not any("_min" in line or "depart_" in line for line in diff)


def test_verdict_levels():
    """Optimal and clean is success; time limit a warning; violations an error."""
    ok = {"status": "optimal", "method": "mip", "gap": 0.0, "validation": {"ok": True}}
    assert verdict(ok)[0] == "success"
    late = {**ok, "status": "time_limit", "gap": 0.05}
    level, text = verdict(late)
    assert level == "warning" and "Time limit reached" in text and "5.00 %" in text
    bad = {**ok, "validation": {"ok": False, "violations": [{"kind": "x"}]}}
    assert verdict(bad)[0] == "error" and "1 violation" in verdict(bad)[1]


def test_progress_lines_skip_unknown_numbers():
    """nan incumbent/bound/gap are left out of the live log and the status title."""
    nan = float("nan")
    assert progress_text("build", "building", nan, nan, nan) == "**build** — building"
    line = progress_text("mip", "improved", 305.0, 291.75, 0.0434)
    assert line.endswith("incumbent 305.0 · bound 291.8 · gap 4.34 %")
    assert status_label("mip", 305.0, nan, math.inf).startswith("MIP: improving the plan (")


def test_comparison_rows_say_which_plan_is_better():
    """Less waiting in B is 'better' for B; more cancellations is worse; 0 is neutral."""
    a = {"trains_completed": 3, "trains_cancelled": 0, "total_wait_min": 30.0,
         "loads_by_loadout": {"G": 2}, "objective": 100.0, "gap": 0.1}  # fmt: skip
    b = {"trains_completed": 3, "trains_cancelled": 1, "total_wait_min": 12.5,
         "loads_by_loadout": {"G": 3}, "objective": 90.0, "gap": 0.0}  # fmt: skip
    rows = {r["metric"]: r for r in comparison_rows(a, b)}
    assert rows["Total waiting (min)"]["better"] is True
    assert rows["Total waiting (min)"]["change_text"] == "−17.5 · B better"
    assert rows["Trains cancelled"]["better"] is False
    assert rows["Trains completed"]["better"] is None
    assert rows["Trains completed"]["change_text"] == "±0"
    assert rows["· loads at G"]["change"] == 1
    assert rows["Gap (%)"]["A"] == 10.0
    assert "Gap (%)" not in {r["metric"] for r in comparison_rows(a, b, solver=False)}


def test_number_text():
    """Integers plain, small numbers two decimals, signed changes with a real minus."""
    assert number_text(6.0) == "6" and number_text(42.64) == "42.6" and number_text(1.234) == "1.23"
    assert number_text(-3, signed=True) == "−3" and number_text(2, signed=True) == "+2"
    assert number_text(None) == "—"


def test_same_axes_takes_the_union_of_both_ranges():
    """Two figures end up with the same x and y ranges, covering both."""
    f1 = go.Figure(layout=dict(xaxis=dict(range=[0, 10]), yaxis=dict(range=[0, 3])))
    f2 = go.Figure(layout=dict(xaxis=dict(range=[5, 20]), yaxis=dict(range=[-1, 2])))
    a, b = same_axes(f1, f2)
    assert list(a.layout.xaxis.range) == list(b.layout.xaxis.range) == [0, 20]
    assert list(a.layout.yaxis.range) == [-1, 3]
    assert list(f1.layout.xaxis.range) == [0, 10]  # the originals are untouched


def test_sized_scales_fonts_only_in_presentation():
    """sized() sets the height; in presentation it also enlarges the fonts."""
    fig = go.Figure(go.Scatter(x=[0], y=[0], text=["a"], textfont=dict(size=10)))
    fig.update_layout(font=dict(size=13))
    assert sized(fig, 500).layout.height == 500 and sized(fig, 500).layout.font.size == 13
    big = sized(fig, 700, presentation=True)
    assert big.layout.font.size > 13 and big.data[0].textfont.size > 10


def test_plan_highlights_name_the_last_train_the_longest_wait_and_the_missing():
    """The sentences say how many complete, who finishes last and waits most, and list
    cancelled and still-running trains."""
    import pandas as pd

    from mineplan_core.ui.describe import plan_highlights

    trains = pd.DataFrame(
        {
            "train": ["T1", "T2", "T3", "T4"],
            "status": ["completed", "completed", "cancelled", "en_route"],
            "finish_min": [50.0, 75.0, float("nan"), float("nan")],
        }
    )
    kpis = {
        "wait_by_train": pd.DataFrame({"train": ["T1", "T2"], "wait_min": [3.0, 9.0]}),
        "total_wait_min": 12.0,
        "loads_by_loadout": {"G": 2},
    }
    lines = plan_highlights(kpis, trains)
    assert lines[0] == "**2 of 4** trains complete their trips. The last, T2, finishes at T+1:15."
    assert "most T2 (9 min)" in lines[1]
    assert "Cancelled: **T3**." in lines and "Still running at the end: **T4**." in lines
    no_wait = plan_highlights({**kpis, "total_wait_min": 0.0}, trains)
    assert "No train waits anywhere, and every train leaves on time." in no_wait


def test_highlights_name_late_departures_even_when_no_train_waits():
    """Two trains leaving 10 and 15 min late with no wait on the way: the highlights
    never say nobody waits, and name both with their clock times and minutes."""
    import pandas as pd

    from mineplan_core.ui.describe import plan_highlights

    trains = pd.DataFrame(
        {"train": ["T1", "T2", "T3"], "status": ["completed"] * 3, "finish_min": [15.0, 35, 25]}
    )
    delays = pd.DataFrame(
        {"train": ["T1", "T2", "T3"], "requested_min": [0.0, 10, 0],
         "departs_min": [0.0, 25, 10], "delay_min": [0.0, 15, 10]}
    )  # fmt: skip
    kpis = {
        "wait_by_train": pd.DataFrame({"train": ["T1", "T2", "T3"], "wait_min": [0.0] * 3}),
        "total_wait_min": 0.0,
        "departure_delay_by_train": delays,
        "loads_by_loadout": {},
    }
    lines = plan_highlights(kpis, trains, datetime(2026, 1, 5, 6, 0))
    assert not any("anywhere" in line for line in lines)
    [late] = [line for line in lines if line.startswith("Late departures")]
    assert "**2 trains, 25 min**" in late
    assert late.index("T2 leaves 06:25 (15 min late)") < late.index("T3 leaves 06:10 (10 min")
