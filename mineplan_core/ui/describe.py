"""Words about scenarios and plans for the dashboard: size, routes, what changed, progress."""

from __future__ import annotations

import math
import re
from datetime import datetime
from types import MappingProxyType

import networkx as nx

from ..model.scenario import Scenario
from ..results.kpis import fmt_time, kpi_delta
from ..solve.params import bound_words
from .changes import is_number
from .text import md

PHASES = MappingProxyType(
    {
        "build": "Building the time-space network and the model",
        "heuristic": "Heuristic: prioritised planning, one train at a time",
        "lp": "LP relaxation: a bound on the best possible plan",
        "bound": "A lower bound: no plan can cost less",
        "mip": "MIP: improving the plan",
        "windows": "Time windows: improving the plan piece by piece",
        "trains": "Train groups: improving the plan a few trains at a time",
        "improve": "Improving the plan",
        "fallback": "Falling back to the best plan that validates",
        "done": "Done",
    }
)
STATUS_WORDS = MappingProxyType(
    {
        "optimal": "Optimal plan",
        "feasible": "Feasible plan (not proven optimal)",
        "time_limit": "Time limit reached — best plan found so far",
        "infeasible": "No feasible plan — every train cancelled",
        "error": "Solver error — showing the fallback plan",
    }
)


def plural(n: int, word: str) -> str:
    """'1 train', '3 trains'."""
    return f"{n} {word}{'' if n == 1 else 's'}"


def scenario_size(s: Scenario) -> dict:
    """Counts a dispatcher checks first."""
    kinds = [n.kind for n in s.nodes]
    return {
        "nodes": len(s.nodes),
        "stations": kinds.count("station"),
        "loadouts": kinds.count("loadout"),
        "junctions": kinds.count("junction"),
        "links": len(s.links),
        "sidings": sum(1 for lk in s.links if lk.kind == "siding"),
        "trains": len(s.trains),
        "possessions": len(s.possessions),
        "horizon_min": s.horizon_min,
        "time_step_min": s.time_step_min,
        "steps": s.n_steps,
    }


def train_lines(s: Scenario, shift_start: datetime | None = None) -> list[str]:
    """'Mtest01: A → G, departs 06:00' per train."""
    return [
        f"{t.id}: {' → '.join([t.depart_node, *t.stop_nodes])}, departs "
        f"{fmt_time(t.depart_min, shift_start)}"
        for t in s.trains
    ]


def _graph(s: Scenario) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(n.id for n in s.nodes)
    km = {n.id: n.km for n in s.nodes}
    for lk in s.links:
        g.add_edge(lk.from_, lk.to, weight=abs(km[lk.from_] - km[lk.to]) or 1e-3)
    return g


def branches(s: Scenario) -> bool:
    """Does the track network branch (more than one line through it)?"""
    g = _graph(s)
    return any(d > 2 for _, d in g.degree()) or nx.number_connected_components(g) > 1


def route_options(s: Scenario) -> dict[str, list[str] | None]:
    """Routes for the time-distance chart: 'All places by km', then one route between
    each pair of line ends (stations or load-outs with one neighbour), by km."""
    out: dict[str, list[str] | None] = {"All places (by km)": None}
    if not branches(s):
        return out
    g = _graph(s)
    km = {n.id: n.km for n in s.nodes}
    ends = sorted((n for n, d in g.degree() if d == 1), key=lambda n: (km[n], n))
    for i, a in enumerate(ends):
        for b in ends[i + 1 :]:
            if nx.has_path(g, a, b):
                path = nx.dijkstra_path(g, a, b)
                out[f"{a} → {b} (via {len(path) - 2} places)"] = path
    return out


def _val(x: float, pct: bool = False) -> str | None:
    if x is None or not math.isfinite(x):
        return None
    return f"{100 * x:.2f} %" if pct else f"{x:,.1f}"


def progress_text(phase: str, message: str, objective, bound, gap) -> str:
    """One line for the live solve log: the step, then incumbent, bound and gap if known."""
    parts = [
        f"{name} {v}"
        for name, v in (
            ("incumbent", _val(objective)),
            ("bound", _val(bound)),
            ("gap", _val(gap, pct=True)),
        )
        if v is not None
    ]
    head = f"**{md(phase)}** — {md(message)}"
    return head + (f" · {' · '.join(parts)}" if parts else "")


