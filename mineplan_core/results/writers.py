"""Writing output folders: whole runs or nothing, and the solve's three files (a contract).

A folder that other tools read must never hold half a run or a mix of two runs.
`atomic_folder` builds the files in a fresh temporary folder beside the target
and only then swaps it into place, so after a crash the target holds the last
complete run (or nothing new), and a second run into it leaves no stale files
of the first.
"""

from __future__ import annotations

import contextlib
import json
import math
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .columns import SCHEDULE_COLUMNS, TRAINS_COLUMNS


def _clean(value):
    """JSON has no inf/nan: write them as null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def summary_json(summary: dict) -> str:
    return json.dumps(_clean(summary), indent=2)


@contextlib.contextmanager
def atomic_folder(out_dir: str | Path) -> Iterator[Path]:
    """Yield an empty temporary folder; on success it replaces `out_dir` whole.

    On an exception the temporary folder is removed and `out_dir` is untouched.
    The swap is two renames on one file system (the old folder is moved aside,
    then removed), so readers see either the old run or the new one.
    """
    out = Path(out_dir).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out: {out} exists and is not a folder")
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        out.rename(old / out.name)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_plan_files(result, folder: Path) -> None:
    """A `PlanResult` as schedule.csv, trains.csv and summary.json in `folder`."""
    result.schedule[SCHEDULE_COLUMNS].to_csv(folder / "schedule.csv", index=False)
    result.trains[TRAINS_COLUMNS].to_csv(folder / "trains.csv", index=False)
    (folder / "summary.json").write_text(summary_json(result.summary) + "\n", encoding="utf-8")


def write_outputs(result, out_dir: str | Path) -> Path:
    """Write a `PlanResult` as DIR/schedule.csv, DIR/trains.csv and DIR/summary.json,
    replacing whatever DIR held (atomically)."""
    with atomic_folder(out_dir) as tmp:
        write_plan_files(result, tmp)
    return Path(out_dir)
