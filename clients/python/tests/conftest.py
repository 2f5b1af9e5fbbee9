"""Fixtures: a real gallopd on a loopback port, started and stopped (by pid) by the tests, with
a token file made by the server's own --hash-token, and synthetic animations written by
`gallop synth`.

Environment (ctest sets it, clients/python/CMakeLists.txt):
  GALLOPD      the gallopd binary
  GALLOP_CLI   the gallop binary
  PYTHONPATH   clients/python and the folder of the generated stubs
  GALLOP_DATA_DIR  optional folder of real OBJ + PC2 animations (else ../shared/data beside
                   the repository); the tests that read it skip without it.
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import grpc
import pytest

from gallop import Client, GallopError

READER_TOKEN = "reader-token-5f0c2a9e71d4"
WRITER_TOKEN = "writer-token-c81b6e03a2f7"
ADMIN_TOKEN = "admin-token-9d3e4b7a1c05f"
_ADDRESS_LINE = "gallopd listening on "
_START_TIMEOUT_S = 60


def _binary(variable: str) -> Path:
    value = os.environ.get(variable)
    if not value:
        pytest.skip(f"${variable} is not set (ctest sets it; see clients/python/README.md)")
    path = Path(value)
    if not os.access(path, os.X_OK):
        pytest.fail(f"${variable}={value} is not an executable")
    return path


@pytest.fixture(scope="session")
def gallopd_path() -> Path:
    return _binary("GALLOPD")


@pytest.fixture(scope="session")
def gallop_cli() -> Path:
    return _binary("GALLOP_CLI")


class Gallopd:
    """A gallopd process on 127.0.0.1, port chosen by the server."""

    def __init__(self, binary: Path, workdir: Path, args=()) -> None:
        self.log_path = workdir / "gallopd.log"
        self._log = open(self.log_path, "wb")
        self.process = subprocess.Popen(
            [str(binary), "--listen", "127.0.0.1:0", "--db", ":memory:", *args],
            stdout=subprocess.PIPE,
            stderr=self._log,
            text=True,
        )
        line = self.process.stdout.readline()
        if not line.startswith(_ADDRESS_LINE):
            self.stop()
            raise RuntimeError(f"gallopd printed {line!r}; log:\n{self.log()}")
        self.address = line[len(_ADDRESS_LINE) :].strip()

    def wait_until_serving(self, token: str) -> None:
        # Motion rpcs answer UNAVAILABLE (reason STARTING) until the server has started.
        deadline = time.monotonic() + _START_TIMEOUT_S
        with Client(self.address, token=token, timeout=5) as client:
            while True:
                try:
                    client.list(page_size=1)
                    return
                except GallopError as e:
                    if e.code != grpc.StatusCode.UNAVAILABLE or time.monotonic() > deadline:
                        raise
                time.sleep(0.05)

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def stop(self) -> int:
        """SIGTERM to this process only, then its exit code."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()
        return self.process.returncode


def _token_line(gallopd_path: Path, token: str, name: str, role: str) -> str:
    run = subprocess.run(
        [str(gallopd_path), "--hash-token", name, role],
        input=token + "\n",
        capture_output=True,
        text=True,
        check=True,
    )
    return run.stdout.strip()


@pytest.fixture(scope="module")
def server(gallopd_path, tmp_path_factory):
    """A gallopd with reader, writer and admin tokens; fresh in-memory database per module."""
    workdir = tmp_path_factory.mktemp("gallopd")
    tokens = workdir / "tokens.txt"
    tokens.write_text(
        "\n".join(
            _token_line(gallopd_path, token, name, name)
            for token, name in (
                (READER_TOKEN, "reader"),
                (WRITER_TOKEN, "writer"),
                (ADMIN_TOKEN, "admin"),
            )
        )
        + "\n"
    )
    process = Gallopd(gallopd_path, workdir, ["--token-file", str(tokens)])
    try:
        process.wait_until_serving(ADMIN_TOKEN)
        yield process
    finally:
        process.stop()


@pytest.fixture
def admin(server):
    with Client(server.address, token=ADMIN_TOKEN, timeout=600) as client:
        yield client


@pytest.fixture(scope="session")
def synth(gallop_cli, tmp_path_factory) -> Path:
    """`gallop synth` OBJ + PC2 pairs: pony and greyhound walking, galloping and jumping, 16
    frames each, no tubes."""
    out = tmp_path_factory.mktemp("synth")
    subprocess.run(
        [str(gallop_cli), "synth", "--out", str(out), "--frames", "16", "--bodies",
         "pony,greyhound", "--motions", "walk,gallop,jump", "--no-tubes"],
        check=True,
        capture_output=True,
    )
    return out


@pytest.fixture(scope="session")
def synth_objdir(gallop_cli, tmp_path_factory) -> Path:
    """The same animations as `synth`, as folders of per-frame OBJ files."""
    out = tmp_path_factory.mktemp("synth-objdir")
    subprocess.run(
        [str(gallop_cli), "synth", "--out", str(out), "--format", "objdir", "--frames", "16",
         "--bodies", "pony,greyhound", "--motions", "walk,gallop,jump", "--no-tubes"],
        check=True,
        capture_output=True,
    )
    return out


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The real animations (OBJ + PC2), or a skip saying where they were looked for."""
    configured = os.environ.get("GALLOP_DATA_DIR")
    repo = Path(__file__).resolve().parents[3]
    candidate = Path(configured) if configured else repo.parent / "shared" / "data"
    if not candidate.is_dir():
        pytest.skip(f"no real data at {candidate} (set GALLOP_DATA_DIR)")
    return candidate
