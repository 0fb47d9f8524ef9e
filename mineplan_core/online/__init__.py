"""Online re-planning (paper Section 5): railway state, the rolling-horizon cycle,
the shift simulator, pins, plan stability, "why it waits", maintenance allocation
and movement-authority publication. See docs/online.md.
"""

from .replan.cycle import CycleOutcome, OnlineSettings, Published, plan_cycle
from .replan.maintenance import MaintenanceJob, allocate_maintenance
from .replan.pins import PinDeparture, PinMeet, find_meets
from .replay import CycleRecord, ReplaySession, run_replay
from .simulate.events import load_events, parse_events
from .simulate.simulator import ShiftSimulator

__all__ = [
    "CycleOutcome",
    "CycleRecord",
    "MaintenanceJob",
    "OnlineSettings",
    "PinDeparture",
    "PinMeet",
    "Published",
    "ReplaySession",
    "ShiftSimulator",
    "allocate_maintenance",
    "find_meets",
    "load_events",
    "parse_events",
    "plan_cycle",
    "run_replay",
]
