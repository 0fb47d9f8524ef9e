"""Each role's dashboard in Streamlit's AppTest, served (MINEPLAN_SERVE=1) with a
signed-in `st.user`: the pages show exactly the controls the role allows."""

from __future__ import annotations

from pathlib import Path

import pytest
from streamlit.testing.v1 import AppTest

from mineplan_core.store.access import Role, os_user
from mineplan_core.ui.auth import is_loopback
from tests.ui.apptest import shown as shown_text

ROOT = Path(__file__).resolve().parents[2]
AUTH = {
    "redirect_uri": "http://127.0.0.1:8501/oauth2callback",
    "cookie_secret": "cookie-secret-not-used-by-apptest",
    "client_id": "mineplan",
    "client_secret": "client-secret-never-shown",
    "server_metadata_url": "http://127.0.0.1:9400/.well-known/openid-configuration",
}
#: what each role may do on the pages (the controls that must be there, or not)
MAY = {
    Role.VIEWER: set(),
    Role.PLANNER: {"edit", "save"},
    Role.DISPATCHER: {"edit", "save", "live"},
    Role.ADMIN: {"edit", "save", "live", "delete", "audit"},
}


@pytest.fixture
def served(tmp_path, monkeypatch):
    """A served installation on an empty store with one saved scenario."""
    monkeypatch.setenv("MINEPLAN_SERVE", "1")
    monkeypatch.setenv("MINEPLAN_DB", str(tmp_path / "mineplan.db"))
    from mineplan_core.store import default_store
    from tests.helpers import paper_case

    default_store().save_scenario(paper_case(2), name="Line 1", user=os_user())
    return tmp_path


def app(user: dict | None, mineplan: dict | None = None, auth: dict | None = AUTH) -> AppTest:
    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=90)
    if auth is not None:
        at.secrets["auth"] = auth
    at.secrets["mineplan"] = mineplan or {"roles_claim": "mineplan_roles"}
    at.user = user or {}
    at.run()
    assert not at.exception, [e.message for e in at.exception]
    return at


def signed_in(role: str, **claims) -> dict:
    return {"is_logged_in": True, "email": f"{role}@mine.test", "name": role.title(),
            "mineplan_roles": [role], **claims}  # fmt: skip


def labels(at: AppTest) -> set[str]:
    return {b.label for b in at.button}


def page(at: AppTest, path: str) -> AppTest:
    at.switch_page(path).run()
    assert not at.exception, [e.message for e in at.exception]
    return at


@pytest.mark.parametrize("role", list(Role), ids=lambda r: r.label)
def test_each_role_sees_exactly_the_controls_it_may_use(served, role):
    """Scenario loading, table editors, Solve, saving, deleting, Live and Audit appear
    for the roles allowed them and for no other; the sidebar names the user and role."""
    may = MAY[role]
    at = app(signed_in(role.label))
    caption = shown_text(at.sidebar.caption[0].value)
    who = f"**{role.label.title()}** ({role.label}@mine.test) · {role.label}"
    assert f"Signed in as {who}" in caption
    assert ("Load" in labels(at)) == ("edit" in may)
    for path in ("pages/1_Network.py", "pages/2_Trains.py"):
        assert (len(page(at, path).data_editor) > 0) == ("edit" in may), path
    assert ("Solve" in labels(page(at, "pages/3_Plan.py"))) == ("edit" in may)
    at = page(at, "pages/6_Experiments.py")
    assert ("Run" in labels(at)) == ("save" in may)
    at.session_state["exp_tab"] = "Library"
    at.run()
    shown = labels(at)
    assert "Open" in shown  # every role reads the saved scenarios
    assert ("Save as a new scenario" in shown) == ("save" in may)
    assert ("Rename" in shown) == ("save" in may)
    assert ("Delete…" in shown) == ("delete" in may)
    live = page(at, "pages/5_Live.py")
    assert (live.title[0].value == "Live") == ("live" in may)
    audit = page(at, "pages/7_Audit.py")
    assert (audit.title[0].value == "Audit") == ("audit" in may)
    if "audit" not in may:
        assert "may not read the audit trail: that needs the admin role" in shown_text(
            audit.error[0].value
        )


def test_served_without_sign_in_shows_only_the_sign_in_screen(served):
    """Nobody signed in: a Sign in button and no page of the dashboard."""
    at = app(None)
    assert labels(at) == {"Sign in"}
    assert [t.value for t in at.title] == ["MinePlan"] and not at.get("plotly_chart")


def test_missing_sign_in_settings_are_named_without_any_secret(served):
    """A served dashboard without [auth] keys says which are missing, never a value."""
    at = app(None, auth={k: v for k, v in AUTH.items() if k != "client_id"})
    [error] = at.error
    assert "`[auth] client_id` is missing" in error.value
    assert AUTH["client_secret"] not in error.value and AUTH["cookie_secret"] not in error.value
    assert not at.button
    assert "no `[auth]` section" in app(None, auth=None).error[0].value


def test_a_role_from_the_store_and_a_user_with_no_role(served):
    """With no roles claim the store's roles table decides; no entry and no default
    role means a polite refusal with Sign out."""
    from mineplan_core.store import default_store

    default_store().set_role("pat@mine.test", Role.PLANNER, user=os_user())
    claims = {"is_logged_in": True, "email": "Pat@Mine.Test", "name": "Pat"}
    at = app(claims, {"roles_claim": "mineplan_roles", "default_role": ""})
    assert "Pat** (pat@mine.test) · planner" in shown_text(at.sidebar.caption[0].value)
    assert "Load" in labels(at)
    nobody = app({**claims, "email": "eve@mine.test"}, {"default_role": ""})
    assert "eve@mine.test, who has no MinePlan role yet" in shown_text(nobody.warning[0].value)
    assert labels(nobody) == {"Sign out"}


def test_single_user_mode_says_so_and_only_on_loopback(monkeypatch, tmp_path):
    """Unserved: no sign-in, the OS user as local dispatcher (the sidebar says so); any
    address but loopback is refused."""
    monkeypatch.delenv("MINEPLAN_SERVE", raising=False)
    monkeypatch.setenv("MINEPLAN_DB", str(tmp_path / "mineplan.db"))
    at = app(None, auth=None)
    caption = shown_text(at.sidebar.caption[0].value)
    assert "**Local dispatcher**" in caption and "no sign-in" in caption
    assert "served to this computer only" in caption
    from streamlit import config

    bound = config.get_option("server.address")
    config.set_option("server.address", "0.0.0.0")
    try:
        refused = app(None, auth=None)
    finally:
        config.set_option("server.address", bound)
    assert "no sign-in and is bound to 0.0.0.0" in refused.error[0].value
    assert not refused.button and not refused.get("plotly_chart")
    assert all(is_loopback(a) for a in ("127.0.0.1", "127.0.1.1", "localhost", "::1"))
    assert not any(is_loopback(a) for a in ("", None, "0.0.0.0", "::", "10.1.2.3", "mine.local"))
