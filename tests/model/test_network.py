"""The expanded place network (paper Section 3.3, space half)."""

from mineplan_core.model.network import LOAD, RUN, WAIT, build_place_network
from tests.helpers import paper_case, tiny


def test_loadout_split_into_entry_and_exit_with_loading_arc():
    """A load-out becomes entry and exit places joined by a loading arc of P steps."""
    net = build_place_network(paper_case(1))
    g_in, g_out = net.place_index["G:in"], net.place_index["G:out"]
    loads = [a for a in range(net.n_arcs) if net.arc_kind[a] == LOAD]
    assert len(loads) == 1
    a = loads[0]
    assert (net.arc_from[a], net.arc_to[a], net.arc_steps[a]) == (g_in, g_out, 1)


def test_capacity_two_link_gets_one_dummy_node_and_two_segments():
    """A 10-minute capacity-2 link at 5-minute steps is two 1-step segments."""
    net = build_place_network(paper_case(1))
    assert "B-G#1" in net.place_index
    segments = [r for r in net.resources if r.link == "B-G"]
    assert [r.capacity for r in segments] == [1, 1]
    runs = [
        a
        for a in range(net.n_arcs)
        if net.arc_kind[a] == RUN and net.link_ids[net.arc_link[a]] == "B-G"
    ]
    # one more: the run into G's exit, for a train passing G without loading
    passing = [a for a in runs if net.arc_to[a] == net.place_index["G:out"]]
    assert len(passing) == 1
    assert sorted(int(net.arc_steps[a]) for a in runs if a not in passing) == [1, 1, 1, 1]


def test_short_capacity_two_link_keeps_one_segment_of_capacity_two():
    """A link shorter than its capacity in steps holds `capacity` trains on one segment."""
    net = build_place_network(paper_case(1))
    (seg,) = [r for r in net.resources if r.link == "A-B"]
    assert seg.capacity == 2
    assert not any(p.id.startswith("A-B#") for p in net.places)


def test_siding_has_waiting_node_and_one_shared_resource():
    """A siding gets a siding node per direction with a waiting arc each (a waiting train
    faces the way it came); halves and waits share one resource and one capacity group."""
    net = build_place_network(paper_case(1))
    ahead, back = net.place_index["B-G-loop~>"], net.place_index["B-G-loop~<"]
    assert net.places[ahead].group == net.places[back].group
    for mid, direction in ((ahead, 1), (back, -1)):
        waits = [a for a in range(net.n_arcs)
                 if net.arc_kind[a] == WAIT and net.arc_from[a] == mid]  # fmt: skip
        assert len(waits) == 1 and net.arc_dir[waits[0]] == direction
    siding_arcs = [
        a
        for a in range(net.n_arcs)
        if net.arc_link[a] >= 0 and net.link_ids[net.arc_link[a]] == "B-G-loop"
    ]
    # two halves each way + a wait each way + the half into G's exit (passing G)
    assert len(siding_arcs) == 7
    assert len({net.arc_resources[a] for a in siding_arcs}) == 1


def test_station_waits_and_junctions_do_not():
    """Stations have waiting arcs; stations hold `tracks` trains (node-capacity group)."""
    net = build_place_network(tiny("single_track_opposing"))
    a = net.place_index["A"]
    assert any(net.arc_kind[i] == WAIT and net.arc_from[i] == a for i in range(net.n_arcs))
    assert net.groups[net.places[a].group].capacity == 2


def test_a_load_out_passed_on_the_way_is_run_through_not_loaded_at():
    """Issue 17 item 4: line A - G1 - G2 (10-min runs, 10-min loading), a train with
    stops [G2, A]. Only its stop G2 is a load; G1 is run through both ways, so the
    optimum is 10 + 10 + 10 (loading at G2) + 10 + 10 = 50 min, every minute gamma = 1.
    Before, every way past G1 went through its loader: 70 min, reported optimal."""
    from mineplan_core.model.expansion import expand
    from mineplan_core.model.routes import plan_cost
    from mineplan_core.results.validate import validate
    from mineplan_core.solve import plan_scenario
    from mineplan_core.solve.prioritised import prioritised_plan

    s = tiny("pass_loadout")
    exp = expand(s)
    assert plan_cost(exp, prioritised_plan(exp)) == 50.0
    for method in ("auto", "mip"):
        res = plan_scenario(s, time_limit_s=10, method=method)
        assert res.validation.ok, res.validation.summary()
        assert validate(s, res.schedule, res.trains).ok
        assert res.summary["status"] == "optimal"
        assert res.summary["objective"] == 50.0
        loads = res.schedule[res.schedule["activity"] == "load"]
        assert loads["resource"].tolist() == ["G2"]
        assert res.trains.set_index("train").loc["T", "finish_min"] == 50.0


def test_a_siding_run_in_one_step_has_a_one_step_move():
    """A 5-min siding at 5-min steps: the model ran it in two steps (one per half), so the
    optimum was 25 "proven" while the validator accepts a 20-min plan through the siding
    in 5 min (found by `mineplan score`, a model gap). Now the siding has a direct
    one-step arc each way, and the optimum is 20 = 5 + 5 (Mtest01 A-B, siding) + 10
    (Mtest02 G-B main)."""
    from mineplan_core.solve import plan_scenario

    s = tiny("one_step_siding")
    net = build_place_network(s)
    li = net.link_ids.index("B-G-loop")
    direct = [a for a in range(net.n_arcs)
              if net.arc_link[a] == li and net.arc_kind[a] == RUN and net.arc_steps[a] == 1
              and net.places[net.arc_from[a]].kind != "siding"
              and net.places[net.arc_to[a]].kind != "siding"]  # fmt: skip
    assert len(direct) >= 2  # one each way (and the pass-through twin into G's exit)
    res = plan_scenario(s, time_limit_s=10)
    assert res.validation.ok, res.validation.summary()
    assert res.summary["objective"] == 20.0
    assert res.summary["status"] == "optimal"
