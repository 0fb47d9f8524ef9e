"""Properties of `score`: what the model charges for any valid schedule.

Issue 17: on RAS 2012 RDS1 a first-come-first-served plan the validator accepts
costs less (by the paper's terms) than the bound the product reported. Here the
same question on railways nobody designed (`tests/shapes.py`): every valid
schedule prioritised planning makes in a random order is scored, and its score is
never below the bound the product reports for the scenario, and the product's own
plan scores exactly the objective it reports, part by part.
"""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mineplan_core.model.expansion import expand
from mineplan_core.model.routes import plan_parts
from mineplan_core.model.scenario import parse_scenario
from mineplan_core.results.plan import plan_tables
from mineplan_core.results.score import score_schedule
from mineplan_core.solve import plan_scenario
from mineplan_core.solve.prioritised import prioritised_plan, trains_of
from tests.helpers import tiny
from tests.shapes import railways

CHEAP = settings(
    max_examples=15, deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)  # fmt: skip


@CHEAP
@given(railways(max_trains=4), st.randoms(use_true_random=False))
def test_score_of_any_valid_plan_is_at_least_the_bound(data, rnd):
    """Prioritised planning in a random order makes a valid schedule; the score of it is
    the model's cost of its routes, and never below the product's reported bound."""
    s = parse_scenario(data)
    result = plan_scenario(s, time_limit_s=1)
    assert result.validation.ok, result.validation.summary()
    exp = expand(s)
    order = trains_of(exp)
    rnd.shuffle(order)
    routes = prioritised_plan(exp, order)
    plan = plan_tables(exp, routes)
    score = score_schedule(s, plan.schedule, plan.trains)
    assert score.validation.ok, score.validation.summary()
    assert score.gap is None, score.gap.sentence()
    assert np.isclose(score.parts.total, plan_parts(exp, routes).total)
    tol = 1e-6 * max(1.0, abs(score.parts.total))
    assert score.parts.total >= result.summary["bound"] - tol
    # method mip on a tight delay band: its model is a restriction, its bound is not the
    # problem's; the bound it reports must still be
    banded = plan_scenario(s, time_limit_s=1, method="mip", band_min=5)
    assert score.parts.total >= banded.summary["bound"] - tol


@CHEAP
@given(st.booleans().flatmap(lambda classes: railways(max_trains=4, classes=classes)))
def test_score_of_the_products_plan_is_its_objective(data):
    """The product's own plan, scored from its files, costs what summary.json reports,
    and the summary's objective_parts are the score's parts; also with train classes,
    priorities and holds (a dwell's waits are priced once: found here)."""
    s = parse_scenario(data)
    result = plan_scenario(s, time_limit_s=1)
    score = score_schedule(s, result.schedule, result.trains)
    assert score.gap is None, score.gap.sentence()
    assert np.isclose(score.parts.total, result.summary["objective"])
    parts = result.summary["objective_parts"]
    assert np.allclose(score.parts.as_tuple(), [parts[k] for k in (
        "running", "waiting", "late_departure", "still_to_run", "cancellations")])  # fmt: skip


def test_a_delay_band_bound_is_not_reported_as_the_problems_bound():
    """Issue 17's investigation, found here: method mip solves the delay-band model, whose
    bound holds inside the band only. T0 must wait at A while eight opposing trains pass
    on a capacity-5 link, longer than its band: method auto's plan (whole model) is
    valid and scores below the band model's bound, which mip reported as the bound of
    the problem ("optimal", bound 1090 against a valid plan of 855). Now the band's bound
    is `band_bound` and the reported bound is one of the problem: every valid plan's
    score is at least it."""
    s = tiny("band_cuts_optimum")
    best = plan_scenario(s, time_limit_s=20)
    assert best.validation.ok
    score = score_schedule(s, best.schedule, best.trains)
    assert score.gap is None, score.gap.sentence()
    banded = plan_scenario(s, time_limit_s=20, method="mip")
    assert banded.validation.ok
    assert banded.summary["band_bound"] > score.parts.total  # the band cuts the optimum off
    assert banded.summary["bound"] <= score.parts.total + 1e-6
    assert banded.summary["status"] != "optimal"
