"""The scenario store on SQLite and on a real PostgreSQL server (tests/pg.py)."""

from __future__ import annotations

import threading

import pandas as pd
import pytest

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.solve import plan_scenario
from mineplan_core.store import NotFound, StaleScenario, Store, StoreSchemaError
from mineplan_core.store.db import resolve_url
from tests.helpers import paper_case


@pytest.fixture(scope="module")
def solved():
    """Paper case 3 solved once (three trains, the siding used)."""
    return plan_scenario(paper_case(3), time_limit_s=20)


def edited(scenario, **changes):
    """A copy of a scenario with top-level fields changed (an 'edit')."""
    return parse_scenario({**scenario.model_dump(by_alias=True), **changes})


def test_save_and_open_round_trip(store):
    """A saved scenario opens as version 1 and equals what was saved."""
    ref = store.save_scenario(paper_case(3), name="case 3")
    opened = store.open_scenario(ref.id)
    assert (opened.ref.version, opened.head, opened.ref.name) == (1, 1, "case 3")
    assert opened.scenario == paper_case(3)
    [info] = store.list_scenarios()
    assert info.name == "case 3" and info.updated_at.tzinfo is not None  # UTC on both


def test_editing_makes_a_new_version_and_old_versions_stay(store, solved):
    """An edit is version 2; version 1 and the plan solved from it are unchanged."""
    v1 = store.save_scenario(paper_case(3))
    plan_id = store.save_plan(solved, version_id=v1.version_id)
    v2 = store.save_scenario(
        edited(paper_case(3), horizon_min=30), scenario_id=v1.id, base_version=1
    )
    assert v2.version == 2 and v2.version_id != v1.version_id
    assert store.open_scenario(v1.id).scenario.horizon_min == 30
    assert store.open_scenario(v1.id, version=1).scenario == paper_case(3)
    plan = store.load_plan(plan_id)
    assert plan.ref.version == 1 and plan.scenario == paper_case(3)
    assert [v.version for v in store.versions(v1.id)] == [1, 2]


def test_saving_an_unchanged_scenario_writes_no_version(store):
    """Saving what the head already holds returns that version instead of a copy."""
    v1 = store.save_scenario(paper_case(3))
    again = store.save_scenario(paper_case(3), scenario_id=v1.id, base_version=1)
    assert again == v1 and len(store.versions(v1.id)) == 1


def test_second_session_saving_the_same_base_is_told_and_keeps_its_edits(store):
    """Two sessions edit version 1: the second save raises StaleScenario, writes nothing."""
    ref = store.save_scenario(paper_case(3), name="shared")
    other = Store(store.url)  # a second browser session: its own engine and connections
    try:
        mine = store.open_scenario(ref.id)
        theirs = other.open_scenario(ref.id)
        store.save_scenario(
            edited(mine.scenario, horizon_min=25), scenario_id=ref.id, base_version=1
        )
        their_edit = edited(theirs.scenario, horizon_min=40)
        with pytest.raises(StaleScenario) as info:
            other.save_scenario(their_edit, scenario_id=ref.id, base_version=theirs.ref.version)
    finally:
        other.close()
    err = info.value
    assert (err.base, err.current) == (1, 2) and err.scenario == their_edit
    assert "version 2" in str(err) and "kept" in str(err)
    assert store.open_scenario(ref.id).scenario.horizon_min == 25
    assert [v.version for v in store.versions(ref.id)] == [1, 2]


