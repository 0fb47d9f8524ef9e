"""A search on the second core, in a process of its own.

The search is Python doing many small things, so a second thread would mostly
wait for the first; a second process searches truly beside it. Run as
`python -m mineplan_core.solve.elsewhere JOB.json ROUTES.json`: it reads the
scenario, the parameters and a wall-clock deadline from one JSON file, runs the
same strategy on one core, and writes its plan's routes as JSON to the other. A
plain subprocess, not multiprocessing, so that nothing of the caller (a
dashboard, a notebook, a script without a main guard) is run again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .. import interrupt
from ..model.routes import Plan, Route
from ..model.scenario import parse_scenario
from .params import Method, SolveParams


def params_json(p: SolveParams) -> dict:
    d = dataclasses.asdict(p)
    d["method"] = p.method.value
    return d


def params_from(d: dict) -> SolveParams:
    d = dict(d, method=Method(d["method"]), lns_trains=tuple(d["lns_trains"]))
    return SolveParams(**d)


def routes_json(plan: Plan) -> list[dict]:
    return [{"leg": r.leg, "start": r.start, "arcs": r.arcs.tolist(), "t0": r.t0.tolist(),
             "end": r.end, "end_place": r.end_place, "end_step": r.end_step,
             "end_arc": r.end_arc} for r in plan]  # fmt: skip


def routes_from(rows: list[dict]) -> Plan:
    return [Route(r["leg"], r["start"], np.array(r["arcs"], dtype=np.int64),
                  np.array(r["t0"], dtype=np.int64), r["end"], r["end_place"], r["end_step"],
                  r["end_arc"]) for r in rows]  # fmt: skip


#: the parent's process id, for the child to end with it
PARENT_ENV = "MINEPLAN_PARENT_PID"


class Elsewhere:
    """The child process: started with the job, read back with `result`."""

    def __init__(self, scenario_json: str, params: SolveParams, until_wall: float):
        self.dir = tempfile.TemporaryDirectory(prefix="mineplan-second-core-")
        job = Path(self.dir.name) / "job.json"
        self.out = Path(self.dir.name) / "routes.json"
        document = {"scenario": json.loads(scenario_json), "params": params_json(params),
                    "until": until_wall}  # fmt: skip
        job.write_text(json.dumps(document))
        root = str(Path(__file__).resolve().parents[2])
        path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "mineplan_core.solve.elsewhere", str(job), str(self.out)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env={**os.environ, "PYTHONPATH": path, PARENT_ENV: str(os.getpid())},
        )  # fmt: skip
        # a user's interrupt ends the child at once: its plan would come too late
        self.cancel = contextlib.ExitStack()
        self.cancel.enter_context(interrupt.cancelling(self.proc.kill))

    def result(self, timeout: float) -> Plan | None:
        """The child's plan, or None if it failed or did not finish in time."""
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        finally:
            self.cancel.close()
        try:
            if self.proc.returncode != 0 or not self.out.exists():
                return None
            return routes_from(json.loads(self.out.read_text()))
        finally:
            self.dir.cleanup()


def main() -> int:
    from .pipeline import plan_scenario

    # the parent decides: Ctrl-C at a terminal reaches this process too, and the parent
    # kills it; and it never outlives the parent, however that one ends
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    interrupt.die_with_parent(int(os.environ.get(PARENT_ENV, os.getppid())))

    job_path, out_path = sys.argv[1:3]
    job = json.loads(Path(job_path).read_text())
    scenario = parse_scenario(job["scenario"], internal=True)  # ours: a cycle's, say
    params = params_from(job["params"])
    left = max(0.1, job["until"] - time.time())
    result = plan_scenario(scenario, params=params.replace(time_limit_s=left))
    Path(out_path).write_text(json.dumps(routes_json(result.routes)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