def status_label(phase: str, objective, bound, gap) -> str:
    """The live status box's title while solving."""
    words = PHASES.get(phase, phase)
    parts = [
        f"{name} {v}"
        for name, v in (("incumbent", _val(objective)), ("gap", _val(gap, pct=True)))
        if v is not None
    ]
    return words + (f" ({', '.join(parts)})" if parts else "")


def verdict(summary: dict) -> tuple[str, str]:
    """(level, sentence) for a solved plan: level is success, warning or error."""
    status = summary.get("status", "error")
    words = STATUS_WORDS.get(status, status)
    validation = summary.get("validation") or {}
    violations = validation.get("violations") or []
    gap = summary.get("gap")
    kind = summary.get("bound_kind")
    to = f" to the {kind} bound" if kind and kind != "none" else ""
    gap_txt = f", gap{to} {100 * gap:.2f} %" if gap is not None and math.isfinite(gap) else ""
    text = f"{words} by {summary.get('method', '?')}{gap_txt}; "
    if validation.get("ok", not violations):
        text += "the independent validator found no violations."
    else:
        n = len(violations)
        text += f"the validator found {n} violation{'s' if n != 1 else ''} (marked in red)."
    if status == "optimal" and not violations:
        return "success", text
    if status in ("infeasible", "error") or violations:
        return "error", text
    return "warning", text


def plain_verdict(summary: dict) -> tuple[str, str]:
    """(level, sentence) for a manager: whether the plan is checked, without the
    solver's internals (method, gap, time limit)."""
    violations = (summary.get("validation") or {}).get("violations") or []
    status = summary.get("status", "error")
    if violations:
        return "error", f"The independent check found {plural(len(violations), 'conflict')}."
    if status in ("infeasible", "error"):
        return "error", "No workable plan was found: every train is cancelled."
    if status == "optimal":
        best = "The best possible plan (proven)"
    else:  # never just "the best plan": the best the solver found in the time it had
        took = summary.get("total_s")
        ok = isinstance(took, int | float) and math.isfinite(took)
        when = "under a second" if ok and took < 1 else f"{took:.0f} s" if ok else ""
        best = f"The best plan found in {when}" if ok else "The best plan found"
    return "success", f"{best}; checked independently: no conflicts."


#: (key, label, +1 more is better / -1 less is better / 0 neutral, percent?)
COMPARED = (
    ("trains_completed", "Trains completed", 1, False),
    ("trains_cancelled", "Trains cancelled", -1, False),
    ("trains_en_route", "En route at horizon end", 0, False),
    ("loads_total", "Loads delivered", 1, False),
    ("total_wait_min", "Total waiting (min)", -1, False),
    ("total_departure_delay_min", "Late departures (min)", -1, False),
    ("trains_departed_late", "Trains leaving late", -1, False),
    ("total_delay_min", "Total delay (min)", -1, False),
    ("mean_cycle_min", "Mean trip time (min)", -1, False),
    ("objective", "Objective", -1, False),
    ("bound", "Bound", 0, False),
    ("gap", "Gap (%)", -1, True),
    ("total_s", "Solve time (s)", 0, False),  # mostly the time limit: no verdict
)


#: the solver's account of a plan, not the operation (left off a manager's slides)
SOLVER_KEYS = frozenset({"objective", "bound", "gap", "total_s"})


def comparison_rows(a: dict, b: dict, solver: bool = True) -> list[dict]:
    """Rows of the what-if table: metric, A, B, change (B - A) and whether B is better
    (`change_text` says so too, e.g. "−17.5 · B better"); `solver`: also the solver's
    numbers (objective, bound, gap, solve time).

    a, b: a plan's KPIs merged with its solver summary (`plan_kpis(...) | summary`).
    """
    delta = kpi_delta(a, b)
    rows = []
    for key, label, sense, pct in COMPARED:
        if key in SOLVER_KEYS and not solver:
            continue
        va, vb = a.get(key), b.get(key)
        d = delta.get(key)
        k = 100.0 if pct else 1.0
        rows.append(_row(label, va, vb, d, sense, k))
        if key == "loads_total":
            la, lb = a.get("loads_by_loadout") or {}, b.get("loads_by_loadout") or {}
            for lo, dd in (delta.get("loads_by_loadout") or {}).items():
                rows.append(_row(f"· loads at {lo}", la.get(lo, 0), lb.get(lo, 0), dd, 1, 1.0))
    return rows


