"""The Pyomo path keeps its time limit, and says when method auto cannot run on it."""

import json
import subprocess
import sys

from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.timespace import build_timespace
from mineplan_core.solve.backends.pyomo import solve_pyomo
from tests.helpers import ROOT_DATA


def test_pyomo_highs_stops_at_its_time_limit():
    """4 congested trains: HiGHS needs seconds to prove its optimum. Pyomo 6.10's legacy
    solve() used to reset the time limit set on the solver's config, so it ran on to
    "optimal" whatever the limit; now HiGHS itself reports its time limit."""
    scenario = generate_scenario(trains=4, hours=2, seed=1, congestion=3)
    form = build_formulation(build_timespace(scenario, band_min=60))
    result = solve_pyomo(form, solver="pyomo-highs", time_limit_s=0.2)
    assert result.status == "time_limit"


def test_method_auto_on_pyomo_highs_says_it_solves_the_whole_mip(tmp_path):
    data = json.loads((ROOT_DATA / "paper_case2.json").read_text())
    data["solver"]["name"] = "pyomo-highs"
    path = tmp_path / "s.json"
    path.write_text(json.dumps(data))
    proc = subprocess.run(
        [sys.executable, "-m", "mineplan_core", "solve", str(path), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    said = "method auto runs the search on solver highs only, so the whole MIP"
    assert said in proc.stderr
    assert said in json.loads((tmp_path / "o" / "summary.json").read_text())["method"]
