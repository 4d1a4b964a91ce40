"""A resumed twin run continues the simulated clock: the bag it records starts where the stopped run's ended."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest

from logs.reader import open_bag
from tests.twin.reliability.emdb_cli import EMDB, ROOT, emdb, rows


@pytest.mark.slow
def test_a_resumed_twin_run_bag_continues_the_clock(tmp_path: Path) -> None:
    run_dir, first, second = tmp_path / "r", tmp_path / "bag1", tmp_path / "bag2"
    process = subprocess.Popen([EMDB, "run", "--world", "twin", "--condition", "baseline", "--trials", "3",
                                "--out", str(run_dir), "--bag", str(first), "--camera-rate", "0", "--no-progress"],
                               cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while rows(run_dir / "trials.csv") < 1:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    done = emdb("run", "--resume", str(run_dir), "--bag", str(second), "--camera-rate", "0", "--no-progress")
    assert done.returncode == 0, done.stderr
    stopped, resumed = open_bag(first), open_bag(second)
    assert stopped.end_ns > 0
    assert resumed.start_ns >= stopped.end_ns, (stopped.end_ns, resumed.start_ns)
    assert resumed.end_ns > resumed.start_ns
