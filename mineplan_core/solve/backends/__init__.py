"""Solver back-ends: the same `Formulation` arrays handed to a solver, one `SolveResult` back."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: progress callback: (phase, objective, bound, gap) while a solver runs
Progress = Callable[[str, float, float, float], None]


@dataclass
class SolveResult:
    """What a solver run returned: its status, the best point found, bound and gap."""

    status: str  # optimal | time_limit | feasible | infeasible | error
    x: np.ndarray | None
    objective: float
    bound: float
    gap: float
    solve_s: float
    handoff_s: float = 0.0
    backend: str = "highs"
    reduced_costs: np.ndarray | None = None  # LP relaxations only

    @property
    def has_solution(self) -> bool:
        return self.x is not None


def relative_gap(objective: float, bound: float) -> float:
    """(objective - bound) / |objective|, 0 when both are 0 (HiGHS' definition)."""
    if not np.isfinite(objective) or not np.isfinite(bound):
        return float("inf")
    if abs(objective) < 1e-9:
        return 0.0 if abs(bound) < 1e-9 else float("inf")
    return max(0.0, (objective - bound) / abs(objective))
