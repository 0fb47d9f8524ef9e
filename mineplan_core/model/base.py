"""The building blocks of every part of a scenario: ids, numbers, frozen models, the error.

One rule for every id in every file MinePlan reads (`Id`, `clean_id`), the numbers a
scenario holds, the frozen pydantic base of its parts and the `ScenarioError` that
names each field and its problem. `scenario.py` re-exports them.
"""

from __future__ import annotations

import unicodedata
from typing import Annotated, Literal, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationInfo

NodeKind = Literal["station", "junction", "loadout"]
LinkKind = Literal["main", "siding", "crossover"]
NonNegative = Annotated[float, Field(ge=0)]


#: what a spreadsheet reads as the start of a formula (OWASP, CSV injection)
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _clean_id(value: str, info: ValidationInfo | None) -> str:
    """One rule for every id and every reference to one, in every file MinePlan reads.

    Ids are compared exactly (the schedule CSV, the store, the movement authorities
    all carry them), so an id with edge spaces or a line break would name a
    different thing in a file that trims it: such ids are refused, not trimmed.
    An id is normalised to Unicode NFC, so one name typed in two forms (`Züg` with
    a precomposed or a combining umlaut) is one id; invisible format characters
    (zero-width spaces and joiners, bidirectional overrides: category Cf) would make
    two ids look alike, and an id that starts like a formula would run as one in a
    spreadsheet: both are refused. MinePlan's own scenarios (`internal` in the
    validation context: the online cycle's portals are `@T1`) may start with "@",
    which is also why no user's id can clash with them.
    """
    if value != value.strip():
        raise ValueError("must not start or end with spaces")
    if any(unicodedata.category(ch) == "Cc" for ch in value):
        raise ValueError("must not contain control characters such as a line break")
    invisible = [ch for ch in value if unicodedata.category(ch) == "Cf"]
    if invisible:
        raise ValueError(
            f"must not contain invisible format characters (U+{ord(invisible[0]):04X} "
            f"{unicodedata.name(invisible[0], 'format character')})"
        )
    internal = info is not None and bool((info.context or {}).get("internal"))
    if value.startswith(FORMULA_START) and not (internal and value.startswith("@")):
        raise ValueError(
            f"must not start with {value[0]!r}: a spreadsheet would read it as a formula"
        )
    return unicodedata.normalize("NFC", value)


def clean_id(value: str, field: str) -> str:
    """`value` as an id (see `_clean_id`), or ValueError naming `field`."""
    try:
        return _clean_id(value, None)
    except ValueError as exc:
        raise ValueError(f"{field}: {exc}") from None


#: an id of a node, link or train, or a reference to one
Id = Annotated[str, Field(min_length=1), AfterValidator(_clean_id)]


class ScenarioError(ValueError):
    """A scenario is invalid; `problems` lists every `field: problem` found."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("; ".join(problems))


M = TypeVar("M", bound=BaseModel)


def end_after_start(window: M) -> M:
    """An after-validator for a window model (a possession, a closure): `end_min` after
    `start_min`."""
    if window.end_min <= window.start_min:
        raise ValueError("end_min must be after start_min")
    return window


class _Frozen(BaseModel):
    # numbers must be finite: 1e400 and Infinity are typing mistakes, not horizons
    model_config = ConfigDict(
        frozen=True, extra="forbid", populate_by_name=True, allow_inf_nan=False
    )
