"""How sure a comparison is: each plan's quality, and "better" only beyond the noise."""

from __future__ import annotations

import math

from mineplan_core.ui.describe import comparison_rows, plain_verdict
from mineplan_core.ui.verdicts import NOISE_WORDS, compare, hedge, plan_quality
from tests.ui.apptest import edit, go, load_case, solve, texts

# the two plans: stopped at their 10-s time limits, 17.8 % and 22.6 % gaps
A = {"status": "time_limit", "objective": 1590.0, "bound": 1590.0 * (1 - 0.178), "total_s": 10.2}
B = {"status": "time_limit", "objective": 1517.0, "bound": 1517.0 * (1 - 0.226), "total_s": 10.1}
PROVEN_A = {"status": "optimal", "objective": 30.0, "bound": 30.0, "total_s": 0.4}
PROVEN_B = {"status": "optimal", "objective": 25.0, "bound": 25.0, "total_s": 0.3}


def test_each_plan_says_how_good_it_is_known_to_be():
    assert plan_quality(PROVEN_A).text() == "proven optimal"
    assert plan_quality(A).text() == (
        "within 17.8 % of its bound (stopped at the time limit after 10 s)"
    )
    no_bound = plan_quality({"status": "feasible", "objective": 9.0, "bound": -math.inf})
    assert no_bound.text().startswith("not proven: no bound")
    assert plan_quality({"status": "infeasible"}).text() == "no workable plan"


def test_a_difference_inside_the_gaps_is_noise_not_better():
    """1517 vs 1590 with gaps of 283 and 343: no winner, and it says so."""
    v = compare(plan_quality(A), plan_quality(B))
    assert not v.sure and v.better is None
    assert NOISE_WORDS in v.text and "342.8" in v.text  # the larger absolute gap
    assert v.difference == -73.0


def test_a_difference_beyond_both_gaps_is_better():
    tight_a = {**A, "bound": 1580.0}  # gap 10
    tight_b = {**B, "bound": 1500.0}  # gap 17
    v = compare(plan_quality(tight_a), plan_quality(tight_b))
    assert v.sure and v.better == "B" and "B is better by 73.0" in v.text
    proven = compare(plan_quality(PROVEN_A), plan_quality(PROVEN_B))
    assert proven.sure and proven.better == "B" and "both proven optimal" in proven.text


def test_kpi_rows_lose_their_better_within_the_noise():
    ka = {**A, "loads_total": 20, "total_wait_min": 300.0}
    kb = {**B, "loads_total": 21, "total_wait_min": 250.0}
    rows = comparison_rows(ka, kb)
    assert any(r["better"] for r in rows)  # without the verdict: "B better"
    hedged = {r["metric"]: r for r in hedge(rows, compare(plan_quality(A), plan_quality(B)))}
    assert all(r["better"] is None for r in hedged.values())
    assert hedged["Loads delivered"]["change_text"] == f"+1 · {NOISE_WORDS}"
    assert "better" not in " ".join(r["change_text"] for r in hedged.values())


def test_presentation_says_the_best_plan_found_in_so_many_seconds():
    assert plain_verdict(A)[1].startswith("The best plan found in 10 s;")
    assert plain_verdict(PROVEN_A)[1].startswith("The best possible plan (proven);")


def test_the_compare_page_says_how_sure_and_calls_noise_no_win(at):
    """Two real plans of case 3 (before and after a siding edit), then the same two
    with the issue's time-limit summaries (17.8 % and 22.6 % gaps): the page names each
    plan's quality, and the second time says "within the solver's noise" instead of
    "better" everywhere; the slide says it in plain words."""
    load_case(at, 3)
    go(at, "Plan")
    solve(at)
    go(at, "Network")
    edit(at, "links", {2: {"capacity": 2}})
    go(at, "Plan")
    solve(at)
    go(at, "Compare")
    shown = texts(at.markdown)
    assert "**How sure:** A proven optimal; B proven optimal." in shown
    plans = at.session_state["plans"]
    for plan, summary in zip(plans, (A, B), strict=True):
        plan["summary"] = {**plan["summary"], **summary}
    at.run()
    shown = texts(at.markdown)
    assert "A within 17.8 % of its bound (stopped at the time limit after 10 s)" in shown
    assert "B within 22.6 % of its bound" in shown and NOISE_WORDS in shown
    [table] = [d.value for d in at.dataframe if "KPI" in d.value.columns]
    changes = " ".join(table["Change B − A"])
    assert "better" not in changes and NOISE_WORDS in changes
    at.session_state["presentation"] = True
    go(at, "Compare")
    assert "too close to call" in texts(at.markdown)
    assert "B is the best plan found in 10 s" in texts(at.markdown)
