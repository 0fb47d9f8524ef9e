"""`replay` and `sweep` answer bad files and flags with one line naming the field, and
write their output folders whole or not at all."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from mineplan_core.cli import main
from mineplan_core.experiments import params as params_module
from mineplan_core.experiments import parse_varies
from mineplan_core.experiments.params import MAX_VARIANTS, VaryError
from mineplan_core.model.scenario import load_scenario
from mineplan_core.online.publish import outputs
from mineplan_core.online.replan.maintenance import parse_jobs
from mineplan_core.online.simulate.events import parse_events
from mineplan_core.online.simulate.inputs import InputFileError
from tests.helpers import DATA, ROOT_DATA

CASE2 = str(ROOT_DATA / "paper_case2.json")
LINE = str(DATA / "online_line.json")
LATE = '{"type": "late_departure", "train": "Mtest01", "minutes": %s}'


def run(capsys, *args: str) -> tuple[int, str]:
    """The CLI in-process: (exit code, stderr's last line)."""
    try:
        code = main(list(args))
    except SystemExit as exc:  # argparse's way out
        code = exc.code
    lines = capsys.readouterr().err.strip().splitlines()
    return code, lines[-1] if lines else ""


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" + LATE % "-5" + "]", "events[0].minutes: Input should be greater than or equal to 0"),
        ("[" + LATE % "1e400" + "]", "events[0].minutes: Input should be a finite number"),
        ("[" + LATE % '"soon"' + "]", "events[0].minutes: Input should be a valid number, "
         "unable to parse string as a number"),
        ('[{"type": "late_departure", "minutes": 5}]', "events[0].train: Field required"),
        ('[{"type": "late_departure", "train": "X9", "minutes": 5}]',
         "events[0].train: unknown train 'X9'"),
        ('[{"type": "close_link", "link": "Q", "start_min": 1, "end_min": 9}]',
         "events[0].link: unknown link 'Q'"),
        ('[{"type": "close_link", "link": "A-B", "start_min": 9, "end_min": 1}]',
         "events[0]: end_min must be after start_min"),
        ('[{"type": "slow_loading", "node": "A", "at_min": 1, "extra_min": 2}]',
         "events[0].node: 'A' is not a load-out"),
        ('[{"type": "hold", "train": "Mtest01", "at_min": 1, "minutes": 2, "why": 1}]',
         "events[0].why: unknown field"),
        ('[{"type": "flood"}]', "events[0].type: unknown event type 'flood' (one of "
         "late_departure, hold, slow_loading, close_link, slow_run, random)"),
        ('[{"minutes": 5}]', "events[0].type: missing (one of late_departure, hold, "
         "slow_loading, close_link, slow_run, random)"),
        ("[7]", "events[0]: must be an object, not a number"),
        ('{"type": "hold"}', "disturbances: {path} must hold a JSON list, not an object"),
        ("", "disturbances: {path} is empty (expected a JSON list, [] for none)"),
        ("  \n", "disturbances: {path} is empty (expected a JSON list, [] for none)"),
        ("[{", "disturbances: {path} is not valid JSON (Expecting property name enclosed in "
         "double quotes at line 1, column 3)"),
    ],
)  # fmt: skip
def test_a_bad_disturbance_file_is_named_in_one_line(tmp_path, capsys, text, message):
    """Each mistake in a disturbance file is one `error:` line naming the entry and field
    (or the file and what is wrong with it), exit code 2, and nothing is written."""
    path = tmp_path / "events.json"
    path.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    code, err = run(capsys, "replay", CASE2, "--disturbances", str(path), "--out", str(out))
    assert (code, err) == (2, "error: " + message.format(path=path))
    assert not out.exists()


def test_a_disturbance_file_that_is_not_utf8(tmp_path, capsys):
    """A Latin-1 disturbance file is named with the offending byte, like a scenario."""
    path = tmp_path / "events.json"
    path.write_bytes(("[" + LATE % "5" + "]").replace("Mtest01", "Mtést01").encode("latin-1"))
    code, err = run(capsys, "replay", CASE2, "--disturbances", str(path), "--out",
                    str(tmp_path / "o"))  # fmt: skip
    assert code == 2
    assert err.startswith(f"error: disturbances: {path} is not UTF-8 text (byte 0xe9")


