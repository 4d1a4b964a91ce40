"""Starts a local Ray instance as ``emdb reproduce --ray`` does, runs tasks, and prints the listening sockets of
every process of the instance (the descendants of this driver) and the authentication mode each runs with.

Usage: ``python ray_listeners_script.py``; prints one JSON object. Used by ``test_ray_loopback.py``.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from tests.twin.reliability.sockets import descendants, listening_sockets
from twin.experiment.executor import ExecutorConfig, start_ray


def _remote_pid() -> int:
    return os.getpid()


def main() -> None:
    ray = start_ray(ExecutorConfig(jobs=2, ray_address="local"))
    try:
        remote = ray.remote(num_cpus=1)(_remote_pid)
        workers = sorted(set(ray.get([remote.remote() for _ in range(4)])))
        time.sleep(1.0)  # the agents finish starting
        pids = descendants(os.getpid())
        modes = {}
        for pid in pids:
            try:
                environment = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
            except OSError:
                continue
            entry = next((e for e in environment if e.startswith(b"RAY_AUTH_MODE=")), b"RAY_AUTH_MODE=")
            modes[pid] = entry.split(b"=", 1)[1].decode()
        names = {pid: Path(f"/proc/{pid}/comm").read_text().strip() for pid in modes}
        listeners = [{"pid": s.pid, "process": s.process, "ip": s.ip, "port": s.port, "loopback": s.loopback}
                     for s in listening_sockets([os.getpid(), *pids])]
        print(json.dumps({"workers": workers, "listeners": listeners, "auth_modes": modes, "names": names}))
    finally:
        ray.shutdown()


if __name__ == "__main__":
    main()
