"""The scenario file contract: valid files load, broken ones name every problem."""

import json

import pytest

from mineplan_core.model.scenario import (
    ScenarioError,
    load_scenario,
    parse_scenario,
    scenario_json_schema,
)
from tests.helpers import DATA, ROOT_DATA


def test_paper_files_load_with_documented_keys():
    """Every bundled scenario loads and keeps the keys of the documented format."""
    for path in sorted(ROOT_DATA.glob("*.json")):
        s = load_scenario(path)
        dumped = json.loads(s.to_json())
        assert {"name", "time_step_min", "horizon_min", "nodes", "links", "trains"} <= set(dumped)
        assert all("from" in link and "to" in link for link in dumped["links"])


def test_defaults_fill_missing_fields():
    """Weights, solver settings, capacity and run_min_back get sensible defaults."""
    s = parse_scenario(
        {
            "nodes": [{"id": "A", "kind": "station"}, {"id": "B", "kind": "station"}],
            "links": [{"id": "A-B", "from": "A", "to": "B", "run_min": 7}],
        }
    )
    assert s.weights.cancel == 10000 and s.weights.gamma == 1
    assert s.solver.name == "highs" and s.solver.time_limit_s > 0
    assert s.links[0].capacity == 1 and s.links[0].back_min == 7


def test_all_problems_reported_at_once():
    """A file with several mistakes gets one error naming each field and problem."""
    with pytest.raises(ScenarioError) as err:
        load_scenario(DATA / "broken_many.json")
    problems = err.value.problems
    assert any(p.startswith("links[0].run_min:") for p in problems)
    assert any(p.startswith("trains[0].depart_min:") for p in problems)
    assert any(p.startswith("horizon_min:") and "shorter than one time step" in p for p in problems)
    assert "nodes: duplicate id 'A'" in problems
    assert any(p.startswith("trains[1].depart_node: unknown node 'Q'") for p in problems)


def test_malformed_json_names_line():
    """Malformed JSON is answered with the line and column, not a traceback."""
    with pytest.raises(ScenarioError, match=r"file: not valid JSON .* line 3"):
        load_scenario(DATA / "broken_json.json")


def test_unreachable_stop_rejected():
    """A stop that no track leads to is rejected, naming the train's stop."""
    with pytest.raises(ScenarioError, match=r"trains\[0\]\.stops\[0\]: 'C' is not reachable"):
        load_scenario(DATA / "broken_unreachable.json")


def test_unknown_field_and_duplicate_ids():
    """Unknown keys and duplicate link/train ids are named."""
    data = json.loads((ROOT_DATA / "paper_case2.json").read_text())
    data["links"].append(dict(data["links"][0]))
    data["trains"][1]["id"] = "Mtest01"
    data["nodes"][0]["colour"] = "red"
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    text = str(err.value)
    assert "nodes[0].colour: unknown field" in text
    # field errors stop pydantic early; the cross-checks still run on what parsed
    assert "links: duplicate id 'A-B'" in text
    assert "trains: duplicate id 'Mtest01'" in text


def test_junction_cannot_be_a_stop():
    """Trains start and stop only at stations and load-outs."""
    data = json.loads((ROOT_DATA / "paper_case1.json").read_text())
    data["nodes"].append({"id": "J", "kind": "junction", "km": 1})
    data["links"].append({"id": "A-J", "from": "A", "to": "J", "run_min": 5})
    data["trains"][0]["stops"] = ["J"]
    with pytest.raises(ScenarioError, match=r"trains\[0\]\.stops\[0\]: 'J' is a junction"):
        parse_scenario(data)


def test_json_schema_generated_from_models():
    """The JSON Schema is generated from the models and uses the file's key names."""
    schema = scenario_json_schema()
    link = schema["$defs"]["Link"]["properties"]
    assert "from" in link and "run_min_back" in link
    assert set(schema["required"]) == {"nodes"}


def test_json_round_trip_keeps_every_setting():
    """Saving and loading a scenario gives the same scenario, null settings included."""
    s = load_scenario(ROOT_DATA / "paper_case4.json")
    s = s.model_copy(update={"solver": s.solver.model_copy(update={"delay_band_min": None})})
    again = parse_scenario(s.to_json())
    assert again == s
    assert again.solver.delay_band_min is None


def test_shipped_json_schema_is_current():
    """docs/scenario.schema.json is exactly what the models generate today."""
    shipped = json.loads((ROOT_DATA.parent / "docs" / "scenario.schema.json").read_text())
    assert shipped == scenario_json_schema()


def test_a_copy_reads_its_own_classes_not_the_originals():
    """`model_copy(update=...)` rebuilds the lookups behind run_min (pydantic copies the
    instance's __dict__, where they are cached): a copy with another class runs at its
    own class's time."""
    from mineplan_core.model.scenario import TrainClass

    s = parse_scenario({
        "nodes": [{"id": "A", "kind": "station"}, {"id": "B", "kind": "station"}],
        "links": [{"id": "L1", "from": "A", "to": "B", "run_min": 10}],
        "trains": [{"id": "T1", "depart_node": "A", "stops": ["B"], "class": "ore"}],
        "train_classes": [{"id": "ore", "run_factor": 1.4}],
        "horizon_min": 120,
    })  # fmt: skip
    assert s.run_min("T1", "L1", True) == 14.0
    faster = s.model_copy(update={"train_classes": [TrainClass(id="ore", run_factor=2)]})
    assert faster.run_min("T1", "L1", True) == 20.0
    assert s.run_min("T1", "L1", True) == 14.0
