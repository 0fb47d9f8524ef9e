"""A real PostgreSQL server for the store tests: initdb in a temp dir, unix socket only.

The server runs as the `postgres` system user when the tests run as root (PostgreSQL
refuses root), listens on no TCP port (`listen_addresses=''`), only on a socket in
its temp dir, and is stopped at the end of the session. Missing binaries FAIL the
tests (`make test` installs Debian's `postgresql`); they are never skipped.
"""

from __future__ import annotations

import glob
import itertools
import os
import pwd
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pytest

PG_USER = "mineplan"


def find_bindir() -> Path | None:
    """The directory of initdb/pg_ctl: Debian's versioned dir, or initdb on PATH."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), key=_version)
    if found:
        return Path(found[-1]).parent
    on_path = shutil.which("initdb")
    return Path(on_path).parent if on_path else None


def _version(path: str) -> float:
    try:
        return float(Path(path).parts[-3])
    except ValueError:
        return 0.0


@dataclass
class PgServer:
    """A running throw-away server; `new_database()` gives each test a fresh database."""

    bindir: Path
    root: Path
    run_as: list[str]
    _names: itertools.count = field(default_factory=lambda: itertools.count(1))

    @property
    def socket_dir(self) -> Path:
        return self.root / "sock"

    def url(self, database: str = "postgres") -> str:
        return f"postgresql+psycopg://{PG_USER}@/{database}?host={self.socket_dir}"

    def new_database(self) -> str:
        """Create an empty database and return its SQLAlchemy URL."""
        import psycopg

        name = f"t{os.getpid()}_{next(self._names)}"
        conninfo = f"host={self.socket_dir} user={PG_USER} dbname=postgres"
        with psycopg.connect(conninfo, autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def _run(self, *args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [*self.run_as, *args], capture_output=True, text=True, timeout=120, check=False
        )

    def start(self) -> None:
        data = self.root / "data"
        init = self._run(
            str(self.bindir / "initdb"), "-D", str(data), "-U", PG_USER, "-A", "trust",
            "-E", "UTF8", "--no-sync",
        )  # fmt: skip
        if init.returncode:
            raise RuntimeError(f"initdb failed: {init.stderr.strip() or init.stdout.strip()}")
        options = (
            f"-k {self.socket_dir} -c listen_addresses='' -c fsync=off "
            "-c synchronous_commit=off -c full_page_writes=off"
        )
        log = self.root / "server.log"
        ctl = self._run(
            str(self.bindir / "pg_ctl"), "-D", str(data), "-l", str(log), "-o", options,
            "-w", "-t", "60", "start",
        )  # fmt: skip
        if ctl.returncode:
            tail = log.read_text()[-2000:] if log.exists() else ctl.stderr
            raise RuntimeError(f"PostgreSQL did not start: {tail.strip()}")

    def stop(self) -> None:
        self._run(str(self.bindir / "pg_ctl"), "-D", str(self.root / "data"), "-m", "fast", "stop")
        shutil.rmtree(self.root, ignore_errors=True)


def start_server() -> PgServer:
    """Start a server in a fresh temp dir (as `postgres` when we are root)."""
    bindir = find_bindir()
    if bindir is None:
        pytest.fail(
            "PostgreSQL server binaries (initdb, pg_ctl) not found: the store tests need a "
            "real PostgreSQL; run `make system-deps` (apt-get install -y postgresql)",
            pytrace=False,
        )
    root = Path(tempfile.mkdtemp(prefix="mppg-"))  # short: unix socket paths max ~107 bytes
    (root / "sock").mkdir()
    run_as: list[str] = []
    if os.geteuid() == 0:
        try:
            owner = pwd.getpwnam("postgres")
        except KeyError:
            pytest.fail("running as root but there is no `postgres` user to run the server")
        for path in (root, root / "sock"):
            os.chown(path, owner.pw_uid, owner.pw_gid)
        run_as = ["runuser", "-u", "postgres", "--"]
    server = PgServer(bindir, root, run_as)
    try:
        server.start()
    except RuntimeError as exc:
        shutil.rmtree(root, ignore_errors=True)
        pytest.fail(str(exc), pytrace=False)
    return server


@pytest.fixture(scope="session")
def pg_server():
    """A PostgreSQL server for the whole test session, stopped at its end."""
    server = start_server()
    yield server
    server.stop()


@pytest.fixture(params=["sqlite", "postgresql"])
def store(request, tmp_path):
    """An empty scenario store on each backend: an SQLite file, and a fresh database on
    the session's PostgreSQL server."""
    from mineplan_core.store import Store

    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path / 'store.db'}"
    else:
        url = request.getfixturevalue("pg_server").new_database()
    s = Store(url)
    yield s
    s.close()