def test_every_problem_of_an_events_list_is_listed():
    """Several bad entries: every problem is reported at once, each naming its entry."""
    events = [
        {"type": "late_departure", "train": "Mtest01", "minutes": -1},
        {"type": "hold", "train": "Mtest01", "at_min": 1},
        {"type": "slow_run", "train": "Mtest01", "link": "A-B", "extra_min": 2},
    ]
    with pytest.raises(InputFileError) as err:
        parse_events(events)
    assert err.value.problems == [
        "events[0].minutes: Input should be greater than or equal to 0",
        "events[1].minutes: Field required",
    ]


@pytest.mark.parametrize(
    ("jobs", "message"),
    [
        ([{"id": "j", "link": "A-B", "duration_min": -5}],
         "maintenance[0].duration_min: Input should be greater than 0"),
        ([{"id": "j", "link": "A-B", "duration_min": float("inf")}],
         "maintenance[0].duration_min: Input should be a finite number"),
        ([{"id": "j", "link": "Q", "duration_min": 5}], "maintenance[0].link: unknown link 'Q'"),
        ([{"link": "A-B", "duration_min": 5}], "maintenance[0].id: Field required"),
        ([{"id": "j", "link": "A-B", "duration_min": 5, "crew": 2}],
         "maintenance[0].crew: unknown field"),
        ([{"id": "j", "link": "A-B", "duration_min": 5}] * 2,
         "maintenance[1].id: duplicate job id 'j'"),
        ([{"id": "j", "link": "A-B", "duration_min": 5, "earliest_min": 10,
           "latest_end_min": 12}],
         "maintenance[0]: the window 10-12 min is shorter than duration_min (5)"),
    ],
)  # fmt: skip
def test_a_bad_maintenance_file_is_named_in_one_line(tmp_path, capsys, jobs, message):
    """Each mistake in a maintenance file is one line naming the job and field, exit 2."""
    path = tmp_path / "jobs.json"
    path.write_text(json.dumps(jobs).replace("Infinity", "1e400"), encoding="utf-8")
    out = tmp_path / "out"
    code, err = run(capsys, "replay", CASE2, "--maintenance", str(path), "--out", str(out))
    assert (code, err) == (2, "error: " + message)
    assert not out.exists()


def test_a_good_maintenance_file_is_read_with_its_defaults():
    """A job without a deadline has none; the links are checked against the scenario."""
    [job] = parse_jobs([{"id": "j", "link": "A-B", "duration_min": 5}],
                       load_scenario(CASE2))  # fmt: skip
    assert (job.id, job.link, job.duration_min, job.earliest_min) == ("j", "A-B", 5.0, 0.0)
    assert job.latest_end_min == float("inf")


# deliberately parallel to the solve flags' table in tests/cli/test_bad_input.py:
# each command's flags pin their own messages, case by case
@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--cycle", "0"], "error: --cycle: must be a number > 0 (got 0)"),
        (["--cycle", "-5"], "error: --cycle: must be a number > 0 (got -5)"),
        (["--lookahead", "0"], "error: --lookahead: must be a number > 0 (got 0)"),
        (["--budget", "0"], "error: --budget: must be a number > 0 (got 0)"),
        (["--gap", "-0.1"], "error: --gap: must be a number >= 0 (got -0.1)"),
        (["--freeze", "-1"], "error: --freeze: must be a number >= 0 (got -1)"),
        (["--cycle", "inf"], "error: --cycle: must be a number > 0 (got inf)"),
        (["--seed", "1.5"], "error: --seed: must be a whole number >= 0 (got 1.5)"),
        (["--stability-shift", "-1"], "error: --stability-shift: must be a number >= 0 (got -1)"),
    ],
)
def test_bad_replay_flags_get_one_line(tmp_path, capsys, flags, message):
    """A bad replay flag is refused (not clamped) in one line, exit 2, nothing written."""
    out = tmp_path / "out"
    assert run(capsys, "replay", CASE2, "--out", str(out), *flags) == (2, message)
    assert not out.exists()


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("trains.count=3..1", "--vary 'trains.count=3..1': the range 3..1 is empty "
         "(A..B needs A <= B)"),
        ("link:A-B.capacity=1,4..2", "--vary 'link:A-B.capacity=1,4..2': the range 4..2 is "
         "empty (A..B needs A <= B)"),
        ("trains.count=1..100000000", "--vary 'trains.count=1..100000000': 100000000 values, "
         f"so 100000000 variants; a sweep runs at most {MAX_VARIANTS} (vary fewer values)"),
    ],
)  # fmt: skip
def test_bad_sweep_ranges_get_one_line(tmp_path, capsys, spec, message):
    """An empty range or one with more values than a sweep runs is refused in one line."""
    out = tmp_path / "out"
    code_and_line = run(capsys, "sweep", CASE2, "--vary", spec, "--out", str(out))
    assert code_and_line == (2, "error: " + message)
    assert not out.exists()


