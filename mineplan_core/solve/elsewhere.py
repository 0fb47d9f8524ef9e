"""Work on the second core, in a process of its own: a second search, or HiGHS on the
trust region around a plan.

The search is Python doing many small things, so a second thread would mostly
wait for the first; a second process searches truly beside it. HiGHS on a large
model does not stop when told (its presolve and root LP run seconds past a time
limit on a whole day), and a process can be ended at once where a thread cannot.
Run as `python -m mineplan_core.solve.elsewhere JOB.json OUT.json`: it reads the
scenario, the parameters, a wall-clock deadline and (for the trust region) the plan
from one JSON file, and writes its plan's routes (and the region's bound) as JSON to
the other. Told to stop (SIGTERM) it ends its work at the next check and writes what
it has. A plain subprocess, not multiprocessing, so that nothing of the caller (a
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

    def __init__(self, scenario_json: str, params: SolveParams, until_wall: float,
                 region: Plan | None = None):  # fmt: skip
        self.dir = tempfile.TemporaryDirectory(prefix="mineplan-second-core-")
        job = Path(self.dir.name) / "job.json"
        self.out = Path(self.dir.name) / "routes.json"
        document = {"scenario": json.loads(scenario_json), "params": params_json(params),
                    "until": until_wall}  # fmt: skip
        if region is not None:  # HiGHS on the trust region around this plan
            document["region"] = routes_json(region)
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

    def finished(self) -> bool:
        return self.proc.poll() is not None

    def result(self, timeout: float, grace: float = 0.0) -> Plan | None:
        """The child's plan, or None if it failed or did not finish in time: waited for
        `timeout` s, then told to stop and given `grace` s to write what it has, then
        ended. `answer` holds the whole of what it wrote."""
        self.answer: dict = {}
        try:
            self.proc.wait(timeout=max(0.0, timeout))
        except subprocess.TimeoutExpired:
            self.proc.terminate()  # SIGTERM: stop and write the best plan so far
            try:
                self.proc.wait(timeout=max(0.0, grace))
            except subprocess.TimeoutExpired:
                self.proc.kill()  # too late: its plan is dropped
                self.proc.wait()
        finally:
            self.cancel.close()
        try:
            # the file is replaced whole with each better plan (never half-written): a
            # child ended before it finished still leaves its best plan so far
            if not self.out.exists():
                return None
            self.answer = json.loads(self.out.read_text())
            return routes_from(self.answer["routes"])
        except (OSError, ValueError, KeyError):
            return None
        finally:
            self.dir.cleanup()


def main() -> int:
    from .pipeline import plan_scenario

    # the parent decides: Ctrl-C at a terminal reaches this process too, and the parent
    # kills it; and it never outlives the parent, however that one ends
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    interrupt.die_with_parent(int(os.environ.get(PARENT_ENV, os.getppid())))
    # the parent's "stop now" (its deadline): the work ends at its next check and the
    # best plan so far is written (the work runs in a thread, so this handler runs at
    # once even while HiGHS or numpy hold the main thread's C code)
    signal.signal(signal.SIGTERM, lambda number, _frame: interrupt.request(number))

    job_path, out_path = sys.argv[1:3]
    job = json.loads(Path(job_path).read_text())
    scenario = parse_scenario(job["scenario"], internal=True)  # ours: a cycle's, say
    params = params_from(job["params"])
    left = max(0.1, job["until"] - time.time())
    if "region" in job:
        answer = interrupt.run_interruptible(
            lambda: _region(scenario, params, routes_from(job["region"]), left)
        )
    else:
        # each better plan is written as it is found: the parent takes the best so far
        # at its deadline, whatever this process is doing then
        def solve():
            return plan_scenario(scenario, params=params.replace(time_limit_s=left),
                                 on_plan=lambda plan: _write(out_path, plan))  # fmt: skip

        answer = {"routes": routes_json(interrupt.run_interruptible(solve).routes)}
    _write(out_path, answer)
    return 0


def _write(path: str, answer: dict | Plan) -> None:
    """Replace `path` whole (the parent reads a whole file or none); a plan as routes."""
    if isinstance(answer, list):
        answer = {"routes": routes_json(answer)}
    tmp = Path(path).with_suffix(".tmp")
    tmp.write_text(json.dumps(answer))
    os.replace(tmp, path)


def _region(scenario, params: SolveParams, plan: Plan, left: float) -> dict:
    """HiGHS on the trust region around `plan` (`stages.RegionModel`): its best plan,
    its bound (a proof inside the region only) and whether it proved its plan."""
    from ..model.expansion import expand
    from .stages import Context, RegionModel

    t0 = time.perf_counter()
    exp = expand(scenario)
    ctx = Context(exp, params, lambda *_a: None, t0)
    model = RegionModel(ctx, plan, np.full(len(exp.legs), ctx.base_delta, dtype=np.int64))
    model.solve(plan, t0 + left)
    res = model.result
    routes = plan
    if res is not None and res.has_solution:
        from ..model.routes import routes_from_vector

        routes = routes_from_vector(model.ts, res.x)
    bound = None if res is None or not np.isfinite(res.bound) else float(res.bound)
    return {"routes": routes_json(routes), "region_bound": bound,
            "lp_bound": model.lp_bound, "optimal": res is not None and res.status == "optimal",
            "n_vars": int(model.form.n_vars)}  # fmt: skip


if __name__ == "__main__":
    raise SystemExit(main())
