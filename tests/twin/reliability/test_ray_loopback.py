"""A local Ray instance (``emdb reproduce --ray`` / ``emdb study --ray``) listens on loopback only and runs with
token authentication: the listening sockets of every process of a running instance, read from ``/proc``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.twin.reliability.emdb_cli import ROOT

SCRIPT = Path(__file__).resolve().parent / "ray_listeners_script.py"


def test_a_local_ray_instance_listens_on_loopback_only() -> None:
    pytest.importorskip("ray")
    done = subprocess.run([sys.executable, str(SCRIPT)], cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    listeners = report["listeners"]
    processes = {entry["process"] for entry in listeners}
    assert {"gcs_server", "raylet"} <= processes, listeners  # the instance's servers were seen
    assert any(entry["process"].startswith("ray::") for entry in listeners), listeners  # and its workers'
    outside = [entry for entry in listeners if not entry["loopback"]]
    assert not outside, f"listening beyond loopback: {outside}"
    names = report["names"]
    servers = {pid for pid, name in names.items() if name in ("gcs_server", "raylet")}
    assert servers and all(report["auth_modes"][pid] == "token" for pid in servers), report["auth_modes"]
