"""A real OpenID Connect provider on 127.0.0.1 for the sign-in tests, and the secrets
file that points the served dashboard at it.

The provider is PyPI's `oidc-provider-mock` (Authlib's OIDC server on Flask), run as
its own process: discovery, authorization code flow, signed ID tokens, end session.
Its sign-in page offers one button per predefined user, whose claims (e-mail, name,
the `mineplan_roles` claim) go into the ID token as a real provider's would.
"""

from __future__ import annotations

import contextlib
import json
import secrets
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

from .server import free_port, stop

ROLES_CLAIM = "mineplan_roles"


@contextlib.contextmanager
def oidc_provider(users: list[dict], log_path: Path) -> Iterator[str]:
    """Run the provider on a free 127.0.0.1 port with these users (each a dict of
    claims with "sub"); yields its issuer URL, stops it at the end."""
    port = free_port()
    cmd = [sys.executable, "-m", "oidc_provider_mock", "--host", "127.0.0.1", "--port", str(port)]
    for user in users:
        cmd += ["--user-claims", json.dumps(user)]
    log = open(log_path, "wb")  # noqa: SIM115 - closed below, after the provider
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    issuer = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"the OIDC provider exited:\n{log_path.read_text()}")
            try:
                with urllib.request.urlopen(f"{issuer}/.well-known/openid-configuration") as r:
                    if json.load(r)["issuer"] == issuer:
                        break
            except OSError as exc:
                if time.monotonic() > deadline:
                    text = log_path.read_text()
                    raise TimeoutError(f"no OIDC provider at {issuer}:\n{text}") from exc
                time.sleep(0.2)
        yield issuer
    finally:
        stop(proc)
        log.close()


def write_secrets(path: Path, issuer: str, app_port: int, role_prefix: str = "") -> dict:
    """A `.streamlit/secrets.toml` for the served dashboard (fresh random secrets, roles
    from `ROLES_CLAIM`, each value `role_prefix` + a role); returns the secrets, so a
    test can check that none of them is ever logged."""
    values = {
        "cookie_secret": secrets.token_urlsafe(32),
        "client_secret": secrets.token_urlsafe(24),
    }
    path.write_text(
        "[auth]\n"
        f'redirect_uri = "http://127.0.0.1:{app_port}/oauth2callback"\n'
        f'cookie_secret = "{values["cookie_secret"]}"\n'
        'client_id = "mineplan-dashboard"\n'
        f'client_secret = "{values["client_secret"]}"\n'
        f'server_metadata_url = "{issuer}/.well-known/openid-configuration"\n'
        "\n[mineplan]\n"
        f'roles_claim = "{ROLES_CLAIM}"\n'
        f'role_prefix = "{role_prefix}"\n'
        'default_role = ""\n',
        encoding="utf-8",
    )
    return values
