"""Drawn classes, holds, dwells and priorities on generated lines (issue 21).

Each seed draws a line (`generate_scenario`: depot -> load-out -> depot cycles) and
gives its trains random classes (run and loading factors, a per-link time, a delay
weight), priorities and holds/dwells at their load-outs. Both plans — prioritised
planning and the MIP — must run every main-line link in the class's own steps, load
in the class's own steps, leave no held stop before its hold, stand every dwell,
satisfy the validator (which reads each train's class on its own), and cost what
the model says; the prioritised plan, dwell waits written out, must be a feasible
point of the whole model at the same cost. So must the model's own greedy plan.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mineplan_core.model.expansion import expand
from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.routes import CandidateLookup, plan_cost, routes_from_vector
from mineplan_core.model.scenario import Scenario, parse_scenario
from mineplan_core.model.timespace import build_timespace
from mineplan_core.results.plan import plan_tables
from mineplan_core.results.validate import validate
from mineplan_core.solve.backends.highs import HighsOptions, solve_mip
from mineplan_core.solve.greedy import greedy_plan
from mineplan_core.solve.prioritised import prioritised_plan


def draw(seed: int) -> Scenario:
    rng = np.random.default_rng(seed)
    base = generate_scenario(trains=int(rng.integers(2, 6)), hours=3, step_min=5, loops=2,
                             loadouts=int(rng.integers(1, 3)), seed=seed)  # fmt: skip
    data = json.loads(base.to_json())
    links = [x["id"] for x in data["links"]]
    data["train_classes"] = [
        {"id": "loaded", "run_factor": float(rng.choice([1.0, 1.4, 2.0])),
         "loading_factor": float(rng.choice([1, 1.5])), "delay_weight": float(rng.choice([1, 2])),
         "links": [{"link": str(rng.choice(links)), "run_min": float(rng.integers(5, 30))}]},
        {"id": "slowish", "run_factor": 1.2},
    ]  # fmt: skip
    for t in data["trains"]:
        cls = [None, "loaded", "slowish"][int(rng.integers(0, 3))]
        if cls is not None:
            t["class"] = cls
        t["priority"] = float(rng.choice([1, 1, 2, 3]))
        for j in range(len(t["stops"]) - 1):  # never the last stop: a hold there is refused
            if rng.random() < 0.5:
                stop: dict = {"node": t["stops"][j]}
                if rng.random() < 0.6:
                    stop["earliest_min"] = float(rng.integers(0, 90))
                if rng.random() < 0.6:
                    stop["dwell_min"] = float(rng.integers(0, 25))
                t["stops"][j] = stop
    return parse_scenario(data)


def problems(s: Scenario, exp, routes) -> list:
    """What is wrong with a plan, by the validator and by hand."""
    tables = plan_tables(exp, routes)
    sch, g = tables.schedule, s.time_step_min

    def up(minutes: float) -> float:
        return math.ceil(minutes / g - 1e-9) * g

    out = [v.message for v in validate(s, sch, tables.trains).violations]
    for train in s.trains:
        rows = sch[sch["train"] == train.id].sort_values(["leg", "seq"])
        for r in rows.itertuples():
            cut = not isinstance(r.to_node, str)
            if r.activity == "run" and not cut and s.link(r.resource).kind != "siding":
                forward = s.link(r.resource).from_ == r.from_node
                if r.end_min - r.start_min != up(s.run_min(train.id, r.resource, forward)):
                    out.append(("class run", train.id, r.resource, r.start_min, r.end_min))
            loading = up(s.loading_min(train.id, r.resource)) if r.activity == "load" else 0
            if loading and r.end_min < s.plan_end_min and r.end_min - r.start_min != loading:
                out.append(("class load", train.id, r.start_min, r.end_min))
        for j, rule in enumerate(train.stop_rules[:-1]):
            before, after = rows[rows["leg"] == j + 1], rows[rows["leg"] == j + 2]
            runs = after[after["activity"] == "run"]
            if len(before) == 0 or len(runs) == 0:
                continue
            arrive, leave = before["end_min"].max(), runs["start_min"].min()
            if rule.earliest_min is not None and leave < up(rule.earliest_min):
                out.append(("hold", train.id, j, leave))
            if leave - arrive < up(rule.dwell_min):
                out.append(("dwell", train.id, j, arrive, leave))
    return out


@pytest.mark.parametrize("seed", range(8))
def test_drawn_classes_and_holds_are_honoured(seed):
    s = draw(seed)
    exp = expand(s)
    heuristic = prioritised_plan(exp)
    assert problems(s, exp, heuristic) == []
    whole = build_timespace(s, expansion=exp)
    form = build_formulation(whole)
    x = CandidateLookup(whole).vector(heuristic)
    assert x is not None, "the prioritised plan is not in the whole model"
    x = np.concatenate([x, np.zeros(form.n_vars - len(x))])
    assert form.n_vars == form.n_x  # the drawn lines have no capacity-2 links: no y
    ax = form.matrix @ x
    assert ((ax >= form.row_lo - 1e-6) & (ax <= form.row_hi + 1e-6)).all()
    assert form.cost @ x == pytest.approx(plan_cost(exp, heuristic))
    banded = build_timespace(s, band_min=60, expansion=exp)
    form = build_formulation(banded)
    res = solve_mip(form, HighsOptions(time_limit_s=20))
    assert res.x is not None
    routes = routes_from_vector(banded, res.x)
    assert plan_cost(exp, routes) == pytest.approx(res.objective)
    assert problems(s, exp, routes) == []
    # the model's own greedy (LP-guided planning, the online warm start): its chained
    # search reads a dwell's start arc (arrival t0, standing until t1)
    x = greedy_plan(form)
    ax = form.matrix @ x
    assert ((ax >= form.row_lo - 1e-6) & (ax <= form.row_hi + 1e-6)).all()
    routes = routes_from_vector(banded, x)
    assert plan_cost(exp, routes) == pytest.approx(form.cost @ x)
    assert problems(s, exp, routes) == []
