"""Small helpers of the Streamlit dashboard (`app.py`, `pages/`).

`tables`, `describe` and `present` are pure (no Streamlit): scenario <-> editable
tables, problem messages by table row, scenario descriptions and diffs, progress
lines, presentation CSS and figure sizing. `state` keeps each user's session
(current scenario, edited tables, solved plans); `solving` holds the cached,
live-progress solve. Pages lay out; the model, KPIs and figures stay in the core.
"""