def test_concurrent_saves_on_one_base_exactly_one_wins(store):
    """Four threads save edits of version 1 at once: one becomes v2, three are stale."""
    ref = store.save_scenario(paper_case(3))
    barrier, results = threading.Barrier(4), []

    def save(k: int) -> None:
        s = Store(store.url)
        try:
            barrier.wait()
            s.save_scenario(
                edited(paper_case(3), horizon_min=21 + k), scenario_id=ref.id, base_version=1
            )
            results.append("saved")
        except StaleScenario:
            results.append("stale")
        finally:
            s.close()

    threads = [threading.Thread(target=save, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert sorted(results) == ["saved", "stale", "stale", "stale"]
    assert [v.version for v in store.versions(ref.id)] == [1, 2]


def test_plan_round_trip_keeps_tables_summary_and_kpis(store, solved):
    """load_plan gives back the schedule, trains, summary and KPIs that were saved."""
    ref = store.save_scenario(solved.scenario)
    plan_id = store.save_plan(solved, version_id=ref.version_id, settings={"time_limit_s": 20})
    plan = store.load_plan(plan_id)
    pd.testing.assert_frame_equal(
        plan.schedule, solved.schedule.reset_index(drop=True)[plan.schedule.columns],
        check_dtype=False,
    )  # fmt: skip
    pd.testing.assert_frame_equal(
        plan.trains, solved.trains[plan.trains.columns], check_dtype=False
    )
    assert plan.summary["status"] == solved.summary["status"]
    assert plan.summary["objective"] == pytest.approx(solved.summary["objective"])
    assert plan.kpis["trains_completed"] == 3 and plan.validation["ok"] is True
    assert plan.settings == {"time_limit_s": 20}
    [info] = store.list_plans()
    assert (info.id, info.scenario.version_id, info.status) == (plan_id, ref.version_id, "optimal")


def test_a_plan_must_match_the_version_it_names(store, solved):
    """Saving a plan against a version it was not solved from is refused, nothing written."""
    ref = store.save_scenario(edited(solved.scenario, horizon_min=30))
    with pytest.raises(ValueError, match="not solved from scenario version"):
        store.save_plan(solved, version_id=ref.version_id)
    assert store.list_plans() == []


def test_rename_and_delete_with_cascade(store, solved):
    """Rename changes labels only; deleting a scenario deletes its versions and plans."""
    ref = store.save_scenario(solved.scenario, name="old")
    plan_id = store.save_plan(solved, version_id=ref.version_id, name="p")
    store.rename_scenario(ref.id, "new")
    store.rename_plan(plan_id, "issued plan")
    assert store.list_scenarios()[0].name == "new" and store.list_scenarios()[0].n_plans == 1
    assert store.load_plan(plan_id).name == "issued plan"
    store.delete_scenario(ref.id)
    assert store.list_scenarios() == [] and store.list_plans() == []
    with pytest.raises(NotFound):
        store.load_plan(plan_id)
    with pytest.raises(NotFound):
        store.rename_scenario(ref.id, "gone")


def test_experiment_save_is_one_transaction(store, solved):
    """A variant that cannot be stored mid-way leaves no experiment, scenario or plan."""

    class Variant:
        def __init__(self, index, row):
            self.index, self.status, self.reason, self.row = index, "optimal", "", row
            self.scenario, self.schedule = solved.scenario, solved.schedule
            self.trains, self.summary = solved.trains, solved.summary

    base = store.save_scenario(solved.scenario)
    good, bad = Variant(1, {"variant": 1}), Variant(2, {"variant": object()})
    with pytest.raises(TypeError):
        store.save_experiment(
            "x", base_version_id=base.version_id, params=[], settings={}, variants=[good, bad]
        )
    assert store.list_experiments() == [] and store.list_plans(include_variants=True) == []
    exp_id = store.save_experiment(
        "x", base_version_id=base.version_id, params=[], settings={}, variants=[good]
    )
    saved = store.load_experiment(exp_id)
    assert saved.results["variant"].tolist() == [1] and saved.plan_ids[1] is not None
    [info] = store.list_experiments()
    assert (info.id, info.name, info.n_variants, info.base) == (exp_id, "x", 1, base)
    assert store.load_plan(saved.plan_ids[1]).scenario == solved.scenario
    assert len(store.list_scenarios()) == 1  # the variant's scenario is not listed
    store.delete_experiment(exp_id)
    assert store.list_plans(include_variants=True) == []


def test_default_location_and_module_api(tmp_path, monkeypatch, solved):
    """MINEPLAN_DB picks the file (created on first use); list_plans/load_plan read it."""
    from mineplan_core import store as store_mod

    monkeypatch.delenv("MINEPLAN_DB", raising=False)
    monkeypatch.chdir(tmp_path)
    assert resolve_url() == f"sqlite:///{tmp_path / 'var' / 'mineplan.db'}"
    assert resolve_url("postgresql+psycopg://u@/db") == "postgresql+psycopg://u@/db"
    monkeypatch.setenv("MINEPLAN_DB", str(tmp_path / "sub" / "plans.db"))
    s = store_mod.default_store()
    assert (tmp_path / "sub" / "plans.db").exists()
    ref = s.save_scenario(solved.scenario)
    plan_id = s.save_plan(solved, version_id=ref.version_id)
    assert [p.id for p in store_mod.list_plans()] == [plan_id]
    assert store_mod.load_plan(plan_id).scenario == solved.scenario


def test_deleting_a_base_scenario_deletes_its_experiments(store, solved):
    """Experiments based on a deleted scenario go too, with their variant plans."""

    class Variant:
        index, status, reason, row = 1, "optimal", "", {"variant": 1}
        scenario, schedule = solved.scenario, solved.schedule
        trains, summary = solved.trains, solved.summary

    base = store.save_scenario(solved.scenario)
    kept = store.save_scenario(solved.scenario, name="unrelated")
    store.save_experiment(
        "x", base_version_id=base.version_id, params=[], settings={}, variants=[Variant()]
    )
    store.delete_scenario(base.id)
    assert store.list_experiments() == [] and store.list_plans(include_variants=True) == []
    assert [s.id for s in store.list_scenarios()] == [kept.id]


def test_save_solved_stores_scenario_and_plan_together(store, solved):
    """save_solved writes the version and its plan at once, or neither when stale."""
    ref, plan_id = store.save_solved(solved, plan_name="issued")
    assert store.load_plan(plan_id).ref == ref and ref.version == 1
    same, again = store.save_solved(solved, scenario_id=ref.id, base_version=1)
    assert same == ref and again != plan_id  # unchanged scenario: no new version
    store.save_scenario(edited(solved.scenario, horizon_min=30), scenario_id=ref.id, base_version=1)
    with pytest.raises(StaleScenario):
        store.save_solved(solved, scenario_id=ref.id, base_version=1)
    assert len(store.list_plans()) == 2 and len(store.versions(ref.id)) == 2


def test_find_version_finds_identical_saved_scenarios_only(store):
    """find_version returns the stored version equal to a scenario, None for any other."""
    v1 = store.save_scenario(paper_case(3))
    v2 = store.save_scenario(
        edited(paper_case(3), horizon_min=30), scenario_id=v1.id, base_version=1
    )
    assert store.find_version(paper_case(3)) == v1
    assert store.find_version(edited(paper_case(3), horizon_min=30)) == v2
    assert store.find_version(paper_case(2)) is None


def test_a_store_of_another_schema_version_is_refused_clearly(store):
    """Tables of another (or no) schema version raise StoreSchemaError naming both."""
    from sqlalchemy import text

    from mineplan_core.store.models import SCHEMA_VERSION

    for other in ("0", str(SCHEMA_VERSION + 1)):
        with store.engine.begin() as conn:
            conn.execute(
                text("UPDATE mineplan_meta SET value = :v WHERE key = 'schema_version'"),
                {"v": other},
            )
        with pytest.raises(
            StoreSchemaError, match=f"has schema {other}, this MinePlan needs {SCHEMA_VERSION}"
        ):
            Store(store.url)
    with store.engine.begin() as conn:
        conn.execute(text("DROP TABLE mineplan_meta"))
    with pytest.raises(StoreSchemaError, match="unversioned"):
        Store(store.url)


def test_the_test_server_listens_on_its_socket_only(pg_server):
    """The PostgreSQL fixture serves a unix socket in its temp dir and no TCP port."""
    import psycopg

    conninfo = f"host={pg_server.socket_dir} user=mineplan dbname=postgres"
    with psycopg.connect(conninfo) as conn:
        assert conn.execute("SHOW listen_addresses").fetchone() == ("",)
        assert conn.execute("SHOW unix_socket_directories").fetchone() == (
            str(pg_server.socket_dir),
        )
    assert next(pg_server.socket_dir.glob(".s.PGSQL.*"))
