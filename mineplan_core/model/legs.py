"""Real trains -> model trains (legs), paper Section 3.2 and Table 1.

A train departing `depart_node` and visiting stops s1, s2, ... becomes the legs
depart_node -> s1, s1 -> s2, ...; each leg after the first departs exactly when
its predecessor arrives (the train departure constraint).

Load-outs: a leg that arrives at a load-out ends at its entry, and the next leg
starts there, so the next leg's first movements are queueing in the loop and the
loading itself. A train whose *departure* node is a load-out stands at its exit,
loaded and ready to leave. (This is the reading under which the paper's test
cases, whose trains end at G, fit their 20-minute window; see docs/model.md.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .network import PlaceNetwork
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

    @property
    def is_first(self) -> bool:
        return self.pred < 0


def build_legs(s: Scenario, net: PlaceNetwork) -> list[Leg]:
    legs: list[Leg] = []
    for train in s.trains:
        places = [train.depart_node, *train.stop_nodes]
        start_step = math.ceil(train.depart_min / s.time_step_min - 1e-9)
        for k, (a, z) in enumerate(zip(places, places[1:], strict=False)):
            # the departure node of a first leg is left from its exit; later legs
            # start where their predecessor arrived (a load-out's entry)
            origin = net.departure_place(a) if k == 0 else net.arrival_place(a)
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
                )
            )
    return legs
