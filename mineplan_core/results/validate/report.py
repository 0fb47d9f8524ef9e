"""What the validator finds: violations, the report, and how times read in a message."""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field


@dataclass(frozen=True)
class Violation:
    """One broken rule: what, which train(s), where, when, and a plain sentence."""

    kind: str
    train: str
    resource: str
    start_min: float
    end_min: float
    message: str


@dataclass
class ValidationReport:
    """Every violation found in a schedule, ordered by time."""

    violations: list[Violation] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when the schedule breaks no rule."""
        return not self.violations

    def kinds(self) -> set[str]:
        """The distinct kinds of violation found."""
        return {v.kind for v in self.violations}

    def summary(self) -> str:
        """One line of counts per kind, then one line per violation."""
        if self.ok:
            return "valid: no violations"
        n = len(self.violations)
        counts = Counter(v.kind for v in self.violations)
        head = ", ".join(f"{c} {kind}" for kind, c in sorted(counts.items()))
        lines = [f"{n} violation{'s' if n > 1 else ''}: {head}"]
        lines += [f"- {v.message}" for v in self.violations]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """A JSON-ready dict: {"ok": bool, "violations": [...]}."""
        return {"ok": self.ok, "violations": [asdict(v) for v in self.violations]}


def mins(x: float) -> str:
    """A time for a message: 12.0 -> '12', 12.5 -> '12.5'."""
    return f"{x:g}"


def span(lo: float, hi: float) -> str:
    """'at 5 min' for an instant, 'during 5-10 min' for a period."""
    return f"at {mins(lo)} min" if lo == hi else f"during {mins(lo)}-{mins(hi)} min"


def names(trains: list[str]) -> str:
    """'A', 'A and B', or 'A, B and C'."""
    return trains[0] if len(trains) == 1 else ", ".join(trains[:-1]) + " and " + trains[-1]
