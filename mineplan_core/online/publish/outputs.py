"""Files of a replay (the CLI contract): one folder per cycle, the KPI log, the executed shift.

DIR/cycles/NNN/schedule.csv      the plan published at cycle NNN (schedule.csv columns)
DIR/cycles/NNN/authorities.csv   its movement authorities (and .json, `authority.py`)
DIR/cycles/NNN/waits.csv         why each train waits in it (`explain.py`)
DIR/cycles/NNN/summary.json      the cycle's solve, changes and validation
DIR/cycles.csv                   cycle, now_min, solve_s, gap, trains_changed, loads_done
DIR/executed.csv                 what actually happened (schedule.csv columns)
DIR/trains.csv                   train, status, finish_min
DIR/summary.json                 KPIs and the validation of the executed shift
"""

from __future__ import annotations

from pathlib import Path

from ...results.columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS
from ...results.writers import summary_json
from ..replay import CycleRecord, ReplaySession
from .authority import movement_authorities, write_authorities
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
    sched.to_csv(folder / "schedule.csv", index=False)
    auth = movement_authorities(session.scenario, sched, rec.now_min)
    write_authorities(auth, rec.now_min, folder)
    why_waits(session.scenario, sched).to_csv(folder / "waits.csv", index=False)
    text = summary_json(cycle_summary(rec))
    (folder / "summary.json").write_text(text + "\n", encoding="utf-8")
    return folder


def write_replay(session: ReplaySession, out_dir: str | Path) -> Path:
    """The whole-shift files (cycle folders are written as the cycles run)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    session.cycles_table().to_csv(out / "cycles.csv", index=False)
    session.sim.executed()[SCHEDULE_COLUMNS].to_csv(out / "executed.csv", index=False)
    session.sim.trains_table()[TRAINS_COLUMNS].to_csv(out / "trains.csv", index=False)
    summary = session.summary()
    (out / "summary.json").write_text(summary_json(summary) + "\n", encoding="utf-8")
    return out
