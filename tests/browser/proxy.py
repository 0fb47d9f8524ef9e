"""nginx on 127.0.0.1 in front of a dashboard, with the repository's own proxy settings
(deploy/nginx/mineplan-proxy.conf), for tests/browser/test_proxy.py."""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from urllib.parse import urlsplit

from .server import ROOT, free_port, stop

NGINX = shutil.which("nginx") or "/usr/sbin/nginx"
SNIPPET = ROOT / "deploy" / "nginx" / "mineplan-proxy.conf"
SITE = ROOT / "deploy" / "nginx" / "mineplan.conf"


def nginx_conf(folder: Path, port: int, upstream: str) -> str:
    """A whole nginx.conf: everything in `folder`, listening on 127.0.0.1:`port`, the
    snippet included as deploy/nginx/mineplan.conf includes it."""
    up = urlsplit(upstream)
    temps = "\n".join(
        f"  {kind}_temp_path {folder / kind};" for kind in ("client_body", "proxy", "fastcgi",
                                                            "uwsgi", "scgi")
    )  # fmt: skip
    user = "user root;\n" if os.geteuid() == 0 else ""  # workers may then use `folder`
    return f"""{user}daemon off;
worker_processes 1;
pid {folder / "nginx.pid"};
error_log {folder / "error.log"};
events {{ worker_connections 64; }}
http {{
  access_log {folder / "access.log"};
{temps}
  map $http_upgrade $connection_upgrade {{ default upgrade; "" close; }}
  upstream mineplan_app {{ server {up.hostname}:{up.port}; }}
  server {{
    listen 127.0.0.1:{port};
    server_name 127.0.0.1;
    set $mineplan_origin "http://127.0.0.1:{port}";
    include {SNIPPET};
  }}
}}
"""


@contextlib.contextmanager
def nginx_proxy(folder: Path, upstream: str) -> Iterator[str]:
    """nginx in front of `upstream` (the dashboard's base URL); yields its base URL."""
    folder.mkdir(parents=True, exist_ok=True)
    port = free_port()
    conf = folder / "nginx.conf"
    conf.write_text(nginx_conf(folder, port, upstream))
    log = open(folder / "nginx.out", "wb")  # noqa: SIM115 - closed below
    proc = subprocess.Popen(
        [NGINX, "-p", str(folder), "-c", str(conf)], stdout=log, stderr=subprocess.STDOUT
    )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 30
        while True:
            if proc.poll() is not None:
                text = (folder / "nginx.out").read_text() + _read(folder / "error.log")
                raise RuntimeError(f"nginx exited with {proc.returncode}:\n{text}")
            try:
                with urllib.request.urlopen(f"{url}/_stcore/health", timeout=2) as r:
                    if r.status == 200:
                        break
            except (urllib.error.URLError, OSError) as exc:
                if time.monotonic() > deadline:
                    text = _read(folder / "error.log")
                    raise TimeoutError(f"nginx did not answer:\n{text}") from exc
                time.sleep(0.2)
        yield url
    finally:
        stop(proc)
        log.close()


def _read(path: Path) -> str:
    return path.read_text(errors="replace") if path.exists() else ""


def status_of(url: str, headers: dict | None = None) -> tuple[int, dict[str, str]]:
    """(status, headers) of a GET, without raising on 4xx/5xx."""
    request = urllib.request.Request(url, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=10) as r:
            return r.status, dict(r.headers)
    except urllib.error.HTTPError as exc:
        return exc.code, dict(exc.headers)
