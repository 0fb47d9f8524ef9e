"""Served to a team: real sign-in (a local OIDC provider) in real Chromium, one user
per role, each seeing and doing exactly what the role allows; the store's audit trail
records every action. One provider and one served dashboard for the whole module."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import urllib.error
import urllib.request
from types import SimpleNamespace
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import Page, expect

from mineplan_core.model.scenario import parse_scenario
from mineplan_core.solve import plan_scenario
from mineplan_core.store import Store
from mineplan_core.store.access import Role, User
from tests.helpers import paper_case

from .driver import LONG_MS, go, load_bundled, solve, wait_idle
from .oidc import ROLES_CLAIM, oidc_provider, write_secrets
from .server import ROOT, free_port, streamlit_server

pytestmark = pytest.mark.browser

PREFIX = "mineplan-"  # role_prefix: the provider's roles for this application
USERS = {
    "vera": {"email": "vera@mine.test", "name": "Vera Viewer", ROLES_CLAIM: ["mineplan-viewer"]},
    "pat": {"email": "pat@mine.test", "name": "Pat Planner"},  # role: the store's table
    "dan": {
        "email": "dan@mine.test", "name": "Dan Dispatcher", ROLES_CLAIM: ["mineplan-dispatcher"]
    },
    "ada": {"email": "ada@mine.test", "name": "Ada Admin", ROLES_CLAIM: ["mineplan-admin", "x"]},
    "eve": {"email": "eve@mine.test", "name": "Eve"},  # no role anywhere
    # near misses of admin: none names a role, so the claim gives nothing...
    "mal": {
        "email": "mal@mine.test", "name": "Mal",
        ROLES_CLAIM: ["admin-ish", "Admin ", "admin", "mineplan-Admin", "mineplan-admin "],
    },
    # ... and next to a real role, only that one counts
    "max": {"email": "max@mine.test", "name": "Max", ROLES_CLAIM: ["admin", "mineplan-viewer"]},
}  # fmt: skip
READER_PAGES = ["Scenario", "Network", "Trains", "Plan", "Compare", "Experiments"]
SEEDER = User("seed@mine.test", Role.PLANNER, "Seed")


@pytest.fixture(scope="module")
def team(tmp_path_factory):
    """The provider, a store with two saved plans and a role assigned with the `roles`
    command, and the dashboard served with sign-in (MINEPLAN_SERVE=1)."""
    tmp = tmp_path_factory.mktemp("team")
    db = tmp / "mineplan.db"  # where streamlit_server points MINEPLAN_DB
    store = Store(str(db))
    before = plan_scenario(paper_case(2))
    ref, _ = store.save_solved(before, scenario_name="Line 1", plan_name="as planned", user=SEEDER)
    wider = paper_case(2).model_dump(by_alias=True)
    wider["links"][1]["capacity"] = 3
    after = plan_scenario(parse_scenario(wider))
    store.save_solved(after, plan_name="what-if: B-G holds 3", user=SEEDER)
    cli = subprocess.run(
        [sys.executable, "-m", "mineplan_core", "roles", "set", "pat@mine.test", "planner"],
        capture_output=True, text=True, timeout=120, cwd=ROOT,
        env={**os.environ, "MINEPLAN_DB": str(db)},
    )  # fmt: skip
    assert cli.returncode == 0, cli.stderr
    users = [{"sub": sub, **claims} for sub, claims in USERS.items()]
    with oidc_provider(users, tmp / "oidc.log") as issuer:
        port = free_port()
        secret_values = write_secrets(tmp / "secrets.toml", issuer, port, role_prefix=PREFIX)
        args = ("--secrets.files", str(tmp / "secrets.toml"))
        env = {"MINEPLAN_SERVE": "1"}
        log = tmp / "streamlit.log"
        with streamlit_server(log, port=port, args=args, env=env) as url:
            yield SimpleNamespace(url=url, store=store, log=log, secrets=secret_values, ref=ref)
    store.close()


def only_local(route) -> None:
    """Let the browser reach this machine's loopback only (the provider's page links a
    CDN stylesheet: never fetched)."""
    host = urlsplit(route.request.url).hostname or ""
    if host in ("127.0.0.1", "localhost", "::1"):
        route.continue_()
    else:
        route.abort()


@pytest.fixture
def sign_in(browser, team):
    """sign_in(sub) -> a fresh browser session signed in as that provider user."""
    contexts = []

    def _sign_in(sub: str, lands_on: str = "Plan the next shift") -> Page:
        context = browser.new_context(viewport={"width": 1500, "height": 1000})
        context.route("**/*", only_local)
        contexts.append(context)
        page = context.new_page()
        page.set_default_timeout(LONG_MS)
        page.goto(team.url)
        page.get_by_role("button", name="Sign in").click()
        page.get_by_role("button", name=sub, exact=True).click()  # the provider's page
        expect(page.get_by_text(lands_on).first).to_be_visible(timeout=LONG_MS)
        wait_idle(page)
        return page

    yield _sign_in
    for context in contexts:
        context.close()


def nav(page: Page) -> list[str]:
    """The page titles in the sidebar navigation (each link's last line: its icon first)."""
    links = page.locator('[data-testid="stSidebarNav"] a').all_inner_texts()
    return [text.strip().split("\n")[-1] for text in links]


def audit_of(team, actor: str) -> list[tuple]:
    """(role, action, object type, object name) of an actor's audit rows, oldest first."""
    log = team.store.audit_log(user=User("t", Role.ADMIN), actors=[actor])[::-1]
    cols = ["actor_role", "action", "object_type", "object_name"]
    return [tuple(r) for r in log[cols].itertuples(index=False)]


def library(page: Page) -> None:
    go(page, "Experiments")
    page.get_by_role("tab", name="Library").click()
    expect(page.get_by_text("Saved plans")).to_be_visible()
    wait_idle(page)


def pick(page: Page, label: str, option: str) -> None:
    """Choose `option` (its start) in the selectbox labelled `label`."""
    page.locator('[data-testid="stSelectbox"]').filter(has_text=label).first.click()
    page.get_by_role("option").filter(has_text=option).first.click()
    wait_idle(page)


def test_the_sign_in_screen_lists_no_page(team, browser):
    """Before anyone signs in (the first test on a fresh server, when Streamlit would
    list every file of pages/): no navigation, no sidebar, no Audit or Live, not even by
    their addresses."""
    context = browser.new_context(viewport={"width": 1500, "height": 1000})
    context.route("**/*", only_local)
    page = context.new_page()
    try:
        for path in ("", "/Audit", "/Live"):
            page.goto(team.url + path)
            expect(page.get_by_role("button", name="Sign in")).to_be_visible(timeout=LONG_MS)
            wait_idle(page)
            expect(page.locator('[data-testid="stSidebarNav"]')).to_have_count(0)
            expect(page.locator('[data-testid="stSidebar"]')).to_have_count(0)
            for title in ("Audit", "Live", "Scenario"):
                expect(page.get_by_role("link", name=title)).to_have_count(0)
    finally:
        context.close()


def test_a_viewer_reads_and_compares_saved_plans_and_changes_nothing(team, sign_in):
    """Vera (viewer, from the ID token): reading pages only, no loading, editing,
    solving, saving or deleting; she sends two saved plans to Compare; Live is not
    there even by its address; Sign out ends the session."""
    page = sign_in("vera")
    assert nav(page) == READER_PAGES
    sidebar = page.locator('[data-testid="stSidebar"]')
    who = "Signed in as Vera Viewer (vera@mine.test) · viewer — reading only"
    expect(sidebar.get_by_text(who)).to_be_visible()
    expect(page.get_by_role("button", name="Load", exact=True)).to_have_count(0)
    go(page, "Network")
    expect(page.get_by_role("button", name="Add row")).to_have_count(0)  # no editors
    go(page, "Plan")
    expect(page.get_by_role("button", name="Solve")).to_have_count(0)
    library(page)
    expect(page.get_by_role("tab", name="New experiment")).to_have_count(0)
    for absent in ("Save as a new scenario", "Rename", "Delete…"):
        expect(page.get_by_role("button", name=absent)).to_have_count(0)
    for plan in ("as planned", "what-if: B-G holds 3"):
        pick(page, "Saved plan", plan)
        page.get_by_role("button", name="Send to Compare").click()
        wait_idle(page)
    go(page, "Compare", "#1 as planned → #2 what-if: B-G holds 3")
    page.goto(f"{team.url}/Live")
    expect(page.get_by_role("dialog").get_by_text("Page not found")).to_be_visible()
    expect(page.get_by_role("heading", name="Live", exact=True)).to_have_count(0)
    page.keyboard.press("Escape")  # the dialog
    expect(page.get_by_role("dialog")).to_have_count(0)
    wait_idle(page)
    page.get_by_role("button", name="Sign out").click()
    page.get_by_role("button", name="End session").click()  # the provider's page
    expect(page.get_by_role("button", name="Sign in")).to_be_visible()
    assert audit_of(team, "vera@mine.test") == []


def test_a_planner_solves_and_saves_a_plan_but_does_not_delete(team, sign_in):
    """Pat (planner, from the store's roles table set by the `roles` command) loads,
    solves and saves a plan; the audit trail records both saves as his."""
    page = sign_in("pat")
    assert nav(page) == READER_PAGES
    expect(page.get_by_text("Signed in as Pat Planner (pat@mine.test) · planner")).to_be_visible()
    load_bundled(page, "Paper case 2")
    go(page, "Network")
    expect(page.get_by_role("button", name="Add row").first).to_be_attached()  # editors
    go(page, "Plan")
    solve(page)
    library(page)
    page.get_by_role("button", name="Save this plan").click()
    expect(page.get_by_text("Saved with Paper test case 2")).to_be_visible()
    expect(page.get_by_role("button", name="Delete…")).to_have_count(0)
    assert [a[:3] for a in audit_of(team, "pat@mine.test")] == [
        ("planner", "save", "scenario"), ("planner", "save", "plan"),
    ]  # fmt: skip


def test_a_dispatcher_runs_live_and_publishes_movement_authorities(team, sign_in):
    """Dan (dispatcher): Live is his, a published set of authorities is stored with him
    as its author; deleting and the audit trail are not his."""
    page = sign_in("dan")
    assert nav(page) == [*READER_PAGES[:5], "Live", "Experiments"]
    go(page, "Live")
    for label, value in (("Trains", "3"), ("Hours", "2"), ("Budget (s)", "1")):
        page.get_by_label(label, exact=True).fill(value)
    page.get_by_role("button", name="Start the shift").click()
    wait_idle(page)
    page.get_by_role("button", name="Next cycle").click()
    cycles = page.locator('[data-testid="stMetric"]').filter(has_text="Cycles")
    expect(cycles.locator('[data-testid="stMetricValue"]')).to_have_text("1")
    wait_idle(page)
    page.get_by_role("tab", name="Movement authorities").click()
    page.get_by_role("button", name="Publish to the trains").click()
    expect(page.get_by_text("Published as #1 by Dan Dispatcher.")).to_be_visible()
    [pub] = team.store.list_publications()
    assert pub.published_by == "dan@mine.test" and pub.n_trains >= 1
    assert audit_of(team, "dan@mine.test") == [
        ("dispatcher", "publish", "publication", pub.scenario_name)
    ]
    library(page)
    expect(page.get_by_role("button", name="Delete…")).to_have_count(0)


def test_an_admin_deletes_reads_the_audit_trail_and_assigns_a_role(team, sign_in, tmp_path):
    """Ada (admin): deletes a saved scenario (a tombstone keeps it), filters the audit
    trail to herself, downloads it as CSV and assigns a role."""
    page = sign_in("ada")
    assert nav(page) == [*READER_PAGES[:5], "Live", "Experiments", "Audit"]
    library(page)
    pick(page, "Scenario", "Line 1 ·")
    page.get_by_role("button", name="Delete…").first.click()  # the scenario's
    asked = "Delete scenario 'Line 1' with its 1 version and 1 plan?"
    expect(page.get_by_text(asked)).to_be_visible()
    page.get_by_role("button", name="Yes, delete").click()
    wait_idle(page)
    assert "Line 1" not in [s.name for s in team.store.list_scenarios()]
    [(role, action, kind, name)] = audit_of(team, "ada@mine.test")
    assert (role, action, kind, name) == ("admin", "delete", "scenario", "Line 1")

    go(page, "Audit")
    page.locator('[data-testid="stMultiSelect"]').filter(has_text="User").click()
    page.get_by_role("option", name="ada@mine.test").click()
    page.keyboard.press("Escape")
    wait_idle(page)
    with page.expect_download() as download:
        page.get_by_role("button", name="Audit trail (CSV)").click()
    saved = tmp_path / "audit.csv"
    download.value.save_as(saved)
    with open(saved, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [(r["actor"], r["action"], r["object_name"]) for r in rows] == [
        ("ada@mine.test", "delete", "Line 1")
    ]
    expect(page.get_by_text("Tombstones")).to_be_visible()

    page.get_by_role("tab", name="Roles").click()
    page.get_by_label("User (e-mail)").fill("newbie@mine.test")
    pick(page, "Role", "dispatcher")
    page.get_by_role("button", name="Assign").click()
    expect(page.get_by_text("newbie@mine.test: dispatcher.")).to_be_visible()
    assert team.store.role_of("newbie@mine.test") == Role.DISPATCHER
    assert audit_of(team, "ada@mine.test")[-1] == (
        "admin", "assign_role", "user", "newbie@mine.test"
    )  # fmt: skip


def test_someone_without_a_role_gets_no_page(team, sign_in):
    """Eve signs in, but no claim, table entry or default gives her a role: a message
    and Sign out, no page of the dashboard."""
    page = sign_in("eve", lands_on="eve@mine.test, who has no MinePlan role yet")
    expect(page.locator('[data-testid="stSidebarNav"]')).to_have_count(0)
    expect(page.get_by_role("button", name="Sign out")).to_be_visible()


def test_near_misses_of_a_role_name_give_no_role(team, sign_in):
    """Mal's claim says "admin-ish", "Admin ", an unprefixed "admin", "mineplan-Admin"
    and "mineplan-admin " (role_prefix = "mineplan-"): none is a role, so no page."""
    page = sign_in("mal", lands_on="mal@mine.test, who has no MinePlan role yet")
    expect(page.locator('[data-testid="stSidebarNav"]')).to_have_count(0)
    expect(page.get_by_role("heading", name="Plan the next shift")).to_have_count(0)


def test_only_the_exact_prefixed_role_counts(team, sign_in):
    """Max's claim says "admin" (another application's, unprefixed) and
    "mineplan-viewer": he is a viewer, with no Live and no Audit."""
    page = sign_in("max")
    assert nav(page) == READER_PAGES
    sidebar = page.locator('[data-testid="stSidebar"]')
    expect(sidebar.get_by_text("Signed in as Max (max@mine.test) · viewer")).to_be_visible()


def test_the_audit_csv_is_made_on_click_and_not_served_after(team, sign_in, tmp_path):
    """Ada's audit CSV is no file on the server until she asks for it, and once she has
    it (and the page has run again) the address she downloaded it from answers nobody
    (no cookie) any more."""
    page = sign_in("ada")
    media: list[str] = []
    page.on("response", lambda r: media.append(r.url) if "/media/" in r.url else None)
    go(page, "Audit")
    assert not [u for u in media if u.endswith(".csv")]  # nothing made before the click
    with page.expect_download() as download:
        page.get_by_role("button", name="Audit trail (CSV)").click()
    url = download.value.url
    download.value.save_as(tmp_path / "audit.csv")
    assert (tmp_path / "audit.csv").read_text(encoding="utf-8").startswith("id,at,actor,")
    wait_idle(page)  # the rerun after the click marks the file made for it
    assert "/media/" in url
    page.get_by_label("Name or id contains").fill("a")  # any later run drops it
    page.keyboard.press("Enter")
    wait_idle(page)
    with pytest.raises(urllib.error.HTTPError) as gone:
        urllib.request.urlopen(url, timeout=10)  # no cookie: like anyone on the network
    assert gone.value.code == 404


def test_no_secret_reaches_the_server_log(team):
    """After every sign-in above, the server's log holds neither the client secret nor
    the cookie secret."""
    text = team.log.read_text(errors="replace")
    assert "Uvicorn server started" in text or "You can now view" in text
    for value in team.secrets.values():
        assert value not in text
