"""Full-page screenshots of every dashboard page with solved plans, for the README.

    python -m tests.browser.screenshots docs/screenshots      (what `make screenshots` runs)

Starts the app, uploads a generated scenario with a possession (eight trains, two
load-outs, passing loops), solves it, makes a what-if (a passing loop that holds two
trains) and solves again, then saves each page, and the Plan and Compare pages in
presentation mode too; the Live and Experiments pages (other teams') when present.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import expect, sync_playwright

from mineplan_core.generate import generate_scenario

from .driver import LONG_MS, edit_cell, full_page, go, grid, open_app, solve, wait_idle
from .server import ROOT, launch_chromium, streamlit_server

#: (file, navigation title, page heading); pages other teams add come last, if present
PAGES = (
    ("1_scenario.png", "Scenario", "Plan the next shift"),
    ("2_network.png", "Network", "Network"),
    ("3_trains.png", "Trains", "Trains"),
    ("4_plan.png", "Plan", "Plan"),
    ("5_compare.png", "Compare", "Compare plans"),
)
PRESENTATION = (
    ("6_plan_presentation.png", "Plan", "Plan"),
    ("7_compare_presentation.png", "Compare", "Compare plans"),
)
OPTIONAL = (("8_live.png", "Live", "Live"), ("9_experiments.png", "Experiments", "Experiments"))


WHAT_IF_LINK = "X3-X4-loop"


def demo_scenario() -> dict:
    """A shift worth showing: meets on single track, queues at load-outs, a possession
    (8 trains every 10 min over 3 h, 2 passing loops, 2 load-outs)."""
    s = generate_scenario(
        trains=8, hours=3, step_min=1, loops=2, loadouts=2, seed=1, interval_min=10
    )
    data = s.model_dump(by_alias=True, exclude_none=True)
    data["name"] = "Demo shift: 8 trains, 2 load-outs"
    data["solver"] = {**data.get("solver", {}), "time_limit_s": 10}
    main = [lk["id"] for lk in data["links"] if lk["kind"] == "main"]
    data["possessions"] = [{"link": main[2], "start_min": 60, "end_min": 90}]
    return data


def link_row(link_id: str) -> int:
    """Row of a link in the Links table (the file's order)."""
    return next(i for i, lk in enumerate(demo_scenario()["links"]) if lk["id"] == link_id)


def shrink(path: Path) -> None:
    """Re-save a screenshot with a 256-colour palette: a quarter of the bytes, and UI
    screenshots look the same."""
    from PIL import Image

    with Image.open(path) as im:
        small = im.convert("RGB").quantize(
            colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
        )
    small.save(path, optimize=True)


def main(out_dir: str = "docs/screenshots") -> list[Path]:
    out = (ROOT / out_dir) if not Path(out_dir).is_absolute() else Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="mineplan-shots-"))
    scenario_file = tmp / "demo_shift.json"
    scenario_file.write_text(json.dumps(demo_scenario(), indent=2))
    written = []
    with streamlit_server(tmp / "streamlit.log") as url, sync_playwright() as pw:
        browser = launch_chromium(pw)
        page = browser.new_page(viewport={"width": 1500, "height": 1000}, device_scale_factor=1)
        page.set_default_timeout(LONG_MS)
        open_app(page, url)
        page.get_by_role("tab", name="Upload a scenario file").click()
        page.locator('[data-testid="stFileUploaderDropzoneInput"]').set_input_files(scenario_file)
        expect(page.get_by_text("Loaded demo_shift.json.")).to_be_visible()
        wait_idle(page)

        go(page, "Plan")
        page.get_by_label("Plan name (optional)").fill("as planned")
        solve(page)
        go(page, "Network")
        edit_cell(page, grid(page, 1), link_row(WHAT_IF_LINK), 4, "2")  # column 4: capacity
        go(page, "Plan")
        page.get_by_label("Plan name (optional)").fill(f"what-if: {WHAT_IF_LINK} holds 2 trains")
        solve(page)

        for name, title, heading in PAGES:
            go(page, title, heading)
            if title == "Trains":  # show the "fill a shift" helper too
                page.get_by_text("Fill a shift").click()
                expect(page.get_by_role("button", name="Create trains")).to_be_visible()
            full_page(page, out / name)
            written.append(out / name)
        for name, title, heading in PRESENTATION:
            go(page, title, heading)
            page.get_by_text("Presentation mode").click()
            expect(page.get_by_role("button", name="Exit presentation")).to_be_visible()
            wait_idle(page)
            full_page(page, out / name)
            written.append(out / name)
            page.get_by_role("button", name="Exit presentation").click()
            expect(page.get_by_text("Presentation mode")).to_be_visible()
            wait_idle(page)
        nav = page.locator('[data-testid="stSidebarNav"]')
        for name, title, heading in OPTIONAL:
            if nav.get_by_role("link", name=title, exact=True).count():
                go(page, title, heading)
                full_page(page, out / name)
                written.append(out / name)
        browser.close()
    for path in written:
        shrink(path)
        print(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)
    return written


if __name__ == "__main__":
    main(*sys.argv[1:2])
