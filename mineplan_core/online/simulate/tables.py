"""What the simulation has done, as tables: the dispatcher's view of the railway, the
executed schedule, the trains' outcome and the scenario as it really happened."""

from __future__ import annotations

import pandas as pd

from ...model.scenario import Possession, Scenario
from ..state import RailwayState, TrainState, close_at, ending_at, rows_frame
from .trains import SimTrain

Closures = list[tuple[str, float, float]]


def railway_state(
    t: int, trains: dict[str, SimTrain], closures: Closures, maintenance: Closures
) -> RailwayState:
    """The railway at step t as the dispatcher sees it (holds count as not ready)."""
    out = {}
    for tid, tr in trains.items():
        out[tid] = TrainState(
            train=tid,
            status=tr.status,
            node=tr.node,
            since=tr.since,
            next_stop=tr.next_stop,
            ready=max(tr.ready, tr.hold_until),
            load=tr.load,
            booked=list(tr.booked),
            finish=tr.finish,
        )
    return RailwayState(t, out, list(closures), list(maintenance))


def executed_rows(
    scenario: Scenario, trains: dict[str, SimTrain], t: int, upto: int | None
) -> pd.DataFrame:
    """Everything booked, in minutes, up to step `upto` (default: the shift's end);
    once the clock `t` has reached `upto`, a train short of its journey's end waits
    where it stands until then (`close_at`)."""
    upto = scenario.n_steps if upto is None else min(upto, scenario.n_steps)
    rows = [(tid, leg, m) for tid, tr in trains.items() for leg, m in tr.rows]
    frame = rows_frame(rows, scenario.time_step_min)
    if t < upto:  # the future is not a fact yet: only cut it there
        return close_at(scenario, frame, upto * scenario.time_step_min, stand=False)
    return close_at(scenario, frame, upto * scenario.time_step_min)


def trains_table(trains: dict[str, SimTrain], g: float) -> pd.DataFrame:
    """train, status (completed | en_route | cancelled | not_departed), finish_min."""
    out = []
    for tid, tr in trains.items():
        if tr.status == "done":
            out.append((tid, "completed", tr.finish * g))
        elif tr.rows:
            out.append((tid, "en_route", None))
        elif tr.status == "pending":  # still waiting to depart
            out.append((tid, "not_departed", None))
        else:
            out.append((tid, "cancelled", None))
    return pd.DataFrame(out, columns=["train", "status", "finish_min"])


def executed_scenario(scenario: Scenario, closed: Closures, upto: int | None) -> Scenario:
    """The scenario with the possessions that really happened (`closed`), ending at
    step `upto` (default: the shift's own end)."""
    extra = [Possession(link=li, start_min=a, end_min=b) for li, a, b in closed]
    happened = scenario.model_copy(update={"possessions": [*scenario.possessions, *extra]})
    return happened if upto is None else ending_at(happened, upto)
