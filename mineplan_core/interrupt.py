"""A user's interrupt (Ctrl-C, SIGTERM): every running solve stops at its next check.

A signal is for the whole process, so this is one process-wide flag. The command
line's signal handler calls `request`; long loops read `requested()` (the solve's
stages see it as "no time left"), and whatever cannot look — a HiGHS run, the
second core's child process — registers a callback with `cancelling` that
`request` calls. The solve then ends the ordinary way, with the best validated
plan found so far, and the command decides what to write (README, "Exit codes").

Python runs a signal handler in the main thread only, and only between bytecodes,
so a command that must answer promptly solves in a worker thread while its main
thread waits (`run_interruptible`).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from typing import TypeVar

T = TypeVar("T")

#: exit codes of a command ended by a signal (128 + its number, as shells report them)
EXIT_SIGINT, EXIT_SIGTERM = 128 + signal.SIGINT, 128 + signal.SIGTERM

_requested = threading.Event()
_signal: list[int] = []
_cancels: set[Callable[[], None]] = set()
_lock = threading.Lock()
#: the handlers `install` replaced, for `uninstall`
_previous: dict[int, object] = {}


class Interrupted(Exception):
    """Raised by a command's loop once an interrupt was requested (nothing is written)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def request(signum: int = signal.SIGINT) -> None:
    """Ask every running solve to stop now (from a signal handler or a test)."""
    with _lock:
        _signal.append(signum)
        _requested.set()
        cancels = list(_cancels)
    for cancel in cancels:
        cancel()


def requested() -> bool:
    return _requested.is_set()


def signum() -> int | None:
    """The first signal that asked to stop, if any."""
    return _signal[0] if _signal else None


def clear() -> None:
    """Forget an earlier request (a new command in the same process, a test)."""
    with _lock:
        _requested.clear()
        _signal.clear()


def check() -> None:
    """Raise `Interrupted` if an interrupt was requested (a command's own loop)."""
    if _requested.is_set():
        raise Interrupted(signum() or signal.SIGINT)


@contextlib.contextmanager
def cancelling(cancel: Callable[[], None]) -> Iterator[None]:
    """While inside, an interrupt calls `cancel` (at once, if one came already)."""
    with _lock:
        _cancels.add(cancel)
        already = _requested.is_set()
    if already:
        cancel()
    try:
        yield
    finally:
        with _lock:
            _cancels.discard(cancel)


def exit_code() -> int:
    """130 after SIGINT, 143 after SIGTERM."""
    return EXIT_SIGTERM if signum() == signal.SIGTERM else EXIT_SIGINT


def install(signals: tuple[int, ...] = (signal.SIGINT,)) -> None:
    """Handle `signals` by `request`; the same signal a second time ends the process at
    once (the user insists), without writing anything."""

    def handle(number: int, _frame) -> None:
        if requested():
            print("error: interrupted again: stopped without writing", file=sys.stderr, flush=True)
            os._exit(128 + number)
        name = "Ctrl-C" if number == signal.SIGINT else signal.Signals(number).name
        print(
            f"{name}: stopping; finishing with what is done so far ({name} again: stop at once)",
            file=sys.stderr,
            flush=True,
        )
        request(number)

    for number in signals:
        _previous.setdefault(number, signal.getsignal(number))
        signal.signal(number, handle)


def uninstall() -> None:
    """Put back the handlers `install` replaced and forget any request (the command is
    over; a caller running commands in-process, a test say, gets its Ctrl-C back)."""
    for number, handler in _previous.items():
        signal.signal(number, handler)
    _previous.clear()
    clear()


def die_with_parent(parent_pid: int) -> None:
    """End this (child) process with its parent, however the parent ends (SIGKILL too):
    on Linux the kernel sends SIGKILL when the parent goes (PR_SET_PDEATHSIG); if it
    went before this was set, end now. Elsewhere a no-op."""
    if not sys.platform.startswith("linux"):
        return
    pr_set_pdeathsig = 1
    ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:
        os._exit(1)


def run_interruptible(work: Callable[[], T]) -> T:
    """`work()` in a worker thread while the main thread waits for it and so stays free
    to run the signal handler; its result, or its exception re-raised here."""
    box: dict[str, object] = {}

    def target() -> None:
        try:
            box["value"] = work()
        except BaseException as exc:  # handed to the caller's thread
            box["error"] = exc

    worker = threading.Thread(target=target, name="mineplan-solve")
    worker.start()
    while worker.is_alive():
        worker.join(0.1)
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    return box["value"]  # type: ignore[return-value]
