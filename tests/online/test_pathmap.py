"""Schedule rows -> candidate arcs (online/replan/pathmap.py), on a load-out and back.

tests/data/loadout_queue.json: 5-min steps, A-G 10 min (2 steps), loading 10 min (2
steps). T1 runs A -> G over steps 0..2, loads 2..4 and runs back 4..6.
"""

from __future__ import annotations

import numpy as np
import pytest

from mineplan_core.model.timespace import COMPLETE, SKIP, START, build_timespace
from mineplan_core.online.replan.pathmap import CandidateIndex, begin_pending, map_rows
from mineplan_core.online.state import Move
from mineplan_core.results.plan import extract_plan
from tests.helpers import tiny

ROWS = [
    Move("run", "A-G", "A", "G", 0, 2),
    Move("load", "G", "G", "G", 2, 4),
    Move("run", "A-G", "G", "A", 4, 6),
]


@pytest.fixture(scope="module")
def ix() -> CandidateIndex:
    return CandidateIndex(build_timespace(tiny("loadout_queue")))


def _only(ix: CandidateIndex, chosen: list[int]) -> np.ndarray:
    """A solution vector: `chosen` for T1, T2's legs skipped."""
    c = ix.ts.cand
    x = np.zeros(len(c))
    x[chosen] = 1.0
    for leg in ix.by_train["T2"]:
        x[np.flatnonzero((c.leg == leg) & (c.kind == SKIP))] = 1.0
    return x


def test_rows_map_to_arcs_that_reproduce_them(ix):
    """T1's three rows map to arcs (both legs started and completed) whose timetable is
    exactly those rows, and the mapping ends at A at step 6 with the train home."""
    got = map_rows(ix, "T1", begin_pending(ix, "T1", "A", 0), ROWS)
    assert got.ok and got.finished and got.leg_pos == 2
    assert (got.place, got.t) == (ix.place("A", leaving=False), 6)
    kinds = ix.ts.cand.kind[got.chosen].tolist()
    assert kinds.count(START) == 2 and kinds.count(COMPLETE) == 2
    schedule = extract_plan(ix.ts, _only(ix, got.chosen)).schedule
    rows = schedule[["resource", "from_node", "to_node", "start_min", "end_min", "activity"]]
    assert rows.values.tolist() == [
        ["A-G", "A", "G", 0.0, 10.0, "run"],
        ["G", "G", "G", 10.0, 20.0, "load"],
        ["A-G", "G", "A", 20.0, 30.0, "run"],
    ]


def test_mapping_stops_at_the_first_row_the_candidates_cannot_reproduce(ix):
    """A return run of 3 steps (the link takes 2) cannot be reproduced: the mapping
    keeps the run out and the loading, and stops at G's exit at step 4 on leg 2."""
    good = map_rows(ix, "T1", begin_pending(ix, "T1", "A", 0), ROWS[:2])
    slow_back = Move("run", "A-G", "G", "A", 4, 7)
    never_reached = Move("wait", "A", "A", "A", 7, 8)
    got = map_rows(ix, "T1", begin_pending(ix, "T1", "A", 0), [*ROWS[:2], slow_back, never_reached])
    assert good.ok and not got.ok and not got.finished
    assert got.chosen == good.chosen  # nothing of the row that failed, nor after it
    assert (got.leg_pos, got.place, got.t) == (1, ix.place("G", leaving=True), 4)


def test_a_train_cannot_start_where_the_model_has_no_start(ix):
    """A departure at a step with no start arc (past the plan's end) maps to nothing."""
    assert not begin_pending(ix, "T1", "A", ix.ts.n_steps + 1).ok