def _row(label, va, vb, d, sense, k) -> dict:
    def show(v):
        return None if v is None or not is_number(v) or not math.isfinite(v) else v * k

    change = show(d)
    better = None
    if change is not None and sense and abs(change) > 1e-9:
        better = (change > 0) == (sense > 0)
    return {
        "metric": label,
        "A": show(va),
        "B": show(vb),
        "change": change,
        "better": better,
        "A_text": number_text(show(va)),
        "B_text": number_text(show(vb)),
        "change_text": number_text(change, signed=True)
        + ("" if better is None else " · B better" if better else " · A better"),
    }


def number_text(v, signed: bool = False) -> str:
    """6 -> '6', 50.25 -> '50.3', change -1 -> '−1', 0 -> '±0' (signed)."""
    if v is None:
        return "—"
    if signed and abs(v) < 5e-10:
        return "±0"
    text = (
        f"{v:,.0f}" if abs(v - round(v)) < 5e-10 else f"{v:,.1f}" if abs(v) >= 10 else f"{v:,.2f}"
    )
    if signed and v > 0:
        text = "+" + text
    return text.replace("-", "−")


def plan_metrics(kpis: dict, summary: dict) -> tuple[list, list]:
    """(label, value, help) of the headline numbers of a plan: the operation's, and
    the solver's account of it (left out in presentation mode)."""
    violations = (summary.get("validation") or {}).get("violations") or []
    cycle = kpis.get("mean_cycle_min")
    late = kpis.get("trains_departed_late", 0)
    operation = [
        ("Trains completed", f"{kpis['trains_completed']}", None),
        ("Cancelled", f"{kpis['trains_cancelled']}", "Trains the plan does not run at all"),
        ("En route", f"{kpis['trains_en_route']}", "Still running when the horizon ends"),
        ("Loads delivered", f"{kpis['loads_total']}", "Loading visits at the load-outs"),
        ("Total waiting", f"{number_text(kpis['total_wait_min'])} min", "On the way"),
        (
            "Late departures",
            f"{number_text(kpis.get('total_departure_delay_min', 0.0))} min",
            f"{plural(late, 'train')} leave after the requested time (minutes in all)",
        ),
        (
            "Mean trip",
            "—" if cycle is None else f"{cycle:.0f} min",
            "Mean time from first departure to last arrival of the completed trains",
        ),
    ]
    solver = [
        ("Objective", _val(summary.get("objective")) or "—", "Weighted cost; lower is better"),
        (
            "Bound" + (f" ({kind})" if (kind := summary.get("bound_kind")) else ""),
            _val(summary.get("bound")) or "—",
            "No plan can cost less than this"
            + (f". The bound is {bound_words(kind)}" if kind and kind != "none" else ""),
        ),
        (
            "Gap",
            _val(summary.get("gap"), pct=True) or "—",
            "How far above the bound the plan is: proven optimal at 0"
            + (
                ". Against the uncoupled bound a large gap is how much trains wait for "
                "each other, not how far the plan is from the best one"
                if kind == "uncoupled"
                else ""
            ),
        ),
        ("Solve time", f"{summary.get('total_s', 0):.1f} s", None),
        (
            "Validator",
            "OK" if not violations else f"{len(violations)} found",
            "An independent replay of the timetable against every rule",
        ),
    ]
    return operation, solver


#: train status words for people (`trains.csv` keeps its own)
STATUS_TEXT = MappingProxyType(
    {
        "completed": "completed",
        "cancelled": "cancelled",
        "en_route": "still running",
        "not_departed": "not departed by the plan's end",
    }
)


