"""What-if experiments: --vary specs, variants, the local sweep, its CLI and figure."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pandas as pd
import pytest

from mineplan_core.experiments import VaryError, parse_varies, parse_vary, run_sweep
from mineplan_core.experiments.params import scenario_dict
from mineplan_core.experiments.runner import run_variant
from mineplan_core.experiments.sweep import build_tasks
from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.scenario import load_scenario
from mineplan_core.plots.experiments import curve_figure, kpi_columns
from tests.helpers import ROOT_DATA, paper_case

SAMPLE = ROOT_DATA / "paper_sample.json"


def sample():
    return load_scenario(SAMPLE)


def variant(spec: str, value, base=None) -> dict:
    """The scenario dict of `base` with one parameter set to `value`."""
    base = base or sample()
    data = scenario_dict(base)
    parse_vary(spec, base).apply(data, value)
    return data


def test_specs_parse_to_labels_and_values():
    """Each parameter family parses to its label and typed values (ranges too)."""
    base = sample()
    cases = {
        "link:B-G-loop.capacity=1,2,3": ("link:B-G-loop.capacity", (1, 2, 3)),
        "node:G.loading_min=5,8.5": ("node:G.loading_min", (5.0, 8.5)),
        "node:B.tracks=1..3": ("node:B.tracks", (1, 2, 3)),
        "siding:B-G=0,1,2": ("siding:B-G", (0, 1, 2)),
        "trains.count=1,2": ("trains.count", (1, 2)),
        "trains.interval=0,5": ("trains.interval", (0.0, 5.0)),
        "time_step=1,5": ("time_step", (1.0, 5.0)),
    }
    for spec, (label, values) in cases.items():
        p = parse_vary(spec, base)
        assert (p.label, p.values) == (label, values), spec


@pytest.mark.parametrize(
    ("spec", "fragment"),
    [
        ("link:B-G-lop.capacity=1,2", "unknown link 'B-G-lop'"),
        ("link:B-G.speed=1", "field 'speed' is not variable"),
        ("node:B.loading_min=5", "applies to loadout nodes"),
        ("siding:A-G=1", "A and G are not adjacent"),
        ("siding:B-X=1", "not two node ids"),
        ("link:B-G.capacity=1.5", "must be a whole number"),
        ("link:B-G.capacity=0", "value 0 gives links[1].capacity"),
        ("node:G.loading_min=fast", "'fast' is not a number"),
        ("trains.speed=1", "trains.speed is not variable"),
        ("B-G.capacity", "expected WHAT=V1,V2"),
        ("track:B-G=1", "unknown parameter 'track:B-G'"),
    ],
)
def test_bad_specs_fail_with_one_line_naming_the_problem(spec, fragment):
    """A bad --vary raises VaryError whose single line names the spec and the problem."""
    with pytest.raises(VaryError) as info:
        parse_vary(spec, sample())
    message = str(info.value)
    assert fragment in message and spec in message and "\n" not in message


def test_one_or_two_distinct_parameters():
    """No spec, three specs, or the same parameter twice are refused."""
    base = sample()
    for specs in ([], ["time_step=1"] * 3, ["siding:B-G=0,1", "siding:B-G=2"]):
        with pytest.raises(VaryError):
            parse_varies(specs, base)


def test_siding_count_removes_and_adds_passing_sidings():
    """siding:B-G=0 drops the loop (and its possessions); =2 adds B-G-loop2 like the first."""
    base = sample()
    with_possession = scenario_dict(base)
    with_possession["possessions"] = [{"link": "B-G-loop", "start_min": 0, "end_min": 5}]
    from mineplan_core.model.scenario import parse_scenario

    base_p = parse_scenario(with_possession)
    none = variant("siding:B-G=0,1,2", 0, base_p)
    assert [x["id"] for x in none["links"]] == ["A-B", "B-G"] and none["possessions"] == []
    two = variant("siding:B-G=0,1,2", 2)
    loop2 = next(x for x in two["links"] if x["id"] == "B-G-loop2")
    first = next(x for x in two["links"] if x["id"] == "B-G-loop")
    assert loop2 == {**first, "id": "B-G-loop2"}
    added = variant("siding:A-B=1", 1)  # no siding there yet: copies the main link's times
    new = next(x for x in added["links"] if x["id"] == "A-B-loop")
    assert (new["kind"], new["capacity"], new["run_min"]) == ("siding", 1, 5.0)


def test_train_count_and_interval():
    """trains.count repeats base routes beyond the base; trains.interval spaces departures."""
    base = paper_case(3)  # departures 0, 10, 0
    five = variant("trains.count=5", 5, base)
    assert [t["id"] for t in five["trains"]] == [
        "Mtest01", "Mtest02", "Mtest03", "Mtest01-2", "Mtest02-2",
    ]  # fmt: skip
    assert five["trains"][3]["stops"] == base.trains[0].stops
    assert [t["depart_min"] for t in five["trains"][3:]] == [15.0, 20.0]
    assert [t["id"] for t in variant("trains.count=1", 1, base)["trains"]] == ["Mtest01"]
    spaced = variant("trains.interval=4", 4, base)
    assert sorted(t["depart_min"] for t in spaced["trains"]) == [0, 4, 8]


def test_link_run_time_sets_both_directions():
    """link:ID.run_min changes the run time both ways (run_min_back too)."""
    link = next(x for x in variant("link:B-G.run_min=15", 15)["links"] if x["id"] == "B-G")
    assert (link["run_min"], link["run_min_back"]) == (15, 15)


def test_invalid_combination_is_a_failed_variant_not_an_error():
    """A combination that breaks the scenario is recorded as failed with its reason."""
    base = paper_case(3)
    params = parse_varies(["trains.count=3,4", "trains.interval=5,8"], base)
    tasks, invalid = build_tasks(base, params)
    assert [t.index for t in tasks] == [1, 2, 3] and [o.index for o in invalid] == [4]
    assert invalid[0].status == "failed" and "after the horizon" in invalid[0].reason


def test_local_sweep_gives_the_capacity_throughput_curve():
    """Paper case 3 over 0/1/2 sidings on 2 processes: the siding lets the third train finish."""
    base = paper_case(3)
    seen = []
    result = run_sweep(
        base,
        parse_varies(["siding:B-G=0,1,2"], base),
        workers=2,
        time_limit_s=10,
        on_result=lambda o, done, total: seen.append((done, total)),
    )
    table = result.table()
    assert table["variant"].tolist() == [1, 2, 3] and sorted(seen) == [(1, 3), (2, 3), (3, 3)]
    assert table["trains_completed"].tolist()[1:] == [3, 3]
    assert table["trains_completed"][0] < 3
    assert table["worker"].nunique() >= 1 and (table["peak_rss_mb"] > 10).all()
    assert result.engine == "2 local processes"
    direct = run_variant(build_tasks(base, result.params, 10)[0][1])
    assert direct.row["objective"] == pytest.approx(table["objective"][1])


def slow_second(task):
    """Test runner: variant 2 hangs far past the timeout; the others solve normally."""
    if task.index == 2:
        time.sleep(600)
    return run_variant(task)


def crash_first(task):
    """Test runner: variant 1 kills its worker process; the others solve normally."""
    if task.index == 1:
        os._exit(3)
    return run_variant(task)


def test_a_hung_variant_times_out_and_the_sweep_goes_on():
    """Variant 2 sleeps 600 s with a 20 s timeout: recorded as timeout, sweep ends early.

    The timeout is generous so that a loaded machine never times out the variants that
    solve normally; the bound on the whole sweep is far below the hung variant's sleep."""
    base = sample()
    t0 = time.monotonic()
    result = run_sweep(
        base,
        parse_varies(["node:G.loading_min=5,6,7,8"], base),
        workers=2,
        time_limit_s=5,
        timeout_s=20,
        runner=slow_second,
    )
    table = result.table()
    assert table["status"].tolist()[0] == "optimal" and table["status"][1] == "timeout"
    assert "20 s timeout" in table["reason"][1] and set(table["status"][2:]) == {"optimal"}
    assert time.monotonic() - t0 < 300


