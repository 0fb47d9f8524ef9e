"""Time-window decomposition: re-optimise the plan one overlapping window at a time.

For long horizons (24 h and more) the full MIP is too big to improve quickly. The
plan is improved window by window instead: inside [T, T + W) every arc of every
leg is free, outside it everything is fixed to the current plan, and the small MIP
that remains (warm-started from the plan, so never worse) is solved. Windows
overlap by half, so a meet or a queue that straddles one boundary lies inside
the next window. The stitched plan is simply the current vector: it satisfies
every row of the full model by construction, and the validator checks it again.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np

from .. import interrupt
from ..model.formulation import Formulation
from .backends.highs import HighsOptions, solve_mip

T = TypeVar("T")


def window_masks(form: Formulation, start: int, width: int) -> np.ndarray:
    """Variables free in the window [start, start + width): arcs wholly inside it."""
    c = form.ts.cand
    free = np.zeros(form.n_vars, dtype=bool)
    free[: form.n_x] = (c.t0 >= start) & (c.t1 < start + width)
    free[form.n_x :] = (form.y_step > start) & (form.y_step < start + width)
    return free


def train_masks(form: Formulation, legs: list[int]) -> np.ndarray:
    """Variables free when the trains owning `legs` are re-planned: all their arcs."""
    free = np.zeros(form.n_vars, dtype=bool)
    free[: form.n_x] = np.isin(form.ts.cand.leg, legs)
    free[form.n_x :] = True  # directions follow from the arcs
    return free


def _sub_mip(form: Formulation, best: np.ndarray, free: np.ndarray, limit: float, settings):
    opts = HighsOptions(
        time_limit_s=limit,
        mip_rel_gap=settings.mip_rel_gap,
        threads=settings.threads,
        seed=settings.seed,
        # presolve off: with a warm start and fixed columns HiGHS 1.16's
        # presolve loses better points (measured: 1778 vs 1827 at 60 legs)
        extra={"presolve": "off"},
    )
    return solve_mip(form, opts, warm_start=best, fix_zero=~free, fix_values=best)


def _improve(
    form: Formulation,
    x: np.ndarray,
    deadline: float,
    settings,
    say,
    stage: str,
    pieces: Sequence[T],
    free_of: Callable[[T], np.ndarray],
    words: Callable[[T], str],
    sub_limit_s: float,
    max_passes: int,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[np.ndarray, int]:
    """Re-solve each piece (its variables `free_of(piece)`, the rest fixed) in turn, for
    up to `max_passes` passes or until a pass gains nothing; (plan, pieces that improved).

    An improvement is said as `words(piece)` under `stage`."""
    best = np.asarray(x, dtype=float).copy()
    objective = float(form.cost @ best)
    improved = 0
    for _ in range(max_passes):
        gained = False
        for piece in pieces:
            left = 0.0 if interrupt.requested() else deadline - time.perf_counter()
            if left < 0.2 or (should_stop is not None and should_stop()):
                return best, improved
            free = free_of(piece)
            if not free.any():
                continue
            sub = _sub_mip(form, best, free, min(sub_limit_s, left), settings)
            if sub.has_solution and sub.objective < objective - 1e-9:
                best, objective = sub.x, sub.objective
                improved += 1
                gained = True
                say(stage, words(piece), objective, np.nan, np.nan)
        if not gained:
            break
    return best, improved


def improve_by_trains(
    form: Formulation,
    x: np.ndarray,
    deadline: float,
    settings,
    say,
    group: int = 4,
    sub_limit_s: float = 5.0,
    max_passes: int = 2,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[np.ndarray, int]:
    """Re-plan `group` trains at a time (neighbours in departure order), the rest fixed.

    Unlike a time window this may reorder trains (who loads first, who waits at
    the meet), which is where prioritised planning loses most.
    """
    from .greedy import train_order

    trains = train_order(form)
    say("trains", f"re-planning groups of {group} trains", float(form.cost @ x), np.nan, np.nan)
    stride = max(1, group // 2)

    def free_of(first: int) -> np.ndarray:
        return train_masks(form, [leg for t in trains[first : first + group] for leg in t])

    def words(first: int) -> str:
        names = ", ".join(form.ts.legs[t[0]].train for t in trains[first : first + group])
        return f"re-planning {names} improved the plan"

    firsts = range(0, max(1, len(trains) - group + stride), stride)
    return _improve(form, x, deadline, settings, say, "trains", firsts, free_of, words,
                    sub_limit_s, max_passes, should_stop)  # fmt: skip


# its signature parallels improve_by_trains' by design: improve.py calls both alike
def improve_by_windows(
    form: Formulation,
    x: np.ndarray,
    deadline: float,
    settings,
    say,
    window_min: float = 120.0,
    sub_limit_s: float = 5.0,
    max_passes: int = 2,
) -> tuple[np.ndarray, int]:
    """Sweep overlapping windows until no window improves or time runs out.

    Returns the improved vector and the number of windows whose MIP improved it.
    """
    n = form.ts.n_steps
    g = form.ts.scenario.time_step_min
    width = max(2, int(round(window_min / g)))
    stride = max(1, width // 2)

    def words(start: int) -> str:
        return f"window {start * g:g}-{(start + width) * g:g} min improved the plan"

    starts = range(0, max(1, n - stride + 1), stride)
    return _improve(form, x, deadline, settings, say, "windows", starts,
                    lambda start: window_masks(form, start, width), words,
                    sub_limit_s, max_passes)  # fmt: skip
