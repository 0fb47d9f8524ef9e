"""User strings in figures, as Chromium draws them (the figures' standalone HTML, no
dashboard): a train id with an `<a href>` draws no link and reads as written in the
legend and in the hover label, where the figure's own bold still works; a node id
holding a hovertemplate field (`%{meta}`) shows as written in a sweep curve's hover."""

from __future__ import annotations

import html

import pytest
from playwright.sync_api import Page

from mineplan_core.plots import time_distance_figure
from mineplan_core.plots.experiments import curve_figure
from mineplan_core.plots.export import figure_html_bytes
from mineplan_core.solve import plan_scenario
from tests.plots.hostile import HOST, NODES, TRAINS, hostile_scenario, sweep_case

pytestmark = pytest.mark.browser

# the text of every link element in the chart (Plotly sets `xlink:href` on them)
LINKS = """() => Array.from(document.querySelectorAll('.js-plotly-plot svg a'))
    .map(a => a.getAttributeNS('http://www.w3.org/1999/xlink', 'href') || a.getAttribute('href'))"""
HOVER = """([curve, point]) => {
    const gd = document.querySelector('.js-plotly-plot');
    Plotly.Fx.hover(gd, [{curveNumber: curve, pointNumber: point}]);
    const label = document.querySelector('.hoverlayer .hovertext');
    return label ? {
        text: label.textContent,
        bold: Array.from(label.querySelectorAll('tspan'))
            .filter(t => t.style.fontWeight === 'bold').map(t => t.textContent),
    } : null;
}"""


@pytest.fixture
def chart(browser, tmp_path):
    """`chart(fig)`: a page showing the figure as its standalone HTML file."""
    context = browser.new_context(viewport={"width": 1400, "height": 900})

    def show(fig) -> Page:
        path = tmp_path / "figure.html"
        path.write_bytes(figure_html_bytes(fig))
        page = context.new_page()
        page.goto(path.as_uri())
        page.wait_for_selector(".js-plotly-plot .main-svg")
        return page

    yield show
    context.close()


def test_a_train_id_with_a_link_reads_as_written_and_links_nowhere(chart):
    scenario = hostile_scenario()
    fig = time_distance_figure(scenario, plan_scenario(scenario).schedule)
    page = chart(fig)
    assert page.evaluate(LINKS) == []
    legend = page.eval_on_selector_all(".legendtext", "es => es.map(e => e.textContent)")
    assert TRAINS["Mtest01"] in legend and TRAINS["Mtest02"] in legend
    curve = next(i for i, t in enumerate(fig.data) if t.meta == "train")
    hover = page.evaluate(HOVER, [curve, 0])
    assert hover is not None
    # the hover's first line is the figure's own bold, around the id as written
    assert hover["bold"] == [html.unescape(fig.data[curve].name)]
    assert hover["bold"][0] in TRAINS.values()
    assert page.evaluate(LINKS) == []  # the hover label draws no link either
    assert HOST in TRAINS["Mtest01"]  # (what would have been the link)


def test_a_hovertemplate_field_in_a_name_shows_as_written(chart):
    table, params, kpi = sweep_case()
    fig = curve_figure(table, params, kpi)
    page = chart(fig)
    curve = next(i for i, t in enumerate(fig.data) if t.mode == "lines+markers")
    hover = page.evaluate(HOVER, [curve, 0])
    assert hover is not None
    assert f"loads at {NODES['G']}" in hover["text"], hover["text"]
