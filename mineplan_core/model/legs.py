"""Real trains -> model trains (legs), paper Section 3.2 and Table 1.

A train departing `depart_node` and visiting stops s1, s2, ... becomes the legs
depart_node -> s1, s1 -> s2, ...; each leg after the first departs exactly when
its predecessor arrives (the train departure constraint).

Load-outs: a leg that arrives at a load-out ends at its entry, and the next leg
starts there, so the next leg's first movements are queueing in the loop and the
loading itself. A train whose *departure* node is a load-out stands at its exit,
loaded and ready to leave. (This is the reading under which the paper's test
cases, whose trains end at G, fit their 20-minute window; see docs/model.md.)

Train classes, holds and priorities (issue 21): every leg carries its train's
class (the index of its arcs' durations, `PlaceNetwork.steps_for`), its delay
weight (`Scenario.delay_factor`) and the hold of the stop it starts from: it may
not leave that stop before `hold_step` and stands there at least `dwell_steps`
from its arrival (at a load-out: beyond its loading).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .network import LOAD, PlaceNetwork
from .scenario import Scenario


@dataclass(frozen=True)
class Leg:
    """One model train."""

    index: int
    train: str
    number: int  # 1-based leg number within its train
    origin: int  # place index
    dest: int  # place index
    dest_node: str
    start_step: int  # earliest departure step (first legs: ceil(depart_min / step))
    depart_min: float  # the train's scheduled departure (first legs), for the beta cost
    pred: int  # index of the predecessor leg, -1 for a train's first leg
    cls: int = 0  # train class index into `PlaceNetwork.class_steps` (0: no class)
    weight: float = 1.0  # delay weight: priority x class delay_weight (beta, alpha, rho)
    hold_step: int = 0  # no run out of the origin stop starts before this step
    dwell_steps: int = 0  # steps standing at the origin from arrival before moving on

    @property
    def is_first(self) -> bool:
        return self.pred < 0


def build_legs(s: Scenario, net: PlaceNetwork) -> list[Leg]:
    legs: list[Leg] = []
    g = s.time_step_min
    for train in s.trains:
        places = [train.depart_node, *train.stop_nodes]
        rules = [None, *train.stop_rules]  # the hold of the stop each leg starts from
        start_step = math.ceil(train.depart_min / g - 1e-9)
        cls = net.class_index(train.class_)
        weight = s.delay_factor(train.id)
        for k, (a, z) in enumerate(zip(places, places[1:], strict=False)):
            # the departure node of a first leg is left from its exit; later legs
            # start where their predecessor arrived (a load-out's entry)
            origin = net.departure_place(a) if k == 0 else net.arrival_place(a)
            hold, dwell = _hold(rules[k], net, origin, cls, g)
            legs.append(
                Leg(
                    index=len(legs),
                    train=train.id,
                    number=k + 1,
                    origin=origin,
                    dest=net.arrival_place(z),
                    dest_node=z,
                    start_step=start_step,
                    depart_min=train.depart_min,
                    pred=-1 if k == 0 else len(legs) - 1,
                    cls=cls,
                    weight=weight,
                    hold_step=hold,
                    dwell_steps=dwell,
                )
            )
    return legs


def _hold(rule, net: PlaceNetwork, origin: int, cls: int, g: float) -> tuple[int, int]:
    """(hold_step, dwell_steps) of a leg starting at `origin` under stop `rule`.

    hold_step = ceil(earliest_min / g); dwell_steps = ceil(dwell_min / g), less the
    class's loading steps at a load-out (the loading counts towards the dwell), >= 0.
    """
    if rule is None or not rule.holds:
        return 0, 0
    hold = 0 if rule.earliest_min is None else math.ceil(rule.earliest_min / g - 1e-9)
    dwell = math.ceil(rule.dwell_min / g - 1e-9) if rule.dwell_min > 0 else 0
    loads = (net.arc_kind == LOAD) & (net.arc_from == origin)
    if dwell and loads.any():
        dwell = max(0, dwell - int(net.steps_for(cls)[loads].min()))
    return hold, dwell
