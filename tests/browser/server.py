"""Start the dashboard (`streamlit run app.py`) on a free local port, and Chromium for it.

Shared by the browser tests' fixtures and `python -m tests.browser.screenshots`.
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_healthy(url: str, proc: subprocess.Popen, log: Path, timeout_s: float = 60) -> None:
    """Poll `/_stcore/health` until the server answers "ok" (or fail with its log)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            out = log.read_text(errors="replace")
            raise RuntimeError(f"streamlit exited with {proc.returncode}:\n{out}")
        try:
            with urllib.request.urlopen(f"{url}/_stcore/health", timeout=2) as r:
                if r.status == 200 and r.read().strip() == b"ok":
                    return
        except OSError:
            pass
        time.sleep(0.2)
    raise TimeoutError(
        f"streamlit did not become healthy at {url} in {timeout_s:g} s:\n"
        + log.read_text(errors="replace")
    )


@contextlib.contextmanager
def streamlit_server(
    log_path: Path, *, port: int | None = None, args: tuple = (), env: dict | None = None
) -> Iterator[str]:
    """Run the app on a free 127.0.0.1 port, output to `log_path`; yields its base URL.

    The scenario store (`MINEPLAN_DB`) is a fresh SQLite file beside the log, never the
    repository's `var/`. `args` and `env` add to the command line and the environment
    (the sign-in tests serve it with `MINEPLAN_SERVE=1` and their secrets file)."""
    port = port or free_port()
    cmd = [
        sys.executable, "-m", "streamlit", "run", "app.py",
        "--server.headless", "true",
        "--server.port", str(port),
        "--server.address", "127.0.0.1",
        "--browser.gatherUsageStats", "false",
        "--server.fileWatcherType", "none",
        *args,
    ]  # fmt: skip
    env = {
        **os.environ,
        "PYTHONUNBUFFERED": "1",
        "MINEPLAN_DB": str(Path(log_path).with_name("mineplan.db")),
        **(env or {}),
    }
    log = open(log_path, "wb")  # noqa: SIM115 - closed below, after the server
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        wait_healthy(url, proc, Path(log_path))
        yield url
    finally:
        stop(proc)
        log.close()


def stop(proc: subprocess.Popen) -> None:
    """End a server this process started: politely, then for good after 10 s."""
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def launch_chromium(playwright):
    """Debian's Chromium, headless, with the flags that keep it offline and quiet."""
    return playwright.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
