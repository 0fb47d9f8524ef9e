"""Solving: from a scenario's model to the best validated plan within a deadline.

`plan_scenario` is the one entry point the CLI, the dashboard, the online loop
and the experiments call.
"""

from .pipeline import PlanResult, plan_scenario

__all__ = ["PlanResult", "plan_scenario"]
