"""What-if experiments: a base scenario, one or two varied parameters, many solves.

`params` parses the `--vary` specs, `sweep` runs the variants on an engine (local
processes by default, Dask when `MINEPLAN_DASK_SCHEDULER` is set), `runner` is what
a worker runs, `persist` saves a sweep in the store, `figures` draws the KPI curves.
"""

from .params import Parameter, VaryError, parse_varies, parse_vary
from .sweep import SweepResult, run_sweep, write_sweep

__all__ = [
    "Parameter",
    "SweepResult",
    "VaryError",
    "parse_vary",
    "parse_varies",
    "run_sweep",
    "write_sweep",
]
