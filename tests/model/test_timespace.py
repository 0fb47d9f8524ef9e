"""Pre-processing (paper Section 5.1): what pruning removes, and what it must keep."""

import numpy as np

from mineplan_core.model.generate import generate_scenario
from mineplan_core.model.network import RUN
from mineplan_core.model.timespace import MOVE, SKIP, START, Adjustment, build_timespace
from mineplan_core.solve import plan_scenario
from tests.helpers import paper_case, tiny


def test_pruning_removes_variables_and_keeps_the_optimum():
    """Reachability pruning shrinks the model and changes no optimum (paper cases)."""
    for k in (1, 2, 3, 4):
        s = paper_case(k)
        pruned = build_timespace(s)
        raw = build_timespace(s, prune=False)
        assert len(pruned.cand) < len(raw.cand) <= raw.n_unpruned
        a = plan_scenario(s, method="mip")
        ts_raw_obj = _raw_mip_objective(s)
        assert a.summary["objective"] == ts_raw_obj


def _raw_mip_objective(s) -> float:
    from mineplan_core.model.formulation import build_formulation
    from mineplan_core.solve.backends.highs import HighsOptions, solve_mip

    form = build_formulation(build_timespace(s, prune=False))
    return solve_mip(form, HighsOptions(time_limit_s=30)).objective


def test_no_move_before_the_train_could_be_there():
    """Forward reachability: no candidate starts before the leg's earliest time there."""
    ts = build_timespace(paper_case(3))
    c = ts.cand
    moves = np.flatnonzero(c.kind == MOVE)
    assert (c.t0[moves] >= ts.earliest[c.leg[moves], c.src[moves]]).all()
    starts = np.flatnonzero(c.kind == START)
    first = {leg.index: leg.start_step for leg in ts.legs}
    assert all(c.t1[i] >= first[c.leg[i]] for i in starts)


def test_corridor_forbids_reversing_toward_the_origin():
    """A leg A->G never runs G->B or B->A: movements a train may not make are dropped."""
    ts = build_timespace(paper_case(1))
    net, c = ts.net, ts.cand
    moves = np.flatnonzero((c.kind == MOVE) & (net.arc_kind[np.maximum(c.arc, 0)] == RUN))
    back = net.arc_dir[c.arc[moves]] < 0
    assert not back.any()


def test_possession_removes_arcs_on_the_closed_link():
    """No candidate occupies a link while it is under possession."""
    s = tiny("possession")
    ts = build_timespace(s)
    c, net = ts.cand, ts.net
    on_link = np.flatnonzero((c.kind == MOVE) & (net.arc_link[np.maximum(c.arc, 0)] == 0))
    g = s.time_step_min
    assert (c.t0[on_link] * g >= 15).all()


def test_delay_band_shrinks_the_model_and_reports_it():
    """A 60-minute delay band keeps far fewer arcs than exact reachability on a shift."""
    s = generate_scenario(trains=5, hours=4, step_min=1, loops=3, loadouts=2, seed=1)
    exact = build_timespace(s, band_min=None)
    band = build_timespace(s, band_min=60)
    assert len(band.cand) < 0.7 * len(exact.cand)
    assert band.band_steps == 60


def test_an_adjustment_leaves_the_original_model_as_it_was():
    """Adjusting costs and forbidding candidates gives a new model with exactly those
    changes; the original TimeSpace, its candidates and their cost array are untouched."""
    ts = build_timespace(tiny("single_track_opposing"))
    cost, n = ts.cand.cost.copy(), len(ts.cand)
    cost_array = ts.cand.cost
    extra = np.arange(n, dtype=float)
    forbid = np.zeros(n, dtype=bool)
    forbid[:3] = True
    forbid[ts.cand.kind == SKIP] = True  # never removed: a plan must always exist
    out = Adjustment(extra_cost=extra, forbid=forbid).apply(ts)
    assert out is not ts and out.cand is not ts.cand
    assert len(ts.cand) == n and ts.cand.cost is cost_array
    assert np.array_equal(ts.cand.cost, cost)
    kept = ~forbid | (ts.cand.kind == SKIP)
    assert len(out.cand) == kept.sum()
    assert np.array_equal(out.cand.cost, (cost + extra)[kept])
    assert (out.cand.kind == SKIP).sum() == (ts.cand.kind == SKIP).sum()
