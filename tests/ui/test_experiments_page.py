"""The Experiments page in Streamlit's AppTest: run a siding sweep, see it, keep it."""

from __future__ import annotations

from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from tests.ui.apptest import shown

PAGE = str(Path(__file__).resolve().parents[2] / "pages" / "6_Experiments.py")


@pytest.fixture
def app(tmp_path, monkeypatch):
    """The page on an empty store in a temp dir."""
    monkeypatch.setenv("MINEPLAN_DB", str(tmp_path / "mineplan.db"))
    at = AppTest.from_file(PAGE, default_timeout=120)
    at.run()
    assert not at.exception, at.exception
    return at


def library(at):
    """Switch the page to its Library tab."""
    at.session_state["exp_tab"] = "Library"
    at.run()


def by_label(widgets, label):
    return next(w for w in widgets if w.label == label)


def test_siding_sweep_from_the_page_shows_curve_table_and_plan(app):
    """Paper case 3 over 0..3 sidings B–G: saved, charted, a variant's plan shown."""
    from mineplan_core.store import default_store

    by_label(app.selectbox, "Base scenario").set_value("Paper case 3").run()
    by_label(app.selectbox, "Vary").set_value("Passing sidings B–G").run()
    assert by_label(app.text_input, "as").value == "siding:B-G=0,1,2,3"
    by_label(app.number_input, "Worker processes").set_value(1)
    by_label(app.button, "Run").click().run()
    assert not app.exception, app.exception
    [exp] = default_store().list_experiments()
    assert exp.n_variants == 4 and app.session_state["exp_open"] == exp.id
    table = app.dataframe[0].value
    assert table["passing sidings B–G"].tolist() == [0, 1, 2, 3]
    assert table["trains completed"].tolist()[1:] == [3, 3, 3]
    by_label(app.selectbox, "Variant (or click a point)").set_value(2).run()
    assert not app.exception, app.exception
    assert by_label(app.metric, "Trains completed").value == "3"
    assert any("Variant 2 (passing sidings B–G = 1)" in shown(m.value) for m in app.success)


def test_results_read_in_words_and_a_variant_chart_is_titled_by_the_variant(app):
    """A trains.count sweep: headers name the parameter and KPIs in words (no
    `trains.count`, `mean_cycle_min`), numbers are rounded, statuses in words, and
    the chosen variant's chart says which variant it is, not the base's size."""
    import json

    by_label(app.selectbox, "Base scenario").set_value("Paper case 3").run()
    by_label(app.selectbox, "Vary").set_value("Number of trains").run()
    by_label(app.text_input, "as").set_value("trains.count=1,2").run()
    by_label(app.number_input, "Worker processes").set_value(1)
    by_label(app.button, "Run").click().run()
    assert not app.exception, app.exception
    table = app.dataframe[0].value
    headers = " ".join(map(str, table.columns))
    for raw in ("trains.count", "mean_cycle_min", "total_wait_min", "_", "worker"):
        assert raw not in headers, raw
    assert table["number of trains"].tolist() == [1, 2]
    cycle = table["mean train cycle time (min)"].dropna()
    assert all(round(v, 1) == v for v in cycle)
    assert set(table["status"]) <= {"optimal", "feasible", "time limit"}
    by_label(app.selectbox, "Variant (or click a point)").set_value(1).run()
    [chart] = [json.loads(c.proto.spec) for c in app.get("plotly_chart") if c.key.startswith("td_")]
    assert chart["layout"]["title"]["text"].startswith("Variant 1 (number of trains = 1)")


def test_a_bad_parameter_is_said_in_the_pages_words(app):
    """A parameter spec that cannot be used is named in words, not as `--vary` options."""
    by_label(app.selectbox, "Base scenario").set_value("Paper case 3").run()
    by_label(app.text_input, "as").set_value("bogus").run()
    by_label(app.button, "Run").click().run()
    [error] = [e.value for e in app.error]
    assert error.startswith("Cannot run this experiment: 'bogus': write it as WHAT=V1,V2")
    assert "--vary" not in error


