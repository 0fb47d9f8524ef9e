"""How sure a plan's numbers are: each plan's quality, and whether a difference between
two plans is more than the solver's own uncertainty.

A plan stopped at its time limit has an objective (what it costs) and a bound (no plan
of its scenario costs less): the best plan of that scenario lies somewhere between the
two, so a plan is only known to within its absolute gap, objective − bound. Two plans
whose objectives differ by no more than the larger of their two gaps may swap places
with more search time: Compare then says "within the solver's noise" instead of
"better", for the objective and for every operational KPI (the solver trades those
against each other inside the objective, so their changes are no surer than it is).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

NOISE_WORDS = "within the solver's noise"
#: the same for a manager's slides, which say nothing of the solver
CLOSE_WORDS = "too close to call"


def _finite(x) -> float | None:
    if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
        return None
    return float(x)


@dataclass(frozen=True)
class Quality:
    """How good a plan is known to be: proven optimal, within a gap of its bound, or
    unknown (no bound); and whether the solver stopped at its time limit."""

    status: str
    objective: float | None
    bound: float | None
    seconds: float | None

    @property
    def proven(self) -> bool:
        return self.status == "optimal"

    @property
    def abs_gap(self) -> float:
        """How far the plan may be from the best of its scenario (inf: unknown)."""
        if self.proven and self.objective is not None:
            return 0.0
        if self.objective is None or self.bound is None:
            return math.inf
        return max(self.objective - self.bound, 0.0)

    @property
    def rel_gap(self) -> float | None:
        if self.objective is None or math.isinf(self.abs_gap):
            return None
        return self.abs_gap / max(abs(self.objective), 1e-9)

    @property
    def timed_out(self) -> bool:
        return self.status == "time_limit"

    def text(self) -> str:
        """'proven optimal', 'within 17.8 % of its bound (stopped at the time limit
        after 10 s)', 'no bound: how good is unknown' ..."""
        if self.status in ("infeasible", "error") or self.objective is None:
            return "no workable plan"
        if self.proven:
            return "proven optimal"
        stop = ""
        if self.timed_out:
            after = f" after {self.seconds:.0f} s" if self.seconds is not None else ""
            stop = f" (stopped at the time limit{after})"
        if self.rel_gap is None:
            return f"not proven: no bound, so how far from the best is unknown{stop}"
        return f"within {100 * self.rel_gap:.1f} % of its bound{stop}"

    def plain(self) -> str:
        """The same for a manager: 'the best possible plan', 'the best plan found in 10 s'."""
        if self.status in ("infeasible", "error") or self.objective is None:
            return "no workable plan"
        if self.proven:
            return "the best possible plan"
        took = (
            ""
            if self.seconds is None
            else " in under a second"
            if self.seconds < 1
            else f" in {self.seconds:.0f} s"
        )
        return f"the best plan found{took}, not proven the best possible"


def plan_quality(summary: Mapping) -> Quality:
    """A plan's quality from its solver summary."""
    return Quality(
        status=str(summary.get("status", "error")),
        objective=_finite(summary.get("objective")),
        bound=_finite(summary.get("bound")),
        seconds=_finite(summary.get("total_s")),
    )


@dataclass(frozen=True)
class Verdict:
    """Which plan is better by the objective, and whether that is sure."""

    sure: bool
    better: str | None  # "A", "B", or None (equal, unknown, or within the noise)
    difference: float | None  # objective B − A
    noise: float  # the larger of the two plans' absolute gaps
    text: str

    @property
    def plain(self) -> str:
        """For a manager's slides: only a verdict that is not sure is worth a word."""
        if self.sure or self.difference is None:
            return ""
        return (
            "A and B are too close to call: with more time to search, either could come out ahead."
        )


def compare(a: Quality, b: Quality) -> Verdict:
    """A's and B's objectives against the two plans' own uncertainty."""
    if a.objective is None or b.objective is None:
        return Verdict(False, None, None, math.inf, "No comparison: a plan has no objective.")
    diff = b.objective - a.objective
    noise = max(a.abs_gap, b.abs_gap)
    if abs(diff) < 1e-9:
        return Verdict(True, None, diff, noise, "Same objective in A and B.")
    winner = "B" if diff < 0 else "A"
    if abs(diff) > noise:
        why = (
            "both proven optimal"
            if noise == 0
            else f"more than the larger of the two plans' gaps to their bounds ({noise:,.1f})"
        )
        return Verdict(
            True, winner, diff, noise, f"{winner} is better by {abs(diff):,.1f} ({why})."
        )
    size = "unknown" if math.isinf(noise) else f"{noise:,.1f}"
    return Verdict(
        False,
        None,
        diff,
        noise,
        f"The objectives differ by {abs(diff):,.1f}: {NOISE_WORDS} (the larger of the two "
        f"plans' gaps to their bounds is {size}); more solve time could reverse it.",
    )


def hedge(rows: list[dict], verdict: Verdict, words: str = NOISE_WORDS) -> list[dict]:
    """Compare's KPI rows (`describe.comparison_rows`) with no "better" where the
    verdict is not sure: such a change is said to be `words` (within the noise)."""
    if verdict.sure:
        return rows
    out = []
    for row in rows:
        if row.get("better") is None:
            out.append(row)
            continue
        text = row["change_text"].split(" · ")[0]
        out.append({**row, "better": None, "change_text": f"{text} · {words}"})
    return out
