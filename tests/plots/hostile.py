"""A scenario (and a sweep's results) whose ids and names hold HTML that Plotly would
render (a live `<a href>`, `<b>`, `<br>`, `<span style>`, an entity) and a hovertemplate
field, for the figure tests (tests/plots) and Chromium's (tests/browser)."""

from __future__ import annotations

import json

import pandas as pd

from mineplan_core.experiments.params import Parameter
from mineplan_core.model.scenario import Scenario, parse_scenario
from tests.helpers import renamed_case2

#: the host a hostile name links to (nothing listens on port 9, the discard port)
HOST = "127.0.0.1:9"
SCENARIO_NAME = f'<a href="http://{HOST}/s">S</a> <b>bold</b> &amp; <br> end'
NODES = {
    "A": f'A <a href="http://{HOST}/a">x</a>',
    "B": "B <b>bold</b> &amp;",
    "G": "G <br> %{meta}",
}
LINKS = {
    "A-B": f'A-B <a href="http://{HOST}/l">l</a>',
    "B-G": "B-G <b>bold</b>",
    "B-G-loop": 'loop &amp; <br> <span style="color:red">r</span>',
}
TRAINS = {"Mtest01": f'<a href="http://{HOST}/p">T1</a>', "Mtest02": "T2 <b>bold</b> &amp; <br>"}


def hostile_scenario() -> Scenario:
    """Paper case 2 (a main line and a passing loop) with hostile ids and a possession."""
    data = renamed_case2(SCENARIO_NAME, NODES, LINKS, TRAINS)
    data["possessions"] = [{"link": LINKS["A-B"], "start_min": 15, "end_min": 20}]
    return parse_scenario(json.dumps(data))


def sweep_case() -> tuple[pd.DataFrame, list[Parameter], str]:
    """A sweep's results table varying a hostile link's capacity and a hostile node's
    tracks, with a failed variant whose reason quotes a node, and the KPI of the loads
    at a hostile load-out: (table, parameters, KPI column)."""
    params = [
        Parameter(kind="link", target=LINKS["B-G-loop"], field="capacity", values=(1, 2)),
        Parameter(kind="node", target=NODES["B"], field="tracks", values=(1, 2)),
    ]
    table = pd.DataFrame(
        {
            "variant": [1, 2, 3, 4],
            params[0].label: [1, 2, 1, 2],
            params[1].label: [1, 1, 2, 2],
            "status": ["optimal", "optimal", "time_limit", "failed"],
            "gap": [0.0, 0.0, 0.2, None],
            "reason": ["", "", "", f"unknown node {NODES['G']!r}"],
            f"loads_{NODES['G']}": [1, 2, 2, 0],
        }
    )
    return table, params, f"loads_{NODES['G']}"
