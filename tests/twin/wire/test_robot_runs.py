"""``emdb run --robot zenoh:...``: the same trials as the in-process twin in lockstep; a lost server stops the run
with a checkpoint, and ``--resume`` continues it once the server is back."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from logs.reader import open_bag
from tests.twin.wire.served import REPO, free_port, serving, start_server
from twin.cli.main import main

pytest.importorskip("zenoh")
pytestmark = pytest.mark.slow

TRIALS = 2


def test_a_served_run_gives_the_in_process_trials(tmp_path: Path) -> None:
    local, remote = tmp_path / "local", tmp_path / "remote"
    common = ["run", "--condition", "baseline", "--seed", "0", "--trials", str(TRIALS), "--no-progress"]
    assert main([*common, "--world", "twin", "--out", str(local)]) == 0
    bag = tmp_path / "bag"
    with serving(tmp_path / "serve.log") as served:
        assert main([*common, "--out", str(remote), "--robot", f"zenoh:{served.endpoint}", "--bag", str(bag)]) == 0
    in_process = (local / "trials.csv").read_text()
    assert len(in_process.splitlines()) == TRIALS + 1
    assert (remote / "trials.csv").read_text() == in_process
    assert (remote / "iterations.csv").read_text() == (local / "iterations.csv").read_text()
    topics = open_bag(bag).topics  # the client-side bag: what the driver received
    assert topics["/joint_states"].count > 100 and topics["/executed_policy"].count > 0


def test_a_served_realtime_run_completes(tmp_path: Path) -> None:
    """Against a body on its own clock (no sim/step): the run's moves go through the actions and end."""
    out = tmp_path / "run"
    with serving(tmp_path / "serve.log", "--clock", "realtime") as served:
        assert main(["run", "--condition", "baseline", "--seed", "0", "--trials", "1", "--max-iterations", "6",
                     "--no-progress", "--out", str(out), "--robot", f"zenoh:{served.endpoint}"]) == 0
    rows = (out / "iterations.csv").read_text().splitlines()
    assert len(rows) == 6 + 1  # header and the six iterations the cap allows, every one run to its end


def test_a_killed_server_stops_the_run_and_resume_continues(tmp_path: Path) -> None:
    port = free_port()
    server = start_server(tmp_path / "serve1.log", port)
    run_dir = tmp_path / "run"
    robot = f"zenoh:{server.endpoint}"
    command = [sys.executable, "-m", "twin.cli", "run", "--condition", "baseline", "--seed", "1", "--trials", "3",
               "--no-progress", "--out", str(run_dir), "--robot", robot]
    run = subprocess.Popen(command, cwd=str(REPO), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        trials = run_dir / "trials.csv"
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and (not trials.exists() or len(trials.read_text().splitlines()) < 2):
            assert run.poll() is None, run.communicate()
            time.sleep(0.2)
        server.kill()
        _, stderr = run.communicate(timeout=60)
    finally:
        server.kill()
        if run.poll() is None:
            run.kill()
    assert run.returncode == 3, stderr
    last = stderr.strip().splitlines()[-1]
    assert "lost the link to" in last and server.endpoint in last and "--resume" in last
    back = start_server(tmp_path / "serve2.log", port)
    try:
        assert main(["run", "--resume", str(run_dir), "--robot", robot, "--no-progress"]) == 0
    finally:
        back.stop()
    assert len((run_dir / "trials.csv").read_text().splitlines()) == 3 + 1
    assert (run_dir / "DONE").exists() or any(p.name.upper().startswith("DONE") for p in run_dir.iterdir())
