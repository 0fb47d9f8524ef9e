"""User text shown as text: the one escaping rule for every page.

Scenario, node, link, train, plan and experiment names, notes and user ids come from
people, and a served dashboard shows one user's names to another. Streamlit renders
the text of `st.markdown`, `st.caption`, titles, alerts, toasts, expander, tab,
button and metric labels and `help` tooltips as Markdown (with LaTeX between `$`,
`:material/icon:` shortcodes and `:red[...]` colours), so a name such as
`![x](http://host/x.png)` would make a viewer's browser fetch an image, and
`[Re-login](http://host/p)` would be a live link. Every user string put into such
text goes through `md`; tables (`st.dataframe` cells) and `st.text`/`st.code` show
text as it is and need nothing.
"""

from __future__ import annotations

import re
import string

# figures have one rule of their own (the builders escape what they put in); pages use it
# for a figure's text they add themselves
from ..plots.text import plot_text

__all__ = ["JOINER", "md", "plot_text"]

# CommonMark lets a backslash escape any ASCII punctuation character, and an escaped
# character is always literal: no emphasis, link, image, code span, HTML, entity,
# heading, list, table, LaTeX `$` or shortcode `:` can start from it
_PUNCTUATION = re.compile("([" + re.escape(string.punctuation) + "])")
# a line break would end the surrounding bold or list item, and start a new block
_BREAKS = re.compile(r"[\r\n\u2028\u2029\x0b\x0c\x85]+")
# GitHub-flavoured autolinks are found in the text *after* escapes are undone, so an
# escaped `http\:\/\/host` or `www\.host` would still become a live link (seen in
# Chromium): an invisible word joiner between `:` and `//` and after `www` breaks the
# pattern without changing what a reader sees. (A bare e-mail address still shows as a
# mailto: link, as user ids do; it opens the mail program and fetches nothing.)
JOINER = "\u2060"
_AUTOLINK = re.compile(r"(\\:)(?=\\/)|(?i:(www)(?=\\\.))")


def md(value: object) -> str:
    """`value` as Markdown that renders exactly as its text, on one line."""
    escaped = _PUNCTUATION.sub(r"\\\1", _BREAKS.sub(" ", str(value)))
    return _AUTOLINK.sub(lambda m: (m[1] or m[2]) + JOINER, escaped)
