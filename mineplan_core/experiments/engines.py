"""Where variants run: local worker processes, or a Dask distributed cluster.

Both engines only wrap an existing executor — `concurrent.futures.ProcessPoolExecutor`
or a `distributed.Client` — behind the four calls the sweep needs: how many variants
can run at once, submit, wait for the first finished, and give up on one that
overran its timeout. Placement, transport and worker management stay the engine's.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import os
import signal
import sys
import threading
import types
from collections.abc import Callable, Iterable

from .. import interrupt

DASK_ENV = "MINEPLAN_DASK_SCHEDULER"


_MAIN_LOCK = threading.Lock()


@contextlib.contextmanager
def _plain_main():
    """Hide the caller's `__main__` while worker processes start.

    A spawned or forkserver child re-runs the parent's main script (as `__mp_main__`)
    unless it is a module (`python -m`). Under Streamlit that script is the page
    itself, so every worker would run the page; they need only `mineplan_core`.
    """
    with _MAIN_LOCK:
        main = sys.modules.get("__main__")
        sys.modules["__main__"] = types.ModuleType("__main__")
        try:
            yield
        finally:
            sys.modules["__main__"] = main


def _quiet_worker() -> None:
    """Local workers: solver banners on stdout would corrupt the CLI's stdout; Ctrl-C
    at a terminal reaches the whole process group, but the sweep decides (it kills its
    workers), and a worker never outlives the forkserver that forked it (which ends
    with the sweep), so none keeps running, or holds the caller's pipes, after it."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    interrupt.die_with_parent(os.getppid())


class LocalEngine:
    """A pool of `workers` local processes (forkserver: safe under threaded callers)."""

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))
        self._lost: set[cf.Future] = set()
        self._pool = self._new_pool()

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        method = "forkserver" if sys.platform.startswith("linux") else "spawn"
        ctx = multiprocessing.get_context(method)
        if method == "forkserver":  # import the solver stack once, fork it per worker
            # orphans first: the forkserver ends with this process (see orphans.py)
            preload = ["mineplan_core.experiments.orphans", "mineplan_core.experiments.runner"]
            ctx.set_forkserver_preload([*preload, "mineplan_core.solve"])
        return cf.ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_quiet_worker)

    def describe(self) -> str:
        return f"{self.workers} local process{'es' if self.workers > 1 else ''}"

    def slots(self) -> int:
        """Free worker processes; when all are stuck on abandoned variants, a new pool."""
        self._lost = {f for f in self._lost if not f.done()}
        if len(self._lost) >= self.workers or getattr(self._pool, "_broken", False):
            self._kill()  # a worker died (BrokenProcessPool) or all are stuck
            self._lost = set()
            self._pool = self._new_pool()
        return self.workers - len(self._lost)

    def submit(self, fn: Callable, task) -> cf.Future:
        with _plain_main():  # submit() is where the pool starts its processes
            try:
                return self._pool.submit(fn, task)
            except cf.BrokenExecutor:  # broke since slots() looked: start afresh once
                self._kill()
                self._pool = self._new_pool()
                return self._pool.submit(fn, task)

    def wait(self, futures: Iterable[cf.Future], timeout: float) -> set[cf.Future]:
        done, _ = cf.wait(list(futures), timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return set(done)

    def abandon(self, future: cf.Future) -> None:
        """Give up on a running variant; its process counts as busy until it ends."""
        if not future.cancel():
            self._lost.add(future)

    def _kill(self) -> None:
        # ProcessPoolExecutor (3.11) cannot stop a running call; terminate_workers() only
        # arrives in 3.14, so end the processes of an abandoned pool directly.
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            if proc.is_alive():
                proc.terminate()

    def close(self) -> None:
        self._lost = {f for f in self._lost if not f.done()}
        if self._lost:
            self._kill()
        else:
            self._pool.shutdown(wait=True, cancel_futures=True)

    def kill(self) -> None:
        """End every worker now (the sweep was interrupted) and wait until they are gone."""
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._kill()
        for proc in processes:
            proc.join(5)
            if proc.is_alive():
                proc.kill()
                proc.join()


class DaskEngine:
    """A `distributed.Client` connected to the scheduler at `address`."""

    def __init__(self, address: str):
        from distributed import Client

        self.address = address
        self.client = Client(address, timeout="20s", set_as_default=False)

    def describe(self) -> str:
        workers = self.client.nthreads()
        return f"Dask at {self.address} ({len(workers)} workers, {sum(workers.values())} threads)"

    def slots(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def submit(self, fn: Callable, task):
        return self.client.submit(fn, task, pure=False)

    def wait(self, futures: Iterable, timeout: float) -> set:
        from distributed import wait

        futures = list(futures)
        with self.client.as_current(), contextlib.suppress(TimeoutError):
            wait(futures, timeout=timeout, return_when="FIRST_COMPLETED")
        return {f for f in futures if f.done()}

    def abandon(self, future) -> None:
        """Cancel the variant and restart the worker still running it (if any)."""
        busy = [w for w, keys in self.client.processing().items() if future.key in keys]
        future.cancel()
        if busy:
            # a cluster without nannies cannot restart: the task then just runs out
            with contextlib.suppress(Exception):
                self.client.restart_workers(busy, timeout=60, raise_for_error=False)

    def close(self) -> None:
        self.client.close()

    def kill(self) -> None:
        """The sweep was interrupted: the client goes, and with it the scheduler's
        reason to run the variants (the processes are the cluster's own)."""
        self.client.close()


def make_engine(workers: int | None = None, scheduler: str | None = None, n_tasks: int = 1):
    """Dask when `scheduler` (or MINEPLAN_DASK_SCHEDULER) names one, else local processes.

    Local default: one process per core, never more than there are variants.
    """
    address = scheduler or os.environ.get(DASK_ENV, "").strip()
    if address:
        return DaskEngine(address)
    if workers is None:
        workers = min(os.cpu_count() or 1, max(1, n_tasks))
    return LocalEngine(workers)
