"""The replay's own input files (disturbances, maintenance jobs), read like a scenario.

Each is a JSON list of objects. Whatever is wrong with one is answered the way a
scenario is (`scenario.ScenarioError`): every problem as one `field: problem`
sentence — the file itself (`disturbances: /x.json is not valid JSON (…)`), an
item (`events[0]: …`) or a field of it (`events[0].minutes: …`) — never a raw
pydantic dump, a TypeError or an OverflowError.
"""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import BaseModel, ValidationError

from ...model.limits import LimitError, check_text
from ...model.scenario import ScenarioError, problems_of, read_text_file

#: the largest number of minutes an input may give (about two years): far beyond any
#: shift, small enough that steps computed from it stay ordinary integers
MAX_MIN = 1_000_000.0


class InputFileError(ValueError):
    """A disturbance or maintenance file is unusable; `problems` lists `field: problem`."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("; ".join(problems))


def read_json_list(path: str | Path, label: str) -> list:
    """The JSON list in a UTF-8 file; `InputFileError` naming `label` and the file."""
    try:
        text = read_text_file(path, label)
    except ScenarioError as exc:
        raise InputFileError(exc.problems) from exc
    if not text.strip():
        raise InputFileError([f"{label}: {path} is empty (expected a JSON list, [] for none)"])
    try:
        data = check_text(text, label)  # the scenario's size and depth limits
    except LimitError as exc:
        raise InputFileError(exc.problems) from None
    except json.JSONDecodeError as exc:
        raise InputFileError(
            [f"{label}: {path} is not valid JSON ({exc.msg} at line {exc.lineno}, "
             f"column {exc.colno})"]
        ) from exc  # fmt: skip
    if not isinstance(data, list):
        raise InputFileError([f"{label}: {path} must hold a JSON list, not {_kind(data)}"])
    return data


def parse_items(data, label: str, model_of) -> tuple[list, list[str]]:
    """Validate each item of a list: (models of the items that are valid, problems).

    `model_of(item)` is the pydantic model an item must match, or a problem
    sentence (without the item's name) when none does.
    """
    if not isinstance(data, list):
        return [], [f"{label}: must be a JSON list, not {_kind(data)}"]
    out, problems = [], []
    for i, item in enumerate(data):
        where = f"{label}[{i}]"
        if not isinstance(item, dict):
            problems.append(f"{where}: must be an object, not {_kind(item)}")
            continue
        model: type[BaseModel] | str = model_of(item)
        if isinstance(model, str):
            problems.append(f"{where}{model}")
            continue
        try:
            out.append(model.model_validate(item))
        except ValidationError as exc:
            problems += [_under(where, p) for p in problems_of(exc)]
    return out, problems


def _under(where: str, problem: str) -> str:
    """A model's `field: problem` as the item's: `events[0].field: problem`."""
    field, sep, what = problem.partition(": ")
    if not sep or " " in field:  # a whole-item problem (no field named)
        return f"{where}: {problem}"
    return f"{where}.{field}: {what}"


def _kind(value) -> str:
    return {dict: "an object", list: "a list", str: "a string", type(None): "null",
            bool: "true/false"}.get(type(value), "a number")  # fmt: skip
