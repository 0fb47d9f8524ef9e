"""Files of a replay (the CLI contract): one folder per cycle, the KPI log, the executed shift.

The tables are assembled here; `results/writers.py` writes them.

DIR/cycles/NNN/schedule.csv      the plan published at cycle NNN (schedule.csv columns)
DIR/cycles/NNN/authorities.csv   its movement authorities (and .json, `authority.py`)
DIR/cycles/NNN/waits.csv         why each train waits in it (`explain.py`)
DIR/cycles/NNN/summary.json      the cycle's solve, changes and validation
DIR/cycles.csv                   cycle, now_min, solve_s, gap, trains_changed, loads_done,
                                 trains_not_departed, budget_used (solve_s / budget),
                                 bound_kind (what gap is to), method
DIR/executed.csv                 what actually happened (schedule.csv columns)
DIR/trains.csv                   train, status, finish_min
DIR/held_back.csv                the movements started later than planned, and why
DIR/summary.json                 KPIs and the validation of the executed shift (with
                                 train classes: `classes`, the executed shift per class)
"""

from __future__ import annotations

from pathlib import Path

from ...results.columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from ...results.kpis import with_classes
from ...results.writers import write_csv, write_json
from ..replay import CycleRecord, ReplaySession
from .authority import authorities_document, movement_authorities
from .explain import why_waits


def cycle_summary(rec: CycleRecord) -> dict:
    """The JSON summary of one cycle."""
    o = rec.outcome
    s = o.result.summary
    keep = ("status", "method", "objective", "bound", "gap", "n_vars", "n_constraints",
            "trains_completed", "trains_cancelled", "trains_en_route", "total_s")  # fmt: skip
    return {
        "cycle": rec.cycle,
        "now_min": rec.now_min,
        "solve_s": rec.solve_s,
        "solver": {k: s.get(k) for k in keep},
        "warm_start_objective": o.warm_objective,
        "trains_changed": rec.trains_changed,
        "changes": o.changes,
        "loads_done": rec.loads_done,
        "trains_not_departed": rec.trains_not_departed,
        "cycle_scenario": {"back_steps": o.model.back, "trains": len(o.model.entries)},
        "not_forced": o.notes.unforced,
        "pin_notes": o.notes.pins,
        "plan_validation": o.result.validation.to_dict(),
        "shift_so_far_validation": o.validation.to_dict(),
    }


def write_cycle(session: ReplaySession, rec: CycleRecord, out_dir: str | Path) -> Path:
    """DIR/cycles/NNN/ for one cycle."""
    folder = Path(out_dir) / "cycles" / f"{rec.cycle:03d}"
    folder.mkdir(parents=True, exist_ok=True)
    sched = rec.outcome.published.schedule[SCHEDULE_COLUMNS]
    write_csv(sched, folder / "schedule.csv")
    auth = movement_authorities(session.scenario, sched, rec.now_min)
    write_csv(auth, folder / "authorities.csv")
    write_json(authorities_document(auth, rec.now_min), folder / "authorities.json")
    write_csv(why_waits(session.scenario, sched), folder / "waits.csv")
    write_json(cycle_summary(rec), folder / "summary.json")
    return folder


def write_replay(session: ReplaySession, out_dir: str | Path) -> Path:
    """The whole-shift files (cycle folders are written as the cycles run)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(session.cycles_table(), out / "cycles.csv")
    write_csv(session.sim.executed(), out / "executed.csv", SCHEDULE_COLUMNS)
    write_csv(session.sim.trains_table(), out / "trains.csv", TRAINS_COLUMNS)
    write_csv(session.sim.held_back(), out / "held_back.csv")
    executed, trains = session.sim.executed(), session.sim.trains_table()
    write_json(with_classes(session.scenario, session.summary(), executed, trains),
               out / "summary.json")  # fmt: skip
    return out
