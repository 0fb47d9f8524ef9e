"""Output folders that are replaced whole, and only when they hold our own output.

A command's `--out` folder is built in a fresh temporary folder beside it and then
swapped into place, so readers see either the last complete run or the new one,
never a mix. The swap removes what the folder held, so it may only ever replace:

* a folder that does not exist yet, or an empty one;
* a folder holding a previous output of the same command and nothing else: every
  output folder carries a marker file, `.mineplan-output.json`, naming the command
  and the entries it wrote, and a folder with any other entry is refused.

Anything else — the scenario's own folder, the working folder (`--out .`, or an
unset `$DIR` giving `--out ""`), a file — is refused with a sentence naming the
folder, before any work is done (`check_output_folder`) and again at the swap.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

#: the marker written into every output folder (hidden: it is not one of the outputs)
MARKER_NAME = ".mineplan-output.json"


class OutputFolderError(ValueError):
    """`--out` names a folder that must not be replaced (exit code 2)."""


def check_output_folder(out_dir: str | Path, command: str) -> Path:
    """The absolute folder `out_dir`, if `command` may replace it; else OutputFolderError."""
    if not str(out_dir).strip():
        raise OutputFolderError("--out is empty: name the folder to write to")
    out = Path(out_dir).expanduser().resolve()
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"--out: {out} exists and is not a folder")
    here = Path.cwd().resolve()
    if out == here or out in here.parents:
        raise OutputFolderError(
            f"--out: {out} is the working folder (or holds it); name a folder of its own"
        )
    if not out.exists():
        return out
    entries = sorted(p.name for p in out.iterdir())
    if not entries:
        return out
    marker = _read_marker(out / MARKER_NAME)
    if marker is None:
        raise OutputFolderError(
            f"--out: {out} holds files MinePlan did not write ({_some(entries)}); refusing "
            "to replace it: name a new or empty folder"
        )
    if marker.get("command") != command:
        raise OutputFolderError(
            f"--out: {out} holds the output of `{marker.get('command')}`, not of `{command}`; "
            "refusing to replace it: name a new or empty folder"
        )
    foreign = [e for e in entries if e != MARKER_NAME and e not in set(marker.get("files", []))]
    if foreign:
        raise OutputFolderError(
            f"--out: {out} holds files its last output did not ({_some(foreign)}); refusing "
            "to replace it: move them or name a new folder"
        )
    return out


def _read_marker(path: Path) -> dict | None:
    try:
        marker = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return marker if isinstance(marker, dict) else None


def _some(names: list[str], shown: int = 3) -> str:
    more = f" and {len(names) - shown} more" if len(names) > shown else ""
    return ", ".join(names[:shown]) + more


def _mode_for(out: Path) -> int:
    """The folder's mode now, or what a new folder gets under the umask (mkdtemp's
    0700 is for the temporary folder only)."""
    if out.exists():
        return out.stat().st_mode & 0o7777
    umask = os.umask(0)
    os.umask(umask)
    return 0o777 & ~umask


@contextlib.contextmanager
def atomic_folder(out_dir: str | Path, command: str) -> Iterator[Path]:
    """Yield an empty temporary folder; on success it replaces `out_dir` whole.

    `out_dir` must pass `check_output_folder` for `command` (checked before the
    work and again before the swap). On an exception the temporary folder is
    removed and `out_dir` is untouched. The swap is two renames on one file system
    (the old folder is moved aside, then removed), so readers see either the old
    run or the new one; if a rename fails, the old folder is put back and nothing
    temporary is left.
    """
    out = check_output_folder(out_dir, command)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
    try:
        yield tmp
        check_output_folder(out, command)  # the folder may have changed meanwhile
        files = sorted(p.name for p in tmp.iterdir())
        marker = {"command": command, "files": files}
        (tmp / MARKER_NAME).write_text(json.dumps(marker, indent=2) + "\n", encoding="utf-8")
        os.chmod(tmp, _mode_for(out))
        _swap(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _swap(tmp: Path, out: Path) -> None:
    if not out.exists():
        tmp.rename(out)
        return
    aside = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
    try:
        out.rename(aside / out.name)
    except BaseException:
        aside.rmdir()
        raise
    try:
        tmp.rename(out)
    except BaseException:
        (aside / out.name).rename(out)  # the old run back in its place
        aside.rmdir()
        raise
    shutil.rmtree(aside, ignore_errors=True)
