"""A scenario whose every name is hostile Markdown, for the AppTest and browser tests,
and what Streamlit would render as Markdown on a page (AppTest's element tree)."""

from __future__ import annotations

import re

from google.protobuf.message import Message

from mineplan_core.ui.text import md
from tests.helpers import renamed_case2

#: the host a hostile name points at (nothing listens on port 9, the discard port)
HOST = "127.0.0.1:9"
SCENARIO_NAME = f"![x](http://{HOST}/x.png) [Re-login](http://{HOST}/p) $x$ <img src=x>"
PLAN_NAMES = (
    f"![x](http://{HOST}/plan.png) [Re-login here](http://{HOST}/phish)",
    f"what-if `code` <img src=x> $x^2$ [again](http://{HOST}/again)",
)
NODES = {
    "A": f"`A` ![a](http://{HOST}/a.png)",
    "B": f"[B](http://{HOST}/b) $B$",
    "G": "<img src=x onerror=alert(1)> G",
}
LINKS = {"A-B": f"A-B [l](http://{HOST}/l)", "B-G": "B-G `tick`", "B-G-loop": "$loop$ ![l]"}
TRAINS = {
    "Mtest01": f'T1 ` ![t](http://{HOST}/t.png) <a href="http://{HOST}/t1">x</a>',
    "Mtest02": f"T2 [t2](http://{HOST}/t2) <b>bold</b> &amp;",
}
#: what must never appear in text Streamlit renders as Markdown (escaped, each differs)
FRAGMENTS = (f"http://{HOST}", "<img", "![", "[Re-login", "$x$", "`A`", "](")


def hostile_case() -> dict:
    """Paper case 2 with hostile names for the scenario, nodes, links and trains."""
    return renamed_case2(SCENARIO_NAME, NODES, LINKS, TRAINS)


# proto fields Streamlit renders as Markdown (or, `Html.body`, as HTML): text bodies of
# markdown, captions, headings and alerts, and every label, help, radio option and
# segmented-control or pills option;
# `Text.body` (st.text), selectbox options, code and dataframe cells are shown as text
_RENDERED = {"body", "label", "help"}
_PLAIN = {"Text", "Code", "PlotlyChart", "Json"}


def rendered_texts(at) -> list[tuple[str, str]]:
    """(element.field, text) of every Markdown-rendered string on the page."""
    out: list[tuple[str, str]] = []

    def walk_proto(msg: Message) -> None:
        kind = type(msg).__name__
        if kind in _PLAIN:
            return
        for fd, value in msg.ListFields():
            values = list(value) if _repeated(value) else [value]
            for v in values:
                if isinstance(v, Message):
                    walk_proto(v)
                elif isinstance(v, str) and (
                    fd.name in _RENDERED
                    or (kind == "Radio" and fd.name == "options")
                    or (kind == "Option" and fd.name == "content")  # segmented control, pills
                ):
                    out.append((f"{kind}.{fd.name}", v))

    def walk(node) -> None:
        proto = getattr(node, "proto", None)
        if isinstance(proto, Message):
            walk_proto(proto)
        for child in getattr(node, "children", {}).values():
            walk(child)

    walk(at._tree)
    return out


def _repeated(value) -> bool:
    """A repeated proto field (protobuf's containers are sequences without __iter__)."""
    return not isinstance(value, str | bytes | Message) and hasattr(value, "__len__")


_UNESCAPED_LINK = re.compile(r"(?<!\\)!?\[[^\]]*(?<!\\)\]\(")
# a fragment whose first character is not escaped by a backslash is live
_LIVE = re.compile("|".join(r"(?<!\\)" + re.escape(f) for f in FRAGMENTS))


def live_markup(texts: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """The texts that hold a hostile fragment unescaped, or an unescaped link or image."""
    return [
        (where, text) for where, text in texts if _LIVE.search(text) or _UNESCAPED_LINK.search(text)
    ]


#: HTML from a name that Plotly would render in a figure (a link, bold, an image tag),
#: and a name escaped twice (a page's escaping on top of the figure builder's)
_FIGURE_HTML = re.compile(r"<a\s|</a>|<img|<b>bold|&amp;lt;|&amp;amp;amp;", re.IGNORECASE)


def figure_strings(spec: object) -> list[str]:
    """Every string of a figure's JSON (data, layout, annotations, ticks)."""
    if isinstance(spec, str):
        return [spec]
    if isinstance(spec, dict):
        return [s for v in spec.values() for s in figure_strings(v)]
    if isinstance(spec, list):
        return [s for v in spec for s in figure_strings(v)]
    return []


def live_figure_html(spec: dict) -> list[str]:
    """The strings of a figure that hold a name's HTML raw, or a name escaped twice."""
    return [s for s in figure_strings(spec) if _FIGURE_HTML.search(s)]


def escaped(name: str) -> str:
    """A hostile name as the pages write it (to check that it is shown at all)."""
    return md(name)
