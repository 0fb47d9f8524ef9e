"""The first-come-first-served baseline: what a dispatcher does without an optimiser.

Trains in order of requested departure, each on its earliest conflict-free path
given the trains before it (earliest arrival: every step costs one step,
whatever it is), never reconsidering a train once placed, never reordering.
"Conflict-free" is the planner's own rule book (`Occupancy` counts the same
capacity rows the model has) and the result is checked by the independent
validator, so the baseline is a real, valid plan priced with the scenario's
objective — the bar every congested row must clear.

    python bench/fcfs.py SCENARIO.json        # objective, loads delivered, completed
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from mineplan_core.model.expansion import Expansion, expand  # noqa: E402
from mineplan_core.model.routes import Plan, plan_cost  # noqa: E402
from mineplan_core.model.scenario import Scenario, load_scenario  # noqa: E402
from mineplan_core.results.kpis import plan_kpis  # noqa: E402
from mineplan_core.results.plan import plan_tables  # noqa: E402
from mineplan_core.results.validate import validate  # noqa: E402
from mineplan_core.solve.occupancy import Occupancy  # noqa: E402
from mineplan_core.solve.prioritised import departure_order, plan_train  # noqa: E402


def fcfs_plan(exp: Expansion) -> Plan:
    """Every train in departure order on its earliest path around those before it."""
    occ = Occupancy(exp)
    time_only = np.full(exp.net.n_arcs, exp.scenario.time_step_min)  # a step is a step
    plan = [None] * len(exp.legs)
    for legs in departure_order(exp):
        for r in plan_train(exp, legs, occ, step_costs=time_only):
            plan[r.leg] = r
            occ.book(r)
    return plan


def fcfs(scenario: Scenario) -> dict:
    """The baseline's objective (the scenario's weights), loads delivered, trains
    completed, and the validator's verdict."""
    exp = expand(scenario)
    plan = fcfs_plan(exp)
    tables = plan_tables(exp, plan)
    report = validate(scenario, tables.schedule, tables.trains)
    kpis = plan_kpis(scenario, tables.schedule, tables.trains)
    return {
        "objective": plan_cost(exp, plan),
        "loads_delivered": kpis["loads_delivered"],
        "trains_completed": int((tables.trains["status"] == "completed").sum()),
        "valid": report.ok,
    }


if __name__ == "__main__":
    print(fcfs(load_scenario(sys.argv[1])))
