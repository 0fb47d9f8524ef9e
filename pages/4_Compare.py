"""Compare: two plans of this session side by side — what changed and what it did."""

import pandas as pd
import streamlit as st

from mineplan_core.results.kpis import plan_kpis
from mineplan_core.ui import shell, state
from mineplan_core.ui.changes import scenario_diff
from mineplan_core.ui.describe import comparison_rows, plain_verdict, verdict
from mineplan_core.ui.plan_view import plan_label
from mineplan_core.ui.present import figure_height, same_axes, sized
from mineplan_core.ui.solving import plan_figure, scenario_of
from mineplan_core.ui.text import md
from mineplan_core.ui.verdicts import CLOSE_WORDS, NOISE_WORDS, compare, hedge, plan_quality

ss = shell.start()


def _tidy(x: float) -> float | int:
    """A metric delta without a trailing .0 (17.0 -> 17)."""
    x = round(x, 2)
    return int(x) if float(x).is_integer() else x


present = ss["presentation"]
shift = state.shift_start(ss)
plans = ss["plans"]

st.title("Compare plans")
if len(plans) < 2:
    st.info(
        "Solve at least two plans to compare them. A what-if in three steps: solve a "
        "scenario on **Plan**; change something on **Network** or **Trains** (a siding's "
        "capacity, a departure time); solve again and come back here."
        " Plans saved in the library can be sent here from the **Experiments** page.",
        icon=":material/info:",
    )
    if plans:
        st.caption(f"Solved so far: {md(plans[0]['label'])} ({plans[0]['solved_at']}).")
else:
    newest_first = list(reversed(plans))
    tag = plans[-1]["id"]  # a new plan resets the choice to the two newest

    ids = [p["id"] for p in newest_first]

    label = {p["id"]: plan_label(p) for p in plans}.get

    if present:
        a, b = newest_first[1], newest_first[0]
    else:
        c1, c2 = st.columns(2)
        a = state.plan_by_id(
            ss, c1.selectbox("Plan A (before)", ids, index=1, format_func=label, key=f"a{tag}")
        )
        b = state.plan_by_id(
            ss, c2.selectbox("Plan B (what-if)", ids, index=0, format_func=label, key=f"b{tag}")
        )
        if st.button("Forget all plans of this session", key="clear_plans", type="tertiary"):
            ss["plans"], ss["pngs"] = [], {}
            st.rerun()

    sa, sb = scenario_of(a["scenario_json"]), scenario_of(b["scenario_json"])
    diff = scenario_diff(sa.model_dump(by_alias=True), sb.model_dump(by_alias=True), shift)
    st.subheader(f"{md(a['label'])}  →  {md(b['label'])}")
    if a["id"] == b["id"]:
        st.warning("Plan A and plan B are the same plan; pick two different ones.")
    elif diff:
        # plain escaped text, not code spans: a backtick in an id cannot break out
        st.markdown("**What changed from A to B:** " + "; ".join(md(d) for d in diff[:12]))
        if len(diff) > 12:
            st.caption(f"… and {len(diff) - 12} more changes.")
    else:
        st.markdown("**Same scenario and settings in A and B.**")

    ka = plan_kpis(sa, a["schedule"], a["trains"]) | a["summary"]
    kb = plan_kpis(sb, b["schedule"], b["trains"]) | b["summary"]
    qa, qb = plan_quality(a["summary"]), plan_quality(b["summary"])
    sure = compare(qa, qb)
    rows = hedge(
        comparison_rows(ka, kb, solver=not present), sure, CLOSE_WORDS if present else NOISE_WORDS
    )
    top = {r["metric"]: r for r in rows}
    if present:  # a slide: in plain words, nothing of the solver
        st.markdown(f"**How sure:** A is {qa.plain()}; B is {qb.plain()}. {sure.plain}")
    else:
        st.markdown(f"**How sure:** A {qa.text()}; B {qb.text()}. {sure.text}")
    st.markdown("**Plan B, and its change from plan A**")
    headline = [
        ("Trains completed", False),
        ("Trains cancelled", True),
        ("Loads delivered", False),
        ("Total waiting (min)", True),
        ("Late departures (min)", True),
    ]
    if not present:
        headline.append(("Objective", True))
    for col, (name, inverse) in zip(st.columns(len(headline)), headline, strict=True):
        r = top[name]
        same = r["change"] is None or r["change_text"] == "±0"
        noise = not same and not sure.sure  # a change, but no surer than the solver
        col.metric(
            name,
            r["B_text"],
            delta="same as A" if same else _tidy(r["change"]),
            delta_description=None if same else "within noise" if noise else "vs plan A",
            delta_color="off" if same or noise else ("inverse" if inverse else "normal"),
            delta_arrow="off" if same else "auto",
        )

    table = pd.DataFrame(rows)
    shown = table[["metric", "A_text", "B_text", "change_text"]].rename(
        columns={"metric": "KPI", "A_text": "Plan A", "B_text": "Plan B",
                 "change_text": "Change B − A"}
    )  # fmt: skip
    colours = {True: "color: #1b7f3b", False: "color: #b42318", None: ""}
    styled = shown.style.apply(
        lambda col: [colours[x] for x in table["better"]], subset=["Change B − A"]
    )
    left, right = st.columns([3, 2])
    with left:
        if present:
            st.table(styled, hide_index=True)
        else:
            st.dataframe(
                styled,
                hide_index=True,
                height=38 + 35 * len(shown),
                column_config={"Change B − A": st.column_config.TextColumn(width="large")},
            )
    with right:
        for p in (a, b):
            level, text = (plain_verdict if present else verdict)(p["summary"])
            getattr(st, level)(f"**{md(p['label'].split(' ')[0])}** — {text}")

    st.subheader("Time-distance diagrams on the same axes")
    figs = []
    for which, p in (("A", a), ("B", b)):
        viol = (p["summary"].get("validation") or {}).get("violations") or []
        figs.append(
            plan_figure(
                "time_distance",
                p["scenario_json"],
                p["schedule"],
                violations=tuple(tuple(sorted(v.items())) for v in viol),
                shift_start=shift,
                presentation=present,
                title=f"{which}: {p['label']}",
            )
        )
    # one above the other, each the page's width: side by side, half-width charts of a
    # real shift crowd their labels
    height = figure_height(present)
    for fig, key in zip(same_axes(*figs), ("compare_a", "compare_b"), strict=True):
        st.plotly_chart(sized(fig, height), key=key, config={"displaylogo": False})

shell.end()
