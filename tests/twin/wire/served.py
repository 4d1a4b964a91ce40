"""``emdb serve`` in another process for the wire tests: a free loopback port, start, wait, kill."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).absolute().parents[3]
START_TIMEOUT_S = 180.0


def free_port() -> int:
    """A TCP port on 127.0.0.1 nobody listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@dataclass
class Served:
    """A running ``emdb serve`` process."""

    process: subprocess.Popen[str]
    endpoint: str
    log: Path

    def kill(self) -> None:
        """Kills the server at once (SIGKILL), as a crash would."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGKILL)
            self.process.wait(timeout=10)

    def stop(self) -> str:
        """Stops the server (SIGTERM) and returns its log."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.kill()
        return self.log.read_text()


def start_server(log: Path, port: int | None = None, *extra: str, host: str = "tcp/127.0.0.1") -> Served:
    """Starts ``emdb serve --listen HOST:PORT`` and returns once it listens."""
    endpoint = f"{host}:{port or free_port()}"
    handle = log.open("w")
    process = subprocess.Popen([sys.executable, "-m", "twin.cli", "serve", "--listen", endpoint, *extra],
                               cwd=str(REPO), stdout=handle,
                               stderr=subprocess.STDOUT, text=True)
    served = Served(process, endpoint, log)
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:
        if "listening on" in log.read_text():
            return served
        if process.poll() is not None:
            raise RuntimeError(f"emdb serve exited: {log.read_text()}")
        time.sleep(0.1)
    served.kill()
    raise RuntimeError(f"emdb serve did not start within {START_TIMEOUT_S} s: {log.read_text()}")


@contextmanager
def serving(log: Path, *extra: str, host: str = "tcp/127.0.0.1") -> Iterator[Served]:
    """A server for the duration of the block."""
    served = start_server(log, None, *extra, host=host)
    try:
        yield served
    finally:
        served.stop()