def test_a_crashed_worker_fails_its_variant_and_the_sweep_goes_on():
    """A worker process dying on variant 1 records it as failed; the rest are solved."""
    base = sample()
    result = run_sweep(
        base, parse_varies(["node:G.loading_min=5,6,7"], base), workers=1, runner=crash_first
    )
    table = result.table()
    assert table["status"][0] == "failed" and "BrokenProcessPool" in table["reason"][0]
    assert set(table["status"][1:]) == {"optimal"}


def test_curve_figure_points_carry_their_variant():
    """The chart has one line per second-parameter value; customdata = variant numbers."""
    table = pd.DataFrame(
        {
            "variant": [1, 2, 3, 4],
            "siding:B-G": [0, 0, 1, 1],
            "trains.count": [2, 3, 2, 3],
            "status": ["optimal", "failed", "optimal", "optimal"],
            "reason": ["", "boom", "", ""],
            "loads_total": [2, 0, 2, 3],
        }
    )
    base = sample()
    params = parse_varies(["trains.count=2,3", "siding:B-G=0,1"], base)
    fig = curve_figure(table, params, "loads_total")
    lines = {t.name: list(t.customdata) for t in fig.data}
    assert lines == {
        "passing sidings B–G = 0": [1],
        "passing sidings B–G = 1": [3, 4],
        "failed / timed out": [2],
    }
    assert kpi_columns(table) == ["loads_total"]