def train_status_table(trains, kpis: dict, shift_start: datetime | None = None):
    """Per train: status in words, first departure and how late it is, finishing
    clock time and minutes waited on the way."""
    waits = kpis["wait_by_train"].set_index("train")["wait_min"]
    delays = kpis["departure_delay_by_train"].set_index("train")
    out = trains[["train"]].copy()
    out["status"] = [STATUS_TEXT.get(x, str(x).replace("_", " ")) for x in trains["status"]]

    def delay_of(t, column):
        v = delays[column].get(t) if t in delays.index else None
        return None if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)

    out["departs"] = [
        "—" if (d := delay_of(t, "departs_min")) is None else fmt_time(d, shift_start)
        for t in trains["train"]
    ]
    out["late_min"] = [delay_of(t, "delay_min") or 0.0 for t in trains["train"]]
    out["finishes"] = [
        "—" if f is None or math.isnan(float(f)) else fmt_time(float(f), shift_start)
        for f in trains["finish_min"]
    ]
    out["waiting_min"] = [float(waits.get(t, 0.0)) for t in trains["train"]]
    return out.reset_index(drop=True)


def plan_highlights(kpis: dict, trains, shift_start: datetime | None = None) -> list[str]:
    """A few sentences a manager reads first: completion, the last arrival, who waits
    most, loads, and any train cancelled or still running at the horizon end."""
    n = len(trains)
    done = trains[trains["status"] == "completed"]
    out = [f"**{len(done)} of {n}** trains complete their trips."]
    if len(done):
        last = done.loc[done["finish_min"].astype(float).idxmax()]
        out[0] += (
            f" The last, {md(last['train'])}, finishes at "
            f"{fmt_time(last['finish_min'], shift_start)}."
        )
    waits = kpis["wait_by_train"]
    total = kpis["total_wait_min"]
    late = kpis.get("departure_delay_by_train")
    late = late[late["delay_min"].fillna(0) > 1e-9] if late is not None else []
    if total > 0 and len(waits):
        worst = waits.loc[waits["wait_min"].idxmax()]
        out.append(
            f"Waiting on the way: **{number_text(total)} min** in all; most {md(worst['train'])} "
            f"({number_text(worst['wait_min'])} min)."
        )
    elif not len(late):
        out.append("No train waits anywhere, and every train leaves on time.")
    else:
        out.append("No train waits on the way.")
    if len(late):
        who = sorted(late.itertuples(), key=lambda r: -r.delay_min)
        out.append(
            f"Late departures: **{plural(len(late), 'train')}, "
            f"{number_text(float(late['delay_min'].sum()))} min** in all — "
            + ", ".join(
                f"{md(r.train)} leaves {fmt_time(r.departs_min, shift_start)} "
                f"({number_text(r.delay_min)} min late)"
                if r.departs_min is not None and not math.isnan(r.departs_min)
                else f"{md(r.train)} has not left by "
                f"{fmt_time(r.requested_min + r.delay_min, shift_start)} "
                f"(at least {number_text(r.delay_min)} min late)"
                for r in who[:5]
            )
            + ("…" if len(who) > 5 else "")
            + "."
        )
    loads = kpis.get("loads_by_loadout") or {}
    if loads:
        out.append("Loads: " + ", ".join(f"{md(lo)} **{k}**" for lo, k in loads.items()) + ".")
    for status, words in (("cancelled", "Cancelled"), ("en_route", "Still running at the end"),
                          ("not_departed", "Not departed by the plan's end")):  # fmt: skip
        ids = trains.loc[trains["status"] == status, "train"].tolist()
        if ids:
            out.append(f"{words}: **{', '.join(map(md, ids))}**.")
    return out


def vary_words(message: str) -> str:
    """A sweep's parameter problem as the Experiments page says it: the same facts
    as the command line's message, without its `--vary` option talk."""
    text = re.sub(r"^--vary(?: ('[^']*'))?: ", lambda m: f"{m[1]}: " if m[1] else "", message)
    text = text.replace(" (give --vary once or twice)", "")
    text = text.replace("expected WHAT=V1,V2,...", "write it as WHAT=V1,V2,…")
    return f"Cannot run this experiment: {text}."
