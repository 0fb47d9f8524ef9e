"""Command-line arguments that check themselves: one plain line per bad flag.

Every command of `python -m mineplan_core` builds its flags with these, so a bad
value is answered the same way everywhere — `error: --band: must be a number
>= 0 (got -5)` on stderr and exit code 2 — and never silently clamped.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line naming the flag (exit code 2)."""

    def error(self, message: str):  # argparse's hook; never returns
        print(f"error: {message.replace('argument ', '', 1)}", file=sys.stderr)
        raise SystemExit(2)


def number(
    *, at_least: float | None = None, above: float | None = None, integer: bool = False
) -> Callable[[str], float | int]:
    """An argparse `type=`: a finite number (a whole one with `integer`) in range."""
    kind = "a whole number" if integer else "a number"
    if above is not None:
        want = f"{kind} > {above:g}"
    elif at_least is not None:
        want = f"{kind} >= {at_least:g}"
    else:
        want = kind

    def parse(text: str):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {want} (got {text!r})") from None
        bad = not math.isfinite(value) or (integer and value != int(value))
        bad = bad or (above is not None and value <= above)
        bad = bad or (at_least is not None and value < at_least)
        if bad:
            raise argparse.ArgumentTypeError(f"must be {want} (got {text})")
        return int(value) if integer else value

    parse.__name__ = want  # argparse names the type in its messages
    return parse


#: the flags most commands share
SECONDS = number(above=0)
MINUTES = number(above=0)
NON_NEGATIVE = number(at_least=0)
COUNT = number(at_least=1, integer=True)
WHOLE = number(integer=True)
#: a random seed: numpy's generators take whole numbers >= 0 only
SEED = number(at_least=0, integer=True)
