"""Output files of a solve: schedule.csv, trains.csv, summary.json (the CLI contract)."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .plan import SCHEDULE_COLUMNS, TRAINS_COLUMNS


def _clean(value):
    """JSON has no inf/nan: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def summary_json(summary: dict) -> str:
    return json.dumps(_clean(summary), indent=2)


def write_outputs(result, out_dir: str | Path) -> Path:
    """Write a `PlanResult` as DIR/schedule.csv, DIR/trains.csv and DIR/summary.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    result.schedule[SCHEDULE_COLUMNS].to_csv(out / "schedule.csv", index=False)
    result.trains[TRAINS_COLUMNS].to_csv(out / "trains.csv", index=False)
    (out / "summary.json").write_text(summary_json(result.summary) + "\n", encoding="utf-8")
    return out
