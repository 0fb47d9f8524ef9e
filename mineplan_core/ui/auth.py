"""Sign-in and roles in the dashboard: who the session's user is and what they may do.

Single user (the default, `make run`): no sign-in; the operating-system user acts
with full rights, and only on a loopback address: without sign-in the dashboard
refuses to run when bound to any other (`--server.address 0.0.0.0`, say).

Served (`MINEPLAN_SERVE=1`, `make serve`): Streamlit's OpenID Connect sign-in
(`st.login`, `st.user`, `st.logout`), set up in `.streamlit/secrets.toml`: `[auth]`
for the identity provider, `[mineplan]` for where roles come from (see
`access.RoleSettings` and `.streamlit/secrets.toml.example`). The user and role are
worked out afresh on every run, so a role changed by an admin applies at the next
click. Secrets are never shown or logged: a setup problem names the missing keys.
"""

from __future__ import annotations

import ipaddress

import streamlit as st

from ..store import Store, StoreSchemaError, default_store
from ..store.access import (
    AccessDenied,
    RoleSettings,
    User,
    os_user,
    require,
    served,
    signed_in_user,
    user_id,
)
from ..store.access import can as user_can
from .text import md

AUTH_KEYS = ("redirect_uri", "cookie_secret")
PROVIDER_KEYS = ("client_id", "client_secret", "server_metadata_url")
SETUP_HINT = "See `.streamlit/secrets.toml.example` and *Serving to a team* in the README."


def is_loopback(address: str | None) -> bool:
    """Whether a server address reaches this computer only (empty means every one)."""
    if not address:
        return False
    if address.strip().lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(address.strip().strip("[]")).is_loopback
    except ValueError:
        return False


def _secrets_section(name: str) -> dict:
    try:
        section = st.secrets.get(name)
    except Exception:  # no secrets file, or an unreadable one: nothing configured
        return {}
    return dict(section) if section else {}


def role_settings() -> RoleSettings:
    """The `[mineplan]` settings of the secrets file (defaults when absent)."""
    return RoleSettings.from_mapping(_secrets_section("mineplan"))


def provider() -> str | None:
    """The named `[auth.NAME]` provider to sign in with (`[mineplan] provider`), if any."""
    name = _secrets_section("mineplan").get("provider")
    return str(name) if name else None


def setup_problems() -> list[str]:
    """What the secrets file lacks for sign-in (key names only, never values)."""
    auth = _secrets_section("auth")
    if not auth:
        return ["`.streamlit/secrets.toml` has no `[auth]` section"]
    missing = [k for k in AUTH_KEYS if not auth.get(k)]
    name = provider()
    section = dict(auth.get(name) or {}) if name else auth
    where = f"[auth.{name}]" if name else "[auth]"
    missing += [f"{where} {k}" for k in PROVIDER_KEYS if not section.get(k)]
    return [f"`{k}` is missing" for k in missing]


def resolve() -> tuple[User | None, str]:
    """(the user of this run, why there is none) — no user means sign in first."""
    if not served():
        address = st.get_option("server.address")
        if not is_loopback(address):
            shown = address or "every network interface"
            return None, (
                f"This dashboard has no sign-in and is bound to {shown}: anyone who can "
                "reach it could change plans. Run `make run` (this computer only) or "
                "serve it to a team with sign-in (`make serve`)."
            )
        return os_user("local"), ""
    if not st.user.get("is_logged_in"):
        return None, ""
    claims = st.user.to_dict()
    settings = role_settings()
    stored = default_store().role_of(user_id(claims))
    user, _ = signed_in_user(claims, settings, stored)
    if user is None:
        return None, f"You are signed in as {user_id(claims)}, who has no MinePlan role yet."
    return user, ""


def gate() -> User:
    """The session's user; otherwise a sign-in, setup or no-access screen and `st.stop()`."""
    ss = st.session_state
    try:
        problems = setup_problems() if served() else []
        user, why = (None, "") if problems else resolve()
    except (ValueError, StoreSchemaError) as exc:
        user, why, problems = None, "", [str(exc)]
    ss["user"] = user
    if user is not None:
        return user
    # no navigation before sign-in: without an `st.navigation` call in this run,
    # Streamlit would list every file of `pages/` (Audit and Live among them)
    st.navigation([st.Page(_signed_out, title="Sign in", url_path="sign-in")], position="hidden")
    st.title("MinePlan")
    if problems:
        st.error(
            "Sign-in is not set up, so nobody can use this served dashboard yet:\n\n"
            + "\n".join(f"- {p}" for p in problems)
            + f"\n\n{SETUP_HINT}",
            icon=":material/lock:",
        )
    elif why and served():
        st.warning(f"{md(why)} Ask an admin to assign you one.", icon=":material/lock:")
        st.button("Sign out", on_click=st.logout, key="sign_out_norole")
    elif why:
        st.error(why, icon=":material/lock:")
    else:
        st.subheader("Sign in")
        st.write(
            "This dashboard is shared with a team: sign in with your organisation's "
            "account. What you may do (read, plan, dispatch, administer) comes with it."
        )
        name = provider()
        st.button(
            "Sign in",
            type="primary",
            icon=":material/login:",
            on_click=st.login,
            args=(name,) if name else (),
            key="sign_in",
        )
    st.stop()
    raise AssertionError("unreachable")  # st.stop() raises


def _signed_out() -> None:
    """The only page before sign-in (never run: `gate` draws the screen and stops)."""


def user() -> User | None:
    """The user of this run (set by `gate`)."""
    return st.session_state.get("user")


def can(action: str) -> bool:
    """Whether this run's user may do `action` (see `access.ACTIONS`)."""
    return user_can(user(), action)


def store() -> Store:
    """The default store acting as this run's user (each change checked and recorded)."""
    return default_store().as_user(user())


def require_page(action: str) -> None:
    """Stop a page this run's user may not use, saying why."""
    try:
        require(user(), action)
    except AccessDenied as exc:
        st.title("Not for your role")
        st.error(md(exc), icon=":material/lock:")
        st.stop()


def identity() -> None:
    """The sidebar's line on who is acting (and for a signed-in user, Sign out)."""
    u = user()
    if u is None:
        return
    if u.source == "local":
        st.caption(
            f":material/person: **Local dispatcher** {md(u.id)} — no sign-in, full rights; "
            "served to this computer only. To serve a team, see *Serving to a team* in "
            "the README."
        )
        return
    reading = " — reading only" if u.role.label == "viewer" else ""
    st.caption(
        f":material/person: Signed in as **{md(u.label)}** ({md(u.id)}) · {u.role.label}{reading}"
    )
    st.button("Sign out", on_click=st.logout, key="sign_out", icon=":material/logout:")