def test_saving_the_current_scenario_twice_from_stale_sessions_warns(app):
    """Saving on a base someone else already advanced shows the conflict, edits kept."""
    from mineplan_core.store import default_store

    library(app)
    by_label(app.button, "Save as a new scenario").click().run()
    [info] = default_store().list_scenarios()
    ref = app.session_state["store_ref"]
    assert ref["id"] == info.id and ref["version"] == 1
    assert not [b for b in app.button if b.label.startswith("Save as version")]  # unchanged
    # another session saves version 2 meanwhile
    other = default_store().open_scenario(info.id)
    changed = other.scenario.model_copy(update={"horizon_min": 25.0})
    default_store().save_scenario(changed, scenario_id=info.id, base_version=1)
    mine = app.session_state["scenario"].model_copy(update={"horizon_min": 30.0})
    app.session_state["scenario"] = mine  # this session's edit
    app.run()
    by_label(app.button, "Save as version 2").click().run()
    assert any("saved as version 2 by someone else" in w.value for w in app.warning)
    assert app.session_state["scenario"] == mine
    assert len(default_store().versions(info.id)) == 2


def test_delete_asks_for_confirmation_first(app):
    """Delete… only asks; Yes, delete removes the saved scenario, Cancel keeps it."""
    from mineplan_core.store import default_store

    library(app)
    by_label(app.button, "Save as a new scenario").click().run()
    by_label(app.button, "Delete…").click().run()
    assert len(default_store().list_scenarios()) == 1
    assert any("cannot be undone" in w.value for w in app.warning)
    by_label(app.button, "Cancel").click().run()
    assert len(default_store().list_scenarios()) == 1
    by_label(app.button, "Delete…").click().run()
    by_label(app.button, "Yes, delete").click().run()
    assert not app.exception, app.exception
    assert default_store().list_scenarios() == []


def test_a_sweep_with_two_seeds_says_its_equal_effort_and_draws_the_spread(app):
    """Seeds per variant 2: the caption says every variant had the same time limit and
    seeds, the curve has a spread band, and its points say how proven they are."""
    import json

    by_label(app.selectbox, "Base scenario").set_value("Paper case 3").run()
    by_label(app.selectbox, "Vary").set_value("Passing sidings B–G").run()
    by_label(app.text_input, "as").set_value("siding:B-G=0,1").run()
    by_label(app.number_input, "Worker processes").set_value(1)
    by_label(app.number_input, "Time limit per variant (s)").set_value(5.0)
    by_label(app.number_input, "Seeds per variant").set_value(2)
    by_label(app.button, "Run").click().run()
    assert not app.exception, app.exception
    captions = "\n".join(c.value for c in app.caption)
    assert "same effort: 5 s per solve, seeds 0–1, the cheapest kept" in captions
    [curve] = [
        json.loads(c.proto.spec) for c in app.get("plotly_chart") if c.key.startswith("curve_")
    ]
    assert [t for t in curve["data"] if t.get("meta") == "spread"]
    assert "proven optimal" in json.dumps(curve["layout"]["title"])


def test_the_library_tells_two_scenarios_of_one_name_apart_and_counts_plans_in_words(app):
    """Two saved scenarios named alike are listed with when each was saved and its
    number; one plan is '1 plan', never '1 plans'."""
    from mineplan_core.solve import plan_scenario
    from mineplan_core.store import default_store
    from tests.helpers import paper_case

    store = default_store()
    a = store.save_scenario(paper_case(2), name="Night shift")
    b = store.save_scenario(paper_case(3), name="Night shift")
    store.save_plan(plan_scenario(paper_case(2)), version_id=a.version_id, name="first")
    library(app)
    options = by_label(app.selectbox, "Scenario").options
    night = [o for o in options if o.startswith("Night shift")]
    assert len(night) == 2 and len(set(night)) == 2
    assert any("· 1 plan · saved " in o and o.endswith(f"#{a.id}") for o in night)
    assert any("· 0 plans · saved " in o and o.endswith(f"#{b.id}") for o in night)
    assert not any("1 plans" in o for o in options)
