"""What changed between two scenarios, in the dispatcher's words (Plan, Compare).

Each edited cell as `Table row · column: old → new` (times as clock times with a shift
start), the settings by their names on the pages, the train classes and their run
times.
"""

from __future__ import annotations

from datetime import datetime
from types import MappingProxyType

from ..results.kpis import fmt_time
from .stops import format_stops
from .tables import COLUMNS, LABELS, TABLES, TIME_FIELDS, TITLES


def is_number(v) -> bool:
    """A number a table or a summary holds (not a bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool)


def _fmt(v, shift_start: datetime | None = None, clock: bool = False) -> str:
    if clock and is_number(v):
        return fmt_time(float(v), shift_start)
    if isinstance(v, float) and v.is_integer():
        return f"{v:g}"
    if isinstance(v, list):  # a train's stops (a stop with a hold as the table shows it)
        return format_stops(v) if v else "—"
    return "—" if v is None else str(v)


def _flat(prefix: str, d: dict, out: dict) -> None:
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            _flat(f"{key}.", v, out)
        else:
            out[key] = v


#: scenario settings in words (anything else: its key with spaces)
SETTING_WORDS = MappingProxyType(
    {
        "name": "name",
        "time_step_min": "time step (min)",
        "horizon_min": "horizon (min)",
        "weights.gamma": "weight γ (running, loading)",
        "weights.alpha": "weight α (waiting)",
        "weights.beta": "weight β (late departure)",
        "weights.rho": "weight ρ (left to run)",
        "weights.cancel": "cost of a cancelled train",
        "solver.name": "solver",
        "solver.time_limit_s": "time limit (s)",
        "solver.mip_rel_gap": "gap target",
        "solver.method": "method",
        "solver.delay_band_min": "delay band (min)",
    }
)


def scenario_diff(a: dict, b: dict, shift_start: datetime | None = None) -> list[str]:
    """What changed from scenario dict a to b, one short line per change in plain
    words (items matched by id; possessions by link and times), times as clock times
    from `shift_start` (else T+H:MM from the horizon start)."""
    fa, fb = {}, {}
    lists = (*TABLES, "train_classes")
    _flat("", {k: v for k, v in a.items() if k not in lists}, fa)
    _flat("", {k: v for k, v in b.items() if k not in lists}, fb)
    out = [
        f"{SETTING_WORDS.get(key, key.replace('_', ' ').replace('.', ' '))}: "
        f"{_fmt(fa.get(key))} → {_fmt(fb.get(key))}"
        for key in dict.fromkeys([*fa, *fb])
        if fa.get(key) != fb.get(key)
    ]
    for name in TABLES:
        title = TITLES[name]
        clock = set(TIME_FIELDS.get(name, ()))
        if name == "possessions":

            def key(p) -> str:
                start = _fmt(p.get("start_min"), shift_start, clock=True)
                return f"{p.get('link')} {start}–{_fmt(p.get('end_min'), shift_start, True)}"
        else:

            def key(x) -> str:
                return str(x.get("id"))

        ia = {key(x): x for x in a.get(name) or []}
        ib = {key(x): x for x in b.get(name) or []}
        for k in ia.keys() - ib.keys():
            out.append(f"{title}: removed {k}")
        for k in ib.keys() - ia.keys():
            out.append(f"{title}: added {k}")
        for k in [k for k in ia if k in ib]:
            for field in COLUMNS[name]:
                va, vb = ia[k].get(field), ib[k].get(field)
                if va != vb and not (is_number(va) and is_number(vb) and float(va) == float(vb)):
                    on = field in clock
                    out.append(
                        f"{title} {k} · {LABELS.get(field, field)}: "
                        f"{_fmt(va, shift_start, on)} → {_fmt(vb, shift_start, on)}"
                    )
    return out + _class_diff(a.get("train_classes") or [], b.get("train_classes") or [])


def _class_diff(a: list[dict], b: list[dict]) -> list[str]:
    """What changed in the train classes, matched by id (their run times per link as
    one value each)."""
    ia, ib = {str(c.get("id")): c for c in a}, {str(c.get("id")): c for c in b}
    out = [f"Classes: removed {k}" for k in ia.keys() - ib.keys()]
    out += [f"Classes: added {k}" for k in ib.keys() - ia.keys()]
    for k in [k for k in ia if k in ib]:
        for field in COLUMNS["classes"][1:]:
            va, vb = ia[k].get(field), ib[k].get(field)
            if va != vb:
                out.append(f"Classes {k} · {LABELS[field]}: {_fmt(va)} → {_fmt(vb)}")
        la = {x["link"]: x for x in ia[k].get("links") or []}
        lb = {x["link"]: x for x in ib[k].get("links") or []}
        for link in dict.fromkeys([*la, *lb]):
            if la.get(link) != lb.get(link):
                out.append(f"Classes {k} · run times on {link}: changed")
    return out
