"""User text on a figure shown as text: the one escaping rule for every Plotly figure.

Train, node, link, scenario, plan and parameter names come from people, and a served
dashboard shows one user's names to another. Plotly reads a subset of HTML in every
string it draws (trace names in the legend, `text`, `hovertext`, titles, tick labels,
annotations): `<a href>` is a live link, `<b>`, `<br>` and `<span style>` change what
is shown, and entities such as `&amp;` are decoded. Every user string goes through
`plot_text` where a figure builder puts it in; the builders' own markup (`<b>`, `<br>`
around it) is added after, so it keeps working.
"""

from __future__ import annotations

import html


def plot_text(value: object) -> str:
    """`value` for any text Plotly draws: escaped, it shows as its text."""
    return html.escape(str(value), quote=False)


def template_text(value: object) -> str:
    """`value` for the literal part of a `hovertemplate`, where Plotly also replaces
    `%{...}` by the point's data: escaped, with `%` as an entity (which Plotly decodes
    when it draws the text, after the replacement), it shows as its text."""
    return plot_text(value).replace("%", "&#37;")
