"""A settings widget's default, bounds, choices and help, read from the scenario models.

The pydantic models of `model.scenario` are the single source of truth for the
scenario's fields (`Field(default=…, ge=…, gt=…, description=…)`), so a widget
asks them instead of repeating their numbers: a changed default or bound changes
the page. Pure (no Streamlit): `number_field` returns `st.number_input` arguments.
"""

from __future__ import annotations

from typing import Any, get_args

from annotated_types import Ge, Gt
from pydantic import BaseModel
from pydantic.fields import FieldInfo

#: the smallest value a widget offers for a field that must be above its bound
#: (`gt`): a number input's minimum is itself allowed
ABOVE = 0.01


def _field(model: type[BaseModel], name: str) -> FieldInfo:
    return model.model_fields[name]


def default(model: type[BaseModel], name: str) -> Any:
    """The field's default value."""
    return _field(model, name).get_default(call_default_factory=True)


def defaults(model: type[BaseModel]) -> dict[str, Any]:
    """Every field's default, by field name (a model whose fields all have one)."""
    return {name: default(model, name) for name in model.model_fields}


def lower_bound(model: type[BaseModel], name: str, scale: float = 1.0) -> float | None:
    """The smallest value a widget may offer (in the widget's unit: field value × scale)."""
    for rule in _field(model, name).metadata:
        if isinstance(rule, Ge):
            return float(rule.ge) * scale
        if isinstance(rule, Gt):
            return float(rule.gt) * scale + ABOVE
    return None


def help_text(model: type[BaseModel], name: str, fallback: str | None = None) -> str | None:
    """The field's description, else `fallback` (the page's words for it)."""
    return _field(model, name).description or fallback


def choices(model: type[BaseModel], name: str) -> list[str]:
    """The values a `Literal` field allows, in the model's order."""
    return list(get_args(_field(model, name).annotation))


def number_field(
    model: type[BaseModel],
    name: str,
    value: Any = None,
    *,
    scale: float = 1.0,
    help: str | None = None,
) -> dict[str, Any]:
    """`st.number_input` arguments for a field: its bound, `value` (else its default) and
    help, the numbers multiplied by `scale` (e.g. 100 for a fraction shown in %)."""
    current = default(model, name) if value is None else value
    return {
        "min_value": lower_bound(model, name, scale),
        "value": float(current) * scale,
        "help": help_text(model, name, help),
    }
