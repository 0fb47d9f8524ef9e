"""Parts of the Plan page that draw: the live solve box, the per-train table, downloads.

Each takes what the page has (the session `ss`, a plan of `state.add_plan`, its
tables and figures) and lays it out; the words and numbers come from `describe`,
`plan_view` and the core.
"""

from __future__ import annotations

from collections.abc import Mapping, MutableMapping

import pandas as pd
import streamlit as st

from ..plots.export import figure_html_bytes
from ..results.writers import schedule_csv_bytes
from .describe import progress_text, status_label, verdict
from .plan_view import TRAIN_COLUMNS, longest_minutes
from .present import sized
from .solving import collect, excel_cached, follow, png_cached

#: PNGs kept in a session (the newest), so it stays small
MAX_PNGS = 8
XLSX = "application/vnd.openxmlformats-officedocument.spreadsheetml.sheet"


def show_solve(ss: MutableMapping, job) -> None:
    """The session's solve in a live status box, until it ends; then its plan is kept."""
    log: list[str] = []
    title = {"label": "Solving …"}
    limit = job.scenario.solver.time_limit_s
    with st.status(f"Solving (started {job.started_at}) …", expanded=True) as box:
        lines = st.empty()

        def report(phase, message, objective, bound, gap) -> None:
            line = progress_text(phase, message, objective, bound, gap)
            if not log or log[-1] != line:
                log.append(line)
            title["label"] = status_label(phase, objective, bound, gap)
            box.update(label=f"{title['label']} …", expanded=True)
            lines.markdown("\n".join(f"- {x}" for x in log[-10:]))

        def tick(seconds: float) -> None:
            box.update(
                label=f"{title['label']} — {seconds:.0f} s of at most {limit:g} s …",
                expanded=True,
            )

        try:
            solved, cached = follow(job, report, tick)
        except Exception:  # a solver failure is a message, not a traceback
            box.update(label="The solver failed", state="error", expanded=True)
            collect(ss)
            return
        summary = solved["summary"]
        level, _ = verdict(summary)
        took = f"{summary.get('total_s', 0):.2f} s"
        words = "Served from cache" if cached else f"Solved in {took}"
        box.update(
            label=f"{words}: {summary['status']}, objective {summary['objective']:.1f}",
            state="error" if level == "error" else "complete",
            expanded=False,
        )
        if cached:
            lines.markdown("Same scenario and settings as an earlier solve: plan reused.")
    collect(ss)


def train_table(per_train: pd.DataFrame, present: bool) -> None:
    """Each train's status and times: a plain table on a slide, else with bars for the
    minutes waited and late (on one scale)."""
    if present:
        shown = per_train.rename(columns=TRAIN_COLUMNS)
        st.table(
            shown.style.format({"Waiting (min)": "{:.0f}", "Late (min)": "{:.0f}"}),
            hide_index=True,
        )
        return
    most = longest_minutes(per_train)
    bars = {
        col: st.column_config.ProgressColumn(
            TRAIN_COLUMNS[col], format="%.0f", min_value=0, max_value=most
        )
        for col in ("late_min", "waiting_min")
    }
    st.dataframe(per_train, hide_index=True, column_config={**TRAIN_COLUMNS, **bars})


def downloads(
    ss: MutableMapping, plan: Mapping, shift, figures: Mapping[str, tuple], route
) -> None:
    """The plan's schedule (CSV), timetable workbook (Excel) and each figure (`title ->
    (kind, figure)`) as HTML or, once prepared, PNG."""
    st.subheader("Downloads")
    schedule, trains, summary = plan["schedule"], plan["trains"], plan["summary"]
    d = st.columns(4)
    tag = f"plan{plan['id']}"
    d[0].download_button(
        "Schedule (CSV)",
        # each download is made on click (a callable): an unauthenticated /media URL
        # then lives only until the next rerun, not for as long as the page is shown
        lambda: schedule_csv_bytes(schedule),
        file_name=f"schedule_{tag}.csv",
        mime="text/csv",
        icon=":material/table:",
        on_click="ignore",
        key="dl_csv",
    )
    try:
        workbook = excel_cached(plan["scenario_json"], schedule, trains, summary, shift)
    except Exception as exc:  # an export problem must not take the page down
        d[1].warning(f"No timetable workbook: {exc}")
    else:
        d[1].download_button(
            "Timetable (Excel)",
            lambda: workbook,
            file_name=f"timetable_{tag}.xlsx",
            mime=XLSX,
            icon=":material/grid_on:",
            on_click="ignore",
            key="dl_xlsx",
        )
    st.markdown("**Figures** — standalone HTML (interactive, works offline) or PNG for slides")
    pngs = ss.setdefault("pngs", {})
    for title, (kind, fig) in figures.items():
        row = st.columns([2, 1, 1, 3], vertical_alignment="center")
        row[0].markdown(title)
        row[1].download_button(
            "HTML",
            lambda fig=fig: figure_html_bytes(fig),
            file_name=f"{kind}_{tag}.html",
            mime="text/html",
            icon=":material/code:",
            on_click="ignore",
            key=f"dl_html_{kind}",
        )
        png_key = f"{tag}_{kind}_{route}"
        if png_key in pngs:
            row[2].download_button(
                "PNG",
                lambda png=pngs[png_key]: png,
                file_name=f"{kind}_{tag}.png",
                mime="image/png",
                icon=":material/image:",
                on_click="ignore",
                key=f"dl_png_{kind}",
            )
        elif row[2].button("Prepare PNG", key=f"prep_png_{kind}", icon=":material/image:"):
            with row[3], st.spinner("Rendering the PNG (a few seconds) …"):
                try:
                    pngs[png_key] = png_cached(sized(fig, 900).to_json(), 1600, 900)
                    for old in list(pngs)[:-MAX_PNGS]:  # keep the session small
                        del pngs[old]
                except Exception as exc:  # no browser for kaleido, say
                    row[3].error(f"PNG export failed: {exc}")
                else:
                    st.rerun()
