"""The reverse proxy example (deploy/nginx/) in front of a real dashboard: the security
headers, the metrics path blocked, the websocket only from the dashboard's own origin,
and the app still working in Chromium under its Content-Security-Policy."""

from __future__ import annotations

import base64
import http.client
import os
import shutil
import subprocess
from urllib.parse import urlsplit

import pytest
from playwright.sync_api import expect

from .driver import LONG_MS, go, wait_idle
from .proxy import NGINX, SITE, SNIPPET, nginx_proxy, status_of

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def proxy(app_url, tmp_path_factory):
    if not os.access(NGINX, os.X_OK):
        pytest.skip(f"{NGINX} is not installed (make system-deps installs it)")
    with nginx_proxy(tmp_path_factory.mktemp("nginx"), app_url) as url:
        yield url


def upgrade_status(base: str, origin: str) -> int:
    """The status a websocket upgrade of /_stcore/stream with this Origin gets."""
    parts = urlsplit(base)
    conn = http.client.HTTPConnection(parts.hostname, parts.port, timeout=10)
    key = base64.b64encode(os.urandom(16)).decode()
    conn.request(
        "GET",
        "/_stcore/stream",
        headers={
            "Host": parts.netloc, "Origin": origin, "Upgrade": "websocket",
            "Connection": "Upgrade", "Sec-WebSocket-Key": key, "Sec-WebSocket-Version": "13",
        },
    )  # fmt: skip
    status = conn.getresponse().status
    conn.close()
    return status


def test_every_answer_carries_the_security_headers(proxy):
    """The page, a static file and an error page: X-Frame-Options DENY, a CSP that
    allows only the dashboard's own origin and no framing, nosniff, no referrer."""
    for path in ("/", "/_stcore/health", "/_stcore/metrics", "/no-such-page"):
        _, headers = status_of(proxy + path)
        assert headers.get("X-Frame-Options") == "DENY", path
        csp = headers.get("Content-Security-Policy", "")
        assert "default-src 'self'" in csp and "frame-ancestors 'none'" in csp, path
        assert "connect-src 'self'" in csp and "img-src 'self' data: blob:" in csp
        assert headers.get("X-Content-Type-Options") == "nosniff"
        assert headers.get("Referrer-Policy") == "no-referrer"


def test_the_metrics_path_is_blocked_by_the_proxy(app_url, proxy):
    """Streamlit answers /_stcore/metrics to anyone; through the proxy it is not there."""
    assert status_of(app_url + "/_stcore/metrics")[0] == 200  # what the proxy closes
    assert status_of(proxy + "/_stcore/metrics")[0] == 404
    assert status_of(proxy + "/_stcore/metrics?x=1")[0] == 404
    assert status_of(proxy + "/_stcore/health")[0] == 200


def test_the_websocket_opens_only_from_the_dashboards_own_origin(app_url, proxy):
    """Streamlit accepts an Origin of the same host on another port; the proxy accepts
    only its own address."""
    other_port = f"http://127.0.0.1:{urlsplit(proxy).port + 1}"
    assert upgrade_status(app_url, other_port) == 101  # what the proxy closes
    assert upgrade_status(proxy, other_port) == 403
    assert upgrade_status(proxy, "http://evil.example") == 403
    assert upgrade_status(proxy, proxy) == 101


def test_the_dashboard_works_in_chromium_behind_the_proxy_and_its_csp(browser, proxy):
    """Open it through nginx, change page, see the charts: no request leaves the
    dashboard's origin (the favicon is its own file) and the CSP refuses nothing."""
    context = browser.new_context(viewport={"width": 1500, "height": 1000})
    page = context.new_page()
    page.set_default_timeout(LONG_MS)
    requests, refused = [], []
    page.on("request", lambda r: requests.append(r.url))
    page.on(
        "console",
        lambda m: refused.append(m.text) if "Content Security Policy" in m.text else None,
    )
    try:
        page.goto(proxy)
        expect(page.get_by_role("heading", name="Plan the next shift")).to_be_visible()
        wait_idle(page)
        go(page, "Network")
        icon = page.locator("link[rel~='icon']").first.get_attribute("href") or ""
    finally:
        context.close()
    assert refused == []
    foreign = [u for u in requests if not u.startswith(proxy) and not u.startswith("data:")]
    assert foreign == []
    assert icon and not icon.startswith("http") or icon.startswith(proxy), icon


def test_the_example_site_file_passes_nginx_t(tmp_path):
    """deploy/nginx/mineplan.conf, with a throwaway certificate, is valid for nginx."""
    if not os.access(NGINX, os.X_OK) or not shutil.which("openssl"):
        pytest.skip("nginx or openssl is not installed")
    cert, key = tmp_path / "c.pem", tmp_path / "k.pem"
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
         "-subj", "/CN=mineplan.mine.example", "-keyout", str(key), "-out", str(cert)],
        check=True, capture_output=True, timeout=60,
    )  # fmt: skip
    site = SITE.read_text()
    site = site.replace("/etc/ssl/certs/mineplan.pem", str(cert))
    site = site.replace("/etc/ssl/private/mineplan.key", str(key))
    site = site.replace("/etc/nginx/snippets/mineplan-proxy.conf", str(SNIPPET))
    site = site.replace("listen 80;", "listen 127.0.0.1:1;").replace(
        "listen 443", "listen 127.0.0.1:2"
    )
    (tmp_path / "site.conf").write_text(site)
    (tmp_path / "nginx.conf").write_text(
        f"pid {tmp_path / 'nginx.pid'};\nerror_log {tmp_path / 'error.log'};\n"
        f"events {{}}\nhttp {{ access_log off; include {tmp_path / 'site.conf'}; }}\n"
    )
    proc = subprocess.run(
        [NGINX, "-t", "-p", str(tmp_path), "-c", str(tmp_path / "nginx.conf")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "syntax is ok" in proc.stderr
