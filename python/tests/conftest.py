"""Fixtures: the workspace's binaries (`footstrike`, `footstrike-replay`,
`footstrike-qtm-server`, `footstrike-live`) and a real daemon.

The binaries are taken from ``FOOTSTRIKE_BIN`` / ``FOOTSTRIKE_REPLAY_BIN`` /
``FOOTSTRIKE_QTM_SERVER_BIN`` / ``FOOTSTRIKE_LIVE_BIN`` when set, else from
``target/release`` of the workspace (what CI has after ``cargo test --workspace --release``),
else built there with ``cargo build --release``.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import threading
import uuid
from pathlib import Path
from typing import Iterator

import pytest

import footstrike

REPO = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))


def pytest_report_header(config: pytest.Config) -> str:
    return f"footstrike {footstrike.__version__} from {Path(footstrike.__file__).parent}"


def _binary(env: str, name: str, package: str) -> Path:
    if os.environ.get(env):
        return Path(os.environ[env])
    path = TARGET / "release" / name
    if not path.exists():
        subprocess.run(
            ["cargo", "build", "--release", "-p", package, "--bin", name],
            cwd=REPO,
            check=True,
        )
    return path


@pytest.fixture(scope="session")
def footstrike_bin() -> Path:
    return _binary("FOOTSTRIKE_BIN", "footstrike", "footstrike")


@pytest.fixture(scope="session")
def replay_bin() -> Path:
    return _binary("FOOTSTRIKE_REPLAY_BIN", "footstrike-replay", "footstrike-replay")


@pytest.fixture(scope="session")
def qtm_server_bin() -> Path:
    return _binary("FOOTSTRIKE_QTM_SERVER_BIN", "footstrike-qtm-server", "footstrike-live")


@pytest.fixture(scope="session")
def live_bin() -> Path:
    return _binary("FOOTSTRIKE_LIVE_BIN", "footstrike-live", "footstrike-live")


def unique_prefix(tag: str) -> str:
    """A service prefix no other test (or test run) uses."""
    return f"pytest-{tag}-{os.getpid()}-{uuid.uuid4().hex[:8]}"


class Daemon:
    """A running ``footstrike serve --prefix <unique>``, its stderr collected."""

    def __init__(self, binary: Path, prefix: str, args: list[str]) -> None:
        self.prefix = prefix
        self.lines: list[str] = []
        self._queue: queue.Queue[str] = queue.Queue()
        self.process = subprocess.Popen(
            [str(binary), "serve", "--prefix", prefix, *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "RUST_LOG": "info"},
        )
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.process.stderr is not None
        for line in self.process.stderr:
            self.lines.append(line.rstrip("\n"))
            self._queue.put(line)

    def wait_for(self, text: str, timeout: float) -> bool:
        try:
            while True:
                if text in self._queue.get(timeout=timeout):
                    return True
        except queue.Empty:
            return False

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


@pytest.fixture
def start_daemon(footstrike_bin: Path, tmp_path: Path) -> Iterator:
    """Starts daemons (``start_daemon(tag, config=None)``), each on a prefix of its own, and
    stops them after the test."""
    started: list[Daemon] = []

    def start(tag: str, config: str | None = None) -> Daemon:
        args: list[str] = []
        if config is not None:
            path = tmp_path / f"{tag}.toml"
            path.write_text(config)
            args = ["--config", str(path)]
        d = Daemon(footstrike_bin, unique_prefix(tag), args)
        started.append(d)
        if not d.wait_for("footstrike daemon ready", timeout=60):
            d.stop()
            pytest.fail(f"the daemon did not log ready; stderr: {d.lines}")
        return d

    yield start
    for d in started:
        d.stop()


@pytest.fixture
def daemon(start_daemon) -> Daemon:
    """One daemon with the built-in defaults (Table 1 as body 0)."""
    return start_daemon("daemon")


def run_eval(footstrike_bin: Path, lines: list[dict], params: Path | None = None) -> list[dict]:
    """``footstrike eval`` on JSON lines; its output lines, parsed."""
    args = [str(footstrike_bin), "eval"]
    if params is not None:
        args += ["--params", str(params)]
    text = "".join(json.dumps(line, allow_nan=False) + "\n" for line in lines)
    out = subprocess.run(args, input=text, capture_output=True, text=True, timeout=120)
    assert out.returncode in (0, 1), out.stderr
    return [json.loads(line) for line in out.stdout.splitlines()]
