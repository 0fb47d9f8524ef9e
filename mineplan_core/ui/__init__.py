"""Small helpers of the Streamlit dashboard (`app.py`, `pages/`).

`tables`, `describe`, `present`, `fields` and `plan_view` draw nothing: scenario <->
editable tables, problem messages by table row, scenario descriptions and diffs,
progress lines, presentation CSS and figure sizing, settings read from the scenario
models, what the Plan page shows of a plan, `verdicts` how sure a plan and a
comparison are. `state` keeps each user's session (current scenario, edited tables,
solved plans), `workspace` keeps it in the store across sessions; `solving` holds the cached,
live-progress solve; `shell` the frame and sidebar around every page. The rest are
parts a page lays out (`settings`, `plan_parts`, `library`, `experiment_view`,
`editors`, `live`, `audit`). Pages lay out; the model, KPIs and figures stay in the core.
"""
