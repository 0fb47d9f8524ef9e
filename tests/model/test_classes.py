"""Train classes, holds and priorities in the model (issue 21), by hand.

One place network for all trains, each arc with its duration per class; legs that
carry their class, delay weight, hold and dwell; earliest times after a hold and a
dwell; the delay terms (beta, alpha, rho) weighted per train, gamma and M not.
"""

from __future__ import annotations

import numpy as np
import pytest

from mineplan_core.model.expansion import expand
from mineplan_core.model.formulation import build_formulation
from mineplan_core.model.network import LOAD, RUN, WAIT, build_place_network
from mineplan_core.model.scenario import Scenario, parse_scenario
from mineplan_core.model.timespace import START, build_timespace


def scenario(trains: list[dict], classes: list[dict], links: list[dict] | None = None,
             **extra) -> Scenario:  # fmt: skip
    """A (station) - L (load-out, 10 min) - B (station), steps of 5; A-L 10 min with
    capacity 2, L-B a 5-min passing siding."""
    return parse_scenario({
        "name": "model classes", "time_step_min": 5, "horizon_min": 120,
        "nodes": [{"id": "A", "kind": "station", "tracks": 2},
                  {"id": "L", "kind": "loadout", "loading_min": 10, "loop_capacity": 2},
                  {"id": "B", "kind": "station", "tracks": 2}],
        "links": links or [
            {"id": "A-L", "from": "A", "to": "L", "run_min": 10, "capacity": 2},
            {"id": "L-B", "from": "L", "to": "B", "run_min": 5, "kind": "siding"}],
        "train_classes": classes, "trains": trains, **extra,
    })  # fmt: skip


SLOW = {"id": "slow", "run_factor": 1.4, "loading_factor": 1.5, "delay_weight": 3}


def arcs_of(net, link: str, direction: int) -> list[int]:
    li = net.link_ids.index(link)
    return [a for a in range(net.n_arcs) if net.arc_link[a] == li and net.arc_kind[a] == RUN
            and net.arc_dir[a] == direction]  # fmt: skip


def test_each_arc_has_its_duration_per_class_on_one_topology():
    """A-L (10 min, capacity 2): two 1-step segments for the links' own times; the slow
    class's 14 min are 3 steps, split over the same two segments as 2 + 1. Its loading
    is 15 min = 3 steps (1.5 x 10); the 5-min siding runs in one step straight through
    (the direct arc) for no class and in 2 (7 min) for the slow one."""
    s = scenario([], [SLOW])
    net = build_place_network(s)
    assert net.class_ids == [None, "slow"]
    assert (net.steps_for(0) == net.arc_steps).all()
    slow = net.steps_for(1)
    segs = [a for a in arcs_of(net, "A-L", +1) if net.places[net.arc_to[a]].id != "L:out"]
    assert [int(net.arc_steps[a]) for a in segs] == [1, 1]
    assert [int(slow[a]) for a in segs] == [2, 1]
    (load,) = np.flatnonzero(net.arc_kind == LOAD)
    assert (net.arc_steps[load], slow[load]) == (2, 3)
    direct = [a for a in arcs_of(net, "L-B", +1) if net.places[net.arc_to[a]].id == "B"
              and net.places[net.arc_from[a]].id == "L:out"]  # fmt: skip
    assert [(int(net.arc_steps[a]), int(slow[a])) for a in direct] == [(1, 2)]
    assert (slow[net.arc_kind == WAIT] == 1).all()


def test_a_class_runs_its_own_link_times_where_it_names_the_link():
    """Per-link times beat the run factor: 20 min forward, 15 back on A-L (4 and 3
    steps over the link's segments), the factor elsewhere."""
    cls = {**SLOW, "links": [{"link": "A-L", "run_min": 20, "run_min_back": 15}]}
    net = build_place_network(scenario([], [cls]))
    slow = net.steps_for(1)

    def total(direction):
        return sum(int(slow[a]) for a in arcs_of(net, "A-L", direction)
                   if net.places[net.arc_to[a]].id != "L:out")  # fmt: skip

    assert (total(+1), total(-1)) == (4, 3)


def test_legs_carry_class_weight_hold_and_dwell():
    """T1 (slow, priority 2) A -> L (dwell 25, not before minute 42) -> B: its second
    leg may not run out of L before step 9 (42 / 5 rounded up), and dwells 5 steps less
    its 3 loading steps = 2; weight 2 x 3 = 6. T2 (no class) has none of it."""
    t1 = {"id": "T1", "depart_node": "A", "class": "slow", "priority": 2,
          "stops": [{"node": "L", "earliest_min": 42, "dwell_min": 25}, "B"]}  # fmt: skip
    t2 = {"id": "T2", "depart_node": "A", "stops": ["L", "B"]}
    exp = expand(scenario([t1, t2], [SLOW]))
    first, second, other, _ = exp.legs
    assert (first.cls, first.weight, first.hold_step, first.dwell_steps) == (1, 6, 0, 0)
    assert (second.hold_step, second.dwell_steps) == (9, 2)
    assert (other.cls, other.weight, other.hold_step, other.dwell_steps) == (0, 1, 0, 0)


