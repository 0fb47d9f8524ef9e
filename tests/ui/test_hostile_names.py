"""Hostile names (Markdown images and links, backticks, LaTeX, HTML) are shown as text
on every page: no Markdown-rendered element holds them live (AppTest)."""

from __future__ import annotations

import html
import json
import re

from streamlit.testing.v1 import AppTest

from mineplan_core.ui.text import JOINER, md
from tests.ui.apptest import APP, charts, edit, go, shown, solve, upload
from tests.ui.hostile import (
    NODES,
    PLAN_NAMES,
    SCENARIO_NAME,
    TRAINS,
    escaped,
    hostile_case,
    live_figure_html,
    live_markup,
    rendered_texts,
)

# what GitHub-flavoured Markdown turns into a link without any brackets
AUTOLINKABLE = re.compile(r"https?://|www\.", re.IGNORECASE)


def check(at: AppTest, page: str, seen: dict) -> None:
    assert not at.exception, [e.message for e in at.exception]
    texts = rendered_texts(at)
    assert live_markup(texts) == [], page
    # Plotly renders a subset of HTML in every text of a figure
    for key, spec in charts(at).items():
        assert live_figure_html(spec) == [], (page, key)
    seen[page] = "\n".join(t for _, t in texts)


def test_md_escapes_every_markdown_construct():
    """The escaped text has no unescaped punctuation and no line break left."""
    text = "a*b_c`d[e](f)!g#h<i>j|k$l~m\\n:o\n# p\r\n- q"
    out = md(text)
    assert "\n" not in out and "\r" not in out
    for i, ch in enumerate(out):  # every punctuation character follows a backslash
        if not ch.isalnum() and ch not in " \\" + JOINER:
            assert out[i - 1] == "\\", (ch, out)
    assert md("North Yard 2") == "North Yard 2"
    # autolinks are found after escapes are undone: a joiner breaks each pattern
    for link in ("http://h/p", "HTTPS://h", "www.h.example", "see http://h and www.h.e"):
        rendered_text = md(link).replace("\\", "")  # what the autolinker sees
        assert not AUTOLINKABLE.search(rendered_text), (link, rendered_text)
        assert shown(md(link)) == link


def test_a_hostile_scenario_is_shown_as_text_on_every_page():
    """Upload it, look at Scenario, Network and Trains, solve two plans with hostile
    names, edit an id with a backtick in between, Compare them, run a Live cycle on it
    (a toast and a pin), save a plan to the library, and read the Audit page: no page
    renders any name as Markdown, and the names are there (escaped)."""
    at = AppTest.from_file(str(APP), default_timeout=120).run()
    seen: dict[str, str] = {}
    upload(at, "hostile.json", json.dumps(hostile_case()).encode())
    assert at.session_state["scenario"].name == SCENARIO_NAME
    check(at, "Scenario", seen)
    assert escaped(SCENARIO_NAME) in seen["Scenario"]
    assert escaped(TRAINS["Mtest01"]) in seen["Scenario"]  # the trains list
    go(at, "Network")
    check(at, "Network", seen)
    go(at, "Trains")
    check(at, "Trains", seen)

    go(at, "Plan")
    for name in PLAN_NAMES:
        [label] = [t for t in at.text_input if t.key and t.key.startswith("plan_name_")]
        label.set_value(name)
        solve(at)
        check(at, "Plan", seen)
        if name == PLAN_NAMES[0]:  # a change to compare: a train id with a backtick
            go(at, "Trains")
            edit(at, "trains", {1: {"id": "T2 `x` [y](z)"}})
            go(at, "Plan")
    assert escaped(PLAN_NAMES[1]) in seen["Plan"]

    go(at, "Compare")
    check(at, "Compare", seen)
    # the plans' names in the charts' titles, escaped once (by the figure builder)
    titles = [spec["layout"]["title"]["text"] for spec in charts(at).values()]
    assert any(html.escape(PLAN_NAMES[1], quote=False) in t for t in titles), titles
    assert md("T2 `x` [y](z)") in seen["Compare"]  # "What changed" names the new id

    at.switch_page("pages/5_Live.py").run()
    at.radio(key="live_source").set_value("Current scenario")
    at.number_input(key="live_budget").set_value(1.0)
    [start] = [b for b in at.button if b.label == "Start the shift"]
    start.click().run()
    check(at, "Live", seen)
    [step] = [b for b in at.button if b.label == "Next cycle"]
    step.click().run()
    check(at, "Live", seen)
    [delay] = [b for b in at.button if b.label == "Delay the train"]
    delay.click().run()
    check(at, "Live", seen)
    [pin] = [b for b in at.button if b.label == "Pin departure"]
    pin.click().run()
    check(at, "Live", seen)
    assert any(NODES["A"] in t.value or NODES["G"] in t.value for t in at.text)  # as text

    at.switch_page("pages/6_Experiments.py").run()
    at.session_state["exp_tab"] = "Library"  # the saved plans
    at.run()
    [save] = [b for b in at.button if b.label == "Save this plan"]
    save.click().run()
    check(at, "Experiments", seen)
    at.switch_page("pages/7_Audit.py").run()
    check(at, "Audit", seen)
    assert set(seen) == {
        "Scenario", "Network", "Trains", "Plan", "Compare", "Live", "Experiments", "Audit"
    }  # fmt: skip
