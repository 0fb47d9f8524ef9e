"""Holds at stops (issue 21) in a cycle's scenario: the shift's stops, in cycle minutes.

A stop's `earliest_min` is a shift minute; the cycle counts from its origin. A portal
train's anchor, when it is the stop the train reached, keeps that stop's hold; its
dwell counts from the real arrival, which the cycle does not see (the portal arrives
at the cycle's start), so it becomes an earliest leaving there.
"""

from __future__ import annotations

from ...model.scenario import Stop, Train
from ..state import Action, TrainState, to_steps


def in_cycle(stop: str | Stop, origin_min: float) -> str | Stop:
    """A stop of the shift in cycle minutes: a hold's `earliest_min` counted from the
    cycle's origin (a hold already past holds nothing more)."""
    if not isinstance(stop, Stop) or stop.earliest_min is None:
        return stop
    earliest = stop.earliest_min - origin_min
    return stop.model_copy(update={"earliest_min": earliest if earliest > 0 else None})


def anchor_stop(
    spec: Train, ts: TrainState, reserved: list[Action], node: str, ns: int, origin: int,
    g: float,
) -> str | Stop:  # fmt: skip
    """A portal's anchor as its cycle's first stop: where the train stands (or will),
    with the hold of the stop it reached there, if it is one (`ns`: the next stop
    after it). In the model the portal arrives there only at the cycle's start, so a
    dwell counted from the real arrival becomes an earliest leaving, as the simulator
    releases it (`simulate/trains.stop_hold`)."""
    rules = spec.stop_rules
    if not 1 <= ns < len(rules) or rules[ns - 1].node != node or not rules[ns - 1].holds:
        return node
    rule, k, arrived = rules[ns - 1], ts.next_stop, ts.stop_since
    for a in reserved:
        if a.kind == "hop" and k < len(rules) and a.dest == rules[k].node:
            k, arrived = k + 1, a.end
    earliest, dwell = rule.earliest_min, rule.dwell_min
    if arrived is not None and dwell > 0:  # arrived: to_steps as the simulator rounds it
        leave = (arrived + to_steps(dwell, g)) * g
        earliest, dwell = max(earliest or 0.0, leave), 0.0
    return in_cycle(Stop(node=node, earliest_min=earliest, dwell_min=dwell), origin * g)
