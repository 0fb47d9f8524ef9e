"""Plotly figures of scenarios and plans; pure functions, no dashboard code."""

from .gantt import gantt_figure
from .network_map import network_map_figure
from .style import train_colors
from .timedistance import time_distance_figure
from .timespace import time_space_figure

__all__ = [
    "gantt_figure",
    "network_map_figure",
    "time_distance_figure",
    "time_space_figure",
    "train_colors",
]
