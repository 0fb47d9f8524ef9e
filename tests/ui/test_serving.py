"""`make run` serves this computer only: started as the README says, the dashboard
listens on a loopback address and on no other."""

from __future__ import annotations

import ipaddress
import os
import signal
import socket
import subprocess
from pathlib import Path

from tests.browser.server import ROOT, free_port, wait_healthy

LISTEN = "0A"  # the TCP state code of a listening socket in /proc/net/tcp*


def listening_addresses(port: int) -> list[str]:
    """The local addresses of every listening TCP socket on `port` (IPv4 and IPv6),
    read from the kernel's /proc/net/tcp and /proc/net/tcp6 tables."""
    found = []
    for table, family in (("tcp", socket.AF_INET), ("tcp6", socket.AF_INET6)):
        path = Path("/proc/net") / table
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            fields = line.split()
            address, hex_port = fields[1].split(":")
            if fields[3] != LISTEN or int(hex_port, 16) != port:
                continue
            raw = bytes.fromhex(address)  # 32-bit words in host (little-endian) order
            raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
            found.append(socket.inet_ntop(family, raw))
    return found


def test_listening_addresses_reads_the_kernel_tables():
    """A socket bound to 127.0.0.1 and one bound to every interface show as such."""
    with socket.socket() as local, socket.socket() as everywhere:
        local.bind(("127.0.0.1", 0))
        local.listen()
        everywhere.bind(("0.0.0.0", 0))
        everywhere.listen()
        assert listening_addresses(local.getsockname()[1]) == ["127.0.0.1"]
        assert listening_addresses(everywhere.getsockname()[1]) == ["0.0.0.0"]


def test_make_run_listens_on_loopback_only(tmp_path):
    """`make run` (the README's one command) answers on 127.0.0.1 and its port is bound
    to no non-loopback address, IPv4 or IPv6."""
    port = free_port()
    env = {k: v for k, v in os.environ.items() if k not in ("MINEPLAN_SERVE", "MAKEFLAGS")}
    env["MINEPLAN_DB"] = str(tmp_path / "mineplan.db")
    log_path = tmp_path / "make_run.log"
    with open(log_path, "wb") as log:
        proc = subprocess.Popen(
            ["make", "--no-print-directory", "run", f"PORT={port}"],
            cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
        )  # fmt: skip
        try:
            wait_healthy(f"http://127.0.0.1:{port}", proc, log_path, timeout_s=300)
            addresses = listening_addresses(port)
            assert addresses, f"nothing listens on port {port}"
            assert all(ipaddress.ip_address(a).is_loopback for a in addresses), addresses
        finally:
            os.killpg(proc.pid, signal.SIGTERM)  # make and the streamlit it started
            try:
                proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    assert "--server.address 127.0.0.1" in log_path.read_text()


def test_the_example_secrets_file_is_complete_and_the_real_one_never_committed():
    """secrets.toml.example parses, has every key sign-in needs and valid [mineplan]
    settings; git ignores .streamlit/secrets.toml."""
    import tomllib

    from mineplan_core.store.access import RoleSettings
    from mineplan_core.ui.auth import AUTH_KEYS, PROVIDER_KEYS

    example = tomllib.loads((ROOT / ".streamlit" / "secrets.toml.example").read_text())
    assert set(AUTH_KEYS + PROVIDER_KEYS) <= set(example["auth"])
    assert example["auth"]["redirect_uri"].endswith("/oauth2callback")
    assert RoleSettings.from_mapping(example["mineplan"]) == RoleSettings()
    ignored = subprocess.run(
        ["git", "check-ignore", "-q", ".streamlit/secrets.toml"], cwd=ROOT, check=False
    )
    assert ignored.returncode == 0


def test_the_server_caps_match_the_scenario_limits():
    """Streamlit refuses an upload over the same size the app checks (one number in the
    README), a rerun's widget state is capped, and the protections are on."""
    import tomllib

    from mineplan_core.model.limits import Limits

    config = tomllib.loads((ROOT / ".streamlit" / "config.toml").read_text())["server"]
    assert config["maxUploadSize"] == Limits().upload_mb
    assert 0 < config["maxWidgetStateSize"] <= 25  # Streamlit's default is 25 MB
    assert config["enableXsrfProtection"] and config["enableCORS"]
    assert not config["enableStaticServing"]