def test_a_huge_sweep_is_refused_before_any_variant_is_built(monkeypatch):
    """Two ranges whose product is too large are refused by counting, without building or
    checking a single variant (no scenario is parsed)."""

    def no_variant(*_):
        raise AssertionError("a variant was built")

    monkeypatch.setattr(params_module, "parse_scenario", no_variant)
    base = load_scenario(CASE2)
    with pytest.raises(VaryError, match=rf"40 x 30 = 1200 variants; a sweep runs at most "
                       rf"{MAX_VARIANTS}"):  # fmt: skip
        parse_varies(["trains.count=1..40", "link:A-B.capacity=1..30"], base)
    with pytest.raises(VaryError, match="100000000 variants"):
        parse_varies(["link:A-B.capacity=1..100000000"], base)


def test_bad_sweep_flags_get_one_line(tmp_path, capsys):
    """--workers 0 and --time-limit -1 are refused in one line."""
    out = str(tmp_path / "o")
    assert run(
        capsys, "sweep", CASE2, "--vary", "trains.count=1,2", "--workers", "0", "--out", out
    ) == (2, "error: --workers: must be a whole number >= 1 (got 0)")
    assert run(
        capsys, "sweep", CASE2, "--vary", "trains.count=1,2", "--time-limit", "-1", "--out", out
    ) == (2, "error: --time-limit: must be a number > 0 (got -1)")
    # fmt: skip


def _replay(out, *flags: str) -> int:
    return main(["replay", LINE, "--lookahead", "60", "--budget", "1", "--out", str(out),
                 *flags])  # fmt: skip


def test_a_second_replay_leaves_no_stale_cycle_folders(tmp_path):
    """A replay with fewer cycles into the same --out replaces the folder whole: one
    cycles/NNN per row of cycles.csv, none left from the first run."""
    out = tmp_path / "run"
    assert _replay(out, "--cycle", "2") == 0
    first = len(pd.read_csv(out / "cycles.csv"))
    assert _replay(out, "--cycle", "10") == 0
    second = len(pd.read_csv(out / "cycles.csv"))
    assert second < first
    assert sorted(p.name for p in (out / "cycles").iterdir()) == [f"{k:03d}" for k in range(second)]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary folder


def test_a_crash_mid_replay_leaves_the_previous_run(tmp_path, monkeypatch):
    """The second replay dies while writing its third cycle: --out still holds the first
    run, complete and unchanged; no half-written folder or temporary folder remains."""
    out = tmp_path / "run"
    assert _replay(out, "--cycle", "5") == 0
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    real, calls = outputs.write_cycle, []

    def dies_at_cycle_2(session, rec, folder):
        calls.append(rec.cycle)
        if rec.cycle == 2:
            raise RuntimeError("disk full")
        return real(session, rec, folder)

    monkeypatch.setattr(outputs, "write_cycle", dies_at_cycle_2)
    with pytest.raises(RuntimeError, match="disk full"):
        _replay(out, "--cycle", "5")
    assert calls == [0, 1, 2]
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_crash_in_a_first_replay_writes_nothing(tmp_path, monkeypatch):
    """Dying during the first cycle of a first run leaves no --out folder at all."""

    def dies(*_):
        raise RuntimeError("boom")

    monkeypatch.setattr(outputs, "write_cycle", dies)
    with pytest.raises(RuntimeError):
        _replay(tmp_path / "run")
    assert list(tmp_path.iterdir()) == []


def test_a_second_sweep_leaves_no_stale_variant_folders(tmp_path):
    """A sweep of two variants into the folder of a sweep of three: no variants/003."""
    out = tmp_path / "sweep"
    base = ["sweep", CASE2, "--out", str(out), "--workers", "1", "--method", "heuristic"]
    assert main([*base, "--vary", "link:A-B.capacity=1,2,3"]) == 0
    assert main([*base, "--vary", "link:A-B.capacity=1,2"]) == 0
    assert sorted(p.name for p in (out / "variants").iterdir()) == ["001", "002"]
    assert len(pd.read_csv(out / "results.csv")) == 2