def _cli(*args, env=None):
    return subprocess.run(
        [sys.executable, "-m", "mineplan_core", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, **(env or {})},
    )


def test_cli_sweep_writes_results_and_every_plan(tmp_path):
    """The documented command writes 9 result rows, 9 plan folders, progress on stderr."""
    out = tmp_path / "sweep"
    proc = _cli(
        "sweep", str(SAMPLE), "--vary", "link:B-G-loop.capacity=1,2,3",
        "--vary", "node:G.loading_min=5,8,10", "--out", str(out), "--time-limit", "5",
        "--workers", "2",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 9 and table["variant"].tolist() == list(range(1, 10))
    assert {"link:B-G-loop.capacity", "node:G.loading_min", "loads_total", "gap"} <= set(table)
    for k in range(1, 10):
        folder = out / "variants" / f"{k:03d}"
        assert {p.name for p in folder.iterdir()} == {
            "scenario.json", "schedule.csv", "trains.csv", "summary.json",
        }  # fmt: skip
    assert "[9/9]" in proc.stderr and "HiGHS" not in proc.stdout
    assert load_scenario(out / "variants" / "009" / "scenario.json").node("G").loading_min == 10


def test_cli_bad_vary_is_one_line_and_exit_2(tmp_path):
    """A bad --vary prints one error line naming the problem and exits 2, writing nothing."""
    proc = _cli("sweep", str(SAMPLE), "--vary", "link:B-X.capacity=1", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: --vary 'link:B-X.capacity=1': unknown link 'B-X' (known: A-B, B-G, B-G-loop)"
    ]
    assert not (tmp_path / "o").exists()


def test_cli_save_stores_the_experiment(tmp_path):
    """--save puts the base, the experiment and each variant's plan in MINEPLAN_DB, and
    the audit trail names the operating-system user (also on a served installation)."""
    import getpass

    from mineplan_core.store import Store
    from mineplan_core.store.access import os_user

    db = tmp_path / "mineplan.db"
    proc = _cli(
        "sweep", str(SAMPLE), "--vary", "siding:B-G=0,1", "--out", str(tmp_path / "o"),
        "--save", "--name", "sidings", "--time-limit", "5", "--workers", "1",
        env={"MINEPLAN_DB": str(db), "MINEPLAN_SERVE": "1"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    store = Store(str(db))
    [info] = store.list_experiments()
    saved = store.load_experiment(info.id)
    assert (info.name, info.n_variants, info.base.name) == ("sidings", 2, "Paper sample network")
    plan = store.load_plan(saved.plan_ids[1])
    assert [x.id for x in plan.scenario.links] == ["A-B", "B-G"]
    log = store.audit_log(user=os_user())[::-1]
    assert list(log["object_type"]) == ["scenario", "experiment"]
    assert set(log["actor"]) == {getpass.getuser()} and set(log["source"]) == {"cli"}
    store.close()


def test_generated_bench_scenario_has_the_documented_ids():
    """The bench scenario has the main/loop link ids the docs' examples use."""
    s = generate_scenario(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1)
    assert {"X2-X3", "X2-X3-loop"} <= {x.id for x in s.links}
    assert parse_vary("siding:X2-X3=0,1,2", s).ends == ("X2", "X3")


def test_every_variant_gets_the_same_budget_and_seeds():
    """Each task carries the sweep's time limit and the same seeds, the base's first."""
    base = paper_case(3)
    params = parse_varies(["siding:B-G=0,1,2", "node:G.loading_min=5,8"], base)
    tasks, _ = build_tasks(base, params, 7, None, (0, 1, 2))
    assert {(t.time_limit_s, t.seeds) for t in tasks} == {(7, (0, 1, 2))}


def test_several_seeds_keep_the_cheapest_plan_and_report_the_spread():
    """Three seeds per variant: the row is the seed with the lowest objective, says which
    seed that was, and the spread of the KPIs over the seeds; the plan is valid."""
    base = paper_case(3)
    result = run_sweep(
        base, parse_varies(["siding:B-G=0,1"], base), workers=1, time_limit_s=5, seeds=3
    )
    assert result.settings["seeds"] == [0, 1, 2]
    table = result.table()
    assert (table["seeds"] == 3).all()
    for column in ("objective", "loads_total", "total_wait_min"):
        assert (table[f"{column}_lo"] <= table[column]).all()
        assert (table[column] <= table[f"{column}_hi"]).all()
    assert (table["objective"] == table["objective_lo"]).all()
    for o in result.outcomes:
        assert o.row["seed"] in (0, 1, 2)
        assert o.scenario.solver.seed == o.row["seed"]
        assert o.summary["validation"]["ok"]


def test_seeds_below_one_are_refused():
    base = sample()
    with pytest.raises(ValueError, match="seeds: must be at least 1"):
        run_sweep(base, parse_varies(["node:G.loading_min=5"], base), seeds=0)


def test_the_curve_marks_unproven_points_and_draws_the_seed_spread():
    """A point stopped at its time limit is an open marker with its gap in the hover
    text, the subtitle counts such points with their gaps; _lo/_hi columns are a band."""
    base = sample()
    params = parse_varies(["node:G.loading_min=5,6,7"], base)
    table = pd.DataFrame(
        {
            "variant": [1, 2, 3],
            "node:G.loading_min": [5.0, 6.0, 7.0],
            "status": ["optimal", "time_limit", "time_limit"],
            "reason": ["", "", ""],
            "objective": [100.0, 150.0, 160.0],
            "gap": [0.0, 0.25, 0.31],
            "seeds": [3, 3, 3],
            "objective_lo": [100.0, 140.0, 150.0],
            "objective_hi": [100.0, 170.0, 175.0],
        }
    )
    fig = curve_figure(table, params, "objective")
    [band] = [t for t in fig.data if t.meta == "spread"]
    assert list(band.y) == [100.0, 170.0, 175.0, 150.0, 140.0, 100.0]
    assert "3 seeds" in band.name
    [line] = [t for t in fig.data if t.mode == "lines+markers"]
    assert list(line.marker.symbol) == ["circle", "circle-open", "circle-open"]
    assert list(line.text) == ["proven optimal", "gap 25.0 %", "gap 31.0 %"]
    assert "2 of 3 points not proven optimal (gaps 25–31 %)" in fig.layout.title.subtitle.text
    plain = curve_figure(table.drop(columns=["objective_lo", "objective_hi"]), params, "objective")
    assert not [t for t in plain.data if t.meta == "spread"]


def test_cli_seeds_solves_each_variant_with_every_seed(tmp_path):
    """`--seeds 2`: results.csv keeps its columns and adds the seed kept, the seed count
    and each spread column; `--seeds 0` is one line naming the option, exit 2."""
    out = tmp_path / "sweep"
    proc = _cli(
        "sweep", str(SAMPLE), "--vary", "node:G.loading_min=5,8", "--out", str(out),
        "--time-limit", "5", "--workers", "1", "--seeds", "2",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    table = pd.read_csv(out / "results.csv")
    assert list(table.columns[:4]) == ["variant", "node:G.loading_min", "status", "reason"]
    assert {"seed", "seeds", "bound", "objective_lo", "objective_hi"} <= set(table)
    assert (table["seeds"] == 2).all() and table["seed"].isin([0, 1]).all()
    bad = _cli("sweep", str(SAMPLE), "--vary", "node:G.loading_min=5", "--out", str(out / "x"),
               "--seeds", "0")  # fmt: skip
    assert bad.returncode == 2 and "--seeds" in bad.stderr and "Traceback" not in bad.stderr
