"""The Plan page's solver settings form and its Solve button.

Each number's default, lower bound and help come from the scenario models
(`fields`), so the form follows `model.scenario`; the words of each setting that
the model does not describe are the page's.
"""

from __future__ import annotations

from collections.abc import MutableMapping

import streamlit as st

from ..model.limits import current as current_limits
from ..model.scenario import Scenario, SolverSettings, Weights
from . import state
from .fields import choices, defaults, help_text, number_field
from .solving import available_solver_names

#: how the Method box names each `SolverSettings.method`
METHODS = {
    "auto": "auto — heuristic, LP-guided improvement, then MIP",
    "mip": "MIP only (HiGHS branch and bound)",
    "lp_guided": "LP-guided — MIP over the LP's support",
    "heuristic": "heuristic only (fastest)",
}
#: the first boxes of the form: label, step, model and field, scale shown, help
NUMBERS = (
    ("Time step (min)", 0.5, Scenario, "time_step_min", 1.0,
     "Plans move in whole steps: smaller is finer and slower."),
    ("Horizon (min)", 5.0, Scenario, "horizon_min", 1.0,
     "How far ahead to plan, from the shift start."),
    ("Time limit (s)", 5.0, SolverSettings, "time_limit_s", 1.0,
     "The best plan found by then is shown."),
    ("Gap (%)", 0.5, SolverSettings, "mip_rel_gap", 100,
     "Stop when the plan is provably within this of the best possible."),
)  # fmt: skip
#: each objective weight's label, in the order of the expander's columns
WEIGHTS = {
    "gamma": "γ running/loading per min",
    "alpha": "α waiting per min",
    "beta": "β late departure per min",
    "rho": "ρ left to run at the end",
    "cancel": "M per cancelled train",
}


def solver_names(current: str) -> list[str]:
    """The solvers installed here, and the scenario's own even if it is not."""
    names = available_solver_names()
    return names if current in names else [*names, current]


def settings_form(ss: MutableMapping, blocked: bool) -> bool:
    """Solver settings and the Solve button (off while `blocked`); True when pressed.

    Enter in a field only confirms it (no accidental second solve): Solve solves.
    When pressed, the settings are the scenario's and `pending_label` names the plan."""
    meta = ss["meta"]
    solver = defaults(SolverSettings) | (meta.get("solver") or {})
    weights = defaults(Weights) | (meta.get("weights") or {})
    v = ss["version"]
    names = solver_names(solver["name"])
    methods = choices(SolverSettings, "method")
    with st.form(f"settings_{v}", border=True, enter_to_submit=False):
        c = st.columns([1, 1, 1, 1, 1.3, 2.2])
        current = {**solver, "time_step_min": meta.get("time_step_min"),
                   "horizon_min": meta.get("horizon_min")}  # fmt: skip
        step, horizon, limit, gap = (
            col.number_input(
                label,
                step=inc,
                **number_field(model, key, current[key], scale=scale, help=words),
            )
            for col, (label, inc, model, key, scale, words) in zip(c, NUMBERS, strict=False)
        )
        name = c[4].selectbox(
            "Solver",
            names,
            index=names.index(solver["name"]),
            help=help_text(
                SolverSettings, "name", "Only solvers installed on this machine are listed."
            ),
        )
        method = c[5].selectbox(
            "Method",
            methods,
            index=methods.index(solver["method"]),
            format_func=lambda m: METHODS.get(m, m),
            help=help_text(SolverSettings, "method"),
        )
        with st.expander("Objective weights (paper §4.1)"):
            chosen = {
                key: col.number_input(label, **number_field(Weights, key, weights[key]))
                for col, (key, label) in zip(st.columns(len(WEIGHTS)), WEIGHTS.items(), strict=True)
            }
        b = st.columns([3, 1], vertical_alignment="bottom")
        label = b[0].text_input(
            "Plan name (optional)",
            placeholder="e.g. what-if: loop B–G holds 2",
            key=f"plan_name_{v}",
            max_chars=current_limits().name_chars,
        )
        pressed = b[1].form_submit_button(
            "Solve", type="primary", icon=":material/play_arrow:", width="stretch",
            disabled=blocked,
        )  # fmt: skip
        st.caption(
            "Enter only confirms a field; **Solve** starts solving. A solve goes on when "
            "you open another page, and its plan is added to this session when it ends."
        )
    if pressed:
        ss["pending_label"] = label
        state.set_meta(
            ss,
            time_step_min=step,
            horizon_min=horizon,
            weights=chosen,
            solver=dict(name=name, time_limit_s=limit, mip_rel_gap=gap / 100, method=method),
        )
    return pressed
