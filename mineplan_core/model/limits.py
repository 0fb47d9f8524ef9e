"""How big a scenario may be: file size, JSON depth, item counts and text lengths.

A scenario comes from people (an upload, a file on the command line, an edit in the
dashboard) and a served dashboard is shared: one hostile or mistaken file must not
hold the server's memory, freeze a browser tab with a 50 MB name, or crash the
parser with a 5000-deep nest. `check_text` (the raw file, before and while parsing)
and `check_data` (the parsed object, before validation) refuse such a scenario with
one `field: problem` sentence each, naming the limit and the setting that raises it.
`parse_scenario` calls both, so the command line, the dashboard and the store share
one rule.

Each limit is configurable with an environment variable (documented in the README,
*Serving to a team*); `current()` reads them.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

MB = 1024 * 1024
MAX_LISTED = 20  # problems listed one by one; the rest are counted
ENV_PREFIX = "MINEPLAN_MAX_"
#: the fields that hold an id or a reference to one (each at most `id_chars` long)
ID_FIELDS = frozenset({"id", "from", "to", "depart_node", "link", "stops", "node", "class"})
#: the lists whose length is limited, and the `Limits` field that limits each
COUNTED = {
    "nodes": "nodes",
    "links": "links",
    "trains": "trains",
    "possessions": "possessions",
    "train_classes": "train_classes",
}


class LimitError(ValueError):
    """A scenario exceeds a limit; `problems` are `field: problem` sentences."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("; ".join(problems))


@dataclass(frozen=True)
class Limits:
    """The limits; each field is also the environment variable MINEPLAN_MAX_<FIELD>."""

    upload_mb: int = 5  # a scenario file (the 30-train case is about 10 KB)
    json_depth: int = 16  # a scenario nests 4 levels deep
    nodes: int = 1_000
    links: int = 2_000
    trains: int = 2_000
    possessions: int = 2_000
    train_classes: int = 200
    id_chars: int = 100  # node, link and train ids, and references to them
    name_chars: int = 200  # the scenario's name and any other text

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None) -> Limits:
        """The defaults, each overridden by MINEPLAN_MAX_<FIELD> when set (a whole
        number of at least 1; anything else is a `LimitError` naming the variable)."""
        env = os.environ if env is None else env
        values = {}
        for f in fields(cls):
            name = ENV_PREFIX + f.name.upper()
            raw = env.get(name, "").strip()
            if not raw:
                continue
            try:
                values[f.name] = int(raw)
            except ValueError:
                values[f.name] = 0
            if values[f.name] < 1:
                raise LimitError([f"{name}: {raw!r} is not a whole number of at least 1"])
        return cls(**values)

    @property
    def upload_bytes(self) -> int:
        return self.upload_mb * MB

    def setting(self, field: str) -> str:
        return ENV_PREFIX + field.upper()


def current() -> Limits:
    """The limits now (read from the environment on each call: cheap, and a setting
    changed for a test or a served process applies without a restart)."""
    return Limits.from_env()


def check_size(n_bytes: int, field: str = "file", limits: Limits | None = None) -> None:
    """Refuse a file larger than `upload_mb` (before it is read or decoded)."""
    limits = limits or current()
    if n_bytes > limits.upload_bytes:
        raise LimitError(
            [
                f"{field}: {n_bytes / MB:.1f} MB is larger than the limit of "
                f"{limits.upload_mb} MB ({limits.setting('upload_mb')})"
            ]
        )


def check_text(text: str, field: str = "file", limits: Limits | None = None) -> Any:
    """The parsed JSON of a scenario file's text, within the size and depth limits.

    Raises `LimitError` (too big, too deep) or `json.JSONDecodeError` (not JSON)."""
    limits = limits or current()
    check_size(len(text.encode("utf-8", errors="surrogatepass")), field, limits)
    try:  # the C parser recurses per level: a very deep nest ends in RecursionError
        data = json.loads(text)
    except RecursionError:
        raise LimitError([_too_deep(field, limits)]) from None
    return data


def check_data(data: Any, limits: Limits | None = None) -> None:
    """Refuse a parsed scenario that nests too deep, lists too many items or holds too
    long a text; every problem names its field (`trains[3].id: ...`)."""
    limits = limits or current()
    problems: list[str] = []
    if isinstance(data, Mapping):
        for key, limit_field in COUNTED.items():
            items = data.get(key)
            limit = getattr(limits, limit_field)
            if isinstance(items, list) and len(items) > limit:
                problems.append(
                    f"{key}: {len(items)} {key}, more than the limit of {limit} "
                    f"({limits.setting(limit_field)})"
                )
    if problems:  # counted first: a 690k-train file is not walked item by item
        raise LimitError(problems)
    # an explicit stack, not recursion: the walk must not fail where the parser did not
    stack: list[tuple[Any, str, int, str]] = [(data, "", 1, "")]
    while stack:
        value, path, depth, key = stack.pop()
        if depth > limits.json_depth:
            problems.append(_too_deep(path or "file", limits))
            break
        if isinstance(value, str):
            kind = "id_chars" if key in ID_FIELDS else "name_chars"
            limit = getattr(limits, kind)
            if len(value) > limit:
                problems.append(
                    f"{path or 'file'}: {len(value)} characters, longer than the limit of "
                    f"{limit} ({limits.setting(kind)})"
                )
        elif isinstance(value, Mapping):
            for k, v in value.items():
                if len(str(k)) > limits.name_chars:  # before it goes into a path
                    problems.append(
                        f"{path or 'file'}: a key of {len(str(k))} characters, longer than "
                        f"the limit of {limits.name_chars} ({limits.setting('name_chars')})"
                    )
                    continue
                sub = f"{path}.{k}" if path else str(k)
                stack.append((v, sub, depth + 1, str(k)))
        elif isinstance(value, list):
            for i, v in enumerate(value):
                stack.append((v, f"{path}[{i}]", depth + 1, key))
    if problems:
        problems.sort()
        if len(problems) > MAX_LISTED:  # a page or a terminal of them helps nobody
            more = len(problems) - MAX_LISTED
            problems = [*problems[:MAX_LISTED], f"file: and {more} more text(s) too long"]
        raise LimitError(problems)


def _too_deep(field: str, limits: Limits) -> str:
    return (
        f"{field}: nested deeper than the limit of {limits.json_depth} levels "
        f"({limits.setting('json_depth')}); a scenario nests 4 levels deep"
    )
