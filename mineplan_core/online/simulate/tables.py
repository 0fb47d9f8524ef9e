"""What the simulation has done, as tables: the dispatcher's view of the railway, the
executed schedule, the trains' outcome and the scenario as it really happened."""

from __future__ import annotations

import pandas as pd

from ...model.scenario import Possession, Scenario
from ...results.columns import TRAINS_COLUMNS
from ..state import RailwayState, TrainState, close_at, ending_at, rows_frame
from .booking import HeldBack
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
            stop_since=tr.stop_since,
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


#: the trains table's statuses: the offline ones, and a train that was to leave but
#: never got the authority to (held at its origin, or not due before the shift's end)
STATUSES = ("completed", "en_route", "cancelled", "not_departed")
HELD_BACK_COLUMNS = ["train", "node", "activity", "planned_min", "started_min", "held_min", "cause"]


def trains_table(trains: dict[str, SimTrain], g: float) -> pd.DataFrame:
    """train, status (`STATUSES`), finish_min. A train that never departed is
    cancelled if the last plan published cancels it (the dispatcher's decision),
    not_departed if it was still to leave (never given the authority to)."""
    out = []
    for tid, tr in trains.items():
        if tr.status == "done":
            out.append((tid, "completed", tr.finish * g))
        elif tr.rows:
            out.append((tid, "en_route", None))
        else:
            out.append((tid, "cancelled" if tr.cancelled else "not_departed", None))
    return pd.DataFrame(out, columns=TRAINS_COLUMNS)


def held_back_table(held: list[HeldBack], g: float) -> pd.DataFrame:
    """One row per movement started later than planned (minutes), and why."""
    rows = [
        (h.train, h.node, h.activity, h.planned * g, h.started * g, (h.started - h.planned) * g,
         h.cause)
        for h in held
    ]  # fmt: skip
    return pd.DataFrame(rows, columns=HELD_BACK_COLUMNS)


def executed_scenario(scenario: Scenario, closed: Closures, upto: int | None) -> Scenario:
    """The scenario with the possessions that really happened (`closed`), ending at
    step `upto` (default: the shift's own end)."""
    extra = [Possession(link=li, start_min=a, end_min=b) for li, a, b in closed]
    happened = scenario.model_copy(update={"possessions": [*scenario.possessions, *extra]})
    return happened if upto is None else ending_at(happened, upto)