def test_earliest_times_start_after_the_dwell_and_the_hold():
    """T1 (slow) reaches L at step 3 (14 min); with a 2-step dwell and 3 loading steps it
    could leave at 8, but its hold is 9: it is at B no earlier than 9 + 2 (the siding's
    two slow steps); the rest after its first leg counts the dwell and the run."""
    t1 = {"id": "T1", "depart_node": "A", "class": "slow",
          "stops": [{"node": "L", "earliest_min": 42, "dwell_min": 25}, "B"]}  # fmt: skip
    exp = expand(scenario([t1], [SLOW]))
    net = exp.net
    assert exp.earliest[0, net.place_index["L:in"]] == 3
    second = exp.legs[1]
    assert exp.earliest[1, net.place_index["L:in"]] == 3
    assert exp.earliest[1, net.place_index["L:out"]] == 3 + 2 + 3
    assert exp.earliest[1, net.place_index["B"]] == 9 + 2
    # rest after leg 1: the dwell (2 steps) + loading (3) + the siding (2), in minutes
    assert exp.rest_after[0] == pytest.approx((2 + 3 + 2) * 5)
    # no run out of L (its entry or its exit) before the hold
    ts = build_timespace(exp.scenario, expansion=exp)
    c = ts.cand
    moves = (c.leg == 1) & (c.arc >= 0)
    out_of_l = moves & (net.arc_kind[np.maximum(c.arc, 0)] == RUN) & (
        c.src == net.place_index["L:out"])  # fmt: skip
    assert out_of_l.any() and (c.t0[out_of_l] >= 9).all()
    assert second.dwell_steps == 2


def test_a_dwell_is_the_start_arc_and_holds_its_place():
    """The second leg's start at arrival step k reaches L's entry at k + 2 (its dwell),
    costs w x alpha x 10 min, chains on k, and counts in L's loop (of one train, which
    a second train could fill) at k + 1 and k + 2: two node-capacity rows."""
    stops = [{"node": "L", "dwell_min": 20}, "B"]
    t1 = {"id": "T1", "depart_node": "A", "priority": 2, "stops": stops}
    t2 = {"id": "T2", "depart_node": "A", "stops": stops}
    s = scenario([t1, t2], [], weights={"alpha": 3})
    nodes = [n.model_copy(update={"loop_capacity": 1}) if n.id == "L" else n for n in s.nodes]
    ts = build_timespace(s.model_copy(update={"nodes": nodes}))
    c = ts.cand
    starts = np.flatnonzero((c.kind == START) & (c.leg == 1))
    assert len(starts) and (c.t1[starts] == np.minimum(c.t0[starts] + 2, ts.n_steps)).all()
    k = int(starts[0])
    assert c.cost[k] == pytest.approx(2 * 3 * 10)
    form = build_formulation(ts)
    column = form.by_column[:, k]
    node_rows = form.family("node_capacity").rows
    assert column[node_rows].nnz == 2
    chain = form.family("leg_chaining").rows
    assert column[chain].nnz == 1
    # the predecessor's completion at k is on the same chaining row
    (row,) = column[chain].nonzero()[0]
    done = np.flatnonzero(form.matrix[chain][row].toarray()[0])
    assert set(c.t0[done]) == {c.t0[k]}


def test_delay_terms_are_weighted_and_running_and_cancelling_are_not():
    """Weight 6: beta, alpha and rho x 6; gamma (running, loading) and M as they are."""
    t1 = {"id": "T1", "depart_node": "A", "depart_min": 3, "class": "slow", "priority": 2,
          "stops": ["L", "B"]}  # fmt: skip
    s = scenario([t1], [SLOW], weights={"alpha": 2, "beta": 5, "gamma": 7, "rho": 11})
    exp = expand(s)
    net = exp.net
    assert exp.start_cost(0, np.array([2]))[0] == pytest.approx(6 * 5 * (10 - 3))
    cost = exp.step_cost_of(0)
    assert (cost[net.arc_kind == WAIT] == 6 * 2 * 5).all()
    assert (cost[net.arc_kind != WAIT] == 7 * 5).all()
    (load,) = np.flatnonzero(net.arc_kind == LOAD)
    assert exp.move_cost(np.array([load]), 0)[0] == pytest.approx(7 * 15)
    b = net.place_index["A"]
    rest = exp.d_to[0, b] * 5 + exp.rest_after[0]
    assert exp.horizon_cost(0, np.array([b]))[0] == pytest.approx(6 * 11 * rest)
    assert exp.skip_cost(0) == s.weights.cancel
