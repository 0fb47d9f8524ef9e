"""Driving the dashboard in a Playwright page: waits, navigation, grid edits, plot data."""

from __future__ import annotations

from playwright.sync_api import Locator, Page, expect

LONG_MS = 60_000
# Streamlit reruns take a moment on a busy machine: every expectation waits this long
expect.set_options(timeout=30_000)


def wait_idle(page: Page, timeout_ms: int = LONG_MS) -> None:
    """Until Streamlit is connected, no script run is going on (checked twice, so a rerun
    starting right after one is waited for too) and every chart is drawn (charts load
    late and push the elements below them down)."""
    app = page.locator('[data-testid="stApp"]')
    for _ in range(2):
        expect(app).to_have_attribute("data-test-connection-state", "CONNECTED", timeout=timeout_ms)
        expect(app).to_have_attribute("data-test-script-state", "notRunning", timeout=timeout_ms)
        page.wait_for_function(
            """() => Array.from(document.querySelectorAll('[data-testid="stPlotlyChart"]'))
                       .every(c => c.querySelector('.js-plotly-plot .main-svg'))""",
            timeout=timeout_ms,
        )
        page.wait_for_timeout(250)


def open_app(page: Page, url: str) -> None:
    page.goto(url)
    expect(page.get_by_role("heading", name="Plan the next shift")).to_be_visible(timeout=LONG_MS)
    wait_idle(page)


def go(page: Page, title: str, heading: str | None = None) -> None:
    """Click a page in the sidebar navigation and wait for its title."""
    page.locator('[data-testid="stSidebarNav"]').get_by_role("link", name=title, exact=True).click()
    expect(page.get_by_role("heading", name=heading or title, exact=True).first).to_be_visible(
        timeout=LONG_MS
    )
    wait_idle(page)


def load_bundled(page: Page, label: str) -> None:
    """Scenario page: pick a bundled scenario and press Load."""
    page.locator('[data-testid="stSelectbox"]').filter(has_text="Scenario").first.click()
    page.get_by_role("option", name=label, exact=True).click()
    page.get_by_role("button", name="Load", exact=True).click()
    expect(page.get_by_text(f"Loaded {label}.")).to_be_visible(timeout=LONG_MS)
    wait_idle(page)


def solve(page: Page) -> None:
    """Plan page: press Solve and wait until the status box reports the result."""
    page.get_by_role("button", name="Solve", exact=True).click()
    status = (
        page.locator('[data-testid="stExpander"]')
        .filter(has_text="Solved in")
        .or_(page.locator('[data-testid="stExpander"]').filter(has_text="Served from cache"))
    )
    expect(status.first).to_be_visible(timeout=LONG_MS)
    wait_idle(page)


def grid(page: Page, index: int = 0) -> Locator:
    """The index-th data editor (glide grid) on the page."""
    return page.locator('[data-testid="stDataFrame"]').nth(index)


def edit_cell(
    page: Page, editor: Locator, row: int, col: int, text: str, was: str | None = None
) -> None:
    """Type `text` into cell (row, col) of a data editor (0-based, no index column).

    The grid is a canvas: click its first cell, move with the arrow keys, type (which
    opens the cell editor on the typed text) and press Enter to commit. `was`: the
    cell's value before; under load an arrow key can be lost before the grid has the
    focus, so the cell editor's starting value is checked and the moves made again.
    """
    for attempt in range(3):
        editor.scroll_into_view_if_needed()
        box = editor.bounding_box()
        assert box is not None, "data editor not laid out"
        header, row_h = 35, 35  # Streamlit's default header and row heights
        marker = 34  # the row-selection column of an editor with addable rows
        page.mouse.click(box["x"] + marker + 12, box["y"] + header + row_h / 2)
        page.wait_for_timeout(200)  # the grid takes the focus
        for _ in range(col):
            page.keyboard.press("ArrowRight")
        for _ in range(row):
            page.keyboard.press("ArrowDown")
        page.keyboard.press("Enter")  # open the cell editor
        overlay = page.locator("[id^='gdg-overlay'] input, [id^='gdg-overlay'] textarea")
        expect(overlay.first).to_be_visible(timeout=10_000)
        if was is None or overlay.first.input_value() == was or attempt == 2:
            break
        page.keyboard.press("Escape")  # another cell: leave it as it was, move again
        expect(overlay).to_have_count(0)
    page.keyboard.press("Control+A")
    page.keyboard.type(text, delay=30)
    expect(overlay.first).to_have_value(text)
    # the cell editor takes its typed value a moment after the input shows it; an
    # Enter pressed before that commits the old value
    page.wait_for_timeout(400)
    page.keyboard.press("Enter")
    expect(overlay).to_have_count(0)
    wait_idle(page)


def type_here(page: Page, text: str, *moves: str) -> None:
    """Press the arrow keys `moves` from the grid's selected cell, then type `text` into
    the cell reached and press Enter (as a user goes on editing a row by keyboard; the
    grid keeps its selection across reruns)."""
    for key in moves:
        page.keyboard.press(key)
    page.keyboard.press("Enter")  # open the cell editor (a text box or a drop-down)
    page.wait_for_timeout(300)
    page.keyboard.type(text, delay=30)
    page.wait_for_timeout(400)  # see `edit_cell`: the editor takes the value a moment later
    page.keyboard.press("Enter")
    wait_idle(page)


def sidebar_text(page: Page) -> str:
    return page.locator('[data-testid="stSidebar"]').inner_text()


def edit_cell_until(
    page: Page, editor: Locator, row: int, col: int, text: str, shows: Locator, tries: int = 3
) -> None:
    """`edit_cell`, repeated (at most `tries` times) until `shows` is visible.

    Under load the grid sometimes commits the cell's old value (see `edit_cell`); the
    edit is then typed again. The caller's expectation is unchanged: `shows` must appear.
    """
    for attempt in range(tries):
        edit_cell(page, editor, row, col, text)
        try:
            expect(shows).to_be_visible(timeout=10_000)
            return
        except AssertionError:
            if attempt == tries - 1:
                raise


def plot_traces(page: Page, title_part: str) -> list[dict]:
    """name, meta and point count of every trace of the plotly chart whose title holds
    `title_part` (read from the chart's own div, as plotly.js holds it)."""
    return page.evaluate(
        """(part) => {
            const divs = Array.from(document.querySelectorAll('.js-plotly-plot'));
            const div = divs.find(d => ((d.layout || {}).title || {}).text?.includes(part));
            if (!div) return null;
            return div.data.map(t => ({name: t.name, meta: t.meta,
                                       n: (t.x || []).filter(v => v !== null).length}));
        }""",
        title_part,
    )


def full_page(page: Page, path, width: int = 1500) -> None:
    """A PNG of the whole page: Streamlit scrolls inside its main container, so the
    viewport is first made as tall as that container's content."""
    height = page.evaluate(
        """() => {
            const main = document.querySelector('[data-testid="stMain"]');
            const side = document.querySelector('[data-testid="stSidebarContent"]');
            return Math.max(main ? main.scrollHeight : 0, side ? side.scrollHeight : 0,
                            window.innerHeight);
        }"""
    )
    page.set_viewport_size({"width": width, "height": int(height) + 40})
    page.wait_for_timeout(600)  # charts re-lay out to the new size
    wait_idle(page)
    page.screenshot(path=str(path), full_page=True)
    page.set_viewport_size({"width": width, "height": 1000})
