"""Full-page screenshots of every dashboard page with solved plans, for the README.

    python -m tests.browser.screenshots docs/screenshots      (what `make screenshots` runs)

Starts the app, uploads a generated scenario with a possession (eight trains, two
load-outs, passing loops), solves it, makes a what-if (a passing loop that holds two
trains) and solves again, then saves each page, and the Plan and Compare pages in
presentation mode too; then the Live page in mid-shift (a replay with a delayed
train), the Experiments page with a sweep's curve, and the Plan page of a 30-train
shift.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import expect, sync_playwright

from mineplan_core.model.generate import generate_scenario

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
THIRTY = "thirty_trains.json"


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


def thirty_trains() -> dict:
    """A real shift's size: 30 trains over 8 hours, three passing loops, two load-outs."""
    s = generate_scenario(trains=30, hours=8, step_min=2, loops=3, loadouts=2, seed=3)
    data = s.model_dump(by_alias=True, exclude_none=True)
    data["name"] = "Day shift: 30 trains, 8 h"
    data["solver"] = {**data.get("solver", {}), "time_limit_s": 20}
    return data


def upload(page, path: Path) -> None:
    """Scenario page: upload a scenario file."""
    go(page, "Scenario", "Plan the next shift")
    page.get_by_role("tab", name="Upload a scenario file").click()
    page.locator('[data-testid="stFileUploaderDropzoneInput"]').set_input_files(path)
    expect(page.get_by_text(f"Loaded {path.name}.")).to_be_visible()
    wait_idle(page)


def live_mid_shift(page) -> None:
    """Live: a generated shift replayed for an hour and a half, one train delayed."""
    go(page, "Live")
    for label, value in (("Trains", 8), ("Hours", 4), ("Budget (s)", 2)):
        field = page.get_by_label(label, exact=True)
        field.fill(str(value))
        field.press("Tab")
    page.get_by_role("button", name="Start the shift").click()
    expect(page.get_by_role("button", name="Next cycle")).to_be_enabled()
    page.get_by_role("button", name="Run 6 cycles").click()
    wait_idle(page, 10 * LONG_MS)
    page.get_by_text("Make something go wrong now").click()
    page.get_by_role("button", name="Delay the train").click()
    wait_idle(page)
    for _ in range(2):
        page.get_by_role("button", name="Run 6 cycles").click()
        wait_idle(page, 10 * LONG_MS)
    page.get_by_text("Make something go wrong now").click()  # closed again
    wait_idle(page)


def sweep_curve(page) -> None:
    """Experiments: the bench's shift with 3 to 6 trains, loads against trains."""
    go(page, "Experiments")
    page.get_by_role("combobox", name="Base scenario", exact=True).click()
    page.get_by_role("option", name="Generated: 5 trains, 4 h (bench)").click()
    wait_idle(page)
    page.get_by_role("combobox", name="Vary", exact=True).click()
    page.keyboard.type("Number of trains")  # the long list shows only its first options
    page.get_by_role("option", name="Number of trains", exact=True).click()
    wait_idle(page)
    page.get_by_role("button", name="Run", exact=True).click()
    expect(page.get_by_text("Variant (or click a point)")).to_be_visible(timeout=10 * LONG_MS)
    wait_idle(page)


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
    thirty_file = tmp / THIRTY
    thirty_file.write_text(json.dumps(thirty_trains(), indent=2))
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
        for name, action in (
            ("8_live.png", live_mid_shift),
            ("9_experiments.png", sweep_curve),
        ):
            action(page)
            full_page(page, out / name)
            written.append(out / name)
        upload(page, thirty_file)
        go(page, "Plan")
        page.get_by_label("Plan name (optional)").fill("day shift")
        solve(page)
        full_page(page, out / "10_plan_30_trains.png")
        written.append(out / "10_plan_30_trains.png")
        browser.close()
    for path in written:
        shrink(path)
        print(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)
    return written


if __name__ == "__main__":
    main(*sys.argv[1:2])
